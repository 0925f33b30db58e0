#!/usr/bin/env python3
"""Golden CDR bytes for every message type the nodes use, made by an independent serializer.

The bytes come from the `rosbags` package: its ROS 2 Jazzy typestore for the standard types,
our own `msgs/msg/*.msg` files parsed by rosbags for `cdpm_msgs`, and the ZED wrapper's
`zed_msgs` fields as listed in `msgs/zed_msgs/*.msg`, and ROS4HRI's `hri_msgs` fields as listed
in `msgs/hri_msgs/*.msg`, and the parts of `lifecycle_msgs`' services as Jazzy's `.srv` files
define them. Each sample's values are written
beside its bytes, so the Rust test (`msgs/tests/golden_cdr.rs`) builds the same message from the
values, encodes it and compares, then decodes the bytes and compares the values.

Values are chosen so that float32 values are exact in JSON, no two fields of a message share a value (a swapped field order changes
the bytes), strings have lengths that exercise CDR alignment, and arrays are non-empty.

Run from the repository root:  python3 tests/scripts/make_cdr_golden.py [OUT]
(OUT defaults to tests/fixtures/cdr_golden.json; the test writes elsewhere and compares.)
"""
import json
import sys
from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.typesys.store import Nodetype

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "tests" / "fixtures" / "cdr_golden.json"

typestore = get_typestore(Stores.ROS2_JAZZY)
own_types = {}
for path in sorted((ROOT / "msgs" / "msg").glob("*.msg")):
    own_types.update(get_types_from_msg(path.read_text(), f"cdpm_msgs/msg/{path.stem}"))
for path in sorted((ROOT / "msgs" / "zed_msgs").glob("*.msg")):
    own_types.update(get_types_from_msg(path.read_text(), f"zed_msgs/msg/{path.stem}"))
for path in sorted((ROOT / "msgs" / "hri_msgs").glob("*.msg")):
    own_types.update(get_types_from_msg(path.read_text(), f"hri_msgs/msg/{path.stem}"))
# lifecycle_msgs' services, which the typestore lacks: each request and response as ROS 2
# Jazzy's .srv files define them, an empty request as its one-byte placeholder.
LIFECYCLE_SERVICES = {
    "ChangeState_Request": "lifecycle_msgs/Transition transition",
    "ChangeState_Response": "bool success",
    "GetState_Response": "lifecycle_msgs/State current_state",
    "GetAvailableStates_Response": "lifecycle_msgs/State[] available_states",
    "GetAvailableTransitions_Response":
        "lifecycle_msgs/TransitionDescription[] available_transitions",
    "GetState_Request": "uint8 structure_needs_at_least_one_member",
}
for name, text in LIFECYCLE_SERVICES.items():
    # Parsed as a message (rosbags names a parsed srv part .../srv/msg/...), kept as the srv part.
    (fields,) = get_types_from_msg(text, f"lifecycle_msgs/msg/{name}").values()
    own_types[f"lifecycle_msgs/srv/{name}"] = fields
typestore.register(own_types)

NUMPY_TYPES = {
    "bool": np.bool_, "byte": np.uint8, "char": np.uint8, "uint8": np.uint8, "int8": np.int8,
    "uint16": np.uint16, "int16": np.int16, "uint32": np.uint32, "int32": np.int32,
    "uint64": np.uint64, "int64": np.int64, "float32": np.float32, "float64": np.float64,
}


def build(typename, values):
    """A rosbags message of `typename` from a dict, recursively; every field must be given."""
    _, fields = typestore.fielddefs[typename]
    names = [name for name, _ in fields]
    if set(values) != set(names):
        raise SystemExit(f"{typename}: fields {sorted(values)} != {sorted(names)}")
    kwargs = {}
    for name, (kind, detail) in fields:
        value = values[name]
        if kind == Nodetype.NAME:
            kwargs[name] = build(detail, value)
        elif kind == Nodetype.BASE:
            kwargs[name] = value
        else:  # sequence or array
            (element_kind, element), _ = detail
            if element_kind == Nodetype.NAME:
                kwargs[name] = [build(element, v) for v in value]
            elif element[0] == "string":
                kwargs[name] = list(value)
            else:
                kwargs[name] = np.array(value, dtype=NUMPY_TYPES[element[0]])
    return typestore.types[typename](**kwargs)


