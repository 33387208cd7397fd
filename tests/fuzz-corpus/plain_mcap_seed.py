"""Rewrites a recording without chunks, compression or CRCs (python mcap's own writer), so that
mutations of the fuzz seed reach the record parsers instead of failing a chunk CRC.

    .venv/bin/python tests/fuzz-corpus/plain_mcap_seed.py IN.mcap OUT.mcap
"""

import sys

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer


def main(src: str, dst: str) -> None:
    with open(src, "rb") as f_in, open(dst, "wb") as f_out:
        reader = make_reader(f_in)
        header = reader.get_header()
        out = Writer(f_out, compression=CompressionType.NONE, use_chunking=False, enable_crcs=False)
        out.start(profile=header.profile, library="plain_mcap_seed.py")
        schemas, channels = {}, {}
        for schema, channel, message in reader.iter_messages():
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = out.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = out.register_channel(
                    channel.topic, channel.message_encoding, schemas.get(channel.schema_id, 0), channel.metadata
                )
            out.add_message(
                channels[channel.id], message.log_time, message.data, message.publish_time, message.sequence
            )
        for record in reader.iter_metadata():
            out.add_metadata(record.name, record.metadata)
        out.finish()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
