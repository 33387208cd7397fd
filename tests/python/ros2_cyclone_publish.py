"""Publish a fracsim message type with Eclipse Cyclone DDS, values from the shared pattern.

Usage: ros2_cyclone_publish.py --domain D --msg-dir msgs/msg --type ROS_TYPE --topic TOPIC
           [--qos reliable|best_effort] [--depth N] [--rate-hz R] [--count N] [--match-timeout-s S]
           [--keep-fields N]  (only the first N fields: samples too short for the real type)
Waits until a subscription is matched, publishes seq = 1..=count on absolute deadlines, waits a
little for acknowledgements, and prints ``SENT count=N late=N``. Exit code 2 if nothing matched.
"""

import argparse
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import fracsim_dds as fd

# After the last write: time for a reliable writer to get its acknowledgements (s).
LINGER_S = 1.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--msg-dir", required=True)
    ap.add_argument("--type", required=True)
    ap.add_argument("--topic", required=True)
    ap.add_argument("--qos", default="reliable")
    ap.add_argument("--depth", type=int, default=10)
    ap.add_argument("--rate-hz", type=float, default=1000.0)
    ap.add_argument("--count", type=int, default=2000)
    ap.add_argument("--match-timeout-s", type=float, default=10.0)
    ap.add_argument("--keep-fields", type=int, default=None)
    a = ap.parse_args()

    cls, spec = fd.make_type(a.msg_dir, a.type, a.keep_fields)
    reliability = (
        Policy.Reliability.Reliable(duration(seconds=1))
        if a.qos == "reliable"
        else Policy.Reliability.BestEffort
    )
    qos = Qos(reliability, Policy.Durability.Volatile, Policy.History.KeepLast(a.depth))
    dp = DomainParticipant(a.domain)
    writer = DataWriter(dp, Topic(dp, "rt" + a.topic, cls), qos=qos)

    deadline = time.monotonic() + a.match_timeout_s
    while not writer.get_matched_subscriptions():
        if time.monotonic() > deadline:
            fd.log(f"no subscription matched {a.topic} within {a.match_timeout_s} s")
            return 2
        time.sleep(0.01)
    # The subscriber side matches us a moment after we match it: give discovery that moment.
    time.sleep(0.2)

    period = 1.0 / a.rate_hz
    start = time.monotonic()
    late = 0
    for seq in range(1, a.count + 1):
        due = start + (seq - 1) * period
        wait = due - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        elif wait < -period:
            late += 1
        writer.write(fd.make_sample(cls, spec, seq))
    time.sleep(LINGER_S)
    print(f"SENT count={a.count} late={late}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
