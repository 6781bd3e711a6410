//! The event queue: a binary heap of predicted events, each stamped with
//! the event counters its particles had when it was predicted. An event
//! whose particle has had another event since is stale and skipped when it
//! comes out (no search through the heap to remove it).
//!
//! Ties break by a fixed rule, so the order of events is a function of the
//! physics alone: earlier time first, then kind (pair, plate, wall, cell,
//! recheck, in the order of [`Kind`]), then the lower particle id, then the
//! higher, then the side, then the counters. The key is a total order, so
//! the heap pops the same sequence whatever its internal layout.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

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
        (self.kind as u8, self.i, self.j, self.side, self.count_i, self.count_j)
    }
}

impl Eq for Event {}

impl Ord for Event {
    /// Reversed, so that `BinaryHeap` (a max-heap) pops the earliest.
    fn cmp(&self, other: &Self) -> Ordering {
        other.time_s.total_cmp(&self.time_s).then_with(|| other.key().cmp(&self.key()))
    }
}

impl PartialOrd for Event {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The heap of pending events.
#[derive(Debug, Default, Clone)]
pub struct Queue {
    heap: BinaryHeap<Event>,
}

impl Queue {
    pub fn push(&mut self, e: Event) {
        self.heap.push(e);
    }
    /// The earliest event if it is due by `until`.
    pub fn pop_until(&mut self, until: f64) -> Option<Event> {
        if self.heap.peek()?.time_s <= until { self.heap.pop() } else { None }
    }
    /// Drops every event `valid` rejects (the stale ones). Which events
    /// remain, and so the order they pop in, is unchanged.
    pub fn retain(&mut self, valid: impl FnMut(&Event) -> bool) {
        self.heap.retain(valid);
    }
    pub fn len(&self) -> usize {
        self.heap.len()
    }
    pub fn capacity(&self) -> usize {
        self.heap.capacity()
    }
    /// The pending events (in the heap's layout, for a snapshot: the pop
    /// order depends only on the set, the key being a total order).
    pub fn events(&self) -> Vec<Event> {
        self.heap.iter().copied().collect()
    }
    /// Replaces the pending events.
    pub fn replace(&mut self, events: Vec<Event>) {
        self.heap = BinaryHeap::from(events);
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
        let mut q = Queue::default();
        for e in [ev(2.0, Kind::Pair, 0, 1), ev(1.0, Kind::Cell, 3, u32::MAX), ev(1.0, Kind::Pair, 5, 6), ev(1.0, Kind::Pair, 2, 9)] {
            q.push(e);
        }
        let order: Vec<(f64, u32)> = std::iter::from_fn(|| q.pop_until(10.0)).map(|e| (e.time_s, e.i)).collect();
        assert_eq!(order, vec![(1.0, 2), (1.0, 5), (1.0, 3), (2.0, 0)]);
        q.push(ev(3.0, Kind::Pair, 0, 1));
        assert!(q.pop_until(2.9).is_none());
    }
}
