//! The event queue: the predicted events, each stamped with
//! the event counters its particles had when it was predicted. An event
//! whose particle has had another event since is stale and skipped when it
//! comes out (no search through the heap to remove it).
//!
//! Ties break by a fixed rule, so the order of events is a function of the
//! physics alone: earlier time first, then kind (plate search, pair, plate,
//! wall, cell, recheck: [`Kind::rank`]), then the lower particle id, then the
//! higher, then the side, then the counters. The key is a total order, so
//! the heap pops the same sequence whatever its internal layout.

use std::cmp::Ordering;

/// What happens at an event, in tie-break order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum Kind {
    /// Two spheres touch (i < j).
    Pair = 0,
    /// A sphere hits a plate (side 0 bottom, 1 top).
    Plate = 1,
    /// A sphere hits a static wall (side = 2 axis + (0 low, 1 high)).
    Wall = 2,
    /// A sphere leaves its cell (side = 2 axis + (0 down, 1 up)).
    Cell = 3,
    /// Nothing within the plate search's horizon: predict again.
    Recheck = 4,
    /// A sphere reaches a plate's band: run its deferred plate search.
    /// It changes no state but the queue, and comes first among events at
    /// one time, so the hit it pushes takes the place an immediate search
    /// would have given it.
    PlateSearch = 5,
}

