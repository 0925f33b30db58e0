#!/usr/bin/env python3
"""A hardware driver in place of the plant, as an independent DDS peer (Eclipse Cyclone DDS): it
announces itself as the ROS node `<namespace>/joint_state_broadcaster` (as ros2_control's is)
and publishes `joint_states` as that broadcaster does, reliable, volatile, positions only, on the
system clock, every `--period` s. Its hardware is ideal: each winch and carriage is where the
newest `winch_cmd` and `rail_cmd` put it. It prints every pose_cmd, winch_cmd and rail_cmd it
reads as a JSON line {"topic": ..., "message": ...}, and each state it writes as
{"state": {"stamp_ns": ..., "rail_cmd_ns": stamp of the rail_cmd it shows, or null}}, and stops
`--seconds` after its first state.

  python3 tests/interop/cyclone_driver.py --domain 80 --cables c1,c2 --lengths '[..]' \
      --heights '[..]' --seconds 6
"""
import argparse
import json
import time

from cyclone_operator import PoseStamped, RailCommand, WinchCommand, plain
from cyclone_peer import Header, JointState, Time, announce

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader, InvalidSample
from cyclonedds.topic import Topic
from cyclonedds.util import duration


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--namespace", default="/cdpm")
    parser.add_argument("--cables", required=True, help="the cable names, comma-separated")
    parser.add_argument("--lengths", required=True, help="the first cable lengths, JSON")
    parser.add_argument("--heights", required=True, help="the first carriage heights, JSON")
    parser.add_argument("--period", type=float, default=0.1)
    parser.add_argument("--seconds", type=float, default=6.0)
    parser.add_argument("--interface", default="lo")
    parser.add_argument("--peer", default="127.0.0.1")
    args = parser.parse_args()
    cables = args.cables.split(",")
    names = cables + [f"{c}_carriage" for c in cables]
    lengths, heights = json.loads(args.lengths), json.loads(args.heights)

    cdr = Policy.DataRepresentation(use_cdrv0_representation=True)
    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    volatile = Qos(reliable, Policy.History.KeepLast(10), cdr)
    kept = Qos(reliable, Policy.History.KeepLast(1000), Policy.Durability.TransientLocal, cdr)
    participant = DomainParticipant(args.domain)

    def topic(name, kind):
        return Topic(participant, f"rt{args.namespace}/{name}", kind)

    states = DataWriter(participant, topic("joint_states", JointState), qos=volatile)
    readers = {name: DataReader(participant, topic(name, kind), qos=kept)
               for name, kind in [("pose_cmd", PoseStamped), ("winch_cmd", WinchCommand),
                                  ("rail_cmd", RailCommand)]}
    announce_again = announce(participant, {f"{args.namespace}/joint_state_broadcaster": [states]})
    first = None
    shown_rail_ns = None
    next_state = time.monotonic()
    announced = 0.0
    while first is None or time.monotonic() - first < args.seconds:
        now = time.monotonic()
        if now - announced >= 0.25:
            announce_again()
            announced = now
        for name, reader in readers.items():
            for sample in reader.take(N=100):
                if isinstance(sample, InvalidSample):
                    continue
                print(json.dumps({"topic": name, "message": plain(sample)}), flush=True)
                if name == "winch_cmd":
                    lengths = list(sample.length)
                elif name == "rail_cmd":
                    heights = list(sample.height)
                    shown_rail_ns = sample.header.stamp.sec * 1_000_000_000 \
                        + sample.header.stamp.nanosec
        if now >= next_state:
            next_state = now + args.period
            first = first if first is not None else now
            ns = time.time_ns()
            states.write(JointState(
                header=Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
                              frame_id=""),
                name=names, position=lengths + heights, velocity=[], effort=[]))
            print(json.dumps({"state": {"stamp_ns": ns, "rail_cmd_ns": shown_rail_ns}}), flush=True)
        time.sleep(0.005)


if __name__ == "__main__":
    main()
