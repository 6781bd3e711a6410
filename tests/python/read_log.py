"""Decode every message of a granlog log with the stock Python MCAP readers
(mcap + mcap-protobuf-support), no granlog code. Prints a JSON summary."""
import json
import sys
from collections import Counter

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

path = sys.argv[1]
counts = Counter()
checks = {}
with open(path, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    attachments = [a.name for a in reader.iter_attachments()]
    for schema, channel, message, decoded in reader.iter_decoded_messages():
        counts[channel.topic] += 1
        if channel.topic == "/particles":
            n = int(meta["run"]["n_particles"])
            assert len(decoded.x_m) == n and len(decoded.vz_m_per_s) == n
        if channel.topic == "/pressure":
            checks["p_pa"] = decoded.p_pa
            assert len(decoded.bin_edges_m) == len(decoded.pxx_pa) + 1
        if channel.topic == "/stats":
            checks["temperature_j"] = decoded.temperature_j
print(json.dumps({"counts": counts, "metadata": meta, "attachments": attachments, "last": checks}))
