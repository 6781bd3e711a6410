//! Verlet neighbour lists with a skin, built from a cell list and rebuilt
//! when some particle has moved more than half the skin since the last build.
//!
//! Particles are stored in cell order, re-sorted at every build, so a cell's
//! particles are one range of slots and a particle's neighbours sit close
//! in memory. Lists are half: each pair appears once, in the row of its
//! lower slot, found from the particle's own cell and the neighbouring cells
//! that come after it (a half stencil). The force pass sorts each particle's
//! contacts by partner id before summing them, so a particle's force depends
//! neither on when the list was built nor on the storage order.

use super::geometry::Geometry;
use super::parallel::{CHUNK, chunk_range, n_chunks};
use crate::state::Column;

/// Neighbour rows of one chunk of particles, as one flat list of entries
/// (the force pass tests all entries of a chunk in one loop).
#[derive(Debug, Default, Clone)]
pub struct ChunkRows {
    /// The neighbour's slot, for every entry.
    pub idx: Vec<u32>,
    /// Index within the chunk of the particle whose row holds each entry;
    /// entries come row by row, in slot order.
    pub owner: Vec<u16>,
    /// The last chunk holding a partner of these rows (at least this chunk).
    pub reach: u32,
}

#[derive(Debug)]
pub struct NeighbourList {
    pub chunks: Vec<ChunkRows>,
    /// Per chunk c: the first chunk whose rows reach into c (c itself when
    /// none before it does). Only chunks from there on can hold pairs
    /// whose other side lies in c.
    pub first_source: Vec<u32>,
    /// List radius d + skin, m.
    pub list_radius_m: f64,
    pub skin_m: f64,
    /// Positions at the last build.
    pub ref_x: Column,
    pub ref_y: Column,
    pub ref_z: Column,
    grid: CellGrid,
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_fill: Vec<u32>,
    /// Per part of a parallel `bin`: its particles, its first slot and
    /// whether its slots were already in cell order.
    part_counts: Vec<u32>,
    part_offsets: Vec<u32>,
    part_sorted: Vec<bool>,
    in_order: bool,
    pub built: bool,
}

#[derive(Debug, Clone)]
struct CellGrid {
    origin: [f64; 3],
    inv_cell: [f64; 3],
    dims: [usize; 3],
    /// Per axis and cell coordinate: the neighbouring coordinates (up to 3,
    /// without duplicates) and how many there are. Precomputed once.
    around: [Vec<([u32; 3], u8)>; 3],
    /// Per z coordinate: the neighbouring z coordinates as runs of
    /// consecutive cells (a cell row along z is one range of slots), all of
    /// them and only those above it.
    z_runs_all: Vec<ZRuns>,
    z_runs_above: Vec<ZRuns>,
}

/// Up to two runs (first, last) of consecutive z cells.
#[derive(Debug, Clone, Copy, Default)]
struct ZRuns {
    runs: [(u32, u32); 2],
    count: u8,
}

impl ZRuns {
    fn from_cells(mut cells: Vec<u32>) -> Self {
        cells.sort_unstable();
        let mut r = ZRuns::default();
        for c in cells {
            let k = r.count as usize;
            if k > 0 && r.runs[k - 1].1 + 1 == c {
                r.runs[k - 1].1 = c;
            } else {
                r.runs[k] = (c, c);
                r.count += 1;
            }
        }
        r
    }
    fn runs(&self) -> &[(u32, u32)] {
        &self.runs[..self.count as usize]
    }
}

