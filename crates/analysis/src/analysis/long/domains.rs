//! The phase domains of one window, and how their number changes in time.
//!
//! A window's fine φ(x) is smoothed over 5 d and read against two
//! thresholds between its extremes (hysteresis): the profile turns liquid
//! where it rises above `lo·(hi/lo)^0.6` and gas where it falls below
//! `lo·(hi/lo)^0.4`, so that noise about one level cannot cut a domain in
//! two. The levels are geometric, not arithmetic, fractions of the contrast:
//! a gas of φ ≈ 0.02 next to a liquid of 0.18 and a thin wall liquid of
//! 0.11 are all told apart, where the arithmetic midpoint (≈ 0.1) cuts the
//! thin liquid into pieces. Domains shorter than [`MIN_DOMAIN_D`] are merged
//! into their neighbours. Each interface is then fitted with its own tanh
//! on the stretch between the midpoints of its two domains.

use super::iface::Iface;
use crate::math::fit::{TanhFit, fit_tanh, moving_average};

/// Shortest domain that counts, d: wall layering and a 5 d noise spike are
/// shorter, the thinnest liquid layers seen at end walls (~25 d) longer.
pub const MIN_DOMAIN_D: f64 = 10.0;
/// Windows per block of the running mode that dates a change of the interface count.
pub const COUNT_BLOCK_WINDOWS: usize = 10;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    Liquid,
    Gas,
}

impl Phase {
    pub fn other(self) -> Phase {
        match self {
            Phase::Liquid => Phase::Gas,
            Phase::Gas => Phase::Liquid,
        }
    }
    fn letter(self) -> char {
        match self {
            Phase::Liquid => 'L',
            Phase::Gas => 'G',
        }
    }
}

/// The domains of one window: `first` is the phase at the low-x wall, and
/// the phases alternate across the interfaces (sorted in x).
#[derive(Debug, Clone)]
pub(super) struct Layout {
    pub(super) first: Phase,
    pub(super) ifaces: Vec<Iface>,
}

impl Layout {
    pub(super) fn single(f: Iface) -> Layout {
        Layout { first: if f.low { Phase::Liquid } else { Phase::Gas }, ifaces: vec![f] }
    }
    pub(super) fn phase(&self, k: usize) -> Phase {
        if k.is_multiple_of(2) { self.first } else { self.first.other() }
    }
    /// Domain edges: 0, the interfaces (clamped into the cell), L.
    pub(super) fn edges(&self, length: f64) -> Vec<f64> {
        let mut e = vec![0.0];
        e.extend(self.ifaces.iter().map(|f| f.x0.clamp(0.0, length)));
        e.push(length);
        e
    }
}

/// "G-L" for one interface (either way round), "L-G-L", "G-L-G" and so on;
/// "homogeneous" without an interface.
pub fn geometry_name(n: usize, first: Phase) -> String {
    if n == 0 {
        return "homogeneous".into();
    }
    if n == 1 {
        return "G-L".into();
    }
    let mut p = first;
    let mut s = String::new();
    for k in 0..=n {
        if k > 0 {
            s.push('-');
            p = p.other();
        }
        s.push(p.letter());
    }
    s
}

