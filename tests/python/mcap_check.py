"""Checks a fracsim MCAP recording with independent readers (used by tests/tests/mcap_readers.rs).

    mcap_check.py RECORDING.mcap EXPECTED.json

EXPECTED.json is what the Rust side decoded from the same file with the mcap crate and our own
structs: {"topics": {topic: {"type", "type_hash", "messages": [{"log_time", "publish_time",
"sequence", "msg"}]}}}. This script checks, with the reference `mcap` reader + `mcap_ros2`
decoder and with `rosbags` (AnyReader on the bare .mcap and on a rosbag2 directory made from
the file's own `rosbag2` metadata record):

- header profile `ros2`; schemas `ros2msg`; channels `cdr` with `offered_qos_profiles` and
  `topic_type_hash`; every payload starts with the little-endian CDR encapsulation header;
- every decoded message equals the Rust decode: ints exactly, floats bit for bit;
- per-topic counts: decoded == summary statistics == expected == rosbags' counts;
- `topic_type_hash` == the Rust hash == rosbags' own RIHS01 hash of the schema text;
- `rosbag2`/`serialized_metadata` parses as YAML with rosbag2's v9 layout and the right counts.

Prints a JSON summary on stdout; exits 1 with the first failure on stderr.
"""

import dataclasses
import json
import math
import struct
import sys
import tempfile
from collections import Counter, defaultdict
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from ruamel.yaml import YAML

SEPARATOR = "=" * 80 + "\n"
CDR_LE_HEADER = b"\x00\x01\x00\x00"


class CheckError(Exception):
    """A check failed."""


def require(cond, what):
    if not cond:
        raise CheckError(what)


def plain(obj):
    """A decoded message as nested dicts (mcap_ros2 slot classes, rosbags dataclasses)."""
    if dataclasses.is_dataclass(obj):
        # rosbags keeps a .msg's constants (SimStatus.FLAG_*) beside the fields; ROS 2 field
        # names are lower case, constant names upper case.
        fields = [f.name for f in dataclasses.fields(obj) if not f.name.startswith("__") and not f.name.isupper()]
        return {name: plain(getattr(obj, name)) for name in fields}
    slots = getattr(type(obj), "__slots__", None)
    if slots and not isinstance(obj, (bool, int, float, str, bytes)):
        return {name: plain(getattr(obj, name)) for name in slots}
    if isinstance(obj, (list, tuple)):
        return [plain(x) for x in obj]
    return obj


def same(want, got, path):
    """Exact equality: ints by value and type, floats bit for bit (JSON null = non-finite)."""
    if isinstance(want, dict):
        require(isinstance(got, dict) and set(want) == set(got), f"{path}: fields {sorted(want)} vs {got!r}")
        for key, value in want.items():
            same(value, got[key], f"{path}.{key}")
    elif want is None:
        require(isinstance(got, float) and not math.isfinite(got), f"{path}: want non-finite, got {got!r}")
    elif isinstance(want, float):
        require(isinstance(got, float), f"{path}: want float {want!r}, got {got!r}")
        require(
            struct.pack("<d", want) == struct.pack("<d", got),
            f"{path}: {want!r} != {got!r} (bits differ)",
        )
    elif isinstance(want, int):
        require(isinstance(got, int) and not isinstance(got, bool) and got == want, f"{path}: {want!r} != {got!r}")
    else:
        require(want == got, f"{path}: {want!r} != {got!r}")


def rihs01_from_schema(name, text):
    """rosbags' own RIHS01 hash of a ros2msg schema (definition + `MSG: dep` sections)."""
    store = get_typestore(Stores.EMPTY)
    parts = text.split(SEPARATOR)
    types = dict(get_types_from_msg(parts[0], name))
    for part in parts[1:]:
        header, body = part.split("\n", 1)
        require(header.startswith("MSG: "), f"{name}: dependency header {header!r}")
        types.update(get_types_from_msg(body, header[len("MSG: "):].strip()))
    store.register(types)
    return store.hash_rihs01(name)


def check_mcap(path, expected):
    """The reference reader: records, metadata, and every message decoded by mcap_ros2."""
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        require(reader.get_header().profile == "ros2", "header profile")
        summary = reader.get_summary()
        require(summary is not None and summary.statistics is not None, "summary with statistics")
        channels = {c.topic: c for c in summary.channels.values()}
        require(set(channels) == set(expected), f"topics {sorted(channels)} vs {sorted(expected)}")
        hashes = {}
        for topic, channel in channels.items():
            schema = summary.schemas[channel.schema_id]
            want = expected[topic]
            require(schema.name == want["type"], f"{topic}: schema {schema.name}")
            require(schema.encoding == "ros2msg", f"{topic}: schema encoding {schema.encoding}")
            require(channel.message_encoding == "cdr", f"{topic}: message encoding")
            require("offered_qos_profiles" in channel.metadata, f"{topic}: no offered_qos_profiles")
            got_hash = channel.metadata.get("topic_type_hash")
            independent = rihs01_from_schema(schema.name, schema.data.decode())
            require(got_hash == want["type_hash"], f"{topic}: topic_type_hash {got_hash} vs ours {want['type_hash']}")
            require(got_hash == independent, f"{topic}: topic_type_hash {got_hash} vs rosbags {independent}")
            hashes[topic] = got_hash
            stat = summary.statistics.channel_message_counts.get(channel.id, 0)
            require(stat == len(want["messages"]), f"{topic}: summary count {stat} vs {len(want['messages'])}")

        decoded = defaultdict(list)
        for schema, channel, message, ros_msg in reader.iter_decoded_messages(log_time_order=False):
            require(message.data[:4] == CDR_LE_HEADER, f"{channel.topic}: encapsulation {message.data[:4]!r}")
            decoded[channel.topic].append((message, plain(ros_msg)))
        for topic, want in expected.items():
            got = decoded[topic]
            require(len(got) == len(want["messages"]), f"{topic}: decoded {len(got)} vs {len(want['messages'])}")
            for i, ((message, msg), w) in enumerate(zip(got, want["messages"])):
                where = f"mcap_ros2 {topic}[{i}]"
                require(message.log_time == w["log_time"], f"{where}: log time")
                require(message.publish_time == w["publish_time"], f"{where}: publish time")
                require(message.sequence == w["sequence"], f"{where}: sequence")
                same(w["msg"], msg, where)

        bag = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        require(len(bag) == 1, f"{len(bag)} rosbag2 metadata records")
        meta = YAML(typ="safe").load(bag[0].metadata["serialized_metadata"])
        stats = summary.statistics
        check_bag_metadata(meta, path, channels, expected, stats)
        return hashes, meta, stats.message_count


