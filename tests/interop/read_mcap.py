#!/usr/bin/env python3
"""Reads a run's MCAP file with the independent `mcap` and `mcap-ros2-support` readers, decoding
every message from the schemas the file itself carries, and prints what it found as JSON:
whether the file is complete (summary and footer written), message counts per topic, the joint
count of every joint_states message, each joint_states and winch_cmd stamp, the platform's
position on every `pose` message (stamp, x, y, z) and its orientation (stamp, x, y, z, w), each
`joint_states`' carriage heights (stamp, {joint: height}), every `/tf` transform (stamp,
parent, child, x, y, z, qx, qy, qz, qw), every `pose_cmd` (stamp, x, y, z, qx, qy, qz, qw),
the end points of the cables on every `markers` message (stamp, [[x, y, z], …]), each
`tensions` (stamp, [tension, …] in the message's order,
[name, …]), every pair of every `clearance` (stamp, kind, cable_a, cable_b, person, limb,
distance, threshold), each `workspace` cloud's stamp, frame, field names, point count and points ([x, y, z, margin],
decoded by the fields' offsets and types), every `events` message (stamp, kind, cable_a,
cable_b, person, limb, moved), every
`plant_hold` and `motion_hold` (stamp,
hold, reason), every `rail_cmd` (stamp, heights), per `clearance` the closest cable–limb pair
(stamp, cable, person, limb, distance) and why the people were unknown (stamp, reason),
every /diagnostics status (name, level, message, values), every /rosout line (logger, text), the
schema encodings, the metadata records' keys and the run's time base; and the clocks: each joint_states, /rosout and
/diagnostics message's stamp beside the recorder's log time (ns).

A file that a killed writer left without its summary and footer is read record by record up to
the cut.

  python3 tests/interop/read_mcap.py runs/thesis_circular/run.mcap
"""
import json
import struct
import sys
from collections import Counter

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory


