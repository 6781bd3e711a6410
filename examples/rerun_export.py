#!/usr/bin/env python3
"""A granlog log as a Rerun recording (.rrd), drawn as the Foxglove layout
viewer-config/run.json draws it.

usage: python3 examples/rerun_export.py RUN.mcap OUT.rrd [--blueprint OUT.rbl]
       python3 examples/rerun_export.py --blueprint-only viewer-config/run.rbl

Rerun's own MCAP import (`rerun RUN.mcap`, `rerun mcap convert`) reads
/points as Points3D, /tf and /tf_static as transforms and /log as text, but
keeps foxglove.SceneUpdate (/plates, /scene) as undrawn messages and has no
plots of the data channels. This script reads the log with the stock Python
MCAP readers (mcap, mcap-protobuf-support: no granlog code) and logs, on a
`sim_time` duration timeline (seconds of simulated time, so no 1970 dates):

- cell/particles: every /particles snapshot as spheres of the particles'
  diameter, coloured by speed on the viewer's scale (turbo on
  [0, 2 A ω], as /scene and /points);
- cell/plates/bottom and cell/plates/top: the plates as thin boxes, moving
  with /wall's plate position; cell/box: the cell at rest, as a wireframe;
- plots/pressure (P from /pressure), plots/temperature (T and T_z from
  /stats, in nJ as in run.json), plots/phase (/wall's drive phase) and, for
  long cells, plots/interface (the tanh centre, converged fits only);
- log: /log's lines.

The blueprint (the layout: a 3D view beside the plots and the log) is sent
with the recording and can be saved on its own (`--blueprint`); the committed
viewer-config/run.rbl is this script's `--blueprint-only` output. Open with
`rerun OUT.rrd` (or `rerun OUT.rrd viewer-config/run.rbl`).

Needs `pip install rerun-sdk mcap mcap-protobuf-support numpy`
(tested with rerun-sdk 0.46.1; .ci/steps/40-rerun.sh runs it).
"""
import argparse
import math
import sys

import numpy as np

APP_ID = "granlog"

# Turbo as the Foxglove/Lichtblick 3D panel computes it (record/viewer.rs, turbo).
TURBO = np.array([
    [0.13572138, 4.6153926, -42.66032258, 132.13108234, -152.94239396, 59.28637943],
    [0.09140261, 2.19418839, 4.84296658, -14.18503333, 4.27729857, 2.82956604],
    [0.1066733, 12.64194608, -60.58204836, 110.36276771, -89.90310912, 27.34824973],
])


def turbo(u):
    """The viewer's turbo (record/viewer.rs), as RGB bytes."""
    t = np.clip(np.nan_to_num(u, nan=0.0), 0.0, 1.0) * 0.99 + 0.01
    powers = np.stack([t**k for k in range(6)], axis=1)
    rgb = np.clip(powers @ TURBO.T, 0.0, 1.0)
    return (rgb * 255).round().astype(np.uint8)


def blueprint():
    import rerun.blueprint as rrb
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="Cell: particles (speed), plates", origin="/cell"),
            rrb.Vertical(
                rrb.TimeSeriesView(name="Whole-cell pressure P(t), Pa", origin="/plots/pressure"),
                rrb.TimeSeriesView(name="Granular temperature T(t), nJ", origin="/plots/temperature"),
                rrb.TimeSeriesView(name="Interface position x0(t), m (long cell)", origin="/plots/interface"),
                rrb.TimeSeriesView(name="Drive phase, rad", origin="/plots/phase"),
                rrb.TextLogView(name="Run log (/log)", origin="/log"),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="collapsed"),
        collapse_panels=False,
    )


def export(log_path, out_path, blueprint_path=None):
    import rerun as rr
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    rec = rr.RecordingStream(APP_ID)
    rec.save(out_path, default_blueprint=blueprint())
    if blueprint_path:
        blueprint().save(APP_ID, blueprint_path)
    with open(log_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        if "run" not in meta:
            sys.exit(f"{log_path}: no 'run' metadata record: not a granlog log")
        run = meta["run"]
        d = float(run["diameter_m"])
        box = [float(x) for x in run["box_m"].split(",")]
        amplitude, freq = float(run["amplitude_m"]), float(run["frequency_hz"])
        # The viewer's speed scale (record/viewer.rs): twice the plates' peak speed.
        scale = 2.0 * amplitude * 2.0 * math.pi * freq if amplitude > 0 else 1.0
        rec.log("cell", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("cell/box", rr.Boxes3D(centers=[[b / 2 for b in box]], half_sizes=[[b / 2 for b in box]],
                                       colors=[[160, 160, 160]], fill_mode="majorwireframe"), static=True)
        plate = dict(half_sizes=[[box[0] / 2, box[1] / 2, d / 8]], colors=[[200, 200, 200]], fill_mode="solid")
        last_plate_t = -1.0
        for _, channel, message, m in reader.iter_decoded_messages():
            t = message.log_time * 1e-9 - float(run.get("start_time_ns", 0)) * 1e-9
            rec.set_time("sim_time", duration=t)
            topic = channel.topic
            if topic == "/particles":
                pos = np.column_stack([m.x_m, m.y_m, m.z_m])
                speed = np.sqrt(np.square(m.vx_m_per_s) + np.square(m.vy_m_per_s) + np.square(m.vz_m_per_s))
                rec.log("cell/particles", rr.Points3D(pos, radii=d / 2, colors=turbo(speed / scale)))
            elif topic == "/wall":
                # The plates at most 60 times per simulated second, as /plates.
                if t - last_plate_t >= 1.0 / 60 or last_plate_t < 0:
                    last_plate_t = t
                    for name, z in (("bottom", m.bottom_z_m), ("top", m.top_z_m)):
                        rec.log(f"cell/plates/{name}", rr.Boxes3D(centers=[[box[0] / 2, box[1] / 2, z]], **plate))
                rec.log("plots/phase", rr.Scalars(m.phase_rad))
            elif topic == "/pressure":
                rec.log("plots/pressure", rr.Scalars(m.p_pa))
            elif topic == "/stats":
                rec.log("plots/temperature/T", rr.Scalars(m.temperature_j * 1e9))
                rec.log("plots/temperature/T_z", rr.Scalars(m.temperature_z_j * 1e9))
            elif topic == "/interface":
                if m.fit_converged:
                    rec.log("plots/interface/center", rr.Scalars(m.center_m))
                if len(m.position_m):
                    rec.log("plots/interface/threshold", rr.Scalars(m.position_m[0]))
            elif topic == "/log":
                level = {1: "DEBUG", 2: "INFO", 3: "WARN", 4: "ERROR", 5: "CRITICAL"}.get(m.level, "INFO")
                rec.log("log", rr.TextLog(m.message, level=level))
    rec.flush()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("log", nargs="?")
    ap.add_argument("out", nargs="?")
    ap.add_argument("--blueprint", help="also save the blueprint (.rbl) here")
    ap.add_argument("--blueprint-only", metavar="OUT.rbl", help="only write the blueprint")
    a = ap.parse_args()
    if a.blueprint_only:
        blueprint().save(APP_ID, a.blueprint_only)
        return
    if not (a.log and a.out):
        ap.error("give RUN.mcap and OUT.rrd (or --blueprint-only OUT.rbl)")
    export(a.log, a.out, a.blueprint)


if __name__ == "__main__":
    main()
