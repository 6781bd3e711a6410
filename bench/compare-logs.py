#!/usr/bin/env python3
"""Compare two granlog logs message by message: same channels, same order, same
log times, and the same decoded content with every field whose name ends in
`wall_s` (wall-clock rates and times, e.g. steps_per_wall_s) masked, plus the
same metadata records with the build's own keys (version, commit) and the
kernel-selection timings and wall-clock rates masked.

Exit 0 when identical under the mask, 1 with the first difference otherwise.

Usage: python3 bench/compare-logs.py OLD.mcap NEW.mcap
(needs the `mcap` and `mcap-protobuf-support` packages: .ci/python-venv.sh)
"""
import sys

from google.protobuf.json_format import MessageToDict
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

# Metadata keys that name the build rather than the run.
BUILD_KEYS = ("version", "commit", "build", "git")
# Metadata keys that measure the machine (rates per wall-clock second).
WALL_KEYS = ("events_per_s",)


def masked(x):
    if isinstance(x, dict):
        return {k: masked(v) for k, v in x.items() if not k.endswith("wall_s") and not k.endswith("WallS")}
    if isinstance(x, list):
        return [masked(v) for v in x]
    return x


def messages(path):
    with open(path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in r.iter_decoded_messages(log_time_order=False):
            yield channel.topic, message.log_time, masked(MessageToDict(decoded, preserving_proto_field_name=True))


def metadata(path):
    with open(path, "rb") as f:
        r = make_reader(f)
        out = []
        for m in r.iter_metadata():
            kept = {k: v for k, v in m.metadata.items() if not any(b in k for b in BUILD_KEYS) and k not in WALL_KEYS and not k.endswith("wall_s")}
            # The kernel choice is part of the run; the timings that chose it are not.
            if "kernels" in kept:
                kept["kernels"] = kept["kernels"].split("; ns per entry")[0]
            out.append((m.name, kept))
        return out


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a, b = sys.argv[1], sys.argv[2]
    n = 0
    for n, (x, y) in enumerate(zip(messages(a), messages(b)), 1):
        if x != y:
            print(f"message {n}: {x[0]} at {x[1]} differs from {y[0]} at {y[1]}")
            for k in sorted(set(x[2]) | set(y[2])):
                if x[2].get(k) != y[2].get(k):
                    print(f"  field {k}: {str(x[2].get(k))[:120]} != {str(y[2].get(k))[:120]}")
            return 1
    na, nb = sum(1 for _ in messages(a)), sum(1 for _ in messages(b))
    if na != nb:
        print(f"message counts differ: {na} against {nb}")
        return 1
    ma, mb = metadata(a), metadata(b)
    if ma != mb:
        for (ka, va), (kb, vb) in zip(ma, mb):
            for k in sorted(set(va) | set(vb)):
                if va.get(k) != vb.get(k):
                    print(f"metadata {ka}/{k}: {str(va.get(k))[:120]} != {str(vb.get(k))[:120]}")
        return 1
    print(f"identical: {na} messages, {len(ma)} metadata records (fields *wall_s and build keys masked)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