def check_bag_metadata(meta, path, channels, expected, stats):
    """rosbag2 BagMetadata v9 (rosbag2_storage yaml.hpp) matching the file's own summary."""
    require(meta["version"] == 9, f"version {meta['version']}")
    require(meta["storage_identifier"] == "mcap", "storage_identifier")
    require(meta["message_count"] == stats.message_count, "message_count")
    require(meta["starting_time"]["nanoseconds_since_epoch"] == stats.message_start_time, "starting_time")
    duration = stats.message_end_time - stats.message_start_time
    require(meta["duration"]["nanoseconds"] == duration, "duration")
    require(meta["relative_file_paths"] == [path.name], f"relative_file_paths {meta['relative_file_paths']}")
    require(meta["files"][0]["path"] == path.name and meta["files"][0]["message_count"] == stats.message_count, "files")
    require(meta["compression_format"] == "" and meta["compression_mode"] == "", "compression fields")
    require(isinstance(meta["custom_data"], dict) and isinstance(meta["ros_distro"], str), "custom_data, ros_distro")
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    require(set(topics) == set(expected), f"metadata topics {sorted(topics)}")
    for topic, entry in topics.items():
        tm = entry["topic_metadata"]
        require(tm["type"] == expected[topic]["type"], f"{topic}: metadata type")
        require(tm["serialization_format"] == "cdr", f"{topic}: serialization_format")
        # rosbag2 >= 9: the record holds the QoS sequence itself, the channel the same as YAML text.
        qos = YAML(typ="safe").load(channels[topic].metadata["offered_qos_profiles"])
        require(isinstance(tm["offered_qos_profiles"], list) and tm["offered_qos_profiles"] == qos, f"{topic}: qos")
        require(tm["type_description_hash"] == expected[topic]["type_hash"], f"{topic}: type_description_hash")
        count = len(expected[topic]["messages"])
        require(entry["message_count"] == count, f"{topic}: metadata count {entry['message_count']} vs {count}")


def check_rosbags(bag_path, expected, decode):
    """rosbags AnyReader: topics, types and counts; with `decode`, every message too."""
    counts = {}
    with AnyReader([bag_path]) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        require(set(by_topic) == set(expected), f"rosbags topics {sorted(by_topic)}")
        for topic, conn in by_topic.items():
            require(conn.msgtype == expected[topic]["type"], f"rosbags {topic}: type {conn.msgtype}")
            require(conn.msgcount == len(expected[topic]["messages"]), f"rosbags {topic}: count {conn.msgcount}")
            counts[topic] = conn.msgcount
        seen = Counter()
        got = defaultdict(list)
        for conn, timestamp, raw in reader.messages(connections=reader.connections):
            seen[conn.topic] += 1
            if decode:
                got[conn.topic].append((timestamp, plain(reader.deserialize(raw, conn.msgtype))))
        require(dict(seen) == {t: len(e["messages"]) for t, e in expected.items() if e["messages"]}, "rosbags read counts")
        for topic, want in expected.items() if decode else ():
            # Log-time order across topics; within a topic, compare in tick order (/clock has no
            # seq: its log-time order).
            ours = sorted(want["messages"], key=lambda m: (m["msg"].get("seq", 0), m["log_time"]))
            theirs = sorted(got[topic], key=lambda m: (m[1].get("seq", 0), m[0]))
            for i, (w, (timestamp, msg)) in enumerate(zip(ours, theirs)):
                require(timestamp == w["log_time"], f"rosbags {topic}[{i}]: timestamp")
                same(w["msg"], msg, f"rosbags {topic}[{i}]")
    return counts


def main():
    path, expected_path = Path(sys.argv[1]), Path(sys.argv[2])
    expected = json.loads(expected_path.read_text())["topics"]
    try:
        hashes, meta, total = check_mcap(path, expected)
        bare = check_rosbags(path, expected, decode=True)
        # A rosbag2 directory (metadata.yaml from the file's own record) as `ros2 bag` writes it.
        with tempfile.TemporaryDirectory() as tmp:
            bag_dir = Path(tmp)
            (bag_dir / path.name).symlink_to(path.resolve())
            YAML(typ="safe").dump({"rosbag2_bagfile_information": meta}, bag_dir / "metadata.yaml")
            directory = check_rosbags(bag_dir, expected, decode=False)
        require(bare == directory, f"bare {bare} vs directory {directory}")
    except CheckError as err:
        print(f"FAIL: {err}", file=sys.stderr)
        return 1
    print(json.dumps({"messages": total, "counts": bare, "type_hashes": hashes}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