impl CellGrid {
    /// Cells of at least the list radius. Non-periodic axes cover the extent
    /// particles can reach (plates move by ±A).
    fn new(geom: &Geometry, list_radius: f64, z_extra: f64, d: f64) -> Self {
        let mut origin = [0.0; 3];
        let mut dims = [1usize; 3];
        let mut inv_cell = [0.0; 3];
        for a in 0..3 {
            let (lo, hi) = if geom.periodic[a] {
                (0.0, geom.box_m[a])
            } else if a == 2 && geom.plates {
                (-z_extra - d, geom.box_m[a] + z_extra + d)
            } else {
                (-d, geom.box_m[a] + d)
            };
            let ext = hi - lo;
            let n = ((ext / list_radius).floor() as usize).max(1);
            origin[a] = lo;
            dims[a] = n;
            inv_cell[a] = n as f64 / ext;
        }
        let mut grid =
            CellGrid { origin, inv_cell, dims, around: [Vec::new(), Vec::new(), Vec::new()], z_runs_all: Vec::new(), z_runs_above: Vec::new() };
        for a in 0..3 {
            let table = (0..dims[a])
                .map(|c| {
                    let mut out = [0usize; 3];
                    let k = grid.around_slow(a, c, geom.periodic[a], &mut out);
                    ([out[0] as u32, out[1] as u32, out[2] as u32], k as u8)
                })
                .collect();
            grid.around[a] = table;
        }
        for (cz, (near, k)) in grid.around[2].iter().enumerate() {
            let near = &near[..*k as usize];
            grid.z_runs_all.push(ZRuns::from_cells(near.to_vec()));
            grid.z_runs_above.push(ZRuns::from_cells(near.iter().copied().filter(|&c| c as usize > cz).collect()));
        }
        grid
    }

    /// Cell coordinate; out-of-range (and NaN) coordinates go to the end cells.
    #[inline]
    fn coord(&self, a: usize, x: f64) -> usize {
        super::bins::bin_index((x - self.origin[a]) * self.inv_cell[a], self.dims[a] - 1)
    }

    #[inline]
    fn flat(&self, c: [usize; 3]) -> usize {
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }

    /// Neighbouring cell coordinates along one axis, without duplicates.
    fn around_slow(&self, a: usize, c: usize, periodic: bool, out: &mut [usize; 3]) -> usize {
        let n = self.dims[a];
        if periodic && n < 3 {
            for (i, o) in out.iter_mut().enumerate().take(n) {
                *o = i;
            }
            return n;
        }
        let mut k = 0;
        for o in [-1isize, 0, 1] {
            let i = c as isize + o;
            let i = if periodic {
                i.rem_euclid(n as isize)
            } else if i < 0 || i >= n as isize {
                continue;
            } else {
                i
            };
            out[k] = i as usize;
            k += 1;
        }
        k
    }
}

impl NeighbourList {
    pub fn new(geom: &Geometry, n: usize, d: f64, skin: f64, plate_amplitude: f64) -> Self {
        let list_radius = d + skin;
        let grid = CellGrid::new(geom, list_radius, plate_amplitude, d);
        let n_cells = grid.dims.iter().product::<usize>();
        NeighbourList {
            chunks: vec![ChunkRows::default(); n_chunks(n)],
            first_source: vec![0; n_chunks(n)],
            list_radius_m: list_radius,
            skin_m: skin,
            ref_x: Column::zeros(n, Column::REFERENCE_SLOTS[0]),
            ref_y: Column::zeros(n, Column::REFERENCE_SLOTS[1]),
            ref_z: Column::zeros(n, Column::REFERENCE_SLOTS[2]),
            grid,
            cell_of: vec![0; n],
            cell_start: vec![0; n_cells + 1],
            cell_items: vec![0; n],
            cell_fill: Vec::with_capacity(n_cells),
            part_counts: Vec::new(),
            part_offsets: Vec::new(),
            part_sorted: Vec::new(),
            in_order: false,
            built: false,
        }
    }

