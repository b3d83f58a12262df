//! Neighbour search: a uniform cell grid with particles counting-sorted by cell, producing a
//! compact (CSR) Verlet list of all pairs closer than `2h + s_i + s_j`, each particle's share
//! `s_i` of the skin given by a [`SkinRule`].
//!
//! The list is rebuilt only when particles may have moved far enough to bring a new pair inside
//! the kernel support (see `Simulation`), and every rebuild re-sorts the particle store by cell so
//! that the neighbour loops read memory nearly in order. The build is parallel over fixed chunks of
//! particles and concatenated in order, so the list is identical whatever the thread count.

use rayon::prelude::*;

use super::lanes::{Lanes, LANES};
use super::particles::{heap_bytes, Particles};
use super::skin::SkinRule;

/// A periodic axis: positions wrap into `[origin, origin + length)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicAxis {
    pub origin: f64,
    pub length: f64,
}

/// Which axes of the domain are periodic.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Periodicity {
    pub x: Option<PeriodicAxis>,
    pub y: Option<PeriodicAxis>,
}

/// Minimum-image convention along one axis: `d - L round(d / L)` on a periodic axis (length
/// `L`), `d` unchanged on a closed one (`L = 0`).
#[derive(Debug, Clone, Copy)]
pub struct MinImage {
    length: f64,
    inv_length: f64,
}

impl MinImage {
    pub fn new(axis: Option<PeriodicAxis>) -> Self {
        match axis {
            Some(a) => Self {
                length: a.length,
                inv_length: 1.0 / a.length,
            },
            None => Self {
                length: 0.0,
                inv_length: 0.0,
            },
        }
    }

    /// The shortest periodic image of a coordinate difference; `d` itself on a closed axis.
    #[inline(always)]
    pub fn wrap(&self, d: f64) -> f64 {
        if self.length == 0.0 {
            return d;
        }
        d - self.length * (d * self.inv_length).round_ties_even()
    }

    /// Whether the axis is periodic (its differences need the minimum image).
    pub fn is_periodic(&self) -> bool {
        self.length != 0.0
    }

    /// [`MinImage::wrap`] of one difference per lane. A closed axis returns `d` as it is, not
    /// `d - 0 round(0 d)`: the pair loops are bound by floating-point throughput, and skipping
    /// the wrap's four operations per axis made the first 0.02 s of the default dam break 18%
    /// faster (measured; the branch is the same for every pair of a run, so always predicted).
    #[inline(always)]
    pub fn wrap_lanes(&self, d: super::lanes::Lanes) -> super::lanes::Lanes {
        if self.length == 0.0 {
            return d;
        }
        d - super::lanes::Lanes::splat(self.length)
            * (d * super::lanes::Lanes::splat(self.inv_length)).round_ties_even()
    }
}

/// Cells along one axis.
#[derive(Debug, Clone, Copy)]
struct AxisCells {
    origin: f64,
    inv_size: f64,
    count: usize,
    periodic: bool,
}

impl AxisCells {
    fn new(axis: Option<PeriodicAxis>, coords: &[f64], cutoff: f64) -> Self {
        match axis {
            Some(a) => {
                let count = (a.length / cutoff).floor() as usize;
                assert!(
                    count >= 3,
                    "periodic length {} is shorter than three neighbour cutoffs ({cutoff})",
                    a.length
                );
                Self {
                    origin: a.origin,
                    inv_size: count as f64 / a.length,
                    count,
                    periodic: true,
                }
            }
            None => {
                let (lo, hi) = coords
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &c| {
                        (lo.min(c), hi.max(c))
                    });
                let (lo, hi) = if lo.is_finite() && hi.is_finite() {
                    (lo, hi)
                } else {
                    (0.0, 0.0)
                };
                Self {
                    origin: lo,
                    inv_size: 1.0 / cutoff,
                    count: ((hi - lo) / cutoff).floor() as usize + 1,
                    periodic: false,
                }
            }
        }
    }

    #[inline]
    fn cell(&self, c: f64) -> usize {
        let k = ((c - self.origin) * self.inv_size).floor();
        if k.is_nan() || k < 0.0 {
            0
        } else {
            (k as usize).min(self.count - 1)
        }
    }

    /// The cell `offset` (-1, 0, 1) away from `k`, wrapped or `None` outside the grid.
    #[inline]
    fn neighbour(&self, k: usize, offset: isize) -> Option<usize> {
        let m = k as isize + offset;
        if self.periodic {
            Some(m.rem_euclid(self.count as isize) as usize)
        } else if m < 0 || m >= self.count as isize {
            None
        } else {
            Some(m as usize)
        }
    }
}