impl Kind {
    /// Tie-break rank (the discriminants stay as snapshots store them).
    #[inline]
    fn rank(self) -> u8 {
        match self {
            Kind::PlateSearch => 0,
            k => k as u8 + 1,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Event {
    pub time_s: f64,
    pub kind: Kind,
    pub side: u8,
    pub i: u32,
    /// The partner of a pair event; `u32::MAX` otherwise.
    pub j: u32,
    /// Event counters of i and j when the event was predicted.
    pub count_i: u32,
    pub count_j: u32,
}

impl Event {
    fn key(&self) -> (u8, u32, u32, u8, u32, u32) {
        (self.kind.rank(), self.i, self.j, self.side, self.count_i, self.count_j)
    }
}

/// The "no event" key of an empty event list: later than every event.
const NONE: Event = Event { time_s: f64::INFINITY, kind: Kind::Recheck, side: 0, i: u32::MAX, j: u32::MAX, count_i: 0, count_j: 0 };

/// Whether `a` comes out before `b` (the total order above).
#[inline]
fn earlier(a: &Event, b: &Event) -> bool {
    match a.time_s.total_cmp(&b.time_s) {
        Ordering::Less => true,
        Ordering::Greater => false,
        Ordering::Equal => a.key() < b.key(),
    }
}

/// The pending events, in two levels (the "particle event lists" of
/// DynamO): each sphere keeps an unsorted list of the events whose lower
/// id it is, and a tournament tree over the spheres finds the list whose
/// earliest event is earliest. An event with a sphere's counter before its
/// last bump is stale, so [`Queue::clear`] drops a bumped sphere's whole
/// list at once instead of popping it event by event, and the tree has one
/// leaf per sphere however many events are pending. The pop order is that
/// of one heap over all events: the earliest by the total order.
#[derive(Debug, Clone)]
pub struct Queue {
    lists: Vec<Vec<Event>>,
    /// Earliest event of each list ([`NONE`] if empty), and its index.
    first: Vec<Event>,
    at: Vec<u32>,
    /// Tournament tree: node k (1 ≤ k < m) holds the sphere with the
    /// earliest first event below it; leaf of sphere p is node m + p.
    tree: Vec<u32>,
    m: usize,
    /// Spheres whose first event got later since the tree last saw them
    /// (their paths are recomputed before the next pop).
    dirty: Vec<u32>,
    is_dirty: Vec<bool>,
    len: usize,
}

impl Queue {
    /// An empty queue for spheres 0..n.
    pub fn new(n: usize) -> Self {
        let m = n.max(1).next_power_of_two();
        let mut tree = vec![0u32; 2 * m];
        for (p, leaf) in tree[m..].iter_mut().enumerate() {
            *leaf = p as u32;
        }
        let mut q = Queue {
            lists: vec![Vec::new(); n],
            first: vec![NONE; m],
            at: vec![0; m],
            tree,
            m,
            dirty: Vec::new(),
            is_dirty: vec![false; m],
            len: 0,
        };
        q.rebuild();
        q
    }

    fn rebuild(&mut self) {
        for k in (1..self.m).rev() {
            self.tree[k] = self.winner(k);
        }
        self.dirty.clear();
        self.is_dirty.iter_mut().for_each(|d| *d = false);
    }

    #[inline]
    fn winner(&self, k: usize) -> u32 {
        let (l, r) = (self.tree[2 * k], self.tree[2 * k + 1]);
        if earlier(&self.first[r as usize], &self.first[l as usize]) { r } else { l }
    }

    fn mark(&mut self, p: usize) {
        if !self.is_dirty[p] {
            self.is_dirty[p] = true;
            self.dirty.push(p as u32);
        }
    }

    /// Recomputes the paths of the dirty leaves. A clean leaf's pushes
    /// (which only make its first event earlier) climb at once in `push`;
    /// nodes they left wrong lie on a dirty path, redone here bottom-up.
    fn settle(&mut self) {
        while let Some(p) = self.dirty.pop() {
            self.is_dirty[p as usize] = false;
            let mut k = (self.m + p as usize) / 2;
            while k >= 1 {
                self.tree[k] = self.winner(k);
                k /= 2;
            }
        }
    }

    pub fn push(&mut self, e: Event) {
        let p = e.i as usize;
        let list = &mut self.lists[p];
        list.push(e);
        self.len += 1;
        if !earlier(&e, &self.first[p]) {
            return;
        }
        self.first[p] = e;
        self.at[p] = (list.len() - 1) as u32;
        if self.is_dirty[p] {
            return;
        }
        // Climb while p beats the node's winner.
        let mut k = (self.m + p) / 2;
        while k >= 1 {
            let w = self.tree[k] as usize;
            if w != p && !earlier(&e, &self.first[w]) {
                break;
            }
            self.tree[k] = p as u32;
            k /= 2;
        }
    }

    /// The earliest event if it is due by `until`.
    pub(crate) fn pop_until(&mut self, until: f64) -> Option<Event> {
        self.settle();
        // The root (node 1; with one sphere, its leaf).
        let p = self.tree[1] as usize;
        if !(self.first[p].time_s <= until) {
            return None;
        }
        let e = self.lists[p].swap_remove(self.at[p] as usize);
        self.len -= 1;
        self.rescan(p);
        Some(e)
    }

    /// The first event of list `p` found again (after a removal).
    fn rescan(&mut self, p: usize) {
        let (mut best, mut at) = (NONE, 0);
        for (k, e) in self.lists[p].iter().enumerate() {
            if earlier(e, &best) {
                (best, at) = (*e, k as u32);
            }
        }
        (self.first[p], self.at[p]) = (best, at);
        self.mark(p);
    }

    /// Drops sphere `p`'s list: call when `p`'s counter moves on, which
    /// makes every event in it stale (each names `p`).
    pub fn clear(&mut self, p: usize) {
        self.len -= self.lists[p].len();
        self.lists[p].clear();
        self.first[p] = NONE;
        self.mark(p);
    }

    pub fn len(&self) -> usize {
        self.len
    }

    /// Bytes held by the lists and the tree.
    pub fn bytes(&self) -> usize {
        let lists: usize = self.lists.iter().map(|l| l.capacity() * std::mem::size_of::<Event>() + 24).sum();
        lists + self.m * (std::mem::size_of::<Event>() + 4 + 1) + self.tree.len() * 4
    }

    /// The pending events, for a snapshot (the pop order depends only on
    /// the set, the key being a total order; each list is its events'
    /// lower id's, so the lists come back as they were).
    pub fn events(&self) -> Vec<Event> {
        self.lists.iter().flatten().copied().collect()
    }

    /// Replaces the pending events.
    pub fn replace(&mut self, events: Vec<Event>) {
        let n = self.lists.len();
        *self = Queue::new(n);
        for e in events {
            self.lists[e.i as usize].push(e);
            self.len += 1;
        }
        for p in 0..n {
            self.rescan(p);
        }
        self.rebuild();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(t: f64, kind: Kind, i: u32, j: u32) -> Event {
        Event { time_s: t, kind, side: 0, i, j, count_i: 0, count_j: 0 }
    }

    #[test]
    fn pops_by_time_then_kind_then_ids() {
        let mut q = Queue::new(10);
        for e in [ev(2.0, Kind::Pair, 0, 1), ev(1.0, Kind::Cell, 3, u32::MAX), ev(1.0, Kind::Pair, 5, 6), ev(1.0, Kind::Pair, 2, 9)] {
            q.push(e);
        }
        let order: Vec<(f64, u32)> = std::iter::from_fn(|| q.pop_until(10.0)).map(|e| (e.time_s, e.i)).collect();
        assert_eq!(order, vec![(1.0, 2), (1.0, 5), (1.0, 3), (2.0, 0)]);
        q.push(ev(3.0, Kind::Pair, 0, 1));
        assert!(q.pop_until(2.9).is_none());
    }

    /// Against a plain sorted list of the same events: random pushes
    /// (times from a coarse grid, so that ties occur), clears and pops,
    /// in any mix, pop the same sequence.
    #[test]
    fn pops_what_one_sorted_list_of_all_events_would() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = |n: u64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed % n
        };
        let n = 37;
        let mut q = Queue::new(n);
        let mut all: Vec<Event> = Vec::new();
        let mut now = 0.0;
        for _ in 0..20_000 {
            match next(10) {
                0..=5 => {
                    let (i, j) = (next(n as u64) as u32, next(n as u64) as u32);
                    let kind = [Kind::Pair, Kind::Plate, Kind::Cell, Kind::PlateSearch][next(4) as usize];
                    let e = Event { time_s: now + next(50) as f64 * 0.25, kind, side: next(2) as u8, i: i.min(j), j: i.max(j), count_i: 0, count_j: 0 };
                    q.push(e);
                    all.push(e);
                }
                6 => {
                    let p = next(n as u64) as u32;
                    q.clear(p as usize);
                    all.retain(|e| e.i != p);
                }
                _ => {
                    let until = now + next(8) as f64 * 0.25;
                    let want = all.iter().enumerate().filter(|(_, e)| e.time_s <= until).min_by(|a, b| {
                        if earlier(a.1, b.1) { Ordering::Less } else if earlier(b.1, a.1) { Ordering::Greater } else { Ordering::Equal }
                    });
                    let got = q.pop_until(until);
                    match want {
                        Some((k, &e)) => {
                            assert_eq!(got, Some(e));
                            all.swap_remove(k);
                            now = e.time_s;
                        }
                        None => assert_eq!(got, None),
                    }
                }
            }
            assert_eq!(q.len(), all.len());
        }
    }
}