    /// Counting sort of the particles into cells; afterwards `cell_order()`
    /// lists the slots cell by cell. With a team, the cells are split into
    /// one contiguous range per thread: each part counts, sums and scatters
    /// its own cells (scanning every particle's cell), so nothing but the
    /// parts' offsets is serial. Within a cell the slots keep their order,
    /// so the result does not depend on the number of parts.
    pub fn bin(&mut self, team: Option<&super::parallel::Team>, unit: &mut Vec<()>, x: &[f64], y: &[f64], z: &[f64]) {
        use super::parallel::{SharedMut, for_chunks, for_indices};
        let n = x.len();
        assert!(y.len() == n && z.len() == n && self.cell_of.len() == n);
        let grid = &self.grid;
        let cells = SharedMut::new(&mut self.cell_of);
        for_chunks(team, n, unit, |r| {
            // SAFETY: for_chunks hands each call a disjoint range.
            let out = unsafe { cells.range(r.clone()) };
            for (c, i) in out.iter_mut().zip(r) {
                *c = grid.flat([grid.coord(0, x[i]), grid.coord(1, y[i]), grid.coord(2, z[i])]) as u32;
            }
        });
        // As many parts as threads will run them: each part scans every
        // particle, so parts beyond the running threads (a team of 4 that
        // the governor runs on 2, or on the caller alone) add whole scans.
        let parts = team.filter(|_| n_chunks(n) >= super::parallel::MIN_PARALLEL_CHUNKS).map_or(1, |t| t.width());
        let team = team.filter(|_| parts > 1);
        let n_cells = self.cell_start.len() - 1;
        let part_cells = |p: usize| p * n_cells / parts..(p + 1) * n_cells / parts;
        self.cell_fill.resize(n_cells, 0);
        let cell_of = &self.cell_of[..];
        // cell_start[c + 1], for the cells c of part p: how many particles
        // the part's cells up to c hold.
        let (start, fill) = (SharedMut::new(&mut self.cell_start[1..]), SharedMut::new(&mut self.cell_fill[..]));
        for_indices(team, parts, &mut self.part_counts, |p| {
            let cells = part_cells(p);
            // SAFETY: the parts' cell ranges are disjoint.
            let counts = unsafe { start.range(cells.clone()) };
            counts.fill(0);
            for &c in cell_of {
                if cells.contains(&(c as usize)) {
                    counts[c as usize - cells.start] += 1;
                }
            }
            let mut total = 0;
            for k in counts.iter_mut() {
                total += *k;
                *k = total;
            }
            total
        });
        let mut offsets = std::mem::take(&mut self.part_offsets);
        offsets.clear();
        offsets.extend(self.part_counts.iter().scan(0u32, |sum, &c| {
            let first = *sum;
            *sum += c;
            Some(first)
        }));
        let items = SharedMut::new(&mut self.cell_items[..]);
        let (counts, offs) = (&self.part_counts[..], &offsets[..]);
        for_indices(team, parts, &mut self.part_sorted, |p| {
            let cells = part_cells(p);
            let (first, len) = (offs[p] as usize, counts[p] as usize);
            // SAFETY: the parts' cell ranges, and so their slot ranges, are disjoint.
            let (ends, fill, items) = unsafe { (start.range(cells.clone()), fill.range(cells.clone()), items.range(first..first + len)) };
            let mut begin = offs[p];
            for (end, f) in ends.iter_mut().zip(fill.iter_mut()) {
                *f = begin;
                *end += offs[p];
                begin = *end;
            }
            let mut in_order = true;
            for (i, &c) in cell_of.iter().enumerate() {
                if cells.contains(&(c as usize)) {
                    let f = &mut fill[c as usize - cells.start];
                    in_order &= *f as usize == i;
                    items[*f as usize - first] = i as u32;
                    *f += 1;
                }
            }
            in_order
        });
        self.cell_start[0] = 0;
        self.part_offsets = offsets;
        self.in_order = self.part_sorted.iter().all(|&s| s);
    }

    /// Slots in cell order (valid after `bin`): new slot k should hold old
    /// slot `cell_order()[k]`.
    pub fn cell_order(&self) -> &[u32] {
        &self.cell_items
    }

    /// Whether the storage already is in cell order (after `bin`).
    pub fn in_cell_order(&self) -> bool {
        self.in_order
    }

    /// After the particles were permuted into `cell_order()`: the cells of
    /// the slots follow the same permutation (cell c now holds slots
    /// `cell_start[c]..cell_start[c + 1]`).
    pub fn mark_sorted(&mut self, team: Option<&super::parallel::Team>, unit: &mut Vec<()>) {
        // `cell_fill` is only needed inside `bin`: its buffer serves as the
        // permutation's scratch.
        self.cell_fill.resize(self.cell_of.len(), 0);
        super::parallel::permute(team, &mut self.cell_of, &self.cell_items, &mut self.cell_fill, unit);
    }