const CHUNK: usize = 1024;

/// Neighbours a particle's list has room for from the start: a lattice at `h = sqrt(2) dp`
/// lists 24 within `2.1 h`, and each particle's share of the skin follows its own speed. The
/// default dam break's lists grow from 20.9 listed neighbours a particle at rest to 23.7 at
/// t = 0.7 s, its fullest chunk 29.4 (measured). With one skin for all, set by the fastest
/// particle, they grew to 33 a particle, and with room for 32 the chunks outgrew their buffers:
/// the reallocated buffers' holes raised the run's resident peak to 380 bytes a particle on one
/// thread, 410 on two (room for 40 then: 354 on two threads).
const RESERVED_PER_PARTICLE: usize = 32;

/// Cells along a side of a tile.
const TILE: usize = 8;

/// The order of the cells in memory: tiles of `TILE x TILE` cells, row-major within a tile, and
/// the tiles along a Z-order (Morton) curve. Cells that are neighbours in space then lie close in
/// memory whatever the domain's shape: plain row-major cells put a whole row between vertical
/// neighbours and made the pair loops of an 8 m wide column 40% dearer per particle than those of
/// a 0.5 m one (measured); row-major tiles still left a row of tiles between them.
#[derive(Debug, Clone, Default)]
struct Tiling {
    tiles_x: usize,
    tiles_y: usize,
    /// Position along the curve of the tile at row-major index `ty * tiles_x + tx`.
    rank: Vec<u32>,
    /// Row-major index of the tile at each position along the curve.
    tile_at: Vec<u32>,
}

/// Interleaves the bits of `x` (even bits) and `y` (odd bits).
fn morton(x: usize, y: usize) -> u64 {
    let spread = |v: usize| {
        let mut v = v as u64 & 0xffff_ffff;
        v = (v | (v << 16)) & 0x0000_ffff_0000_ffff;
        v = (v | (v << 8)) & 0x00ff_00ff_00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        (v | (v << 1)) & 0x5555_5555_5555_5555
    };
    spread(x) | (spread(y) << 1)
}

impl Tiling {
    /// Makes the order for a grid of `nx` x `ny` cells, reusing `self` when the grid is unchanged.
    fn update(&mut self, nx: usize, ny: usize) {
        let (tiles_x, tiles_y) = (nx.div_ceil(TILE), ny.div_ceil(TILE));
        if (tiles_x, tiles_y) == (self.tiles_x, self.tiles_y) && !self.rank.is_empty() {
            return;
        }
        self.tiles_x = tiles_x;
        self.tiles_y = tiles_y;
        self.tile_at.clear();
        self.tile_at.extend(0..(tiles_x * tiles_y) as u32);
        self.tile_at
            .sort_unstable_by_key(|&t| morton(t as usize % tiles_x, t as usize / tiles_x));
        self.rank.clear();
        self.rank.resize(self.tile_at.len(), 0);
        for (position, &tile) in self.tile_at.iter().enumerate() {
            self.rank[tile as usize] = position as u32;
        }
    }

    /// Number of cell keys (some belong to cells past the grid's edge and stay empty).
    fn keys(&self) -> usize {
        self.tiles_x * self.tiles_y * TILE * TILE
    }

    #[inline]
    fn key(&self, cx: usize, cy: usize) -> usize {
        let tile = self.rank[(cy / TILE) * self.tiles_x + cx / TILE] as usize;
        tile * TILE * TILE + (cy % TILE) * TILE + cx % TILE
    }

    #[inline]
    fn coords(&self, key: usize) -> (usize, usize) {
        let (position, local) = (key / (TILE * TILE), key % (TILE * TILE));
        let tile = self.tile_at[position] as usize;
        (
            (tile % self.tiles_x) * TILE + local % TILE,
            (tile / self.tiles_x) * TILE + local / TILE,
        )
    }
}

/// The neighbours of `CHUNK` consecutive particles, as CSR: particle `c * CHUNK + l` has the
/// neighbours `offsets[l]..offsets[l + 1]` of the chunk's indices. The particles of a chunk
/// are close in space, so their neighbours' indices mostly span less than 2^16: the chunk then
/// stores them as 16-bit differences from `base` (`narrow`, half the memory and the memory
/// traffic of the pair loops), and as plain 32-bit indices (`wide`) otherwise.
#[derive(Debug, Clone, Default)]
struct Chunk {
    offsets: Vec<u32>,
    base: u32,
    narrow: Vec<u16>,
    wide: Vec<u32>,
}

