"""Our rosbag2 metadata against an independent writer's, structure for structure.

usage: rosbag2_structure.py OURS.mcap [BAG_DIR]

rosbags' rosbag2 Writer (version 9, MCAP storage) writes a reference bag with the same topics,
types, hashes and QoS as OURS.mcap, one message each (OURS' first, if it has one). Then:
- OURS' `rosbag2` record (serialized_metadata) parsed as YAML must have the reference record's
  structure field for field: the same keys at every level and the same value types (integer,
  string, boolean, sequence, mapping), sequences element by element;
- with BAG_DIR (a rotated recording), its metadata.yaml must have the structure of the reference
  bag's metadata.yaml, and rosbags must open BAG_DIR as one bag: its files, per-topic counts and
  total equal to what the files hold, every message read back.
Values differ where they should (times, counts, ros_distro); only the structure is compared, so
a QoS list written as one string (rosbag2 versions 4-8) fails. Prints what it checked; exits 1
with the first difference.
"""

import sys
import tempfile
from pathlib import Path

from mcap.reader import make_reader
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from ruamel.yaml import YAML


def fail(message):
    print(f"FAIL: {message}")
    sys.exit(1)


def shape(value):
    """The structure of a parsed YAML value: mappings by key, sequences by element, scalars by type."""
    if isinstance(value, dict):
        return {key: shape(v) for key, v in value.items()}
    if isinstance(value, list):
        return [shape(v) for v in value]
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, str):
        return "str"
    if value is None:
        return "null"
    return type(value).__name__


def compare(ours, ref, path):
    """Requires `ours` to have `ref`'s structure; sequences compare each element with ref's first."""
    if isinstance(ref, dict):
        if not isinstance(ours, dict):
            fail(f"{path}: a mapping in the reference, {ours!r} in ours")
        if set(ours) != set(ref):
            fail(f"{path}: keys {sorted(ours)} vs the reference's {sorted(ref)}")
        for key in ref:
            compare(ours[key], ref[key], f"{path}.{key}")
    elif isinstance(ref, list):
        if not isinstance(ours, list):
            fail(f"{path}: a sequence in the reference, {ours!r} in ours")
        if ref and not ours:
            fail(f"{path}: empty, the reference's is not")
        for i, element in enumerate(ours):
            compare(element, ref[min(i, len(ref) - 1)] if ref else element, f"{path}[{i}]")
    elif ours != ref:
        fail(f"{path}: {ours} vs the reference's {ref}")


def load_yaml(text):
    return YAML(typ="safe").load(text)


def rosbag2_record(path):
    """The serialized_metadata of the file's `rosbag2` record, and per topic (schema, first message)."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        records = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        if len(records) != 1:
            fail(f"{path}: {len(records)} rosbag2 records")
        summary = reader.get_summary()
        firsts = {c.topic: (summary.schemas[c.schema_id], c, None) for c in summary.channels.values()}
        for schema, channel, message in reader.iter_messages():
            if firsts[channel.topic][2] is None:
                firsts[channel.topic] = (schema, channel, message)
    return load_yaml(records[0].metadata["serialized_metadata"]), firsts


def qos_of(profile):
    time = lambda t: QosTime(sec=t["sec"], nsec=t["nsec"])
    return Qos(
        history=QosHistory[profile["history"].upper()],
        depth=profile["depth"],
        reliability=QosReliability[profile["reliability"].upper()],
        durability=QosDurability[profile["durability"].upper()],
        deadline=time(profile["deadline"]),
        lifespan=time(profile["lifespan"]),
        liveliness=QosLiveliness[profile["liveliness"].upper()],
        liveliness_lease_duration=time(profile["liveliness_lease_duration"]),
        avoid_ros_namespace_conventions=profile["avoid_ros_namespace_conventions"],
    )


def reference_bag(ours, firsts, where):
    """rosbags' version 9 MCAP bag of the topics of `ours`: (its rosbag2 record, its metadata.yaml)."""
    bag = Path(where) / "reference"
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    writer.set_custom_data("recorded_by", "rosbags")
    for entry in ours["topics_with_message_count"]:
        meta = entry.get("topic_metadata", {}) if isinstance(entry, dict) else {}
        if meta.get("name") not in firsts:
            fail(f"record entry {entry!r} names no recorded topic")
        schema, channel, message = firsts[meta["name"]]
        # The QoS as the channel offers it (rosbag2 >= 9 writes it there as YAML text).
        profiles = load_yaml(channel.metadata["offered_qos_profiles"])
        connection = writer.add_connection(
            channel.topic,
            schema.name,
            msgdef=schema.data.decode(),
            rihs01=channel.metadata["topic_type_hash"],
            offered_qos_profiles=[qos_of(p) for p in profiles],
        )
        if message is not None:
            writer.write(connection, message.log_time, message.data)
    writer.close()
    files = sorted(bag.glob("*.mcap"))
    record, _ = rosbag2_record(files[0])
    return record, load_yaml((bag / "metadata.yaml").read_text())


def check_bag_dir(bag_dir, reference_metadata):
    ours = load_yaml((Path(bag_dir) / "metadata.yaml").read_text())
    compare(shape(ours), shape(reference_metadata), "metadata.yaml")
    info = ours["rosbag2_bagfile_information"]
    counted = {}
    for name in info["relative_file_paths"]:
        with open(Path(bag_dir) / name, "rb") as f:
            for _, channel, _ in make_reader(f).iter_messages():
                counted[channel.topic] = counted.get(channel.topic, 0) + 1
    with Reader(bag_dir) as reader:
        per_topic = {c.topic: c.msgcount for c in reader.connections}
        if per_topic != counted:
            fail(f"rosbags counts {per_topic}, the files hold {counted}")
        read = sum(1 for _ in reader.messages())
        if read != sum(counted.values()) or reader.message_count != read:
            fail(f"rosbags read {read} of {reader.message_count} messages, the files hold {sum(counted.values())}")
    print(
        f"bag directory: {len(info['relative_file_paths'])} files, {read} messages; rosbags opens it as "
        f"one bag with the per-topic counts the files hold; metadata.yaml has rosbags' structure"
    )


def main():
    if len(sys.argv) not in (2, 3):
        fail(__doc__)
    ours, firsts = rosbag2_record(sys.argv[1])
    with tempfile.TemporaryDirectory() as where:
        reference, reference_metadata = reference_bag(ours, firsts, where)
        compare(shape(ours), shape(reference), "serialized_metadata")
        qos = ours["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"]
        print(
            f"rosbag2 record: {len(ours['topics_with_message_count'])} topics, structure identical to "
            f"rosbags' version 9 record (offered_qos_profiles a sequence of {len(qos)} mapping(s) "
            f"with {', '.join(qos[0])})"
        )
        if len(sys.argv) == 3:
            check_bag_dir(sys.argv[2], reference_metadata)


if __name__ == "__main__":
    main()
