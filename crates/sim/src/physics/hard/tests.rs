use super::*;
use std::f64::consts::PI;

const D: f64 = 610e-6;
const G: f64 = 9.81;

fn plates() -> Plates {
    Plates { amplitude_m: 2.1 * D, omega: 2.0 * PI * 60.0, gap_m: 16.4 * D }
}

/// The first time after `from` the gap is ≤ 0 while closing, by a fine scan.
fn brute_force(p: &Plates, which: Plate, z: f64, vz: f64, t0: f64, from: f64, until: f64) -> Option<f64> {
    let n = 2_000_000;
    let h = (until - from) / n as f64;
    let mut prev = plate_gap(p, which, z, vz, t0, G, 0.5 * D, from).0;
    for k in 1..=n {
        let t = from + k as f64 * h;
        let f = plate_gap(p, which, z, vz, t0, G, 0.5 * D, t).0;
        if prev > 0.0 && f <= 0.0 {
            return Some(t);
        }
        prev = f;
    }
    None
}

#[test]
fn plate_prediction_never_misses_an_earlier_root() {
    let p = plates();
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut u = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..60 {
        let t0 = u() / 60.0;
        let zp = p.amplitude_m * (p.omega * t0).sin();
        let z = zp + 0.5 * D + 1e-6 + u() * 4.0 * D;
        let vz = (u() - 0.5) * 0.6;
        let until = t0 + 0.05;
        let found = plate_contact_time(&p, Plate::Bottom, z, vz, t0, G, 0.5 * D, t0, until);
        let truth = brute_force(&p, Plate::Bottom, z, vz, t0, t0, until);
        match (found, truth) {
            (Some(a), Some(b)) => assert!((a - b).abs() < 1e-7, "case {case}: {a} vs scan {b}"),
            (a, b) => assert_eq!(a.is_some(), b.is_some(), "case {case}: {a:?} vs scan {b:?}"),
        }
    }
}

/// A sphere at rest at the top plate's... at the bottom plate's upper
/// turning point, where the plate decelerates away from it faster than it
/// falls: the gap has a minimum of δ there.
fn grazing_at_top_turning_point(delta: f64) -> (Plates, f64, f64, f64) {
    let p = plates();
    let t_star = 0.25 / 60.0;
    let z = p.amplitude_m + 0.5 * D + delta;
    (p, z, 0.0, t_star)
}

#[test]
fn a_sphere_a_hair_above_the_turning_point_is_not_hit_there() {
    // Start 1 ms before the turning point, on the parabola through (t*, z*).
    for delta in [1e-9, 1e-11] {
        let (p, zs, _, ts) = grazing_at_top_turning_point(delta);
        let t0 = ts - 1e-3;
        let (z, vz) = (zs - 0.5 * G * 1e-6, G * 1e-3);
        let t = plate_contact_time(&p, Plate::Bottom, z, vz, t0, G, 0.5 * D, t0, t0 + 0.1).expect("a later hit");
        assert!(t > ts + 1e-3, "delta {delta}: hit at {t}, turning point {ts}");
        let (f, fp) = plate_gap(&p, Plate::Bottom, z, vz, t0, G, 0.5 * D, t);
        assert!(f.abs() <= PLATE_TOUCH_M && fp < 0.0);
    }
}

#[test]
fn a_sphere_a_hair_below_the_turning_point_is_hit_before_it() {
    let (p, zs, _, ts) = grazing_at_top_turning_point(-1e-9);
    let t0 = ts - 1e-3;
    let (z, vz) = (zs - 0.5 * G * 1e-6, G * 1e-3);
    let t = plate_contact_time(&p, Plate::Bottom, z, vz, t0, G, 0.5 * D, t0, t0 + 0.1).expect("a hit");
    assert!(t < ts && t > ts - 1e-4, "hit at {t}, turning point {ts}");
    let fp = plate_gap(&p, Plate::Bottom, z, vz, t0, G, 0.5 * D, t).1;
    assert!(fp < 0.0, "closing at the hit");
}

#[test]
fn just_after_a_bounce_the_same_plate_is_not_hit_again_at_once() {
    let p = plates();
    let t0 = 0.1 / 60.0;
    let s = p.plate_z(t0);
    // On the plate, moving away from it at 1 mm/s relative.
    let vz = p.plate_v(t0) + 1e-3;
    let t = plate_contact_time(&p, Plate::Bottom, s + 0.5 * D, vz, t0, G, 0.5 * D, t0, t0 + 0.1).expect("lands again");
    assert!(t > t0 + 1e-6);
}

#[test]
fn top_plate_reached_only_when_the_sphere_gets_there() {
    let p = plates();
    let t = plate_contact_time(&p, Plate::Top, 8.0 * D, 0.01, 0.0, G, 0.5 * D, 0.0, 0.1);
    assert!(t.is_none());
    let t = plate_contact_time(&p, Plate::Top, 8.0 * D, 2.0, 0.0, G, 0.5 * D, 0.0, 0.1).expect("hits the lid");
    assert_eq!(t.is_finite(), brute_force(&p, Plate::Top, 8.0 * D, 2.0, 0.0, 0.0, 0.1).is_some());
}

#[test]
fn pair_laws_conserve_momentum_and_apply_eps_exactly() {
    let dr = DVec3::new(D, 0.0, 0.0);
    let dv = DVec3::new(-1.0, 0.2, 0.0);
    let dvi = pair_velocity_change(dr, dv, 0.8).unwrap();
    let after = dv + 2.0 * dvi;
    assert!((after.x - 0.8).abs() < 1e-15 && (after.y - 0.2).abs() < 1e-15);
    assert!(pair_velocity_change(dr, -dv, 0.8).is_none());
    // Head-on at 2 d, closing at 1 m/s: contact after d / (1 m/s).
    let t = pair_contact_time(DVec3::new(2.0 * D, 0.0, 0.0), DVec3::new(-1.0, 0.0, 0.0), D).unwrap();
    assert!((t - D).abs() < 1e-18);
    assert!(pair_contact_time(DVec3::new(2.0 * D, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0), D).is_none());
}

#[test]
fn cell_exits_take_the_root_of_the_right_direction() {
    // Just crossed `lo` going up: leaves through hi, or falls back through lo.
    let t = falling_exit_time(0.0, 1.0, G, 0.0, 1e-3);
    assert!((t - 2e-3 / (1.0 + (1.0f64 - 2.0 * G * 1e-3).sqrt())).abs() < 1e-15);
    let t = falling_exit_time(0.0, 0.01, G, 0.0, 1e-3);
    assert!((t - 0.02 / G).abs() < 1e-15, "back down through lo after 2 vz / g");
    assert_eq!(linear_exit_time(0.5, 0.0, 0.0, 1.0), f64::INFINITY);
}
