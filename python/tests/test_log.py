"""granlog.open, frames, profiles and particles against the log and the CLI."""

import json

import numpy as np
import pytest

import granlog
from conftest import cli_json, run


def test_version_matches_cli(granlog_bin):
    assert run(granlog_bin, "--version").stdout.split()[-1] == granlog.__version__


def test_open_small(logs, granlog_bin):
    log = granlog.open(logs["small"])
    info = cli_json(granlog_bin, "info", "--json", str(logs["small"]))
    assert log.status == "complete"
    assert {t: v["messages"] for t, v in log.topics.items()} == {t["topic"]: t["messages"] for t in info["topics"]}
    assert log.metadata["run"]["preset"] == "small-cell"
    assert log.meta["n_particles"] == int(log.metadata["run"]["n_particles"])
    assert log.config["contact"]["contact_time_s"] == pytest.approx(1e-4)
    assert log.config_toml == run(granlog_bin, "config", "--from-log", str(logs["small"])).stdout


def test_pressure_frame(logs):
    log = granlog.open(logs["small"])
    df = log.frame("/pressure")
    assert len(df) == log.topics["/pressure"]["messages"]
    assert df.attrs["units"]["p_pa"] == "Pa" and df.attrs["units"]["t_s"] == "s"
    # p_pa is the whole cell's (P_xx + P_yy)/2, as recorded.
    np.testing.assert_allclose(df.p_pa, 0.5 * (df.p_xx_pa + df.p_yy_pa), rtol=1e-12)
    np.testing.assert_allclose(df.p_xx_pa, df.p_kinetic_xx_pa + df.p_contact_xx_pa, rtol=1e-9)
    assert np.all(np.diff(df.t_s) > 0)


def test_pressure_frame_matches_eos(logs, granlog_bin, tmp_path):
    """The mean of frame('/pressure').p_pa after the transient is analyze eos's P."""
    skip = 0.1
    out = tmp_path / "eos.csv"
    run(granlog_bin, "analyze", "eos", str(logs["small"]), "--output", str(out), "--skip", str(skip))
    table = granlog.read_eos_table(out)
    df = granlog.open(logs["small"]).frame("/pressure")
    kept = df[df.t_s - df.window_s >= skip - 1e-9]
    assert 0 < len(kept) < len(df)
    assert kept.p_pa.mean() == pytest.approx(table.p_pa[0], rel=1e-12)
    pts = granlog.eos([logs["small"]], skip=skip)
    # The point's keys are the EOS's JSON names (p_pa, or p in older builds).
    p, err = (pts[0]["p_pa"], pts[0]["p_err_pa"]) if "p_pa" in pts[0] else (pts[0]["p"], pts[0]["p_err"])
    assert p == pytest.approx(table.p_pa[0], rel=1e-12)
    assert err == pytest.approx(table.p_err_pa[0], rel=1e-12)


def test_stats_and_wall(logs):
    log = granlog.open(logs["small"])
    st = log.frame("/stats")
    assert st.step.dtype == np.uint64 and (st.temperature_j[1:] > 0).all()
    wall = log.frame("/wall")
    # The plate heights the exports and particles() give are the /wall ones.
    for t, bottom, top in zip(wall.t_s[::7], wall.bottom_z_m[::7], wall.top_z_m[::7]):
        b, tp = granlog._granlog.plates_at(log.path, t)
        assert b == pytest.approx(bottom, abs=1e-12) and tp == pytest.approx(top, abs=1e-12)


def test_profiles(logs):
    log = granlog.open(logs["small"])
    pr = log.profiles("/pressure")
    nw = log.topics["/pressure"]["messages"]
    assert pr["p_xx_pa"].shape == (nw, len(pr["x_m"]))
    assert len(pr["x_edges_m"]) == len(pr["x_m"]) + 1
    np.testing.assert_allclose(pr["x_m"], 0.5 * (pr["x_edges_m"][1:] + pr["x_edges_m"][:-1]), rtol=1e-12)
    fine, coarse = log.profiles("/density"), log.profiles("/density", bins="coarse")
    assert len(fine["x_m"]) > len(coarse["x_m"])
    # Mean phi over the bins is the run's mean density (periodic x: every bin spans the cell).
    assert fine["phi"].mean(axis=1) == pytest.approx(np.full(nw, log.meta["volume_fraction"]), rel=0.02)
    with pytest.raises(granlog.GranlogError, match="no profiles"):
        log.profiles("/stats")


