#!/usr/bin/env python3
"""An operator on the graph, as an independent DDS peer (Eclipse Cyclone DDS): it streams target
poses (geometry_msgs/PoseStamped on `target_pose`) and the e-stop (std_msgs/Bool on `estop`)
from a plan, and reads what the graph does: joint_states, pose_cmd, rail_cmd, our cdpm_msgs
WinchCommand and CableTensions (from our .msg definitions) and /rosout. Every sample read is printed as a
JSON line `{"topic": ..., "message": ...}`; each plan step as `{"step": i, ...}` when it starts.

The plan is a JSON list of steps, each `{"after_s": t, "target": [x, y, z, qx, qy, qz, qw]}`
(optionally with `"velocity": [vx, vy, vz]`, m/s: the target then moves on from there) or
`{"after_s": t, "estop": true}` or `{"after_s": t, "reset": true}` (a std_srvs/Trigger request to
the plant's `~/reset_estop`, its answer printed with topic "reset_estop") or
`{"after_s": t, "attack": name}` (a forgery written once, as any participant on the host may:
see `forgery`; the forging writers are announced on `ros_discovery_info` as those of the nodes the
tick contract names), with t counted from the first joint_states read; the current target (reliable) and e-stop (best effort) are re-sent every `--period` s, as an operator's device streams them. Targets
are unstamped (`--stamp none`), stamped with the newest joint_states stamp read (`graph`), or
with this machine's system clock as any ROS node stamps them (`system`); a target step's
`"stamp_age_s": a` stamps it `a` s before it is sent. With `--log-sent` each target written is
printed as `{"sent": {"stamp_ns", "target"}}`.

The readers are transient-local, so the first joint_states read is the plant's first tick, kept
in its history; the peer exits once it reads one `--until-run-ns` after it.

  python3 tests/interop/cyclone_operator.py --domain 74 --namespace /cdpm --plan plan.json \
      --until-run-ns 9000000000
"""
import argparse
import json
import math
import sys
import time
from dataclasses import dataclass

# Discovery on loopback only, and the ROS 2 header and JointState types.
from cyclone_peer import Header, JointState, Point, Pose, Quaternion, Time, announce, as_dict

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, sequence, uint8, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader, InvalidSample
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


@dataclass
class Bool(IdlStruct, typename="std_msgs::msg::dds_::Bool_"):
    data: bool