/// Every interface of a fine profile (centres `c`, φ), by the hysteresis
/// rule of the module; no interface when max/min of the smoothed profile is
/// below `min_contrast`.
pub(super) fn detect(c: &[f64], phi: &[f64], d: f64, min_contrast: f64) -> Layout {
    let none = Layout { first: Phase::Gas, ifaces: Vec::new() };
    if c.len() < 5 || c.len() != phi.len() {
        return none;
    }
    let bin = (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64;
    let half = ((2.5 * d / bin).round() as usize).max(1);
    let mut s = Vec::new();
    moving_average(phi, half, &mut s);
    let hi = s.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let lo = s.iter().cloned().fold(f64::INFINITY, f64::min).max(1e-6 * hi);
    if !(hi > 0.0) || hi / lo < min_contrast {
        return none;
    }
    let level = |a: f64| lo * (hi / lo).powf(a);
    let (mid, up, down) = (level(0.5), level(0.6), level(0.4));
    let mut state = if s[0] >= mid { Phase::Liquid } else { Phase::Gas };
    let first = state;
    let mut last_cross = c[0];
    let mut cuts = Vec::new();
    for i in 1..s.len() {
        let (a, b) = (s[i - 1] - mid, s[i] - mid);
        if (a < 0.0) != (b < 0.0) {
            last_cross = c[i - 1] + a / (a - b) * (c[i] - c[i - 1]);
        }
        let flip = match state {
            Phase::Gas => s[i] > up,
            Phase::Liquid => s[i] < down,
        };
        if flip {
            cuts.push(last_cross);
            state = state.other();
        }
    }
    let length = c[c.len() - 1] + 0.5 * bin;
    let (first, cuts) = merge_short(first, cuts, length, MIN_DOMAIN_D * d);
    let ifaces = refine(c, phi, &s, first, &cuts, length, d);
    Layout { first, ifaces }
}

/// Removes domains shorter than `min_len`, shortest first: one at a wall
/// joins its neighbour, one inside joins both of its.
fn merge_short(mut first: Phase, mut cuts: Vec<f64>, length: f64, min_len: f64) -> (Phase, Vec<f64>) {
    loop {
        let mut e = vec![0.0];
        e.extend(&cuts);
        e.push(length);
        let Some((k, len)) = (0..e.len() - 1).map(|k| (k, e[k + 1] - e[k])).min_by(|a, b| a.1.total_cmp(&b.1)) else { break };
        if len >= min_len || cuts.is_empty() {
            break;
        }
        if k == 0 {
            cuts.remove(0);
            first = first.other();
        } else if k == e.len() - 2 {
            cuts.pop();
        } else {
            cuts.drain(k - 1..=k);
        }
    }
    (first, cuts)
}

/// A tanh fitted to each interface on the stretch between its domains'
/// midpoints; the threshold crossing stands where the fit fails or leaves the stretch.
fn refine(c: &[f64], phi: &[f64], smooth: &[f64], first: Phase, cuts: &[f64], length: f64, d: f64) -> Vec<Iface> {
    let mut e = vec![0.0];
    e.extend(cuts);
    e.push(length);
    (0..cuts.len())
        .map(|i| {
            let (a, b) = (0.5 * (e[i] + e[i + 1]), 0.5 * (e[i + 1] + e[i + 2]));
            let left = if i.is_multiple_of(2) { first } else { first.other() };
            let low = left == Phase::Liquid;
            let idx: Vec<usize> = (0..c.len()).filter(|&k| c[k] >= a && c[k] <= b).collect();
            let (xs, ys): (Vec<f64>, Vec<f64>) = idx.iter().map(|&k| (c[k], phi[k])).unzip();
            let sm = idx.iter().map(|&k| smooth[k]);
            let (hi, lo) = sm.fold((f64::NEG_INFINITY, f64::INFINITY), |(h, l), v| (h.max(v), l.min(v)));
            let guess = TanhFit { phi_liquid: hi, phi_gas: lo, center: cuts[i], width: 5.0 * d, liquid_at_low_x: low, rms_residual: f64::NAN };
            match fit_tanh(&xs, &ys, guess) {
                Some(f) if f.center > a && f.center < b => Iface { x0: f.center, w: f.width, low, fit: Some((f.phi_liquid, f.phi_gas)) },
                _ => Iface { x0: cuts[i], w: f64::NAN, low, fit: None },
            }
        })
        .collect()
}

/// A change of the number of interfaces: the running mode over blocks of
/// [`COUNT_BLOCK_WINDOWS`] windows moved from `from` to `to` at `t_s` (the
/// start of the first window of the first block with the new count) and
/// stayed for a second block. `excursion`: this change or the one that
/// undoes it belongs to an episode that went back to the count before it
/// within less time than that count had held (a gas gap opening at an end
/// wall and closing again, not a merger); excursions do not move the span.
/// `unfinished`: the last change, after which the run ended before the new
/// count had held as long as the one it replaced, so it cannot be told from
/// an excursion; it does not move the span either. Written only where
/// true, so that results from before the rule read back unchanged.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct CountChange {
    pub from: usize,
    pub t_s: f64,
    pub to: usize,
    pub excursion: bool,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub unfinished: bool,
}