    /// Rebuilds every row from the current positions, with the storage in
    /// cell order (`bin`, a permutation, then `mark_sorted`): row i
    /// holds the neighbours j > i.
    pub fn build(&mut self, team: Option<&super::parallel::Team>, geom: &Geometry, x: &[f64], y: &[f64], z: &[f64]) {
        let n = x.len();
        let r2 = self.list_radius_m * self.list_radius_m;
        let grid = &self.grid;
        let cell_start = &self.cell_start;
        let cell_of = &self.cell_of;
        // The positions of this build, copied chunk by chunk with the rows.
        let refs = [&mut self.ref_x, &mut self.ref_y, &mut self.ref_z].map(|r| super::parallel::SharedMut::new(&mut r[..]));
        debug_assert!((1..n).all(|i| cell_of[i - 1] <= cell_of[i]), "storage not in cell order");
        let build_chunk = |c: usize, rows: &mut ChunkRows| {
            let range = chunk_range(c, n);
            for (r, p) in refs.iter().zip([x, y, z]) {
                // SAFETY: each chunk's range is handed to one call.
                unsafe { r.range(range.clone()) }.copy_from_slice(&p[range.clone()]);
            }
            rows.idx.clear();
            rows.owner.clear();
            let first = range.start;
            for i in range {
                // Half stencil: the rest of the particle's own cell, the cells
                // above it in its own z row, and every neighbouring z row
                // that comes later in storage; each z row is a slot range.
                let (cx, cy, cz) = (grid.coord(0, x[i]), grid.coord(1, y[i]), grid.coord(2, z[i]));
                let own_row = (cx * grid.dims[1] + cy) * grid.dims[2];
                debug_assert_eq!(own_row + cz, cell_of[i] as usize);
                // At most 1 + 2 + 8 rows x 2 runs.
                let mut ranges: [(u32, u32); 19] = [(0, 0); 19];
                ranges[0] = (i as u32 + 1, cell_start[own_row + cz + 1]);
                let mut n_ranges = 1;
                for &(lo, hi) in grid.z_runs_above[cz].runs() {
                    ranges[n_ranges] = (cell_start[own_row + lo as usize], cell_start[own_row + hi as usize + 1]);
                    n_ranges += 1;
                }
                let (ax, nx) = &grid.around[0][cx];
                let (ay, ny) = &grid.around[1][cy];
                for &ox in &ax[..*nx as usize] {
                    for &oy in &ay[..*ny as usize] {
                        let row = (ox as usize * grid.dims[1] + oy as usize) * grid.dims[2];
                        if row > own_row {
                            for &(lo, hi) in grid.z_runs_all[cz].runs() {
                                ranges[n_ranges] = (cell_start[row + lo as usize], cell_start[row + hi as usize + 1]);
                                n_ranges += 1;
                            }
                        }
                    }
                }
                for &(lo, hi) in &ranges[..n_ranges] {
                    for j in lo as usize..hi as usize {
                        let dx = geom.min_image(0, x[i] - x[j]);
                        let dy = geom.min_image(1, y[i] - y[j]);
                        let dz = geom.min_image(2, z[i] - z[j]);
                        if dx * dx + dy * dy + dz * dz < r2 {
                            rows.idx.push(j as u32);
                        }
                    }
                }
                rows.owner.resize(rows.idx.len(), (i - first) as u16);
            }
            rows.reach = rows.idx.iter().fold(c as u32, |r, &j| r.max((j as usize / CHUNK) as u32));
        };
        match team {
            Some(team) if self.chunks.len() >= super::parallel::MIN_PARALLEL_CHUNKS => {
                let count = self.chunks.len();
                let rows = super::parallel::SharedMut::new(&mut self.chunks[..]);
                // SAFETY: every chunk index is handed out once.
                team.run(count, &|c| build_chunk(c, unsafe { &mut rows.range(c..c + 1)[0] }));
            }
            _ => self.chunks.iter_mut().enumerate().for_each(|(c, rows)| build_chunk(c, rows)),
        }
        for (c, first) in self.first_source.iter_mut().enumerate() {
            *first = self.chunks[..c].iter().position(|rows| rows.reach as usize >= c).unwrap_or(c) as u32;
        }
        self.built = true;
        debug_assert_eq!(self.chunks.len(), n.div_ceil(CHUNK));
    }
}
