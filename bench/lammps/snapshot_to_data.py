"""Writes the last /particles snapshot of a granlog log as a LAMMPS data file
(atom_style sphere). Uses only the stock mcap readers."""
import math
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

log, out = sys.argv[1], sys.argv[2]
with open(log, "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    run = {m.name: m.metadata for m in reader.iter_metadata()}["run"]
    last = None
    for _, _, _, msg in reader.iter_decoded_messages(topics=["/particles"]):
        last = msg
if last is None:
    sys.exit(f"{log}: no /particles snapshot")
d = float(run["diameter_m"])
rho = float(run["mass_kg"]) / (math.pi * d**3 / 6)
lx, ly, lz = (float(v) for v in run["box_m"].split(","))
amp = float(run["amplitude_m"])
f_hz = float(run["frequency_hz"])
plate = amp * math.sin(2 * math.pi * f_hz * last.time_s)
n = len(last.x_m)
with open(out, "w") as fo:
    fo.write(f"granlog snapshot t = {last.time_s} s of {log}\n\n{n} atoms\n1 atom types\n\n")
    fo.write(f"0 {lx!r} xlo xhi\n0 {ly!r} ylo yhi\n{-d!r} {lz + 2 * amp + d!r} zlo zhi\n\nAtoms # sphere\n\n")
    for i in range(n):
        fo.write(f"{i + 1} 1 {d!r} {rho!r} {last.x_m[i]!r} {last.y_m[i]!r} {last.z_m[i] - plate!r}\n")
    fo.write("\nVelocities\n\n")
    for i in range(n):
        fo.write(f"{i + 1} {last.vx_m_per_s[i]!r} {last.vy_m_per_s[i]!r} {last.vz_m_per_s[i]!r} 0 0 0\n")
