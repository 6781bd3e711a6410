//! Observers on real runs: the binned virial adds up to the whole-cell one,
//! parts add up to totals, and the interface of a separated long cell is found.

mod common;
use granlog_schema::v1;

#[test]
fn binned_pressure_adds_up_to_the_whole_cell() {
    // Method of planes shares each pair's virial between bins without loss,
    // so Σ_bins P_bin V_bin = P V exactly (up to rounding).
    let cfg = common::cfg(
        "small-cell",
        &["cell.size_d=[60.0,10.0,16.4]", "contact.contact_time_s=1e-4", "run.duration_s=0.05", "particles.volume_fraction=0.15"],
    );
    let sink = common::run_memory(cfg);
    let pressure: Vec<v1::Pressure> = common::decode(&sink, "/pressure");
    assert!(pressure.len() >= 2);
    for p in &pressure {
        let w = p.whole_cell.unwrap();
        let (k, c) = (p.whole_cell_kinetic.unwrap(), p.whole_cell_contact.unwrap());
        assert!((k.xx_pa + c.xx_pa - w.xx_pa).abs() <= 1e-12 * w.xx_pa.abs());
        assert!(c.xx_pa > 0.0 && k.xx_pa > 0.0);
        let nb = p.pxx_pa.len();
        assert_eq!(nb, 12);
        assert_eq!(p.bin_edges_m.len(), nb + 1);
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!((mean(&p.pxx_pa) / w.xx_pa - 1.0).abs() < 1e-9, "pxx bins {} vs {}", mean(&p.pxx_pa), w.xx_pa);
        assert!((mean(&p.pzz_pa) / w.zz_pa - 1.0).abs() < 1e-9);
        assert!((p.p_pa - 0.5 * (w.xx_pa + w.yy_pa)).abs() <= 1e-12 * p.p_pa);
        for (b, &pb) in p.p_bin_pa.iter().enumerate() {
            assert!((pb - 0.5 * (p.pxx_pa[b] + p.pyy_pa[b])).abs() <= 1e-12 * pb.abs().max(1e-30));
        }
    }
    let density: Vec<v1::Density> = common::decode(&sink, "/density");
    for d in &density {
        let fine = d.fine.as_ref().unwrap();
        let coarse = d.coarse.as_ref().unwrap();
        assert_eq!(fine.phi.len(), 60);
        let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        // Mean of the profile is the mean volume fraction.
        assert!((m(&fine.phi) - m(&coarse.phi)).abs() < 1e-12);
        assert!((m(&fine.phi) / 0.15 - 1.0).abs() < 0.01, "mean phi {}", m(&fine.phi));
    }
}

#[test]
fn slab_start_gives_an_interface_near_the_slab_edge() {
    let cfg = common::cfg(
        "long-cell",
        &[
            "cell.size_d=[120.0,10.0,16.4]",
            "contact.contact_time_s=1e-4",
            "run.duration_s=0.05",
            "init.placement=slab",
            "particles.volume_fraction=0.1",
            "sampling.snapshot_interval_s=0",
        ],
    );
    let (phi, pl, pg) = (cfg.volume_fraction, cfg.raw.init.slab_phi_liquid, cfg.raw.init.slab_phi_gas);
    let d = cfg.diameter_m;
    let slab_end = (phi - pg) / (pl - pg) * cfg.box_m[0];
    let sink = common::run_memory(cfg);
    let iface: Vec<v1::Interface> = common::decode(&sink, "/interface");
    assert_eq!(iface.len(), 3);
    let last = iface.last().unwrap();
    assert!(last.liquid_at_low_x, "{last:?}");
    assert!(last.fit_converged, "{last:?}");
    assert!(last.phi_liquid > 2.0 * last.phi_gas, "{last:?}");
    assert!((last.center_m - slab_end).abs() < 15.0 * d, "centre {} vs slab edge {}", last.center_m / d, slab_end / d);
    assert!(last.width_m > 0.5 * d && last.width_m < 30.0 * d, "width {} d", last.width_m / d);
    let stats = common::stats(&sink);
    let s = stats.last().unwrap();
    assert!(s.end_wall_low_pa > 0.0 && s.end_wall_high_pa > 0.0, "end walls feel no force: {s:?}");
}
