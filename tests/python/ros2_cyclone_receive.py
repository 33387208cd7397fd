"""Receive fracsim topics with Eclipse Cyclone DDS and check every field of every sample.

Usage: ros2_cyclone_receive.py --domain D --msg-dir msgs/msg
           --topic ROS_TYPE,TOPIC,QOS [--topic ...] [--clock] [--idle-s S] [--timeout-s S]
QOS is ``reliable`` or ``best_effort``. Prints ``READY`` once the readers exist, then, when no
sample arrived for ``--idle-s`` after the first one (or at ``--timeout-s``), one line per topic:
``RESULT topic=... received=N distinct=N min=SEQ max=SEQ bad=N out_of_order=N``. Exit code 1 if any sample
differs from the pattern (details on stderr).
"""

import argparse
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import fracsim_dds as fd

# Reader history: deep enough that a slow Python loop never loses samples in its own cache, so
# the count measures the transport (history depth is not a requested/offered QoS).
READER_DEPTH = 5000
TAKE_BATCH = 1000
POLL_S = 0.005


def reader_qos(kind):
    reliability = (
        Policy.Reliability.Reliable(duration(seconds=1))
        if kind == "reliable"
        else Policy.Reliability.BestEffort
    )
    return Qos(reliability, Policy.Durability.Volatile, Policy.History.KeepLast(READER_DEPTH))


class Stream:
    """One topic being received and checked."""

    def __init__(self, dp, ros_type, topic, kind, msg_dir):
        if ros_type == "rosgraph_msgs/msg/Clock":
            self.cls, self.spec = fd.Clock, None
        else:
            self.cls, self.spec = fd.make_type(msg_dir, ros_type)
        self.ros_type, self.topic = ros_type, topic
        dds_topic = Topic(dp, "rt" + topic, self.cls)
        self.reader = DataReader(dp, dds_topic, qos=reader_qos(kind))
        self.seqs = set()
        self.received = 0
        self.bad = 0
        self.out_of_order = 0
        self.last_seq = None

    def seq_of(self, sample):
        if self.spec is None:  # Clock: the time is the pattern, seq = clock / STEP_NS
            ns = sample.clock.sec * fd.NANOS_PER_SECOND + sample.clock.nanosec
            return ns // fd.STEP_NS, ([] if ns % fd.STEP_NS == 0 else [f"clock {ns} ns off grid"])
        return sample.seq, fd.check_sample(self.cls, self.spec, sample)

    def drain(self):
        got = 0
        while True:
            batch = self.reader.take(N=TAKE_BATCH)
            if not batch:
                return got
            for sample in batch:
                if isinstance(sample, InvalidSample):  # writer left / disposed
                    continue
                seq, bad = self.seq_of(sample)
                self.received += 1
                self.seqs.add(seq)
                if self.last_seq is not None and seq <= self.last_seq:
                    self.out_of_order += 1
                self.last_seq = seq
                got += 1
                if bad:
                    self.bad += 1
                    if self.bad <= 5:
                        fd.log(f"{self.topic} seq {seq}: " + "; ".join(bad))

    def result(self):
        lo = min(self.seqs) if self.seqs else 0
        hi = max(self.seqs) if self.seqs else 0
        return (
            f"RESULT topic={self.topic} type={self.ros_type} received={self.received} "
            f"distinct={len(self.seqs)} min={lo} max={hi} bad={self.bad} "
            f"out_of_order={self.out_of_order}"
        )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--msg-dir", required=True)
    ap.add_argument("--topic", action="append", default=[])
    ap.add_argument("--clock", action="store_true")
    ap.add_argument("--idle-s", type=float, default=1.0)
    ap.add_argument("--timeout-s", type=float, default=20.0)
    a = ap.parse_args()

    dp = DomainParticipant(a.domain)
    streams = []
    for spec in a.topic:
        ros_type, topic, kind = spec.split(",")
        streams.append(Stream(dp, ros_type, topic, kind, a.msg_dir))
    if a.clock:
        streams.append(Stream(dp, "rosgraph_msgs/msg/Clock", "/clock", "best_effort", a.msg_dir))
    print("READY", flush=True)

    start = time.monotonic()
    last = None
    while time.monotonic() - start < a.timeout_s:
        got = sum(s.drain() for s in streams)
        now = time.monotonic()
        if got:
            last = now
        elif last is not None and now - last > a.idle_s:
            break
        time.sleep(POLL_S)

    for s in streams:
        print(s.result(), flush=True)
    return 1 if any(s.bad for s in streams) else 0


if __name__ == "__main__":
    sys.exit(main())