def test_particles(logs):
    log = granlog.open(logs["small"])
    snaps = list(log.snapshots())
    assert len(snaps) == log.topics["/particles"]["messages"]
    last = log.particles()
    n = log.meta["n_particles"]
    assert last["position_m"].shape == (n, 3) and last["velocity_m_per_s"].shape == (n, 3)
    assert (last["id"] == np.arange(n)).all()
    assert last["t_s"] == snaps[-1]["t_s"]
    np.testing.assert_array_equal(last["position_m"], snaps[-1]["position_m"])
    mid = log.particles(t=0.12)
    assert mid["t_s"] == pytest.approx(0.1)
    # Periodic x, y wrapped into [0, L); z between the plates.
    box = log.meta["box_m"]
    for k in range(2):
        assert (last["position_m"][:, k] >= 0).all() and (last["position_m"][:, k] < box[k]).all()
    assert (last["position_m"][:, 2] > last["bottom_z_m"]).all() and (last["position_m"][:, 2] < last["top_z_m"]).all()


def test_long_cell(logs, granlog_bin):
    log = granlog.open(logs["long"])
    assert log.meta["boundaries"][0] == "walls"
    iface = log.frame("/interface")
    assert len(iface) == log.topics["/interface"]["messages"] > 0
    assert iface.position_m.map(len).max() >= 1
    # The Python analyzers return what --json prints.
    for py, cli in [
        (granlog.coexistence([logs["long"]]), ["analyze", "coexistence", "--json", str(logs["long"])]),
        (
            granlog.correlate(logs["long"], surrogates=19, skip=0.05),
            ["analyze", "correlate", "--json", "--surrogates", "19", "--skip", "0.05", str(logs["long"])],
        ),
    ]:
        assert py == cli_json(granlog_bin, *cli)


def test_maxwell_matches_cli(granlog_bin):
    from conftest import ROOT

    table = ROOT / "reproduction" / "quick" / "collect" / "eos-eos.csv"
    py = granlog.maxwell(table, bootstrap=40)
    assert py == cli_json(granlog_bin, "analyze", "maxwell", "--json", "--bootstrap", "40", str(table))
    # A DataFrame gives the same construction as the file.
    assert granlog.maxwell(granlog.read_eos_table(table), bootstrap=40)["p_ea_pa"] == py["p_ea_pa"]


def test_killed_log(killed, granlog_bin):
    log = granlog.open(killed)
    assert log.status == "unfinished"
    info = cli_json(granlog_bin, "info", "--json", str(killed))
    df = log.frame("/pressure")
    assert len(df) == {t["topic"]: t["messages"] for t in info["topics"]}["/pressure"] > 0
    assert log.config["run"]["duration_s"] == 30
    assert log.particles()["position_m"].shape[1] == 3
    # Finished by `granlog recover`, the same messages with status "recovered".
    fixed = killed.with_name("recovered.mcap")
    run(granlog_bin, "recover", str(killed), str(fixed))
    rec = granlog.open(fixed)
    assert rec.status == "recovered"
    assert rec.frame("/pressure").equals(df)


def test_bad_inputs(tmp_path, logs):
    with pytest.raises(FileNotFoundError):
        granlog.open(tmp_path / "missing.mcap")
    notlog = tmp_path / "eos.csv"
    notlog.write_text("v,P\n1,2\n")
    with pytest.raises(granlog.GranlogError, match="not an MCAP"):
        granlog.open(notlog)
    with pytest.raises(granlog.GranlogError, match="scalar"):
        granlog.open(logs["small"]).frame("/particles")
    with pytest.raises(granlog.GranlogError, match="van der Waals"):
        granlog.maxwell({"v": [1, 2, 3, 4, 5, 6], "P": [10, 5, 3.3, 2.5, 2, 1.7]}, bootstrap=10)
