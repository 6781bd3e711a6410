"""Size of each topic of a granlog log: messages, bytes per message, bytes per
particle per message, and its zstd compression ratio (the topic's messages
alone, in 4 MiB chunks at zstd level 3 like the recorder). Also the whole
file's ratio: uncompressed message bytes / file size. Prints Markdown.

Usage: size_report.py LOG.mcap
"""
import os
import sys

import zstandard
from mcap.reader import make_reader

CHUNK = 4 << 20


def main(path):
    per_topic = {}
    n_particles = None
    with open(path, "rb") as f:
        reader = make_reader(f)
        for name, md in ((m.name, m.metadata) for m in reader.iter_metadata()):
            if name == "run":
                n_particles = int(md["n_particles"])
        f.seek(0)
        for _, channel, message in make_reader(f).iter_messages():
            per_topic.setdefault(channel.topic, []).append(message.data)
    cctx = zstandard.ZstdCompressor(level=3)
    rows, total_raw = [], 0
    for topic in sorted(per_topic):
        msgs = per_topic[topic]
        raw = sum(len(m) for m in msgs)
        total_raw += raw
        compressed, buf = 0, bytearray()
        for m in msgs:
            buf += m
            if len(buf) >= CHUNK:
                compressed += len(cctx.compress(bytes(buf)))
                buf.clear()
        if buf:
            compressed += len(cctx.compress(bytes(buf)))
        per_msg = raw / len(msgs)
        rows.append((topic, len(msgs), per_msg, per_msg / n_particles, compressed / len(msgs) / n_particles, raw / compressed))
    size = os.path.getsize(path)
    print(f"{path}: {n_particles} particles, {size} bytes on disk, "
          f"{total_raw} bytes of messages uncompressed, ratio {total_raw / size:.2f}")
    print()
    print("| topic | messages | bytes/message | bytes/particle/message | zstd bytes/particle/message | zstd ratio |")
    print("|---|---:|---:|---:|---:|---:|")
    for t, n, per_msg, per_p, comp_p, ratio in rows:
        print(f"| {t} | {n} | {per_msg:.0f} | {per_p:.2f} | {comp_p:.2f} | {ratio:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1])
