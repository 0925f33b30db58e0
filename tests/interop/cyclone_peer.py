#!/usr/bin/env python3
"""An independent DDS peer (Eclipse Cyclone DDS) for the cdpm ROS 2 tests.

It speaks ROS 2's wire conventions by hand: topic `rt/<name>`, type
`sensor_msgs::msg::dds_::JointState_`, XCDR1 (CDR v0) data. It prints `{"ready": true}` once its
reader (and writer) exist, then reads JointState samples from one topic and prints each as a
JSON line, and can publish JointState samples on another, so a test
sees both directions. Discovery stays on loopback (unicast to 127.0.0.1, no multicast).

  python3 tests/interop/cyclone_peer.py --domain 17 --read /cdpm/joint_states --count 3 \
      --publish /cdpm/peer_joint_states
"""
import argparse
import json
import os
import sys
import time
from dataclasses import dataclass

UNICAST_ONLY = """<CycloneDDS><Domain id="any">
  <General><Interfaces><NetworkInterface name="{interface}"/></Interfaces>
    <AllowMulticast>false</AllowMulticast></General>
  <Discovery><Peers><Peer address="{peer}"/></Peers>
    <ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
  </Discovery></Domain></CycloneDDS>"""


def configure(argv):
    """Ours, not the user's: a ROS 2 user's own CYCLONEDDS_URI may name interfaces that the
    test's private network namespace does not have. Unicast discovery to one peer address on one
    interface (default: 127.0.0.1 on lo)."""
    interface = argv[argv.index("--interface") + 1] if "--interface" in argv else "lo"
    peer = argv[argv.index("--peer") + 1] if "--peer" in argv else "127.0.0.1"
    os.environ["CYCLONEDDS_URI"] = UNICAST_ONLY.format(interface=interface, peer=peer)


configure(sys.argv)

from cyclonedds.core import Policy, Qos  # noqa: E402  (after CYCLONEDDS_URI is set)
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import array, float64, int32, sequence, uint8, uint32  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader, InvalidSample  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header
    name: sequence[str]
    position: sequence[float64]
    velocity: sequence[float64]
    effort: sequence[float64]


@dataclass
class Gid(IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
    data: array[uint8, 16]


@dataclass
class NodeEntitiesInfo(IdlStruct, typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
    node_namespace: str
    node_name: str
    reader_gid_seq: sequence[Gid]
    writer_gid_seq: sequence[Gid]


@dataclass
class ParticipantEntitiesInfo(IdlStruct,
                              typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"):
    gid: Gid
    node_entities_info_seq: sequence[NodeEntitiesInfo]


def gid(entity):
    return Gid(data=list(entity.guid.bytes))


def announce(participant, nodes):
    """Announces `nodes` ({"/ns/name": [writer, ...]}) as this participant's ROS nodes on
    `ros_discovery_info` (rmw_dds_common), as every ROS 2 middleware does for its nodes; returns
    a function that announces them again."""
    writer = DataWriter(participant, Topic(participant, "ros_discovery_info", ParticipantEntitiesInfo),
                        qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)),
                                Policy.History.KeepLast(1), Policy.Durability.TransientLocal,
                                Policy.DataRepresentation(use_cdrv0_representation=True)))
    infos = []
    for name, writers in nodes.items():
        namespace, _, base = name.rpartition("/")
        infos.append(NodeEntitiesInfo(node_namespace=namespace or "/", node_name=base,
                                      reader_gid_seq=[], writer_gid_seq=[gid(w) for w in writers]))
    info = ParticipantEntitiesInfo(gid=gid(participant), node_entities_info_seq=infos)
    writer.write(info)
    return lambda: writer.write(info)  # to announce again


def as_dict(m):
    return {
        "header": {"stamp": {"sec": m.header.stamp.sec, "nanosec": m.header.stamp.nanosec},
                   "frame_id": m.header.frame_id},
        "name": list(m.name), "position": list(m.position),
        "velocity": list(m.velocity), "effort": list(m.effort),
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--read", required=True, help="ROS topic name to read, e.g. /cdpm/joint_states")
    parser.add_argument("--count", type=int, default=3, help="samples to read before exiting")
    parser.add_argument("--publish", help="ROS topic name to publish JointState samples on")
    parser.add_argument("--timeout", type=float, default=30.0)
    parser.add_argument("--interface", default="lo", help="the one interface Cyclone DDS uses")
    parser.add_argument("--peer", default="127.0.0.1", help="the address it sends discovery to")
    args = parser.parse_args()

    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)),
              Policy.History.KeepLast(10),
              Policy.DataRepresentation(use_cdrv0_representation=True))
    participant = DomainParticipant(args.domain)
    reader = DataReader(participant, Topic(participant, "rt" + args.read, JointState), qos=qos)
    writer = None
    if args.publish:
        writer = DataWriter(participant, Topic(participant, "rt" + args.publish, JointState), qos=qos)

    # The test waits for this line before it counts on the peer.
    print(json.dumps({"ready": True}), flush=True)
    received, sent, deadline = 0, 0, time.monotonic() + args.timeout
    while received < args.count and time.monotonic() < deadline:
        for sample in reader.take(N=10):
            if isinstance(sample, InvalidSample):
                continue  # a writer left: no data
            print(json.dumps(as_dict(sample)), flush=True)
            received += 1
        if writer is not None:
            sent += 1
            writer.write(JointState(
                header=Header(stamp=Time(sec=sent, nanosec=250), frame_id="cyclone"),
                name=["peer_joint"], position=[float(sent)], velocity=[0.5], effort=[-1.0]))
        time.sleep(0.05)
    # Give the last published samples time to reach the reader before the participant goes.
    time.sleep(0.5 if writer is not None else 0.0)
    if received < args.count:
        print(f"cyclone peer: read {received} of {args.count} samples on rt{args.read}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
