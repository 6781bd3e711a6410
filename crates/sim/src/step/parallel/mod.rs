//! Fixed-size particle chunks, run sequentially or on a thread `Team`. The chunk
//! size does not depend on the thread count, and partial results are reduced
//! in chunk order, so results are bit-identical for any number of threads.
//! The team itself, its dispatch and its work stealing, is in `team.rs`.

mod governor;
mod team;
mod wait;

pub use governor::{TeamStats, WidthStats};
pub use team::Team;

use std::ops::Range;

/// Particles per chunk.
pub const CHUNK: usize = 512;
// Neighbour-list entries store their owner's index within the chunk as u16.
const _: () = assert!(CHUNK <= 1 << 16);

/// Below this many chunks a step is too short (tens of µs) for a parallel
/// dispatch to pay off: waking the workers costs more than it saves, so
/// small cells run sequentially whatever `threads` says (use ensembles or
/// `sweep run --jobs` for them).
pub const MIN_PARALLEL_CHUNKS: usize = 8;

pub fn n_chunks(n: usize) -> usize {
    n.div_ceil(CHUNK)
}

pub fn chunk_range(c: usize, n: usize) -> Range<usize> {
    c * CHUNK..((c + 1) * CHUNK).min(n)
}

/// Calls `f` on every chunk range and stores the results in chunk order in
/// `out` (whose allocation is reused).
pub fn for_chunks<T, F>(team: Option<&Team>, n: usize, out: &mut Vec<T>, f: F)
where
    T: Send + Default,
    F: Fn(Range<usize>) -> T + Sync + Send,
{
    let team = team.filter(|_| n_chunks(n) >= MIN_PARALLEL_CHUNKS);
    for_indices(team, n_chunks(n), out, |c| f(chunk_range(c, n)))
}

/// Calls `f(k)` for every k < count, on the team if there is one, and
/// stores the results in order in `out` (whose allocation is reused).
pub fn for_indices<T, F>(team: Option<&Team>, count: usize, out: &mut Vec<T>, f: F)
where
    T: Send + Default,
    F: Fn(usize) -> T + Sync + Send,
{
    match team {
        Some(team) => {
            out.resize_with(count, T::default);
            let dst = SharedMut::new(&mut out[..]);
            // SAFETY: every index is handed out once.
            team.run(count, &|k| unsafe { dst.range(k..k + 1)[0] = f(k) });
        }
        None => {
            out.clear();
            out.extend((0..count).map(f));
        }
    }
}

/// Two passes over the chunks, each with one reusable scratch value per
/// chunk: `first(range, &mut s1[c])`, then `second(range, &mut s2[c],
/// s1_of)` with its result stored in chunk order in `out`, where `s1_of(e)`
/// reads the first pass's scratch of chunk e. `second` of chunk c may read
/// only chunks in `needs[c] as usize..=c`, and `first` of chunk c may read
/// what `second` of a chunk c' writes only if c is in needs[c']..=c'.
///
/// On a team this is one phase (`Team::run_two_stage`). In sequence the
/// passes interleave, chunk by chunk (first(c), second(c), first(c + 1),
/// ...), which the contract allows and which keeps each chunk in cache.
#[allow(clippy::too_many_arguments)]
pub fn for_chunks_two_stage<S1, S2, T, F1, F2>(
    team: Option<&Team>,
    n: usize,
    needs: &[u32],
    done: &mut Vec<std::sync::atomic::AtomicU64>,
    s1: &mut Vec<S1>,
    s2: &mut Vec<S2>,
    out: &mut Vec<T>,
    first: F1,
    second: F2,
) where
    S1: Send + Sync + Default,
    S2: Send + Default,
    T: Send + Default,
    F1: Fn(Range<usize>, &mut S1) + Sync + Send,
    F2: for<'s> Fn(Range<usize>, &mut S2, &'s dyn Fn(usize) -> &'s S1) -> T + Sync + Send,
{
    let chunks = n_chunks(n);
    assert_eq!(needs.len(), chunks);
    if s1.len() < chunks {
        s1.resize_with(chunks, S1::default);
    }
    if s2.len() < chunks {
        s2.resize_with(chunks, S2::default);
    }
    match team {
        Some(team) if chunks >= MIN_PARALLEL_CHUNKS => {
            if done.len() < chunks {
                done.resize_with(chunks, Default::default);
            }
            out.resize_with(chunks, T::default);
            let (dst, a, b) = (SharedMut::new(&mut out[..chunks]), SharedMut::new(&mut s1[..chunks]), SharedMut::new(&mut s2[..chunks]));
            // Each chunk's first and second stage run once, so the `&mut`
            // ranges below are disjoint; a second stage reads only the
            // first-stage scratch of its needs (checked), whose first stages
            // have finished, and which nothing writes any more in this phase.
            team.run_two_stage(
                chunks,
                // SAFETY: chunk c's first stage runs once, alone on s1[c].
                &|c| first(chunk_range(c, n), unsafe { &mut a.range(c..c + 1)[0] }),
                &|c| {
                    let s1_of = |e: usize| -> &S1 {
                        assert!(needs[c] as usize <= e && e <= c, "chunk {c} read the first stage of chunk {e}, which it does not wait for");
                        // SAFETY: e is one of c's needs (asserted), whose
                        // first stage has returned, and nothing writes s1[e]
                        // again in this phase.
                        unsafe { &a.range_ref(e..e + 1)[0] }
                    };
                    // SAFETY: chunk c's second stage runs once, alone on s2[c].
                    let result = second(chunk_range(c, n), unsafe { &mut b.range(c..c + 1)[0] }, &s1_of);
                    // SAFETY: only chunk c's second stage writes out[c].
                    unsafe { dst.range(c..c + 1)[0] = result };
                },
                &|c| needs[c] as usize..c + 1,
                done,
            );
        }
        _ => {
            out.clear();
            for c in 0..chunks {
                first(chunk_range(c, n), &mut s1[c]);
                let s1_done = &s1[..=c];
                out.push(second(chunk_range(c, n), &mut s2[c], &|e| &s1_done[e]));
            }
        }
    }
}

