#!/usr/bin/env python3
"""Writes the fuzz targets' seed corpora under fuzz/seeds/: for `cdr_decode`, the golden CDR
bytes of each subscribed type (tests/fixtures/cdr_golden.json) behind the byte that selects it;
for `robot_file`, the robot files; for `params_file`, a params file of each form we read."""
import json
import pathlib

root = pathlib.Path(__file__).resolve().parent.parent
corpus = root / "fuzz" / "seeds"
# The order of the match in fuzz_targets/cdr_decode.rs.
KINDS = ["sensor_msgs/msg/JointState", "geometry_msgs/msg/PoseStamped", "cdpm_msgs/msg/RailCommand",
         "cdpm_msgs/msg/WinchCommand", "std_msgs/msg/Bool", "rosgraph_msgs/msg/Clock",
         "cdpm_msgs/msg/MotionHold", "cdpm_msgs/msg/Clearance", "cdpm_msgs/msg/CableTensions",
         "cdpm_msgs/msg/ReconfigurationEvent", "diagnostic_msgs/msg/DiagnosticArray",
         "tf2_msgs/msg/TFMessage", "rcl_interfaces/msg/Log", "visualization_msgs/msg/MarkerArray",
         "cdpm_msgs/msg/HumanSkeletonArray", "zed_msgs/msg/ObjectsStamped",
         ("tf2_msgs/msg/TFMessage", "hri_msgs/msg/IdsList"),
         "lifecycle_msgs/srv/ChangeState_Request", "std_msgs/msg/String"]
golden = {m["type"]: bytes.fromhex(m["cdr_hex"]) for m in
          json.loads((root / "tests/fixtures/cdr_golden.json").read_text())["messages"]}
(corpus / "cdr_decode").mkdir(parents=True, exist_ok=True)
for kind, interfaces in enumerate(KINDS):
    # A pair is decoded as one message of both, each part aligned as CDR aligns it.
    body = b""
    for interface in interfaces if isinstance(interfaces, tuple) else (interfaces,):
        body += bytes(-len(body) % 4) + golden[interface][4:]  # without the encapsulation header
    name = "+".join(interfaces) if isinstance(interfaces, tuple) else interfaces
    (corpus / "cdr_decode" / name.replace("/", "_")).write_bytes(bytes([kind]) + body)
(corpus / "robot_file").mkdir(parents=True, exist_ok=True)
for robot in (root / "params/robots").glob("*.yaml"):
    (corpus / "robot_file" / robot.name).write_bytes(robot.read_bytes())
(corpus / "params_file").mkdir(parents=True, exist_ok=True)
(corpus / "params_file" / "wildcard.yaml").write_text(
    "/**:\n  ros__parameters:\n    rate_hz: 10.0\n    mode: lockstep\n    initial_pose: [3.0, 3.5, 4.0, 0.0, 0.0, 0.0]\n")
(corpus / "params_file" / "nested.yaml").write_text(
    "cdpm:\n  cdpm_plant:\n    ros__parameters:\n      ticks: 200\n      rail_model: ideal\n      flags: [true, false]\n")