def stamp(sec, nanosec, frame):
    return {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": frame}


def point(x, y, z):
    return {"x": x, "y": y, "z": z}


def quaternion(x, y, z, w):
    return {"x": x, "y": y, "z": z, "w": w}


def color(r, g, b, a):
    return {"r": r, "g": g, "b": b, "a": a}


POSE = {"position": point(1.5, -2.25, 4.0), "orientation": quaternion(0.125, -0.25, 0.375, 0.875)}
TRANSFORM = {"translation": point(0.5, 0.75, -1.0), "rotation": quaternion(-0.5, 0.5, 0.25, 0.625)}
WRENCH = {"force": point(1.0, -2.0, -245.25), "torque": point(0.03125, -0.5, 7.0)}
HEADER = stamp(1_700_000_123, 456_789_012, "world")
COMPRESSED = {"header": stamp(-3, 7, "cam"), "format": "png", "data": [137, 80, 78, 71, 13]}
POINT_FIELD = {"name": "intensity", "offset": 12, "datatype": 7, "count": 1}
KEY_VALUE = {"key": "residual_m", "value": "3.2e-10"}
STATUS = {"level": 1, "name": "cdpm_kinematics: forward kinematics", "message": "slow",
          "hardware_id": "cdpm", "values": [KEY_VALUE, {"key": "iterations", "value": "7"}]}
MARKER = {
    "header": stamp(12, 500_000_000, "world"), "ns": "cables", "id": 7, "type": 5, "action": 0,
    "pose": POSE, "scale": point(0.01, 0.02, 0.03), "color": color(0.25, 0.5, 0.75, 1.0),
    "lifetime": {"sec": 2, "nanosec": 1000}, "frame_locked": True,
    "points": [point(0.0, 1.0, 2.0), point(3.0, 4.0, 5.0)],
    "colors": [color(1.0, 0.0, 0.0, 0.5), color(0.0, 1.0, 0.0, 0.25)],
    "texture_resource": "package://cdpm/tex.png", "texture": COMPRESSED,
    "uv_coordinates": [{"u": 0.125, "v": 0.875}], "text": "cable 1",
    "mesh_resource": "", "mesh_file": {"filename": "platform.stl", "data": [1, 2, 3]},
    "mesh_use_embedded_materials": False,
}
PAIR = {"kind": 0, "cable_a": "cable7", "cable_b": "cable8", "person": "", "limb": "",
        "distance": 0.131, "threshold": 0.132, "point_a": point(1.0, 2.0, 3.0),
        "point_b": point(1.1, 2.1, 3.1)}
HUMAN_PAIR = {"kind": 1, "cable_a": "cable3", "cable_b": "", "person": "operator_1",
              "limb": "right_forearm", "distance": 0.25, "threshold": 0.3,
              "point_a": point(-1.0, 0.5, 1.25), "point_b": point(-1.2, 0.5, 1.25)}

JOINT = {"name": "right_wrist", "position": {"x": 6.0, "y": 0.7, "z": 1.1}, "confidence": 0.5}
LIMB = {"name": "right_forearm", "joint_a": "right_elbow", "joint_b": "right_wrist",
        "radius": 0.05}
SKELETON = {"id": "1", "source": "azure_kinect", "tracking_state": 1, "confidence": 1.0,
            "joints": [JOINT, dict(JOINT, name="right_elbow")], "limbs": [LIMB]}

def keypoints(count, dims, start):
    """`count` keypoints of `dims` coordinates, every value distinct and exact in float32."""
    return [{"kp": [start + 0.25 * (dims * k + d) for d in range(dims)]} for k in range(count)]


def box(corners, dims, start):
    return {"corners": keypoints(corners, dims, start)}


ZED_OBJECT = {
    "label": "Person", "label_id": 7, "sublabel": "Body", "confidence": 87.5,
    "position": [1.5, -0.25, 2.75], "position_covariance": [0.5, 0.0, 0.0, 0.75, 0.0, 1.25],
    "velocity": [0.125, 0.0, -0.0625], "tracking_available": True, "tracking_state": 1,
    "action_state": 2,
    "bounding_box_2d": {"corners": [{"kp": [10 + k, 20 + k]} for k in range(4)]},
    "bounding_box_3d": box(8, 3, 100.0), "dimensions_3d": [0.5, 1.75, 0.25],
    "skeleton_available": True, "body_format": 2,
    "head_bounding_box_2d": box(4, 2, 200.0), "head_bounding_box_3d": box(8, 3, 300.0),
    "head_position": [1.0, 1.5, 1.625], "skeleton_2d": {"keypoints": keypoints(70, 2, 400.0)},
    "skeleton_3d": {"keypoints": keypoints(70, 3, 500.0)},
}

DIMENSION = {"label": "joints", "size": 3, "stride": 7}
LAYOUT = {"dim": [DIMENSION], "data_offset": 11}
TRAJECTORY_POINT = {"positions": [4.25, 0.75], "velocities": [0.5, -1.25],
                    "accelerations": [], "effort": [], "time_from_start": {"sec": 0,
                                                                           "nanosec": 100_000_000}}

STATE = {"id": 13, "label": "activating"}
LIFECYCLE_TRANSITION = {"id": 3, "label": "activate"}
TRANSITION_DESCRIPTION = {"transition": LIFECYCLE_TRANSITION,
                          "start_state": {"id": 2, "label": "inactive"}, "goal_state": STATE}

SAMPLES = {
    "builtin_interfaces/msg/Time": {"sec": -2, "nanosec": 999_999_999},
    "builtin_interfaces/msg/Duration": {"sec": 3, "nanosec": 250},
    "std_msgs/msg/Header": HEADER,
    "std_msgs/msg/ColorRGBA": color(0.125, 0.25, 0.375, 0.5),
    "std_msgs/msg/Bool": {"data": True},
    "rcl_interfaces/msg/Log": {"stamp": {"sec": 1797129889, "nanosec": 598184836}, "level": 30,
                               "name": "cdpm.cdpm_plant", "msg": "tick 7: holding: estop",
                               "file": "nodes/cdpm_nodes/src/plant.rs", "function": "",
                               "line": 716},
    "std_msgs/msg/String": {"data": "name: thesis_8cable\nframe_id: world\n"},
    "std_msgs/msg/MultiArrayDimension": DIMENSION,
    "std_msgs/msg/MultiArrayLayout": LAYOUT,
    "std_msgs/msg/Float64MultiArray": {"layout": LAYOUT, "data": [2.375, -0.625, 9.5]},
    "trajectory_msgs/msg/JointTrajectoryPoint": TRAJECTORY_POINT,
    "trajectory_msgs/msg/JointTrajectory": {
        "header": stamp(0, 0, ""), "joint_names": ["cable1", "cable1_carriage"],
        "points": [TRAJECTORY_POINT, dict(TRAJECTORY_POINT, positions=[1.5, 2.5])]},
    "geometry_msgs/msg/Point": point(1.0, -2.0, 3.5),
    "geometry_msgs/msg/Vector3": point(-0.5, 0.25, 9.81),
    "geometry_msgs/msg/Quaternion": quaternion(0.1, 0.2, 0.3, 0.9),
    "geometry_msgs/msg/Pose": POSE,
    "geometry_msgs/msg/PoseStamped": {"header": HEADER, "pose": POSE},
    "geometry_msgs/msg/Transform": TRANSFORM,
    "geometry_msgs/msg/TransformStamped": {"header": stamp(5, 6, "world"),
                                           "child_frame_id": "platform", "transform": TRANSFORM},
    "geometry_msgs/msg/Wrench": WRENCH,
    "geometry_msgs/msg/WrenchStamped": {"header": stamp(8, 9, "platform"), "wrench": WRENCH},
    "sensor_msgs/msg/JointState": {
        "header": stamp(0, 100_000_000, ""), "name": ["cable1", "cable1_carriage", "c"],
        "position": [3.25, 0.5, 7.0], "velocity": [-0.125, 0.0, 1.5], "effort": [25.5, 0.0, 120.0]},
    "sensor_msgs/msg/PointField": POINT_FIELD,
    "sensor_msgs/msg/PointCloud2": {
        "header": stamp(11, 12, "camera"), "height": 1, "width": 2,
        "fields": [{"name": "x", "offset": 0, "datatype": 7, "count": 1}, POINT_FIELD],
        "is_bigendian": False, "point_step": 16, "row_step": 32, "data": list(range(32)),
        "is_dense": True},
    "sensor_msgs/msg/CompressedImage": COMPRESSED,
    "visualization_msgs/msg/UVCoordinate": {"u": 0.5, "v": -0.75},
    "visualization_msgs/msg/MeshFile": {"filename": "a.dae", "data": [255, 0, 127]},
    "visualization_msgs/msg/Marker": MARKER,
    "visualization_msgs/msg/MarkerArray": {"markers": [MARKER, dict(MARKER, id=8, text="x")]},
    "tf2_msgs/msg/TFMessage": {"transforms": [
        {"header": stamp(1, 2, "world"), "child_frame_id": "platform", "transform": TRANSFORM},
        {"header": stamp(3, 4, "world"), "child_frame_id": "rail_1", "transform": TRANSFORM}]},
    "rosgraph_msgs/msg/Clock": {"clock": {"sec": 19, "nanosec": 900_000_000}},
    "diagnostic_msgs/msg/KeyValue": KEY_VALUE,
    "diagnostic_msgs/msg/DiagnosticStatus": STATUS,
    "diagnostic_msgs/msg/DiagnosticArray": {"header": stamp(20, 0, ""), "status": [
        STATUS, {"level": 2, "name": "cdpm_plant", "message": "holding: estop",
                 "hardware_id": "", "values": []}]},
    "cdpm_msgs/msg/WinchCommand": {"header": stamp(4, 200_000_000, "world"),
                                   "name": ["cable1", "cable2"], "length": [5.125, 6.5],
                                   "velocity": [0.25, -0.375]},
    "cdpm_msgs/msg/RailCommand": {"header": stamp(4, 300_000_000, "world"),
                                  "name": ["cable1", "cable2", "cable3"],
                                  "height": [8.3, 0.5, 7.75]},
    "cdpm_msgs/msg/CableTensions": {"header": stamp(4, 400_000_000, "world"),
                                    "name": ["cable1", "cable2"], "tension": [20.0, 35.68],
                                    "feasible": True, "margin": 37.66, "method": "fast"},
    "cdpm_msgs/msg/ClearancePair": PAIR,
    "cdpm_msgs/msg/Clearance": {"header": stamp(5, 100_000_000, "world"),
                                "pairs": [PAIR, HUMAN_PAIR],
                                "people_unknown": "no skeleton for 0.6 s"},
    "cdpm_msgs/msg/ReconfigurationEvent": {"header": stamp(0, 900_000_000, "world"), "kind": 0,
                                           "cable_a": "cable8", "cable_b": "",
                                           "person": "3", "limb": "right_forearm",
                                           "distance": 0.1315, "moved": "cable8",
                                           "height": 8.3},
    "cdpm_msgs/msg/HumanJoint": JOINT,
    "cdpm_msgs/msg/HumanLimb": LIMB,
    "cdpm_msgs/msg/HumanSkeleton": SKELETON,
    "cdpm_msgs/msg/HumanSkeletonArray": {"header": stamp(7, 250_000_000, "depth_camera_link"),
                                         "people": [SKELETON, dict(SKELETON, id="2", joints=[],
                                                                   limbs=[], tracking_state=2)]},
    "zed_msgs/msg/Keypoint3D": {"kp": [0.5, -1.25, 2.0]},
    "zed_msgs/msg/Keypoint2Df": {"kp": [3.5, 4.25]},
    "zed_msgs/msg/Keypoint2Di": {"kp": [640, 480]},
    "zed_msgs/msg/BoundingBox2Di": ZED_OBJECT["bounding_box_2d"],
    "zed_msgs/msg/BoundingBox2Df": ZED_OBJECT["head_bounding_box_2d"],
    "zed_msgs/msg/BoundingBox3D": ZED_OBJECT["bounding_box_3d"],
    "zed_msgs/msg/Skeleton2D": ZED_OBJECT["skeleton_2d"],
    "zed_msgs/msg/Skeleton3D": ZED_OBJECT["skeleton_3d"],
    "zed_msgs/msg/Object": ZED_OBJECT,
    "zed_msgs/msg/ObjectsStamped": {"header": stamp(9, 33_000_000, "zed_left_camera_frame"),
                                    "objects": [ZED_OBJECT,
                                                dict(ZED_OBJECT, label_id=8, body_format=0)]},
    "hri_msgs/msg/IdsList": {"header": stamp(10, 66_000_000, "head_front_camera"),
                             "ids": ["67dd1", "b0", "c1d2e3f"]},
    "cdpm_msgs/msg/MotionHold": {"header": stamp(6, 0, "world"), "hold": True,
                                 "reason": "carriage cable7 moving"},
    "lifecycle_msgs/msg/State": STATE,
    "lifecycle_msgs/msg/Transition": LIFECYCLE_TRANSITION,
    "lifecycle_msgs/msg/TransitionDescription": TRANSITION_DESCRIPTION,
    "lifecycle_msgs/msg/TransitionEvent": {
        "timestamp": 1_797_925_431_892_519_932, "transition": {"id": 30,
                                                               "label": "transition_success"},
        "start_state": STATE, "goal_state": {"id": 3, "label": "active"}},
    "lifecycle_msgs/srv/GetState_Request": {"structure_needs_at_least_one_member": 0},
    "lifecycle_msgs/srv/ChangeState_Request": {"transition": {"id": 1, "label": "configure"}},
    "lifecycle_msgs/srv/ChangeState_Response": {"success": True},
    "lifecycle_msgs/srv/GetState_Response": {"current_state": {"id": 2, "label": "inactive"}},
    "lifecycle_msgs/srv/GetAvailableStates_Response": {"available_states": [
        STATE, {"id": 15, "label": "errorprocessing"}]},
    "lifecycle_msgs/srv/GetAvailableTransitions_Response": {"available_transitions": [
        TRANSITION_DESCRIPTION, dict(TRANSITION_DESCRIPTION,
                                     transition={"id": 6, "label": "shutdown"})]},
}


def main():
    fixtures = []
    for typename, values in SAMPLES.items():
        cdr = typestore.serialize_cdr(build(typename, values), typename)
        # The decoder must give back exactly the values we started from.
        decoded = typestore.deserialize_cdr(cdr, typename)
        assert typestore.serialize_cdr(decoded, typename) == cdr, typename
        fixtures.append({"type": typename, "value": values, "cdr_hex": bytes(cdr).hex()})
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else OUT
    out.write_text(json.dumps({
        "generator": "tests/scripts/make_cdr_golden.py",
        "serializer": "rosbags (ROS 2 Jazzy typestore; cdpm_msgs from msgs/msg/*.msg; zed_msgs from "
                      "msgs/zed_msgs/*.msg; hri_msgs from msgs/hri_msgs/*.msg; lifecycle_msgs' service "
                      "parts from Jazzy's .srv fields)",
        "messages": fixtures,
    }, indent=1) + "\n")
    print(f"wrote {len(fixtures)} messages to {out}")


if __name__ == "__main__":
    main()
