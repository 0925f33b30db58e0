#!/usr/bin/env python3
"""A standing e-stop, as an independent DDS peer (Eclipse Cyclone DDS): it publishes one
std_msgs/Bool true on `estop` from a reliable, transient-local writer, prints `{"ready": true}`
and keeps it standing until its stdin closes. A plant started later must hear it.

  python3 tests/interop/cyclone_estop.py --domain 75 --namespace /cdpm
"""
import argparse
import json
import sys

# Discovery on loopback only.
import cyclone_peer  # noqa: F401
from cyclone_operator import Bool

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic
from cyclonedds.util import duration


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--namespace", default="/cdpm")
    parser.add_argument("--interface", default="lo")
    parser.add_argument("--peer", default="127.0.0.1")
    args = parser.parse_args()
    standing = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1),
                   Policy.Durability.TransientLocal,
                   Policy.DataRepresentation(use_cdrv0_representation=True))
    participant = DomainParticipant(args.domain)
    estop = DataWriter(participant, Topic(participant, f"rt{args.namespace}/estop", Bool),
                       qos=standing)
    estop.write(Bool(data=True))
    print(json.dumps({"ready": True}), flush=True)
    sys.stdin.read()


if __name__ == "__main__":
    main()
