#!/usr/bin/env python3
"""Opens a run folder as a rosbag2 bag with an independent reader (rosbags' AnyReader, which
reads the folder's metadata.yaml and its MCAP storage), deserializes every message with the
types the bag itself carries, and prints what it found as JSON:

  {"topics": {"/cdpm/joint_states": {"type": "sensor_msgs/msg/JointState", "count": 200,
              "read": 200, "qos": [{"history": "keep_last", "depth": 1000, ...}]}, ...},
   "message_count": 1234, "duration_ns": ..., "start_ns": ...}

`count` is what the bag's metadata says, `read` how many messages deserialized.

  python3 tests/interop/read_bag.py runs/thesis_circular
"""
import json
import sys
from collections import Counter
from pathlib import Path

from rosbags.highlevel import AnyReader


def qos_dict(qos):
    time = lambda t: {"sec": t.sec, "nsec": t.nsec}  # noqa: E731
    return {
        "history": qos.history.name.lower(),
        "depth": qos.depth,
        "reliability": qos.reliability.name.lower(),
        "durability": qos.durability.name.lower(),
        "deadline": time(qos.deadline),
        "lifespan": time(qos.lifespan),
        "liveliness": qos.liveliness.name.lower(),
        "liveliness_lease_duration": time(qos.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": qos.avoid_ros_namespace_conventions,
    }


def main():
    with AnyReader([Path(sys.argv[1])]) as reader:
        read = Counter()
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            read[connection.topic] += 1
        topics = {
            c.topic: {
                "type": c.msgtype,
                "count": c.msgcount,
                "read": read[c.topic],
                "qos": [qos_dict(q) for q in c.ext.offered_qos_profiles],
            }
            for c in reader.connections
        }
        print(json.dumps({
            "topics": topics,
            "message_count": reader.message_count,
            "duration_ns": reader.duration,
            "start_ns": reader.start_time,
        }))


if __name__ == "__main__":
    main()
