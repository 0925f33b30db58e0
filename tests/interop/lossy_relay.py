#!/usr/bin/env python3
"""A lossy, bursty link for tests, as an independent DDS peer (Eclipse Cyclone DDS): it reads
geometry_msgs/PoseStamped on one topic and republishes them best effort on another, dropping,
duplicating, delaying and reordering them at random (seeded), with blackouts that end in a burst
of everything held back, newest first. Each sample put on the wire is printed as a JSON line
`{"relayed": stamp_ns, "delay_s": d}`; at the end `{"stats": {...}}`.

  python3 tests/interop/lossy_relay.py --domain 75 --from /cdpm/operator_target \\
      --to /cdpm/target_pose --duration 12 --seed 7
"""
import argparse
import heapq
import json
import random
import time

# Discovery on loopback only (set up on import), and the PoseStamped type.
from cyclone_operator import PoseStamped, stamp_ns

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader, InvalidSample
from cyclonedds.topic import Topic
from cyclonedds.util import duration


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--from", dest="source", required=True)
    parser.add_argument("--to", dest="sink", required=True)
    parser.add_argument("--duration", type=float, required=True)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--drop", type=float, default=0.3)
    parser.add_argument("--duplicate", type=float, default=0.15)
    parser.add_argument("--delay", type=float, default=0.3, help="chance of a random delay")
    parser.add_argument("--max-delay-s", type=float, default=0.8)
    parser.add_argument("--blackout-every-s", type=float, default=3.0)
    parser.add_argument("--blackout-s", type=float, default=1.0)
    args = parser.parse_args()
    rng = random.Random(args.seed)

    participant = DomainParticipant(args.domain)
    reader = DataReader(participant, Topic(participant, "rt" + args.source, PoseStamped),
                        qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)),
                                Policy.History.KeepLast(100),
                                Policy.DataRepresentation(use_cdrv0_representation=True)))
    writer = DataWriter(participant, Topic(participant, "rt" + args.sink, PoseStamped),
                        qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(100),
                                Policy.DataRepresentation(use_cdrv0_representation=True)))
    print(json.dumps({"ready": True}), flush=True)

    stats = {"received": 0, "dropped": 0, "duplicated": 0, "delayed": 0, "held_in_blackouts": 0,
             "relayed": 0, "reordered": 0}
    held = []  # (release time, order, received at, sample)
    order = 0
    newest_relayed = -1
    start = time.monotonic()

    def relay(sample, received_at):
        nonlocal newest_relayed
        writer.write(sample)
        stats["relayed"] += 1
        stamp = stamp_ns(sample.header)
        if stamp < newest_relayed:
            stats["reordered"] += 1
        newest_relayed = max(newest_relayed, stamp)
        print(json.dumps({"relayed": stamp, "delay_s": time.monotonic() - received_at}), flush=True)

    while time.monotonic() - start < args.duration:
        now = time.monotonic()
        phase = (now - start) % args.blackout_every_s
        blackout = phase >= args.blackout_every_s - args.blackout_s
        for sample in reader.take(N=100):
            if isinstance(sample, InvalidSample):
                continue
            stats["received"] += 1
            if rng.random() < args.drop:
                stats["dropped"] += 1
                continue
            copies = 2 if rng.random() < args.duplicate else 1
            stats["duplicated"] += copies - 1
            for _ in range(copies):
                if blackout:
                    # Released when the blackout ends, newest first.
                    release = now + (args.blackout_every_s - phase)
                    stats["held_in_blackouts"] += 1
                    heapq.heappush(held, (release, -order, now, sample))
                elif rng.random() < args.delay:
                    stats["delayed"] += 1
                    heapq.heappush(held, (now + rng.uniform(0.0, args.max_delay_s), order, now,
                                          sample))
                else:
                    relay(sample, now)
                order += 1
        while held and held[0][0] <= now:
            _, _, received_at, sample = heapq.heappop(held)
            relay(sample, received_at)
        time.sleep(0.002)
    print(json.dumps({"stats": stats}), flush=True)


if __name__ == "__main__":
    main()
