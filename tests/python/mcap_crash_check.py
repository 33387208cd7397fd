"""Independent readers for tests/tests/recorder_crash.rs. Prints one line per topic,
`topic NAME COUNT LAST_LOG_TIME_NS`, then `error TEXT` (stream mode, if the stream ended on the
cut) and `last_state SEQ LOG_TIME_NS` (stream) or `last_seq NAME SEQ` (rosbags).

  stream FILE   the reference Python `mcap` streaming reader (NonSeekingReader.iter_messages)
                on a possibly truncated file: counts and last log time per topic until the
                cut, and the error that ended the stream (decodes the last state with
                mcap-ros2-support's CDR decoder).
  rosbags FILE  rosbags' AnyReader (as a rosbag2 user opens a bare .mcap): counts, last log
                time per topic, every message deserialised.
"""

import sys
from pathlib import Path


def stream(path):
    from mcap.reader import NonSeekingReader
    from mcap_ros2.decoder import DecoderFactory

    topics, error, last = {}, None, None
    with open(path, "rb") as f:
        reader = NonSeekingReader(f, decoder_factories=[DecoderFactory()])
        try:
            # File order (log_time_order=False): sorting would read everything before yielding.
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
                t = topics.setdefault(channel.topic, {"count": 0, "last_log_time": 0})
                t["count"] += 1
                t["last_log_time"] = max(t["last_log_time"], message.log_time)
                if channel.topic.endswith("/state"):
                    last = {"seq": decoded.seq, "log_time": message.log_time}
        except Exception as e:  # the cut: EndOfFile, a short record, ...
            error = f"{type(e).__name__}: {e}"
    return {"topics": topics, "error": error, "last_state": last}


def rosbags(path):
    from rosbags.highlevel import AnyReader

    topics = {}
    with AnyReader([Path(path)]) as reader:
        for conn, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            t = topics.setdefault(conn.topic, {"count": 0, "last_log_time": 0, "last_seq": None})
            t["count"] += 1
            t["last_log_time"] = max(t["last_log_time"], timestamp)
            t["last_seq"] = int(msg.seq)
    return {"topics": topics}


if __name__ == "__main__":
    mode, path = sys.argv[1], sys.argv[2]
    result = {"stream": stream, "rosbags": rosbags}[mode](path)
    for name, t in sorted(result["topics"].items()):
        print(f"topic {name} {t['count']} {t['last_log_time']}")
        if t.get("last_seq") is not None:
            print(f"last_seq {name} {t['last_seq']}")
    if result.get("error"):
        print(f"error {result['error']}")
    if result.get("last_state"):
        print(f"last_state {result['last_state']['seq']} {result['last_state']['log_time']}")
