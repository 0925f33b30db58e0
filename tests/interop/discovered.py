#!/usr/bin/env python3
"""What a DDS participant publishes and subscribes to, as an independent peer (Eclipse Cyclone
DDS) discovers it: the built-in DCPSPublication and DCPSSubscription topics, read until every
expected topic has been seen and then until nothing new has come for --quiet seconds (the
endpoints a node creates at start are announced together). Prints one JSON object:

  {"publications": {"rt/cdpm/joint_states": "TransientLocal", ...},
   "subscriptions": {...}, "timed_out": false}

  python3 tests/interop/discovered.py --domain 30 --expect-pub rt/cdpm/joint_states \
      --expect-sub rt/cdpm/winch_cmd --quiet 2 --timeout 60
"""
import argparse
import json
import time

import cyclone_peer  # noqa: F401  (keeps discovery on loopback, before Cyclone DDS starts)
from cyclonedds.builtin import (
    BuiltinDataReader,
    BuiltinTopicDcpsPublication,
    BuiltinTopicDcpsSubscription,
)
from cyclonedds.core import Policy
from cyclonedds.domain import DomainParticipant


def durability(endpoint):
    """`TransientLocal`, `Volatile`, …: the endpoint's durability kind."""
    policy = endpoint.qos[Policy.Durability]
    return type(policy).__name__.split(".")[-1] if policy is not None else "Volatile"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--expect-pub", action="append", default=[])
    parser.add_argument("--expect-sub", action="append", default=[])
    parser.add_argument("--quiet", type=float, default=2.0)
    parser.add_argument("--timeout", type=float, default=60.0)
    # Read by cyclone_peer.configure at import: the interface and the discovery peer.
    parser.add_argument("--interface", default="lo")
    parser.add_argument("--peer", default="127.0.0.1")
    args = parser.parse_args()

    participant = DomainParticipant(args.domain)
    own = participant.guid
    readers = {
        "publications": BuiltinDataReader(participant, BuiltinTopicDcpsPublication),
        "subscriptions": BuiltinDataReader(participant, BuiltinTopicDcpsSubscription),
    }
    seen = {kind: {} for kind in readers}
    expected = {"publications": set(args.expect_pub), "subscriptions": set(args.expect_sub)}
    start = last_new = time.monotonic()
    timed_out = False
    while True:
        for kind, reader in readers.items():
            for endpoint in reader.take(N=100):
                if endpoint.participant_key == own:
                    continue
                if endpoint.topic_name not in seen[kind]:
                    seen[kind][endpoint.topic_name] = durability(endpoint)
                    last_new = time.monotonic()
        now = time.monotonic()
        complete = all(expected[kind] <= seen[kind].keys() for kind in readers)
        if complete and now - last_new >= args.quiet:
            break
        if now - start > args.timeout:
            timed_out = True
            break
        time.sleep(0.05)
    print(json.dumps({**seen, "timed_out": timed_out}))


if __name__ == "__main__":
    main()