fn mode(v: impl Iterator<Item = usize>) -> Option<usize> {
    let mut counts: Vec<usize> = Vec::new();
    for n in v {
        if counts.len() <= n {
            counts.resize(n + 1, 0);
        }
        counts[n] += 1;
    }
    // Ties go to the larger count: a flickering second interface is still there.
    (0..counts.len()).filter(|&n| counts[n] > 0).max_by_key(|&n| (counts[n], n))
}

/// The changes of the interface count in the series `(t, n)`, and the index
/// of the first window after the last one.
pub(super) fn count_changes(series: &[(f64, usize)]) -> (Vec<CountChange>, usize) {
    let b = COUNT_BLOCK_WINDOWS;
    let modes: Vec<usize> = series.chunks(b).filter_map(|ch| mode(ch.iter().map(|x| x.1))).collect();
    let mut changes = Vec::new();
    let mut blocks = Vec::new();
    let Some(&m0) = modes.first() else { return (changes, 0) };
    let mut cur = m0;
    for k in 1..modes.len() {
        if modes[k] != cur && modes.get(k + 1) == Some(&modes[k]) {
            changes.push(CountChange { from: cur, t_s: series[k * b].0, to: modes[k], excursion: false, unfinished: false });
            blocks.push(k);
            cur = modes[k];
        }
    }
    let start = span_start_block(&mut changes, &blocks, modes.len());
    (changes, start * b)
}

/// The block where the averaged span starts: that of the last change which
/// is not an excursion. An excursion is a change followed by its reverse
/// after fewer blocks than the count it interrupted had held since its own
/// start; both are marked and skipped, and the interrupted count goes on.
/// Without a time scale of its own, the rule keeps a merger (which does not
/// come back) and a long-lived new layout (which outlasts what it replaced).
/// The same test at the run's end: a last change (excursions aside) whose
/// count then held for fewer of the `n_blocks` blocks than the count before
/// it had held is unfinished (the run may have ended inside an excursion),
/// and the span stays with the count before it.
fn span_start_block(changes: &mut [CountChange], blocks: &[usize], n_blocks: usize) -> usize {
    let (mut span, mut before) = (0, 0);
    let mut last = None;
    let mut i = 0;
    while i < changes.len() {
        let a = blocks[i];
        let back = changes.get(i + 1).is_some_and(|n| n.to == changes[i].from && blocks[i + 1] - a < a - span);
        if back {
            changes[i].excursion = true;
            changes[i + 1].excursion = true;
            i += 2;
        } else {
            (before, span, last) = (span, a, Some(i));
            i += 1;
        }
    }
    if let Some(l) = last.filter(|_| n_blocks - span < span - before) {
        changes[l].unfinished = true;
        span = before;
    }
    span
}

