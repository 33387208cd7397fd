"""Shared helpers for the ROS 2 interop scripts (Eclipse Cyclone DDS side).

- IDL types are built at run time from the shipped ``msgs/msg/*.msg`` files, with ROS 2 DDS
  naming (``fracsim_msgs::msg::dds_::Name_``), so the check is independent of the Rust structs:
  if their serde field order differed from the .msg contract, decoding would fail here.
- The value pattern is the one of ``tests/src/ros2_pattern.rs``: every field is a function of
  the sample's seq and of the field's 1-based position after ``stamp`` and ``seq``.
"""

import os
import sys
import types as pytypes
from dataclasses import dataclass, fields

import cyclonedds.idl.types as t
from cyclonedds.idl import IdlStruct

# Tick length of the interop streams (ns): stamps are seq * 1 ms.
STEP_NS = 1_000_000
NANOS_PER_SECOND = 1_000_000_000


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    """builtin_interfaces/msg/Time."""

    sec: t.int32
    nanosec: t.uint32


@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    """rosgraph_msgs/msg/Clock."""

    clock: Time


PRIMITIVES = {
    "bool": bool,
    "int8": t.int8,
    "uint8": t.uint8,
    "int16": t.int16,
    "uint16": t.uint16,
    "int32": t.int32,
    "uint32": t.uint32,
    "int64": t.int64,
    "uint64": t.uint64,
    "float32": t.float32,
    "float64": t.float64,
    "builtin_interfaces/Time": Time,
}


def parse_msg(path):
    """(type, name) pairs of a .msg file's fields, comments, blank lines and constants skipped."""
    out = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if not line or "=" in line:  # blank, or a constant (not on the wire)
                continue
            parts = line.split()
            if len(parts) != 2 or parts[0] not in PRIMITIVES:
                raise ValueError(f"{path}: unsupported line {line!r}")
            out.append((parts[0], parts[1]))
    return out


def make_type(msg_dir, ros_type, keep_fields=None):
    """An IDL dataclass for ``pkg/msg/Name`` from ``msg_dir/Name.msg``; (class, field types).

    With ``keep_fields`` only the first that many fields: a type of the same name whose samples
    are too short for the real one (malformed CDR for its subscribers)."""
    pkg, kind, name = ros_type.split("/")
    spec = parse_msg(os.path.join(msg_dir, name + ".msg"))[:keep_fields]

    def body(ns):
        ns["__annotations__"] = {n: PRIMITIVES[ty] for ty, n in spec}

    cls = pytypes.new_class(name, (IdlStruct,), {"typename": f"{pkg}::{kind}::dds_::{name}_"}, body)
    return dataclass(cls), spec


def stamp_of(seq):
    """The stamp of tick ``seq``: seq * STEP_NS."""
    ns = seq * STEP_NS
    return Time(sec=ns // NANOS_PER_SECOND, nanosec=ns % NANOS_PER_SECOND)


def expected_field(ty, index, seq):
    """Value of the field at 1-based position ``index`` (after stamp, seq) for tick ``seq``."""
    if ty in ("float64", "float32"):
        return index * 1000.0 + seq * 0.001
    if ty == "uint16":
        return (seq * 7 + index) % 4096
    if ty == "uint32":
        return (seq * 3 + index) % (1 << 32)
    if ty == "uint64":
        return seq * 5 + index
    if ty == "int64":
        return index - seq * 5
    raise ValueError(f"no pattern for {ty}")


def make_sample(cls, spec, seq):
    """A sample of the pattern for tick ``seq``."""
    values = {}
    index = 0
    for ty, name in spec:
        if name == "stamp":
            values[name] = stamp_of(seq)
        elif name == "seq":
            values[name] = seq
        else:
            index += 1
            values[name] = expected_field(ty, index, seq)
    return cls(**values)


def check_sample(cls, spec, sample):
    """Field-by-field differences between ``sample`` and the pattern for its seq ([] if none)."""
    want = make_sample(cls, spec, sample.seq)
    bad = []
    for f in fields(cls):
        got, exp = getattr(sample, f.name), getattr(want, f.name)
        if got != exp:
            bad.append(f"{f.name}: got {got!r}, want {exp!r}")
    return bad


def log(msg):
    """A line on stderr (stdout carries the machine-readable result)."""
    print(msg, file=sys.stderr, flush=True)