def nanos(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def read(path):
    """(profile, messages, metadata, complete)."""
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            messages = list(reader.iter_decoded_messages())
            metadata = {record.name: dict(record.metadata) for record in reader.iter_metadata()}
            return reader.get_header().profile, messages, metadata, True
    except McapError:
        pass  # no summary or footer: read it as a stream
    # A non-seeking reader answers one query: one pass each for the header, the messages and the
    # metadata.
    messages, metadata = [], {}
    with open(path, "rb") as stream:
        profile = NonSeekingReader(stream).get_header().profile
    with open(path, "rb") as stream:
        reader = NonSeekingReader(stream, decoder_factories=[DecoderFactory()])
        try:
            # In file order: sorting by time would read to the end first, and the end is cut.
            for record in reader.iter_decoded_messages(log_time_order=False):
                messages.append(record)
        except McapError:
            pass  # the cut: a record written only in part
    with open(path, "rb") as stream:
        try:
            for record in NonSeekingReader(stream).iter_metadata():
                metadata[record.name] = dict(record.metadata)
        except McapError:
            pass
    return profile, messages, metadata, False


# PointField datatype codes and their struct formats.
POINT_FIELD_FORMATS = {1: "b", 2: "B", 3: "h", 4: "H", 5: "i", 6: "I", 7: "f", 8: "d"}


def cloud_points(cloud):
    """The points of a PointCloud2, each the list of its fields' values."""
    order = ">" if cloud.is_bigendian else "<"
    data = bytes(cloud.data)
    points = []
    for start in range(0, cloud.width * cloud.height * cloud.point_step, cloud.point_step):
        points.append([struct.unpack_from(order + POINT_FIELD_FORMATS[f.datatype], data,
                                          start + f.offset)[0] for f in cloud.fields])
    return points


def main(path):
    counts = Counter()
    joints = []
    stamps = []
    winch_stamps = []
    poses = []
    orientations = []
    carriages = []
    transforms = []
    pose_cmds = []
    cable_markers = []
    clouds = []
    tensions = []
    pairs = []
    events = []
    plant_holds = []
    motion_holds = []
    rails = []
    limbs = []
    unknown = []
    statuses = []
    rosout = []
    # [stamp, log time] per message, and the logger of each /rosout line.
    times = {"joint_states": [], "rosout": [], "diagnostics": []}
    encodings = {}
    profile, messages, metadata, complete = read(path)
    for schema, channel, message, decoded in messages:
        counts[channel.topic] += 1
        encodings[channel.topic] = [schema.encoding, channel.message_encoding, schema.name]
        if channel.topic.endswith("/joint_states"):
            joints.append(len(decoded.name))
            assert len(decoded.position) == len(decoded.velocity) == len(decoded.effort) == len(decoded.name)
            stamps.append(nanos(decoded.header.stamp))
            times["joint_states"].append([nanos(decoded.header.stamp), message.log_time])
            heights = {n: p for n, p in zip(decoded.name, decoded.position) if n.endswith("_carriage")}
            carriages.append([nanos(decoded.header.stamp), heights])
        elif channel.topic.endswith("/winch_cmd"):
            winch_stamps.append(nanos(decoded.header.stamp))
        elif channel.topic.endswith("/pose"):
            position = decoded.pose.position
            poses.append([nanos(decoded.header.stamp), position.x, position.y, position.z])
            q = decoded.pose.orientation
            orientations.append([nanos(decoded.header.stamp), q.x, q.y, q.z, q.w])
        elif channel.topic.endswith("/pose_cmd"):
            p, q = decoded.pose.position, decoded.pose.orientation
            pose_cmds.append([nanos(decoded.header.stamp), p.x, p.y, p.z, q.x, q.y, q.z, q.w])
        elif channel.topic.endswith("/markers"):
            for marker in decoded.markers:
                if marker.ns == "cables":
                    cable_markers.append([nanos(marker.header.stamp),
                                          [[p.x, p.y, p.z] for p in marker.points]])
        elif channel.topic.endswith("/workspace"):
            clouds.append({"stamp": nanos(decoded.header.stamp),
                           "frame_id": decoded.header.frame_id,
                           "fields": [f.name for f in decoded.fields],
                           "count": decoded.width * decoded.height, "cloud": decoded})
        elif channel.topic == "/tf":
            for t in decoded.transforms:
                v, q = t.transform.translation, t.transform.rotation
                transforms.append([nanos(t.header.stamp), t.header.frame_id, t.child_frame_id,
                                   v.x, v.y, v.z, q.x, q.y, q.z, q.w])
        elif channel.topic.endswith("/plant_hold"):
            plant_holds.append([nanos(decoded.header.stamp), decoded.hold, decoded.reason])
        elif channel.topic.endswith("/motion_hold"):
            motion_holds.append([nanos(decoded.header.stamp), decoded.hold, decoded.reason])
        elif channel.topic.endswith("/rail_cmd"):
            rails.append([nanos(decoded.header.stamp), list(decoded.height)])
        elif channel.topic.endswith("/events"):
            events.append([nanos(decoded.header.stamp), decoded.kind, decoded.cable_a,
                           decoded.cable_b, decoded.person, decoded.limb, decoded.moved])
        elif channel.topic.endswith("/tensions"):
            tensions.append([nanos(decoded.header.stamp), list(decoded.tension), list(decoded.name)])
        elif channel.topic.endswith("/clearance"):
            stamp = nanos(decoded.header.stamp)
            for p in decoded.pairs:
                pairs.append([stamp, p.kind, p.cable_a, p.cable_b, p.person, p.limb, p.distance,
                              p.threshold])
            human = [p for p in decoded.pairs if p.kind == 1]
            if human:
                p = min(human, key=lambda p: p.distance)
                limbs.append([stamp, p.cable_a, p.person, p.limb, p.distance])
            if decoded.people_unknown:
                unknown.append([stamp, decoded.people_unknown])
        elif channel.topic == "/rosout":
            rosout.append([decoded.name, decoded.msg])
            times["rosout"].append([nanos(decoded.stamp), message.log_time, decoded.name])
        elif channel.topic == "/diagnostics":
            times["diagnostics"].append([nanos(decoded.header.stamp), message.log_time])
            for status in decoded.status:
                values = {kv.key: kv.value for kv in status.values}
                statuses.append([status.name, status.level, status.message, values])
    for cloud in clouds:
        cloud["points"] = cloud_points(cloud.pop("cloud"))
    print(json.dumps({"profile": profile, "complete": complete, "counts": counts, "joints": joints,
                      "joint_state_stamps": stamps, "winch_cmd_stamps": winch_stamps,
                      "poses": poses, "orientations": orientations,
                      "carriage_heights": carriages, "tf": transforms,
                      "pose_cmds": pose_cmds, "cable_markers": cable_markers,
                      "workspace": clouds, "tensions": tensions, "pairs": pairs,
                      "events": events,
                      "plant_holds": plant_holds,
                      "motion_holds": motion_holds, "rails": rails, "closest_limbs": limbs,
                      "people_unknown": unknown,
                      "diagnostics": statuses, "rosout": rosout, "times": times,
                      "encodings": encodings,
                      "metadata": {name: sorted(values) for name, values in metadata.items()},
                      "time_base": metadata.get("cdpm_run", {}).get("time_base")}))


if __name__ == "__main__":
    main(sys.argv[1])
