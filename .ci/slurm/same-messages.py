"""Are two granlog logs the same run? Compares them message by message
(topic, log time, payload) with the stock MCAP readers; /stats is decoded
and its wall-clock field steps_per_wall_s masked (it measures the machine).

    python same-messages.py REFERENCE.mcap CANDIDATE.mcap   # exit 0: identical
"""
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

MASKED = {"/stats": "steps_per_wall_s"}


def messages(path):
    out = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            field = MASKED.get(channel.topic)
            if field is not None:
                decoded.ClearField(field)
                # Bytes, not the message: each reader makes its own classes.
                payload = decoded.SerializeToString(deterministic=True)
            else:
                payload = message.data
            out.append((channel.topic, message.log_time, payload))
    return out


def main():
    ref, cand = messages(sys.argv[1]), messages(sys.argv[2])
    if len(ref) != len(cand):
        print(f"message counts differ: {len(ref)} against {len(cand)}")
        return 1
    for i, (a, b) in enumerate(zip(ref, cand)):
        if a[:2] != b[:2]:
            print(f"message {i}: {a[0]} at {a[1]} ns against {b[0]} at {b[1]} ns")
            return 1
        if a[2] != b[2]:
            print(f"message {i} ({a[0]} at {a[1]} ns) differs")
            return 1
    topics = sorted({m[0] for m in ref})
    print(f"{len(ref)} messages identical ({len(topics)} topics; {', '.join(f'{t}.{f}' for t, f in MASKED.items())} masked)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
