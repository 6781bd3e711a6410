"""granlog export: Parquet read by pyarrow, LAMMPS dumps and extended XYZ by OVITO."""

import numpy as np
import pytest

import granlog
from conftest import need, run


def test_parquet_pressure(logs, granlog_bin, tmp_path):
    pq = need("pyarrow.parquet")
    out = tmp_path / "p.parquet"
    run(granlog_bin, "export", str(logs["small"]), "--format", "parquet", "--topic", "/pressure", "--output", str(out))
    t = pq.read_table(out)
    df = granlog.open(logs["small"]).frame("/pressure")
    assert t.column_names == list(df.columns)
    assert t.schema.field("p_pa").metadata[b"unit"] == b"Pa"
    assert t.schema.field("t_s").metadata[b"unit"] == b"s"
    assert t.schema.metadata[b"granlog.topic"] == b"/pressure"
    np.testing.assert_array_equal(t.column("p_pa").to_numpy(), df.p_pa.to_numpy())
    # Refuses to overwrite without --force, then overwrites with it.
    again = run(granlog_bin, "export", str(logs["small"]), "--format", "parquet", "--output", str(out), check=False)
    assert again.returncode == 2 and "--force" in again.stderr
    run(granlog_bin, "export", str(logs["small"]), "--format", "parquet", "--output", str(out), "--force")


def test_parquet_profile_and_csv(logs, granlog_bin, tmp_path):
    pq = need("pyarrow.parquet")
    import pandas as pd

    out = tmp_path / "d.parquet"
    run(granlog_bin, "export", str(logs["long"]), "--format", "parquet", "--topic", "/density", "--output", str(out))
    t = pq.read_table(out).to_pandas()
    prof = granlog.open(logs["long"]).profiles("/density")
    assert len(t) == prof["phi"].size
    np.testing.assert_array_equal(t.phi.to_numpy(), prof["phi"].ravel())
    np.testing.assert_array_equal(t.x_m.to_numpy()[: len(prof["x_m"])], prof["x_m"])
    csv = tmp_path / "i.csv"
    run(granlog_bin, "export", str(logs["long"]), "--format", "csv", "--topic", "/interface", "--output", str(csv))
    c = pd.read_csv(csv)
    f = granlog.open(logs["long"]).frame("/interface")
    np.testing.assert_array_equal(c.center_m.to_numpy(), f.center_m.to_numpy())


def frames_match(data, snap, meta, id_offset):
    n = meta["n_particles"]
    assert data.particles.count == n
    order = np.argsort(np.asarray(data.particles.identifiers))
    ids = np.asarray(data.particles.identifiers)[order]
    assert (ids == np.arange(n) + id_offset).all()
    # OVITO's number parser may miss the last bit (the file itself is exact:
    # test_files_are_exact), so to within a few ulp.
    np.testing.assert_allclose(np.asarray(data.particles.positions)[order], snap["position_m"], rtol=1e-15, atol=0)
    np.testing.assert_allclose(np.asarray(data.particles["Velocity"])[order], snap["velocity_m_per_s"], rtol=1e-15, atol=0)
    cell = np.asarray(data.cell[...])
    box = meta["box_m"]
    np.testing.assert_allclose(np.diag(cell[:, :3]), [box[0], box[1], snap["top_z_m"] - snap["bottom_z_m"]], rtol=1e-15)
    assert cell[2, 3] == pytest.approx(snap["bottom_z_m"], abs=1e-18)
    assert tuple(data.cell.pbc) == (True, True, False)
    assert np.asarray(data.particles["Radius"])[0] == pytest.approx(0.5 * meta["diameter_m"], rel=1e-15)


@pytest.mark.parametrize("fmt,ext,id_offset", [("lammps-dump", "dump", 1), ("extxyz", "extxyz", 0)])
def test_particles_in_ovito(logs, granlog_bin, tmp_path, fmt, ext, id_offset):
    need("ovito")
    from ovito.io import import_file

    out = tmp_path / f"particles.{ext}"
    run(granlog_bin, "export", str(logs["small"]), "--format", fmt, "--output", str(out))
    log = granlog.open(logs["small"])
    snaps = list(log.snapshots())
    pipeline = import_file(str(out))
    assert pipeline.source.num_frames == len(snaps)
    for k in (0, len(snaps) - 1):
        data = pipeline.compute(k)
        frames_match(data, snaps[k], log.meta, id_offset)
        assert data.attributes["Time"] == pytest.approx(snaps[k]["t_s"], rel=1e-15)


@pytest.mark.parametrize("fmt,skip_head,first_col", [("lammps-dump", 9 + 2, 2), ("extxyz", 2, 1)])
def test_files_are_exact(logs, granlog_bin, tmp_path, fmt, skip_head, first_col):
    """The first frame's numbers, parsed by Python (correctly rounded), are the log's f64 values."""
    out = tmp_path / "f.txt"
    run(granlog_bin, "export", str(logs["small"]), "--format", fmt, "--output", str(out))
    snap = next(granlog.open(logs["small"]).snapshots())
    n = len(snap["id"])
    lines = out.read_text().splitlines()[skip_head : skip_head + n]
    rows = np.array([[float(x) for x in line.split()[first_col : first_col + 6]] for line in lines])
    np.testing.assert_array_equal(rows[:, :3], snap["position_m"])
    np.testing.assert_array_equal(rows[:, 3:], snap["velocity_m_per_s"])


def test_export_refuses(logs, granlog_bin, tmp_path):
    cases = [
        (["--format", "csv", "--output", str(tmp_path / "x.parquet")], "extension of parquet"),
        (["--format", "csv", "--output", str(tmp_path / "no" / "x.csv")], "does not exist"),
        (["--format", "csv", "--output", str(tmp_path)], "is a directory"),
        (["--format", "extxyz", "--topic", "/pressure", "--output", str(tmp_path / "x.xyz")], "/particles only"),
        (["--format", "csv", "--topic", "/particles", "--output", str(tmp_path / "x.csv")], "lammps-dump or extxyz"),
    ]
    for args, msg in cases:
        p = run(granlog_bin, "export", str(logs["small"]), *args, check=False)
        assert p.returncode == 2 and msg in p.stderr, (args, p.stderr)
    assert not list(tmp_path.iterdir())
