#!/usr/bin/env python3
"""An Azure Kinect on the graph, as an independent DDS peer (Eclipse Cyclone DDS): it publishes
body tracking as the Azure Kinect ROS driver does, `visualization_msgs/MarkerArray` on
`/body_tracking_data` (reliable, volatile, depth 1), 32 SPHERE markers per body with id
body·100 + joint in k4abt order, positions in metres, at `--rate` Hz, stamped with this
machine's system clock, in the frame `--frame`.

The body stands still but for its right elbow (k4abt 13) and wrist (14, and the hand joints
15–17 with it), which move linearly between the plan's keyframes. The plan is JSON:

  {"body": {"0": [x, y, z], "4": [...], ...},         # k4abt joints; those not given stand at 0
   "arm": [{"after_s": t, "elbow": [x, y, z], "wrist": [x, y, z]}, ...],
   "faults": [{"after_s": t, "until_s": t2, "kind": "silent" | "nan" | "future" | "stale"}]}

with t counted from the first joint_states read (the plant's first tick, kept in its
transient-local history). During a fault it sends nothing (`silent`), or markers with a NaN
wrist (`nan`), stamped 100 s ahead (`future`) or 5 s behind (`stale`). Each sample written is
printed as a JSON line `{"now_ns": system clock, "stamp_ns": its stamp, "run_s": t,
"fault": kind or null}`; the peer exits
once it reads a joint_states `--until-run-ns` after the first.

  python3 tests/interop/cyclone_kinect.py --domain 84 --plan plan.json --until-run-ns 20000000000
"""
import argparse
import json
import time
from dataclasses import dataclass

from cyclone_peer import Header, JointState, Point, Pose, Quaternion, Time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float32, float64, int32, sequence, uint8, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader, InvalidSample
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class ColorRGBA(IdlStruct, typename="std_msgs::msg::dds_::ColorRGBA_"):
    r: float32
    g: float32
    b: float32
    a: float32


@dataclass
class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: int32
    nanosec: uint32


@dataclass
class CompressedImage(IdlStruct, typename="sensor_msgs::msg::dds_::CompressedImage_"):
    header: Header
    format: str
    data: sequence[uint8]


@dataclass
class UVCoordinate(IdlStruct, typename="visualization_msgs::msg::dds_::UVCoordinate_"):
    u: float32
    v: float32


@dataclass
class MeshFile(IdlStruct, typename="visualization_msgs::msg::dds_::MeshFile_"):
    filename: str
    data: sequence[uint8]


@dataclass
class Marker(IdlStruct, typename="visualization_msgs::msg::dds_::Marker_"):
    """The Jazzy layout."""
    header: Header
    ns: str
    id: int32
    type: int32
    action: int32
    pose: Pose
    scale: Vector3
    color: ColorRGBA
    lifetime: Duration
    frame_locked: bool
    points: sequence[Point]
    colors: sequence[ColorRGBA]
    texture_resource: str
    texture: CompressedImage
    uv_coordinates: sequence[UVCoordinate]
    text: str
    mesh_resource: str
    mesh_file: MeshFile
    mesh_use_embedded_materials: bool


@dataclass
class MarkerArray(IdlStruct, typename="visualization_msgs::msg::dds_::MarkerArray_"):
    markers: sequence[Marker]


SPHERE, ADD = 2, 0
ARM = {13: "elbow", 14: "wrist", 15: "wrist", 16: "wrist", 17: "wrist"}


def lerp(a, b, share):
    return [x + (y - x) * share for x, y in zip(a, b)]


def arm_at(keyframes, t):
    """Elbow and wrist at run time t: linear between keyframes, held outside."""
    before = [k for k in keyframes if k["after_s"] <= t]
    after = [k for k in keyframes if k["after_s"] > t]
    if not before:
        return after[0]["elbow"], after[0]["wrist"]
    if not after:
        return before[-1]["elbow"], before[-1]["wrist"]
    a, b = before[-1], after[0]
    share = (t - a["after_s"]) / (b["after_s"] - a["after_s"])
    return lerp(a["elbow"], b["elbow"], share), lerp(a["wrist"], b["wrist"], share)


def markers(plan, t, stamp_ns, frame, nan_wrist):
    elbow, wrist = arm_at(plan["arm"], t)
    if nan_wrist:
        wrist = [float("nan")] * 3
    header = Header(stamp=Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000),
                    frame_id=frame)
    out = []
    for joint in range(32):
        if joint in ARM:
            at = {"elbow": elbow, "wrist": wrist}[ARM[joint]]
        else:
            at = plan["body"].get(str(joint), plan["body"]["0"])
        out.append(Marker(
            header=header, ns="", id=100 + joint, type=SPHERE, action=ADD,
            pose=Pose(position=Point(*at), orientation=Quaternion(0.0, 0.0, 0.0, 1.0)),
            scale=Vector3(0.05, 0.05, 0.05), color=ColorRGBA(0.0, 1.0, 0.0, 1.0),
            lifetime=Duration(0, 250_000_000), frame_locked=False, points=[], colors=[],
            texture_resource="", texture=CompressedImage(header=Header(stamp=Time(0, 0), frame_id=""),
                                                         format="", data=[]),
            uv_coordinates=[], text="", mesh_resource="",
            mesh_file=MeshFile(filename="", data=[]), mesh_use_embedded_materials=False))
    return MarkerArray(markers=out)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--namespace", default="/cdpm")
    parser.add_argument("--plan", required=True)
    parser.add_argument("--until-run-ns", type=int, required=True)
    parser.add_argument("--rate", type=float, default=30.0)
    parser.add_argument("--frame", default="world")
    parser.add_argument("--timeout", type=float, default=120.0)
    args = parser.parse_args()
    with open(args.plan) as f:
        plan = json.load(f)

    participant = DomainParticipant(args.domain)
    cdr = Policy.DataRepresentation(use_cdrv0_representation=True)
    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    driver = Qos(reliable, Policy.Durability.Volatile, Policy.History.KeepLast(1), cdr)
    kept = Qos(reliable, Policy.Durability.TransientLocal, Policy.History.KeepLast(1000), cdr)
    writer = DataWriter(participant, Topic(participant, "rt/body_tracking_data", MarkerArray),
                        qos=driver)
    states = DataReader(participant,
                        Topic(participant, f"rt{args.namespace}/joint_states", JointState),
                        qos=kept)
    first = None
    deadline = time.monotonic() + args.timeout
    started = None
    period = 1.0 / args.rate
    next_send = time.monotonic()
    while time.monotonic() < deadline:
        for state in states.take(N=100):
            if isinstance(state, InvalidSample):
                continue
            ns = state.header.stamp.sec * 1_000_000_000 + state.header.stamp.nanosec
            if first is None:
                first = ns
                started = time.monotonic()
            if ns - first >= args.until_run_ns:
                return
        now = time.monotonic()
        if started is not None and now >= next_send:
            next_send = now + period
            t = now - started
            fault = next((f["kind"] for f in plan.get("faults", [])
                          if f["after_s"] <= t < f["until_s"]), None)
            if fault == "silent":
                continue
            now_ns = time.time_ns()
            stamp_ns = now_ns + {"future": 100_000_000_000, "stale": -5_000_000_000}.get(fault, 0)
            writer.write(markers(plan, t, stamp_ns, args.frame, fault == "nan"))
            print(json.dumps({"now_ns": now_ns, "stamp_ns": stamp_ns, "run_s": t, "fault": fault}),
                  flush=True)
        time.sleep(0.002)
    raise SystemExit("timed out before the run's end")


if __name__ == "__main__":
    main()