/// A chunk as the build writes it (32-bit indices), before [`Chunk::store`] copies it in.
#[derive(Debug, Clone, Default)]
struct BuiltChunk {
    offsets: Vec<u32>,
    indices: Vec<u32>,
}

/// One particle's neighbours in the list's storage (see [`NeighbourList::of`]).
#[derive(Debug, Clone, Copy)]
pub enum Neighbours<'a> {
    /// The neighbours are `base + d` for each `d`.
    Narrow { base: u32, offsets: &'a [u16] },
    /// The neighbours' indices.
    Wide(&'a [u32]),
}

impl Neighbours<'_> {
    pub fn len(&self) -> usize {
        match self {
            Neighbours::Narrow { offsets, .. } => offsets.len(),
            Neighbours::Wide(indices) => indices.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours' indices, in list order.
    pub fn to_vec(&self) -> Vec<u32> {
        match *self {
            Neighbours::Narrow { base, offsets } => {
                offsets.iter().map(|&d| base + u32::from(d)).collect()
            }
            Neighbours::Wide(indices) => indices.to_vec(),
        }
    }
}

/// A stored neighbour index (16-bit difference or 32-bit index), for the pair loops.
pub trait NeighbourIndex: Copy {
    fn get(self) -> usize;
}

impl NeighbourIndex for u16 {
    #[inline(always)]
    fn get(self) -> usize {
        self as usize
    }
}

impl NeighbourIndex for u32 {
    #[inline(always)]
    fn get(self) -> usize {
        self as usize
    }
}

/// Verlet neighbour list of all pairs closer than `support + s_i + s_j` (except wall-wall
/// pairs), `s_i` each particle's share of the skin.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    /// The kernel's support (m).
    support: f64,
    /// The widest pair cutoff of the last build, `support + 2 max_i s_i`: the grid's cell (m).
    cutoff: f64,
    /// Each particle's share of the skin at the last build (m), in the store's order.
    shares: Vec<f32>,
    particles: usize,
    chunks: Vec<Chunk>,
    cell_start: Vec<u32>,
    tiling: Tiling,
    /// The re-sort's buffer for the fluid flags (the other fields go through borrowed buffers).
    fluid_scratch: Vec<bool>,
    /// Chunks whose neighbours span at most this many indices store 16-bit differences
    /// (`u16::MAX`; tests lower it to exercise the 32-bit storage).
    max_narrow_span: u32,
}

impl NeighbourList {
    /// An empty list for a kernel of this support (m).
    pub fn new(support: f64) -> Self {
        Self {
            support,
            cutoff: support,
            max_narrow_span: u32::from(u16::MAX),
            ..Default::default()
        }
    }

    /// Stores every chunk with 32-bit indices from the next rebuild on (for tests of that
    /// storage on small cases).
    #[cfg(test)]
    pub(crate) fn store_wide_indices(&mut self) {
        self.max_narrow_span = 0;
    }

    /// Chunks stored with 32-bit indices, and all chunks.
    #[cfg(test)]
    pub(crate) fn wide_chunks(&self) -> (usize, usize) {
        let wide = self.chunks.iter().filter(|c| !c.wide.is_empty()).count();
        (wide, self.chunks.len())
    }

    /// The widest pair cutoff of the last build (m): the support and twice the largest share.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// Each particle's share of the skin at the last build (m), in the store's order.
    pub fn shares(&self) -> &[f32] {
        &self.shares
    }

    /// Neighbours of particle `i` (never `i` itself), in a fixed order.
    #[inline(always)]
    pub fn of(&self, i: usize) -> Neighbours<'_> {
        let chunk = &self.chunks[i / CHUNK];
        let l = i % CHUNK;
        let range = chunk.offsets[l] as usize..chunk.offsets[l + 1] as usize;
        if chunk.wide.is_empty() {
            Neighbours::Narrow {
                base: chunk.base,
                offsets: &chunk.narrow[range],
            }
        } else {
            Neighbours::Wide(&chunk.wide[range])
        }
    }

    /// Number of particles the list was built for.
    pub fn len(&self) -> usize {
        self.particles
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Heap memory the list and its search buffers hold (bytes), reserved room included.
    pub fn heap_bytes(&self) -> usize {
        let chunks: usize = self
            .chunks
            .iter()
            .map(|c| heap_bytes(&c.offsets) + heap_bytes(&c.narrow) + heap_bytes(&c.wide))
            .sum();
        chunks
            + heap_bytes(&self.chunks)
            + heap_bytes(&self.cell_start)
            + heap_bytes(&self.tiling.rank)
            + heap_bytes(&self.tiling.tile_at)
            + heap_bytes(&self.fluid_scratch)
            + heap_bytes(&self.shares)
    }

    /// Total number of stored (directed) pairs.
    pub fn pair_count(&self) -> usize {
        self.chunks
            .iter()
            .map(|c| c.narrow.len() + c.wide.len())
            .sum()
    }

    /// Wraps positions on periodic axes, sorts the particles by cell and rebuilds the list with
    /// each particle's share of the skin from `skin` (see [`NeighbourList::shares`]).
    /// `scratch`: four buffers of any contents that come back resized to the particle count
    /// (the caller's start-of-step state, which holds nothing between steps): two carry the
    /// re-sort of the `f64` fields ([`Particles::permute`]), one of them the shares for the
    /// build after it, and two are viewed as integers for the cell keys and sort order and for
    /// the re-sort of the ids, so the list keeps no per-particle buffers of its own beyond the
    /// flags' and the shares (`f32`).
    pub fn rebuild(
        &mut self,
        particles: &mut Particles,
        periodicity: &Periodicity,
        skin: &SkinRule,
        scratch: [&mut Vec<f64>; 4],
    ) {
        let [f64_a, f64_b, sort_buffer, id_buffer] = scratch;
        wrap_positions(&mut particles.x, periodicity.x);
        wrap_positions(&mut particles.y, periodicity.y);
        // The cell holds the widest pair's cutoff, summed as each pair's is below.
        let widest = {
            let p = &*particles;
            (0..p.len())
                .into_par_iter()
                .with_min_len(super::MIN_LEN)
                .map(|i| skin.share(p, i))
                .reduce(|| 0.0, f32::max)
        };
        self.cutoff = (self.support + f64::from(widest)) + f64::from(widest);
        let gx = AxisCells::new(periodicity.x, &particles.x, self.cutoff);
        let gy = AxisCells::new(periodicity.y, &particles.y, self.cutoff);
        self.tiling.update(gx.count, gy.count);
        let tiles = &self.tiling;
        let n_cells = tiles.keys();
        let n = particles.len();

        // An f64 holds two u32: the cell keys and the sort order share one buffer.
        sort_buffer.resize(n, 0.0);
        let (cell_of, order) = bytemuck::cast_slice_mut::<f64, u32>(sort_buffer).split_at_mut(n);
        id_buffer.resize(n, 0.0);
        let id_scratch = &mut bytemuck::cast_slice_mut::<f64, u32>(id_buffer)[..n];

        // Counting sort of particles by cell (cells in row-major order, rows along x).
        cell_of
            .par_iter_mut()
            .zip(particles.x.par_iter().zip(&particles.y))
            .for_each(|(c, (&x, &y))| *c = tiles.key(gx.cell(x), gy.cell(y)) as u32);
        self.cell_start.clear();
        self.cell_start.resize(n_cells + 1, 0);
        for &c in cell_of.iter() {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        {
            // `cell_start[c]` is used as the insertion cursor, then restored; every slot of
            // `order` is written once.
            for (i, &c) in cell_of.iter().enumerate() {
                let slot = &mut self.cell_start[c as usize];
                order[*slot as usize] = i as u32;
                *slot += 1;
            }
            for c in (1..=n_cells).rev() {
                self.cell_start[c] = self.cell_start[c - 1];
            }
            self.cell_start[0] = 0;
        }
        particles.permute(order, [f64_a, f64_b], id_scratch, &mut self.fluid_scratch);
        self.shares.clear();
        let p = &*particles;
        self.shares.par_extend(
            (0..n)
                .into_par_iter()
                .with_min_len(super::MIN_LEN)
                .map(|i| skin.share(p, i)),
        );
        // The build reads them widened, from a buffer the re-sort is done with (a conversion a
        // candidate fewer).
        f64_a.clear();
        f64_a.par_extend(self.shares.par_iter().map(|&s| f64::from(s)));
        // The cell of each sorted particle, from the cell ranges (no second array).
        for (c, w) in self.cell_start.windows(2).enumerate() {
            cell_of[w[0] as usize..w[1] as usize].fill(c as u32);
        }
        let cell_of = &*cell_of;

        let n_chunks = n.div_ceil(CHUNK);
        self.chunks.resize_with(n_chunks, Chunk::default);
        self.particles = n;
        let (xs, ys, fluid) = (&particles.x, &particles.y, &particles.fluid);
        let cell_start = &self.cell_start;
        let max_narrow_span = self.max_narrow_span;
        let (mx, my) = (MinImage::new(periodicity.x), MinImage::new(periodicity.y));
        let periodic = mx.is_periodic() || my.is_periodic();
        let (support, shares) = (self.support, &f64_a[..]);
        let candidates = Candidates {
            x: xs,
            y: ys,
            fluid,
            shares,
        };
        let build_chunk = |chunk_index: usize, buf: &mut BuiltChunk| {
            buf.offsets.clear();
            buf.offsets.push(0);
            buf.indices.clear();
            let start = chunk_index * CHUNK;
            // The particles of a cell are consecutive in the store and share their candidates.
            let mut cell = usize::MAX;
            let mut candidate_ranges = CellRanges::default();
            for i in start..(start + CHUNK).min(n) {
                if cell_of[i] as usize != cell {
                    cell = cell_of[i] as usize;
                    candidate_ranges = CellRanges::around(cell, tiles, &gx, &gy, cell_start);
                }
                let own = Own {
                    index: i,
                    x: xs[i],
                    y: ys[i],
                    fluid: fluid[i],
                    // The pair's cutoff is `(support + s_i) + s_j`.
                    reach: support + shares[i],
                };
                // Room for every candidate and a group's overhang, written once a particle.
                let start = buf.indices.len();
                buf.indices
                    .resize(start + candidate_ranges.total + LANES, 0);
                let mut kept = 0;
                for &(a, b) in candidate_ranges.ranges() {
                    // A slice of its own, so the loop keeps its pointer in a register.
                    let out = &mut buf.indices[start + kept..];
                    kept += if periodic {
                        candidates.accept::<true>(a..b, &own, mx, my, out)
                    } else {
                        candidates.accept::<false>(a..b, &own, mx, my, out)
                    };
                }
                buf.indices.truncate(start + kept);
                buf.offsets.push(buf.indices.len() as u32);
            }
        };
        self.chunks
            .par_iter_mut()
            .enumerate()
            // One chunk a task: a thread delayed in one does not hold up a quarter of the list.
            .with_max_len(1)
            .for_each(|(chunk_index, chunk)| {
                // Built in this thread's scratch buffer, then copied into the chunk's own.
                BUILD_SCRATCH.with_borrow_mut(|buf| {
                    build_chunk(chunk_index, buf);
                    chunk.store(buf, max_narrow_span);
                });
            });
    }
}

/// The candidates of a cell's particles: the particles of the (up to) three by three cells
/// around it, as ranges of the sorted store, row by row; ranges that touch (consecutive keys,
/// mostly: cells of one tile row) are one, so most rows are one loop instead of three.
#[derive(Debug, Default, Clone, Copy)]
struct CellRanges {
    ranges: [(usize, usize); 9],
    count: usize,
    /// Candidates in all the ranges.
    total: usize,
}

impl CellRanges {
    fn around(
        cell: usize,
        tiles: &Tiling,
        gx: &AxisCells,
        gy: &AxisCells,
        cell_start: &[u32],
    ) -> Self {
        let (cx, cy) = tiles.coords(cell);
        let mut r = Self::default();
        for oy in -1..=1 {
            let Some(ny) = gy.neighbour(cy, oy) else {
                continue;
            };
            for ox in -1..=1 {
                let Some(nx) = gx.neighbour(cx, ox) else {
                    continue;
                };
                let key = tiles.key(nx, ny);
                let (a, b) = (cell_start[key] as usize, cell_start[key + 1] as usize);
                r.total += b - a;
                if r.count > 0 && r.ranges[r.count - 1].1 == a {
                    r.ranges[r.count - 1].1 = b;
                } else {
                    r.ranges[r.count] = (a, b);
                    r.count += 1;
                }
            }
        }
        r
    }

    fn ranges(&self) -> &[(usize, usize)] {
        &self.ranges[..self.count]
    }
}

/// The particle a list is built for.
struct Own {
    index: usize,
    x: f64,
    y: f64,
    fluid: bool,
    /// `support + s_i`: a pair's cutoff is this plus the neighbour's share.
    reach: f64,
}

/// What the list build reads of the sorted store's candidates: positions, fluid flags and
/// (widened) shares of the skin.
struct Candidates<'a> {
    x: &'a [f64],
    y: &'a [f64],
    fluid: &'a [bool],
    shares: &'a [f64],
}

/// For each mask of `LANES` accepted candidates, the lanes that were accepted, in order (the
/// rest of the row is never read): the accepted of a group are appended with one vector add and
/// one store.
const ACCEPTED_LANES: [[u32; LANES]; 1 << LANES] = {
    let mut table = [[0; LANES]; 1 << LANES];
    let mut mask = 0;
    while mask < 1 << LANES {
        let (mut lane, mut kept) = (0, 0);
        while lane < LANES {
            if mask & (1 << lane) != 0 {
                table[mask][kept] = lane as u32;
                kept += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
};

impl Candidates<'_> {
    /// Writes the store indices of the candidates in `range` within their pair's cutoff of `own`
    /// to the front of `out` (the range's length and `LANES - 1` more long), in its order, and
    /// returns how many. Leaves out `own` itself and wall-wall pairs: walls never move, so such
    /// a pair adds exactly nothing to any sum. The distances of `LANES` candidates at a time in
    /// SIMD, the range's last group reading past its end with those lanes masked off (one by one
    /// where the store ends first); the same pairs in the same order either way. With
    /// `PERIODIC`, the minimum image (otherwise its test is left out of every group).
    #[inline(always)]
    fn accept<const PERIODIC: bool>(
        &self,
        range: std::ops::Range<usize>,
        own: &Own,
        mx: MinImage,
        my: MinImage,
        out: &mut [u32],
    ) -> usize {
        let (first, end) = (range.start, range.end);
        assert!(
            out.len() + 1 >= end - first + LANES,
            "room for every candidate and a group's overhang"
        );
        let (xi, yi, reach_i) = (
            Lanes::splat(own.x),
            Lanes::splat(own.y),
            Lanes::splat(own.reach),
        );
        let mut kept = 0;
        // The accepted of the `count` first candidates from `j`.
        let mut group = |j: usize, count: usize, kept: &mut usize| {
            // One bounds check a slice: the loads merge into vector loads.
            let (xc, yc) = (&self.x[j..j + LANES], &self.y[j..j + LANES]);
            let (sc, fc) = (&self.shares[j..j + LANES], &self.fluid[j..j + LANES]);
            let xj = Lanes::new(std::array::from_fn(|k| xc[k]));
            let yj = Lanes::new(std::array::from_fn(|k| yc[k]));
            let sj = Lanes::new(std::array::from_fn(|k| sc[k]));
            let wrap = |m: &MinImage, d: Lanes| if PERIODIC { m.wrap_lanes(d) } else { d };
            let (dx, dy) = (wrap(&mx, xi - xj), wrap(&my, yi - yj));
            let cutoff = reach_i + sj;
            let mut accept = (dx * dx + dy * dy).simd_lt(cutoff * cutoff).to_bitmask();
            accept &= (1 << count) - 1;
            if !own.fluid {
                for (k, &fluid_j) in fc.iter().enumerate() {
                    accept &= !((!fluid_j as u32) << k);
                }
            }
            if (j..j + LANES).contains(&own.index) {
                accept &= !(1 << (own.index - j));
            }
            // Branchless append (acceptance is unpredictable, so a branch would mostly be
            // mispredicted): the whole group is written, and the end advances by the accepted.
            // `kept <= j - first`, so the group's `LANES` slots are inside `out`.
            let lanes = &ACCEPTED_LANES[accept as usize & ((1 << LANES) - 1)];
            let slots = &mut out[*kept..*kept + LANES];
            for k in 0..LANES {
                slots[k] = j as u32 + lanes[k];
            }
            *kept += accept.count_ones() as usize;
        };
        let whole = (end - first) / LANES * LANES;
        for j in (first..first + whole).step_by(LANES) {
            group(j, LANES, &mut kept);
        }
        let tail = first + whole;
        if tail < end {
            if tail + LANES <= self.x.len() {
                group(tail, end - tail, &mut kept);
            } else {
                for j in tail..end {
                    let (dx, dy) = (mx.wrap(own.x - self.x[j]), my.wrap(own.y - self.y[j]));
                    let cutoff = own.reach + self.shares[j];
                    let accept = (dx * dx + dy * dy < cutoff * cutoff)
                        & (j != own.index)
                        & (own.fluid | self.fluid[j]);
                    out[kept] = j as u32;
                    kept += accept as usize;
                }
            }
        }
        kept
    }
}

thread_local! {
    /// Each worker's buffer for building a chunk of the list: it grows to the largest chunk
    /// once and is reused, so the chunks' own buffers are never grown in place ([`Chunk::store`];
    /// growing them in place left holes in the allocator's arenas: resident memory up to 590
    /// bytes a particle, measured).
    static BUILD_SCRATCH: std::cell::RefCell<BuiltChunk> = std::cell::RefCell::default();
}

impl Chunk {
    /// Copies `built` in. The buffer has room for `RESERVED_PER_PARTICLE` neighbours a particle
    /// from the start, and is reallocated (with an eighth more) only when a list no longer fits:
    /// a buffer reallocated as the flow changes left holes in the allocator's arenas (the whole
    /// dam break's resident peak 463 bytes a particle above the baseline, against 384 with the
    /// room reserved once, measured), while room never written costs no resident memory.
    /// Sizes stay away from powers of two, whose page-aligned copies made the pair loops 2.5
    /// times slower on one thread (cache-set and 4K-aliasing conflicts, measured).
    /// Narrow (16-bit) when the chunk's neighbours span at most `max_narrow_span` (< 2^16)
    /// indices; a chunk that changes kind drops the other kind's buffer.
    fn store(&mut self, built: &BuiltChunk, max_narrow_span: u32) {
        debug_assert!(max_narrow_span <= u32::from(u16::MAX));
        let len = built.indices.len();
        let particles = built.offsets.len() - 1;
        let room = (len + len / 8).max(RESERVED_PER_PARTICLE * particles) + 24;
        let lowest = built.indices.iter().copied().min().unwrap_or(0);
        let highest = built.indices.iter().copied().max().unwrap_or(0);
        if highest - lowest <= max_narrow_span {
            if self.narrow.capacity() < len {
                self.narrow = Vec::with_capacity(room);
            }
            self.wide = Vec::new();
            self.base = lowest;
            self.narrow.clear();
            self.narrow
                .extend(built.indices.iter().map(|&j| (j - lowest) as u16));
        } else {
            if self.wide.capacity() < len {
                self.wide = Vec::with_capacity(room);
            }
            self.narrow = Vec::new();
            self.base = 0;
            self.wide.clear();
            self.wide.extend_from_slice(&built.indices);
        }
        self.offsets.clone_from(&built.offsets);
    }
}

fn wrap_positions(coords: &mut [f64], axis: Option<PeriodicAxis>) {
    if let Some(a) = axis {
        for c in coords {
            let shifted = (*c - a.origin).rem_euclid(a.length);
            // rem_euclid can round to exactly `length`.
            *c = a.origin + if shifted >= a.length { 0.0 } else { shifted };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (SplitMix64), so the test needs no extra crate.
    fn uniform(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    }

    /// Each row of the append table lists the lanes of its mask's set bits, lowest first.
    #[test]
    fn accepted_lanes_list_each_masks_bits_in_order() {
        for (mask, row) in ACCEPTED_LANES.iter().enumerate() {
            let bits: Vec<u32> = (0..LANES as u32).filter(|l| mask & (1 << l) != 0).collect();
            assert_eq!(&row[..bits.len()], &bits[..], "mask {mask:#06b}");
        }
    }

    fn check_against_brute_force(periodicity: Periodicity, seed: u64) {
        let mut state = seed;
        let mut p = Particles::default();
        for _ in 0..1500 {
            let x = 2.0 * uniform(&mut state) - 0.3;
            let y = 1.3 * uniform(&mut state);
            // A fifth of the particles are walls, whose mutual pairs are left out.
            p.push(x, y, 1000.0, uniform(&mut state) > 0.2);
            let k = p.len() - 1;
            (p.vx[k], p.vy[k]) = (uniform(&mut state) - 0.5, uniform(&mut state) - 0.5);
        }
        // Shares from 0 (at rest) to 0.015 (the fastest a fifth of the particles), walls 0.005.
        let (support, widest) = (0.08, 0.015);
        let skin = SkinRule::by_speed(0.03, 0.0, widest, 0.005);
        let mut list = NeighbourList::new(support);
        let mut scratch: [Vec<f64>; 4] = Default::default();
        let [a, b, c, d] = &mut scratch;
        list.rebuild(&mut p, &periodicity, &skin, [a, b, c, d]);
        let w = f64::from(widest as f32);
        assert_eq!(list.cutoff(), (support + w) + w);
        let shares = list.shares();
        let (mx, my) = (MinImage::new(periodicity.x), MinImage::new(periodicity.y));
        let mut pairs_found = 0;
        for i in 0..p.len() {
            // The shares follow the sorted store.
            assert_eq!(shares[i], skin.share(&p, i));
            let mut expected: Vec<u32> = (0..p.len() as u32)
                .filter(|&j| {
                    let j = j as usize;
                    let dx = mx.wrap(p.x[i] - p.x[j]);
                    let dy = my.wrap(p.y[i] - p.y[j]);
                    let not_wall_pair = p.fluid[i] || p.fluid[j];
                    let cutoff = support + f64::from(shares[i]) + f64::from(shares[j]);
                    j != i && not_wall_pair && dx * dx + dy * dy < cutoff * cutoff
                })
                .collect();
            let mut got = list.of(i).to_vec();
            expected.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, expected, "particle {i}");
            pairs_found += got.len();
        }
        assert!(pairs_found > 10 * p.len(), "too few pairs to be a test");
        // Sorting must keep every particle exactly once.
        let mut ids = p.id.clone();
        ids.sort_unstable();
        assert!(ids.iter().enumerate().all(|(k, &id)| id as usize == k));
    }

    /// More than 2^16 particles over many tiles: some chunks' neighbours span more than 2^16
    /// indices (32-bit storage), the others do not (16-bit differences); both must list exactly
    /// the pairs a brute-force search finds (checked for a sample of the particles).
    #[test]
    fn narrow_and_wide_chunks_list_the_brute_force_pairs() {
        let mut state = 7;
        let mut p = Particles::default();
        for _ in 0..150_000 {
            let x = 8.0 * uniform(&mut state);
            let y = 2.0 * uniform(&mut state);
            p.push(x, y, 1000.0, true);
        }
        let cutoff = 0.03;
        let mut list = NeighbourList::new(cutoff);
        let mut scratch: [Vec<f64>; 4] = Default::default();
        let [a, b, c, d] = &mut scratch;
        let no_skin = SkinRule::uniform(0.0);
        list.rebuild(&mut p, &Periodicity::default(), &no_skin, [a, b, c, d]);
        let (wide, all) = list.wide_chunks();
        assert!(
            wide > 0 && wide < all,
            "{wide} of {all} chunks wide: the test needs both kinds"
        );
        let mut pairs_found = 0;
        for i in (0..p.len()).step_by(97) {
            let mut expected: Vec<u32> = (0..p.len() as u32)
                .filter(|&j| {
                    let (dx, dy) = (p.x[i] - p.x[j as usize], p.y[i] - p.y[j as usize]);
                    j as usize != i && dx * dx + dy * dy < cutoff * cutoff
                })
                .collect();
            let mut got = list.of(i).to_vec();
            assert_eq!(got.len(), list.of(i).len());
            expected.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, expected, "particle {i}");
            pairs_found += got.len();
        }
        assert!(pairs_found > 5 * p.len() / 97, "too few pairs to be a test");
    }

    #[test]
    fn tiling_is_a_bijection() {
        let mut t = Tiling::default();
        t.update(19, 11);
        let mut seen = std::collections::HashSet::new();
        for cy in 0..11 {
            for cx in 0..19 {
                let k = t.key(cx, cy);
                assert!(k < t.keys());
                assert_eq!(t.coords(k), (cx, cy));
                assert!(seen.insert(k));
            }
        }
    }

    #[test]
    fn equals_brute_force_open() {
        check_against_brute_force(Periodicity::default(), 1);
    }

    #[test]
    fn equals_brute_force_periodic_x() {
        let x = Some(PeriodicAxis {
            origin: -0.3,
            length: 2.0,
        });
        check_against_brute_force(Periodicity { x, y: None }, 2);
    }

    #[test]
    fn equals_brute_force_periodic_both() {
        let x = Some(PeriodicAxis {
            origin: -0.3,
            length: 2.0,
        });
        let y = Some(PeriodicAxis {
            origin: 0.0,
            length: 1.3,
        });
        check_against_brute_force(Periodicity { x, y }, 3);
    }
}
