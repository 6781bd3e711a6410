//! `DIR/summary.json` of `granlog reproduce`: the protocol's headline
//! numbers as a typed [`Summary`], built from the analyzers' typed results
//! in DIR/collect and from the manifest (never typed in), and the claims
//! table of REPRODUCTION.md rendered from it. Pressures in Pa, densities as
//! volume fractions, `_err` one standard error; a value the runs cannot give
//! yet is null, with the reason in `missing`.

use crate::collect::Collected;
use crate::manifest::Sweep;
use granlog_analysis::stats;

/// The parameters of a curve that the series are made along.
#[derive(Debug, Clone, Copy)]
struct Sig {
    amplitude_d: f64,
    restitution: f64,
    contact_time_s: f64,
    length_d: f64,
    width_d: f64,
    /// The event engine (hard spheres): its contact time is 0.
    event: bool,
}

fn sig(c: &Collected, task: usize) -> Option<Sig> {
    let s = c.settings.get(task)?.as_ref()?;
    let event = s.event;
    Some(Sig {
        amplitude_d: s.amplitude_d,
        restitution: s.restitution,
        contact_time_s: if event { 0.0 } else { s.contact_time_s? },
        length_d: s.size_d[0],
        width_d: s.size_d[1],
        event,
    })
}

/// How a long run was started and averaged (from its config and group).
#[derive(Debug, Clone)]
struct Start {
    seed: u64,
    placement: String,
    /// The slab start's liquid density.
    slab_phi_liquid: f64,
    duration_s: f64,
    /// The analysis skip of the run's group: the relaxation.
    skip_s: Option<f64>,
}

fn start(sweep: &Sweep, c: &Collected, task: usize) -> Option<Start> {
    let t = &sweep.manifest.tasks[task];
    let s = c.settings.get(task)?.as_ref()?;
    Some(Start {
        seed: t.seed,
        placement: s.placement.clone(),
        slab_phi_liquid: s.slab_phi_liquid,
        duration_s: s.duration_s,
        skip_s: sweep.manifest.group(&t.group).and_then(|g| g.skip_s),
    })
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-30)
}

impl Sig {
    /// The reference drive: ε 0.8 and A 2.1 d (the paper's), at the
    /// protocol's contact time `contact_time_s`. P_EA, P* and the lever
    /// rule's binodals of the summary are read there.
    fn is_reference_drive(&self, contact_time_s: f64) -> bool {
        close(self.restitution, 0.8) && close(self.amplitude_d, 2.1) && close(self.contact_time_s, contact_time_s)
    }
}

/// One size-series point: (cell length [d], P [Pa], P error [Pa]).
pub(super) type SizePoint = (f64, f64, f64);

/// The size series grouped by mean density (to 3 decimals, the runs' φ̄
/// differ in the last digits), each group sorted by cell length.
pub(super) fn sizes_by_phi(sizes: &[SizeRow]) -> Vec<(f64, Vec<SizePoint>)> {
    let mut groups: Vec<(f64, Vec<SizePoint>)> = Vec::new();
    for r in sizes {
        let (Some(phi), Some(l), Some(p)) = (r.phi_mean, r.length_d, r.p_pa) else { continue };
        let phi = (phi * 1000.0).round() / 1000.0;
        let point = (l, p, r.p_err_pa.unwrap_or(0.0));
        match groups.iter_mut().find(|g| g.0 == phi) {
            Some(g) => g.1.push(point),
            None => groups.push((phi, vec![point])),
        }
    }
    groups.sort_by(|a, b| a.0.total_cmp(&b.0));
    for g in &mut groups {
        g.1.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    groups
}

/// Inverse-variance mean of (value, error) pairs: (mean, error).
fn weighted(xs: &[(f64, f64)]) -> Option<(f64, f64)> {
    stats::inverse_variance_mean(xs).map(|m| (m.value, m.err))
}

/// Weighted straight line y = a + b x through (x, y, σ) points: (a, σ_a,
/// b, σ_b, χ²/dof), errors scaled by χ²/dof when it exceeds 1 (the shared
/// fit of `granlog_analysis::stats`).
fn line(pts: &[(f64, f64, f64)]) -> Option<(f64, f64, f64, f64, f64)> {
    let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let s: Vec<f64> = pts.iter().map(|p| p.2).collect();
    let w = stats::weighted_line_fit(&x, &y, &s)?;
    Some((w.fit.intercept, w.fit.intercept_err, w.fit.slope, w.fit.slope_err, w.chi2_per_dof))
}

mod build;
mod claims;
mod from_collect;
mod paper;
mod rows;
pub(crate) mod inputs;
mod types;
mod verdicts;
pub use build::build;
pub use claims::claims_markdown;
pub use from_collect::read_collected;
pub(crate) use from_collect::read_rows;
pub(crate) use rows::{reference_runs, reference_runs_every_tc};
pub use types::*;

impl Summary {
    /// summary.json: the summary with sorted keys, as scripts diff it.
    pub fn to_json(&self) -> String {
        granlog_analysis::analysis::json::to_string_pretty_sorted(self).unwrap_or_default() + "\n"
    }
}

#[cfg(test)]
mod tests {
    use super::{Sig, Summary};

    /// summary.json → Summary → the same bytes, for the committed reproductions.
    #[test]
    fn committed_summaries_round_trip_through_the_struct() {
        for p in ["standard", "quick"] {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../reproduction").join(p).join("summary.json");
            let text = std::fs::read_to_string(&path).unwrap();
            let s: Summary = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let again = s.to_json();
            let first = again.lines().zip(text.lines()).position(|(a, b)| a != b);
            assert!(again == text, "{} does not round-trip: line {first:?}: {:?}", path.display(), first.map(|i| (again.lines().nth(i), text.lines().nth(i))));
        }
    }

    #[test]
    fn a_slab_start_is_near_within_a_fifth_of_the_liquid_binodal() {
        use super::build::start_kind;
        assert_eq!(start_kind("random", 0.2, None).as_deref(), Some("random"));
        assert_eq!(start_kind("slab", 0.2, Some(0.1995)).as_deref(), Some("slab-near"));
        assert_eq!(start_kind("slab", 0.28, Some(0.1995)).as_deref(), Some("slab-off"));
        assert_eq!(start_kind("slab", 0.2, None), None);
        assert_eq!(start_kind("log", 0.2, Some(0.2)), None);
    }

    #[test]
    fn the_reference_drive_is_eps_0p8_at_2p1_d_and_the_protocols_contact_time() {
        let s = Sig { amplitude_d: 2.1, restitution: 0.8, contact_time_s: 1e-4, length_d: 460.0, width_d: 10.0, event: false };
        assert!(s.is_reference_drive(1e-4));
        assert!(!s.is_reference_drive(3.5e-5));
        assert!(!Sig { restitution: 0.65, ..s }.is_reference_drive(1e-4));
        assert!(!Sig { amplitude_d: 1.8, ..s }.is_reference_drive(1e-4));
    }
}