@dataclass
class TriggerRequest(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Request_"):
    structure_needs_at_least_one_member: uint8


@dataclass
class TriggerResponse(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Response_"):
    success: bool
    message: str


@dataclass
class WinchCommand(IdlStruct, typename="cdpm_msgs::msg::dds_::WinchCommand_"):
    header: Header
    name: sequence[str]
    length: sequence[float64]
    velocity: sequence[float64]


@dataclass
class RailCommand(IdlStruct, typename="cdpm_msgs::msg::dds_::RailCommand_"):
    header: Header
    name: sequence[str]
    height: sequence[float64]


@dataclass
class CableTensions(IdlStruct, typename="cdpm_msgs::msg::dds_::CableTensions_"):
    header: Header
    name: sequence[str]
    tension: sequence[float64]
    feasible: bool
    margin: float64
    method: str


@dataclass
class Log(IdlStruct, typename="rcl_interfaces::msg::dds_::Log_"):
    stamp: Time
    level: uint8
    name: str
    msg: str
    file: str
    function: str
    line: uint32


def stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def plain(value):
    """JSON for the types above (NaN as the string "NaN": strict JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return {name: plain(getattr(value, name)) for name in value.__dataclass_fields__}
    return value


# What an attacker on the host writes, stamped like the current tick (the newest joint_states
# read) unless said otherwise; `newest` holds the newest sample read per topic.
def forgery(name, newest):
    tick = newest["joint_states"].header.stamp
    future = Time(sec=tick.sec + 1000, nanosec=tick.nanosec)
    names = list(newest["joint_states"].name[:8])
    many = 10_000
    if name == "rail_beyond_limits":
        return "rail_cmd", RailCommand(header=Header(stamp=tick, frame_id=""), name=names,
                                       height=[50.0] * 8)
    if name == "rail_gap":
        heights = list(newest["rail_cmd"].height)
        heights[1] = heights[0] - 0.01  # cable_2's carriage 1 cm below cable_1's, same rail
        return "rail_cmd", RailCommand(header=Header(stamp=tick, frame_id=""), name=names,
                                       height=heights)
    if name in ("winch_nan", "winch_huge"):
        length = float("nan") if name == "winch_nan" else 1e6
        return "winch_cmd", WinchCommand(header=Header(stamp=tick, frame_id="world"), name=names,
                                         length=[length] * 8, velocity=[0.0] * 8)
    if name == "future_joint_states":
        state = newest["joint_states"]
        return "joint_states", JointState(header=Header(stamp=future, frame_id=""),
                                          name=list(state.name), position=list(state.position),
                                          velocity=list(state.velocity), effort=list(state.effort))
    if name in ("future_pose_cmd", "future_target"):
        on = "pose_cmd" if name == "future_pose_cmd" else "target_pose"
        return on, PoseStamped(header=Header(stamp=future, frame_id="world"),
                               pose=newest["pose_cmd"].pose)
    if name == "big_joint_states":
        return "joint_states", JointState(header=Header(stamp=tick, frame_id=""),
                                          name=[f"j{i}" for i in range(many)],
                                          position=[0.0] * many, velocity=[0.0] * many,
                                          effort=[0.0] * many)
    if name == "big_winch_cmd":
        return "winch_cmd", WinchCommand(header=Header(stamp=tick, frame_id="world"),
                                         name=[f"c{i}" for i in range(many)],
                                         length=[5.0] * many, velocity=[0.0] * many)
    if name == "big_rail_cmd":
        return "rail_cmd", RailCommand(header=Header(stamp=tick, frame_id=""),
                                       name=[f"c{i}" for i in range(many)], height=[5.0] * many)
    raise ValueError(f"no attack named {name}")


def equal_stamp(winch):
    """A winch command for the tick of `winch`, the graph's, but 0.3 m longer."""
    return WinchCommand(header=winch.header, name=list(winch.name),
                        length=[l + 0.3 for l in winch.length], velocity=list(winch.velocity))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--namespace", default="/cdpm")
    parser.add_argument("--plan", required=True, help="JSON file with the steps")
    parser.add_argument("--until-run-ns", type=int, required=True,
                        help="exit after a joint_states stamped this long after the first")
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--interface", default="lo")
    parser.add_argument("--peer", default="127.0.0.1")
    parser.add_argument("--target-topic", default="target_pose")
    parser.add_argument("--period", type=float, default=0.1)
    parser.add_argument("--stamp", choices=["none", "graph", "system"], default="none")
    parser.add_argument("--log-sent", action="store_true")
    parser.add_argument("--plant", default="cdpm_plant", help="the plant's node name")
    args = parser.parse_args()
    with open(args.plan) as f:
        plan = json.load(f)

    reliable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1000),
                   Policy.DataRepresentation(use_cdrv0_representation=True))
    # Reading what the graph does, not what this peer itself writes (its forgeries).
    kept = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1000),
               Policy.Durability.TransientLocal, Policy.IgnoreLocal.Participant,
               Policy.DataRepresentation(use_cdrv0_representation=True))
    participant = DomainParticipant(args.domain)

    def topic(name, kind):
        full = name if name.startswith("/") else f"{args.namespace}/{name}"
        return Topic(participant, "rt" + full, kind)

    readers = {name: DataReader(participant, topic(name, kind), qos=kept) for name, kind in [
        ("joint_states", JointState), ("pose_cmd", PoseStamped), ("rail_cmd", RailCommand),
        ("winch_cmd", WinchCommand), ("tensions", CableTensions), ("pose", PoseStamped),
        ("/rosout", Log)]}
    # The attacker's writers, only for a plan that attacks.
    attacks = any("attack" in step for step in plan)
    # Transient-local, as the graph's per-tick subscriptions ask (a volatile writer does not
    # match them).
    forged_qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10),
                     Policy.Durability.TransientLocal,
                     Policy.DataRepresentation(use_cdrv0_representation=True))
    forging = {name: DataWriter(participant, topic(name, kind), qos=forged_qos)
               for name, kind in [("joint_states", JointState), ("pose_cmd", PoseStamped),
                                  ("rail_cmd", RailCommand), ("winch_cmd", WinchCommand)]
               } if attacks else {}
    if attacks:
        # The strongest attacker without DDS Security: it announces each forging writer as the
        # writer the tick contract names, so the graph takes its samples and the plant's own
        # checks are what stops them.
        impersonated = {"joint_states": "cdpm_plant", "pose_cmd": "cdpm_trajectory",
                        "rail_cmd": "cdpm_reconfiguration", "winch_cmd": "cdpm_kinematics"}
        announce_again = announce(participant, {
            f"{args.namespace}/{node}": [forging[topic]] for topic, node in impersonated.items()})
    newest = {}
    echoes = 0
    targets = DataWriter(participant, topic(args.target_topic, PoseStamped), qos=reliable)
    # Best effort, as an e-stop pendant's bridge may publish it (its state again every period):
    # the plant must hear a best-effort publisher too.
    best_effort = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1),
                      Policy.DataRepresentation(use_cdrv0_representation=True))
    estop = DataWriter(participant, topic("estop", Bool), qos=best_effort)
    # The service in the request-reply mapping of ROS 2's default middleware: plain payloads on
    # rq/<service>Request and rr/<service>Reply.
    service = f"{args.namespace}/{args.plant}/reset_estop"
    resets = DataWriter(participant, Topic(participant, f"rq{service}Request", TriggerRequest),
                        qos=reliable)
    readers["reset_estop"] = DataReader(
        participant, Topic(participant, f"rr{service}Reply", TriggerResponse), qos=reliable)
    print(json.dumps({"ready": True}), flush=True)

    started = None
    first_ns = None
    newest_stamp = Time(sec=0, nanosec=0)
    stamp_age_s = 0.0
    step, target, stopped, velocity, moving_since = -1, None, False, None, 0.0
    last_sent = 0.0
    deadline = time.monotonic() + args.timeout
    done = False
    announced = time.monotonic()
    while not done and time.monotonic() < deadline:
        if attacks and time.monotonic() - announced >= 0.1:
            # Again and again, so that a node whose reader matched late has it at once.
            announce_again()
            announced = time.monotonic()
        for name, reader in readers.items():
            for sample in reader.take(N=100):
                if isinstance(sample, InvalidSample):
                    continue  # a writer left: no data
                if name == "joint_states" and sample.header.frame_id == "forged":
                    continue  # another attacker's (cyclone_second_writer.py), not the plant's
                newest[name] = sample
                if name == "winch_cmd" and echoes > 0:
                    # At once, while the plant is still in that tick.
                    forging["winch_cmd"].write(equal_stamp(sample))
                    echoes -= 1
                if name == "joint_states":
                    print(json.dumps({"topic": name, "message": as_dict(sample)}), flush=True)
                    started = started or time.monotonic()
                    if stamp_ns(sample.header) > stamp_ns(Header(stamp=newest_stamp, frame_id="")):
                        newest_stamp = sample.header.stamp
                    first_ns = first_ns if first_ns is not None else stamp_ns(sample.header)
                    done = done or stamp_ns(sample.header) - first_ns >= args.until_run_ns
                else:
                    print(json.dumps({"topic": name, "message": plain(sample)}), flush=True)
        now = time.monotonic()
        while started is not None and step + 1 < len(plan) and now - started >= plan[step + 1]["after_s"]:
            step += 1
            if "target" in plan[step]:
                target = plan[step]["target"]
                velocity, moving_since = plan[step].get("velocity"), now
                stamp_age_s = plan[step].get("stamp_age_s", 0.0)
            if "estop" in plan[step]:
                stopped = plan[step]["estop"]
            if plan[step].get("attack") == "winch_equal_stamp":
                echoes = 3  # the next three winch commands read, each echoed changed
            elif "attack" in plan[step]:
                on, forged = forgery(plan[step]["attack"], newest)
                (targets if on == "target_pose" else forging[on]).write(forged)
            if plan[step].get("reset"):
                resets.write(TriggerRequest(structure_needs_at_least_one_member=0))
            print(json.dumps({"step": step, "at_s": now - started}), flush=True)
            last_sent = 0.0
        if started is not None and now - last_sent >= args.period:
            last_sent = now
            if target is not None:
                x, y, z, qx, qy, qz, qw = target
                if velocity is not None:
                    x, y, z = (c + v * (now - moving_since) for c, v in zip((x, y, z), velocity))
                if args.stamp == "graph":
                    stamp = newest_stamp
                elif args.stamp == "system":
                    ns = time.time_ns() - round(stamp_age_s * 1e9)
                    stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
                else:
                    stamp = Time(sec=0, nanosec=0)
                targets.write(PoseStamped(
                    header=Header(stamp=stamp, frame_id="world"),
                    pose=Pose(position=Point(x=x, y=y, z=z),
                              orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))))
                if args.log_sent:
                    print(json.dumps({"sent": {"stamp_ns": stamp.sec * 1_000_000_000 + stamp.nanosec,
                                               "target": [x, y, z, qx, qy, qz, qw]}}), flush=True)
            if step >= 0:
                estop.write(Bool(data=stopped))
        time.sleep(0.01)
    if not done:
        print(f"cyclone operator: no joint_states {args.until_run_ns} ns after the first within "
              f"{args.timeout} s", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
