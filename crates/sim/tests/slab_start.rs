//! The slab start gives each phase its own velocity spread when asked.

use granlog_sim::config;
use granlog_sim::state::SimState;

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn slab_phases_start_at_their_own_velocity_spreads() {
    let sets: Vec<String> = [
        "particles.volume_fraction=0.08",
        "init.placement=slab",
        "init.slab_phi_liquid=0.19",
        "init.slab_phi_gas=0.018",
        "init.slab_velocity_std_liquid_m_per_s=0.1",
        "init.slab_velocity_std_gas_m_per_s=0.7",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let raw = config::load(Some("long-cell"), None, &sets).unwrap();
    let cfg = config::resolve(raw).unwrap();
    let s = SimState::initial(&cfg).unwrap();
    let p = &s.particles;
    let slab_end = (0.08 - 0.018) * cfg.box_m[0] / (0.19 - 0.018);
    let (mut liq, mut gas) = (Vec::new(), Vec::new());
    for i in 0..p.len() {
        // Away from the slab's edge, where either phase may sit.
        let target = if p.x[i] < 0.95 * slab_end { &mut liq } else if p.x[i] > 1.05 * slab_end { &mut gas } else { continue };
        target.extend([p.vx[i], p.vy[i], p.vz[i]]);
    }
    let (l, g) = (rms(&liq), rms(&gas));
    assert!((l - 0.1).abs() < 0.03, "liquid spread {l}");
    assert!((g - 0.7).abs() < 0.03, "gas spread {g}");
    // Only for the slab start: a named error otherwise.
    let mut bad = sets.clone();
    bad[1] = "init.placement=random".into();
    let e = config::resolve(config::load(Some("long-cell"), None, &bad).unwrap()).unwrap_err();
    assert!(e.to_string().contains("init.slab_velocity_std_liquid_m_per_s"), "{e}");
}
