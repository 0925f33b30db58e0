#!/usr/bin/env python3
"""A hardware driver in place of the plant, as an independent DDS peer (Eclipse Cyclone DDS): it
announces itself as the ROS node `<namespace>/joint_state_broadcaster` (as ros2_control's is)
and publishes `joint_states` as that broadcaster does, reliable, volatile, positions only, on the
system clock, every `--period` s. Its hardware is ideal: each winch and carriage is where the
newest `winch_cmd` and `rail_cmd` put it. It prints every pose_cmd, winch_cmd and rail_cmd it
reads as a JSON line {"topic": ..., "message": ...}, and each state it writes as
{"state": {"stamp_ns": ..., "rail_cmd_ns": stamp of the rail_cmd it shows, or null, "position":
where its winches and carriages are}}, and stops
`--seconds` after its first state (with `--commands forward`, after the guard's release).

With `--commands forward` it is a ros2_control stack behind our command guard instead: its
winches and carriages are where the newest `hardware_commands` (std_msgs/Float64MultiArray, the
lengths then the heights, as a position forward_command_controller takes them) put them, each
printed with "after_s" as topic "hardware_commands", from `--commands-topic` (as remapped). It
calls the guard's `~/reset_estop` from the start until it succeeds (the graph may take a while to
come up), and its times count from that release, when the robot may first move: "after_s" (-1
before it), `--bad-state FROM UNTIL` reports the first carriage 1 m below its rail's end in that
window, out of limits; `--estop-at S` presses the e-stop (std_msgs/Bool true on `estop`,
reliable) S s after it.

  python3 tests/interop/cyclone_driver.py --domain 80 --cables c1,c2 --lengths '[..]' \
      --heights '[..]' --seconds 6
"""
import argparse
import json
import time

from cyclone_operator import (Bool, PoseStamped, RailCommand, TriggerRequest, TriggerResponse,
                              WinchCommand, plain)
from cyclone_peer import Header, JointState, Time, announce

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader, InvalidSample
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, sequence, uint32
from cyclonedds.topic import Topic
from cyclonedds.util import duration
from dataclasses import dataclass

# Longest the guard may take to release the robot after the first state.
RELEASE_LIMIT_S = 60.0


@dataclass
class MultiArrayDimension(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):
    label: str
    size: uint32
    stride: uint32


@dataclass
class MultiArrayLayout(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):
    dim: sequence[MultiArrayDimension]
    data_offset: uint32


@dataclass
class Float64MultiArray(IdlStruct, typename="std_msgs::msg::dds_::Float64MultiArray_"):
    layout: MultiArrayLayout
    data: sequence[float64]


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
    parser.add_argument("--commands", choices=["graph", "forward"], default="graph")
    parser.add_argument("--guard", default="cdpm_command_guard")
    parser.add_argument("--commands-topic", default="hardware_commands",
                        help="where the set-points come, in the namespace")
    parser.add_argument("--bad-state", type=float, nargs=2, default=None)
    parser.add_argument("--estop-at", type=float, default=None)
    parser.add_argument("--z-min", type=float, default=0.0,
                        help="the first carriage's lowest height (for --bad-state)")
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
    forward = args.commands == "forward"
    if forward:
        # As a controller subscribes: reliable, volatile (a set-point is for now, never replayed).
        readers["hardware_commands"] = DataReader(
            participant, topic(args.commands_topic, Float64MultiArray), qos=volatile)
        service = f"{args.namespace}/{args.guard}/reset_estop"
        resets = DataWriter(participant, Topic(participant, f"rq{service}Request", TriggerRequest),
                            qos=Qos(reliable, Policy.History.KeepLast(10), cdr))
        readers["reset_estop"] = DataReader(
            participant, Topic(participant, f"rr{service}Reply", TriggerResponse),
            qos=Qos(reliable, Policy.History.KeepLast(10), cdr))
        estop = DataWriter(participant, topic("estop", Bool), qos=volatile)
    reset_done, estopped, last_reset = not forward, False, 0.0
    announce_again = announce(participant, {f"{args.namespace}/joint_state_broadcaster": [states]})
    def reported(heights, after_s):
        if args.bad_state and args.bad_state[0] <= after_s < args.bad_state[1]:
            return [args.z_min - 1.0] + heights[1:]
        return heights

    first = None
    # What the times count from: the guard's release (--commands forward), else the first state.
    origin = None
    shown_rail_ns = None
    next_state = time.monotonic()
    announced = 0.0
    while origin is None or time.monotonic() - origin < args.seconds:
        now = time.monotonic()
        if origin is None and first is not None and now - first > RELEASE_LIMIT_S:
            print(json.dumps({"released": False}), flush=True)
            break
        if now - announced >= 0.25:
            announce_again()
            announced = now
        for name, reader in readers.items():
            for sample in reader.take(N=100):
                if isinstance(sample, InvalidSample):
                    continue
                line = {"topic": name, "message": plain(sample)}
                if first is not None:
                    line["after_s"] = now - origin if origin is not None else -1.0
                print(json.dumps(line), flush=True)
                if name == "reset_estop" and sample.success and not reset_done:
                    reset_done, origin = True, now
                if name == "hardware_commands":
                    n = len(cables)
                    lengths, heights = list(sample.data[:n]), list(sample.data[n:2 * n])
                if forward:
                    continue
                if name == "winch_cmd":
                    lengths = list(sample.length)
                elif name == "rail_cmd":
                    heights = list(sample.height)
                    shown_rail_ns = sample.header.stamp.sec * 1_000_000_000 \
                        + sample.header.stamp.nanosec
        if forward and first is not None and not reset_done and now - last_reset >= 0.5:
            resets.write(TriggerRequest(structure_needs_at_least_one_member=0))
            last_reset = now
        if forward and args.estop_at is not None and not estopped and origin is not None \
                and now - origin >= args.estop_at:
            estop.write(Bool(data=True))
            estopped = True
            print(json.dumps({"estop_after_s": now - origin}), flush=True)
        if now >= next_state:
            next_state = now + args.period
            first = first if first is not None else now
            origin = origin if origin is not None or forward else first
            ns = time.time_ns()
            states.write(JointState(
                header=Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
                              frame_id=""),
                name=names,
                position=lengths + (heights if origin is None else reported(heights, now - origin)),
                velocity=[],
                effort=[]))
            print(json.dumps({"state": {"stamp_ns": ns, "rail_cmd_ns": shown_rail_ns,
                                        "position": lengths + heights}}), flush=True)
        time.sleep(0.005)


if __name__ == "__main__":
    main()
