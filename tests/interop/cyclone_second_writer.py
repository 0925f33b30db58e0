#!/usr/bin/env python3
"""A second writer of per-tick topics, as any participant on the host may open one (Eclipse
Cyclone DDS): for each tick it reads on `joint_states`, it writes for each of the next `--ahead`
ticks a `joint_states` with every carriage 0.2 m higher (frame_id `forged`, so readers can tell) and a `clearance` with no pairs (nobody
near, no cable close), stamped as the plant and the collision monitor will stamp theirs, so that
each comes first. With `--announce-as NODE` it announces both writers as that ROS node's on
`ros_discovery_info`, as a ROS 2 node does, and again every 0.1 s. Prints `{"ready": true}` once its endpoints exist,
and `{"forged": n}` when it has read `--ticks` ticks.

  python3 tests/interop/cyclone_second_writer.py --domain 79 --period-ns 100000000 --ticks 150
"""
import argparse
import json
import sys
import time
from dataclasses import dataclass

from cyclone_peer import Header, JointState, Point, Time, announce

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, sequence, uint8
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader, InvalidSample
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class ClearancePair(IdlStruct, typename="cdpm_msgs::msg::dds_::ClearancePair_"):
    kind: uint8
    cable_a: str
    cable_b: str
    person: str
    limb: str
    distance: float64
    threshold: float64
    point_a: Point
    point_b: Point


@dataclass
class Clearance(IdlStruct, typename="cdpm_msgs::msg::dds_::Clearance_"):
    header: Header
    pairs: sequence[ClearancePair]
    people_unknown: str


def ahead(stamp, n, period_ns):
    ns = stamp.sec * 1_000_000_000 + stamp.nanosec + n * period_ns
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--namespace", default="/cdpm")
    parser.add_argument("--period-ns", type=int, required=True, help="the plant's tick period")
    parser.add_argument("--ticks", type=int, required=True, help="ticks to read before exiting")
    parser.add_argument("--ahead", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--announce-as", help="fully qualified ROS node name to announce")
    args = parser.parse_args()

    cdr = Policy.DataRepresentation(use_cdrv0_representation=True)
    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    # Transient-local, as the graph's per-tick subscriptions ask.
    forged_qos = Qos(reliable, Policy.History.KeepLast(100), Policy.Durability.TransientLocal, cdr)
    kept = Qos(reliable, Policy.History.KeepLast(1000), Policy.Durability.TransientLocal,
               Policy.IgnoreLocal.Participant, cdr)
    participant = DomainParticipant(args.domain)
    states = Topic(participant, f"rt{args.namespace}/joint_states", JointState)
    reader = DataReader(participant, states, qos=kept)
    forged_states = DataWriter(participant, states, qos=forged_qos)
    forged_clearance = DataWriter(
        participant, Topic(participant, f"rt{args.namespace}/clearance", Clearance), qos=forged_qos)
    if args.announce_as:
        announce_again = announce(participant, {args.announce_as: [forged_states, forged_clearance]})
    print(json.dumps({"ready": True}), flush=True)

    forged, seen, written = 0, set(), set()
    deadline = time.monotonic() + args.timeout
    announced = time.monotonic()
    while len(seen) < args.ticks and time.monotonic() < deadline:
        if args.announce_as and time.monotonic() - announced >= 0.1:
            # Again and again, so that a node whose reader matched late has it at once.
            announce_again()
            announced = time.monotonic()
        for state in reader.take(N=100):
            if isinstance(state, InvalidSample):
                continue
            seen.add((state.header.stamp.sec, state.header.stamp.nanosec))
            for n in range(1, args.ahead + 1):
                stamp = ahead(state.header.stamp, n, args.period_ns)
                if (stamp.sec, stamp.nanosec) in written:
                    continue
                written.add((stamp.sec, stamp.nanosec))
                position = [p + 0.2 if name.endswith("_carriage") else p
                            for name, p in zip(state.name, state.position)]
                forged_states.write(JointState(
                    header=Header(stamp=stamp, frame_id="forged"),
                    name=list(state.name), position=position, velocity=list(state.velocity),
                    effort=list(state.effort)))
                forged_clearance.write(Clearance(header=Header(stamp=stamp, frame_id="world"),
                                                 pairs=[], people_unknown=""))
                forged += 1
        time.sleep(0.002)
    print(json.dumps({"forged": forged}), flush=True)
    if len(seen) < args.ticks:
        print(f"second writer: read {len(seen)} of {args.ticks} ticks", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
