#!/usr/bin/env python3
"""Reads a run's MCAP file with the independent `mcap` and `mcap-ros2-support` readers, decoding
every message from the schemas the file itself carries, and prints what it found as JSON:
message counts per topic, the joint count of every joint_states message, each joint_states and
winch_cmd stamp, every /diagnostics status (name, level, message, values), every /rosout line
(logger, text), the schema encodings and the metadata records.

  python3 tests/interop/read_mcap.py runs/thesis_circular/run.mcap
"""
import json
import sys
from collections import Counter

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def nanos(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def main(path):
    counts = Counter()
    joints = []
    stamps = []
    winch_stamps = []
    statuses = []
    rosout = []
    encodings = {}
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        header_profile = reader.get_header().profile
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] += 1
            encodings[channel.topic] = [schema.encoding, channel.message_encoding, schema.name]
            if channel.topic.endswith("/joint_states"):
                joints.append(len(decoded.name))
                assert len(decoded.position) == len(decoded.velocity) == len(decoded.effort) == len(decoded.name)
                stamps.append(nanos(decoded.header.stamp))
            elif channel.topic.endswith("/winch_cmd"):
                winch_stamps.append(nanos(decoded.header.stamp))
            elif channel.topic == "/rosout":
                rosout.append([decoded.name, decoded.msg])
            elif channel.topic == "/diagnostics":
                for status in decoded.status:
                    values = {kv.key: kv.value for kv in status.values}
                    statuses.append([status.name, status.level, status.message, values])
        metadata = {record.name: sorted(record.metadata) for record in reader.iter_metadata()}
    print(json.dumps({"profile": header_profile, "counts": counts, "joints": joints,
                      "joint_state_stamps": stamps, "winch_cmd_stamps": winch_stamps,
                      "diagnostics": statuses, "rosout": rosout, "encodings": encodings, "metadata": metadata}))


if __name__ == "__main__":
    main(sys.argv[1])