/// The modal interface count of the windows and its modal first phase.
pub(super) fn modal_key(layouts: &[&Layout]) -> Option<(usize, Phase)> {
    let n = mode(layouts.iter().map(|l| l.ifaces.len()))?;
    let liquid_first = layouts.iter().filter(|l| l.ifaces.len() == n && l.first == Phase::Liquid).count();
    let all = layouts.iter().filter(|l| l.ifaces.len() == n).count();
    Some((n, if 2 * liquid_first >= all { Phase::Liquid } else { Phase::Gas }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_domains_merge_into_their_neighbours() {
        // Gas 0–30, liquid 30–35 (too short), gas 35–100, liquid 100–200.
        let (first, cuts) = merge_short(Phase::Gas, vec![30.0, 35.0, 100.0], 200.0, 10.0);
        assert_eq!((first, cuts), (Phase::Gas, vec![100.0]));
        // A 4 long wall layer joins its neighbour and flips the first phase.
        let (first, cuts) = merge_short(Phase::Liquid, vec![4.0, 150.0], 200.0, 10.0);
        assert_eq!((first, cuts), (Phase::Gas, vec![150.0]));
    }

    #[test]
    fn a_count_change_needs_two_blocks_and_flicker_is_not_one() {
        let b = COUNT_BLOCK_WINDOWS;
        let mut s: Vec<(f64, usize)> = (0..6 * b).map(|k| (k as f64, if k < 3 * b { 2 } else { 1 })).collect();
        let (ch, start) = count_changes(&s);
        assert_eq!(ch.len(), 1);
        assert!(ch[0].from == 2 && ch[0].to == 1 && ch[0].t_s == (3 * b) as f64 && start == 3 * b);
        // One odd block does not count.
        for v in s.iter_mut().skip(b).take(b) {
            v.1 = 3;
        }
        let (ch, _) = count_changes(&s);
        assert_eq!(ch.iter().map(|c| (c.from, c.to)).collect::<Vec<_>>(), vec![(2, 1)]);
    }

    fn blocks_of(counts: &[(usize, usize)]) -> Vec<(f64, usize)> {
        let b = COUNT_BLOCK_WINDOWS;
        counts.iter().flat_map(|&(n, len)| std::iter::repeat_n(n, len * b)).enumerate().map(|(k, n)| (k as f64, n)).collect()
    }

    #[test]
    fn an_excursion_that_comes_back_is_listed_but_keeps_the_span() {
        let b = COUNT_BLOCK_WINDOWS;
        // One interface for 8 blocks, three for 2, one for 5, three for 2, one for 3.
        let (ch, start) = count_changes(&blocks_of(&[(1, 8), (3, 2), (1, 5), (3, 2), (1, 3)]));
        assert_eq!(ch.iter().map(|c| (c.from, c.to, c.excursion)).collect::<Vec<_>>(), vec![(1, 3, true), (3, 1, true), (1, 3, true), (3, 1, true)]);
        assert_eq!(start, 0);
        // A new layout that outlasts the one it interrupted is a change of state:
        // two slabs for 2 blocks, one for 5, two again for 6, then one for 7.
        let (ch, start) = count_changes(&blocks_of(&[(2, 2), (1, 5), (2, 6), (1, 7)]));
        assert!(ch.iter().all(|c| !c.excursion && !c.unfinished), "{ch:?}");
        assert_eq!(start, 13 * b);
        // An excursion longer than what it interrupted is not one.
        let (ch, start) = count_changes(&blocks_of(&[(1, 2), (3, 4), (1, 4)]));
        assert!(ch.iter().all(|c| !c.excursion && !c.unfinished), "{ch:?}");
        assert_eq!(start, 6 * b);
    }

    #[test]
    fn a_last_change_the_run_ends_inside_does_not_move_the_span() {
        let b = COUNT_BLOCK_WINDOWS;
        // Two slabs merge after 1 block; one holds for 18, then splits into
        // three for the last 2 blocks (the run ended before it could outlast).
        let (ch, start) = count_changes(&blocks_of(&[(2, 1), (1, 18), (3, 2)]));
        assert_eq!(ch.iter().map(|c| (c.from, c.to, c.excursion, c.unfinished)).collect::<Vec<_>>(), vec![(2, 1, false, false), (1, 3, false, true)]);
        assert_eq!(start, b);
        // Held as long as the count before it: a change of state.
        let (ch, start) = count_changes(&blocks_of(&[(2, 1), (1, 4), (3, 4)]));
        assert!(ch.iter().all(|c| !c.unfinished), "{ch:?}");
        assert_eq!(start, 5 * b);
        // The first change of a run is judged the same way.
        let (ch, start) = count_changes(&blocks_of(&[(2, 6), (1, 3)]));
        assert!(ch[0].unfinished, "{ch:?}");
        assert_eq!(start, 0);
    }

    #[test]
    fn geometry_names_read_along_x() {
        assert_eq!(geometry_name(2, Phase::Liquid), "L-G-L");
        assert_eq!(geometry_name(2, Phase::Gas), "G-L-G");
        assert_eq!(geometry_name(4, Phase::Liquid), "L-G-L-G-L");
    }
}