/// A mutable slice that chunk kernels write through, each into its own
/// disjoint range.
pub struct SharedMut<T = f64> {
    ptr: *mut T,
    len: usize,
}

impl<T> Clone for SharedMut<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for SharedMut<T> {}

// SAFETY: `range` hands out disjoint sub-slices only (see its contract), so
// sharing the pointer between the threads of `for_chunks` is sound.
unsafe impl<T: Send> Send for SharedMut<T> {}
// SAFETY: as for Send: threads reach the elements only through disjoint
// ranges, each `&mut` on one thread at a time.
unsafe impl<T: Send> Sync for SharedMut<T> {}

impl<T> SharedMut<T> {
    pub fn new(s: &mut [T]) -> Self {
        SharedMut { ptr: s.as_mut_ptr(), len: s.len() }
    }
    /// # Safety
    /// Callers must use disjoint ranges concurrently (one chunk per call of
    /// `for_chunks`) and must not outlive the slice given to `new`.
    #[allow(clippy::mut_from_ref)]
    #[inline]
    pub unsafe fn range(&self, r: Range<usize>) -> &mut [T] {
        assert!(r.start <= r.end && r.end <= self.len);
        // SAFETY: the range is inside the slice given to `new` (asserted),
        // which outlives self, and no other reference to it is live (the
        // caller's contract).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(r.start), r.end - r.start) }
    }
    /// # Safety
    /// As `range`: nothing may write the range while the slice is in use.
    #[inline]
    pub unsafe fn range_ref(&self, r: Range<usize>) -> &[T] {
        assert!(r.start <= r.end && r.end <= self.len);
        // SAFETY: in bounds (asserted), and nothing writes the range while
        // the slice is in use (the caller's contract).
        unsafe { std::slice::from_raw_parts(self.ptr.add(r.start), r.end - r.start) }
    }
}

/// `a[k] = old a[order[k]]` for every k, chunk by chunk in parallel,
/// through `scratch`, which must be as long as `a` and is swapped with it
/// (so no allocation happens here).
pub fn permute<T, A>(team: Option<&Team>, a: &mut A, order: &[u32], scratch: &mut A, unit: &mut Vec<()>)
where
    T: Copy + Send + Sync,
    A: std::ops::DerefMut<Target = [T]>,
{
    let n = a.len();
    assert_eq!(order.len(), n);
    assert_eq!(scratch.len(), n, "the scratch array is as long as the permuted one");
    let out = SharedMut::new(&mut scratch[..]);
    let src = &a[..];
    for_chunks(team, n, unit, |r| {
        // SAFETY: for_chunks hands each call a disjoint range.
        let dst = unsafe { out.range(r.clone()) };
        for (d, &o) in dst.iter_mut().zip(&order[r]) {
            *d = src[o as usize];
        }
    });
    std::mem::swap(a, scratch);
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Chunk c's second stage needs the first stages of chunks
    /// needs[c]..=c: here each reaches back up to 5 chunks, across the
    /// blocks' boundaries.
    pub(crate) fn two_stage_needs(n: usize) -> Vec<u32> {
        (0..n).map(|c| c.saturating_sub(c % 6) as u32).collect()
    }

    #[test]
    fn in_sequence_the_two_stages_interleave_chunk_by_chunk() {
        let n = 5 * CHUNK + 7;
        let chunks = n_chunks(n);
        let needs = two_stage_needs(chunks);
        let order = std::sync::Mutex::new(Vec::new());
        let (mut done, mut s1, mut s2, mut out) = (Vec::new(), Vec::<u32>::new(), Vec::<()>::new(), Vec::<usize>::new());
        for_chunks_two_stage(
            None,
            n,
            &needs,
            &mut done,
            &mut s1,
            &mut s2,
            &mut out,
            |r, a| {
                *a = r.start as u32;
                order.lock().unwrap().push(('a', r.start / CHUNK));
            },
            |r, _, first_of| {
                let c = r.start / CHUNK;
                order.lock().unwrap().push(('b', c));
                (needs[c] as usize..=c).map(|e| *first_of(e) as usize).sum()
            },
        );
        let expected: Vec<(char, usize)> = (0..chunks).flat_map(|c| [('a', c), ('b', c)]).collect();
        assert_eq!(*order.lock().unwrap(), expected);
        let sums: Vec<usize> = (0..chunks).map(|c| (needs[c] as usize..=c).map(|e| e * CHUNK).sum()).collect();
        assert_eq!(out, sums, "each second stage read the first stages it needs");
    }
}
