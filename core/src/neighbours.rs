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
pub use super::periodic::{MinImage, PeriodicAxis, Periodicity};
use super::skin::SkinRule;
use super::vector::{norm2, norm2_lanes};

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
        // The cast truncates and saturates: below the grid and NaN give cell 0.
        let k = ((c - self.origin) * self.inv_size) as usize;
        k.min(self.count - 1)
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

/// Consecutive particles whose lists are built and stored together (one buffer each).
const CHUNK: usize = 1024;

/// Neighbours a particle's list has room for from the start: a lattice at `h = sqrt(2) dp`
/// lists 24 within `2.1 h`, and each particle's share of the skin follows its own speed. The
/// default dam break's lists grow from 20.9 listed neighbours a particle at rest to 23.7 at
/// t = 0.7 s, its fullest chunk 29.4 (measured). With one skin for all, set by the fastest
/// particle, they grew to 33 a particle, and with room for 32 the chunks outgrew their buffers:
/// the reallocated buffers' holes raised the run's resident peak to 380 bytes a particle on one
/// thread, 410 on two (room for 40 then: 354 on two threads).
const RESERVED_PER_PARTICLE: usize = 32;

/// Cells along a side of a tile: 8 x 8 in 2D, 4 x 4 x 4 in 3D (64 cells a tile either way).
const fn tile_side(dimensions: usize) -> usize {
    if dimensions == 2 {
        8
    } else {
        4
    }
}

/// The order of the cells in memory: tiles of `T^D` cells (`T` = [`tile_side`]), row-major
/// within a tile (the first axis fastest), and the tiles along a Z-order (Morton) curve. Cells
/// that are neighbours in space then lie close in memory whatever the domain's shape: plain
/// row-major cells put a whole row between vertical neighbours and made the pair loops of an
/// 8 m wide column 40% dearer per particle than those of a 0.5 m one (measured in 2D);
/// row-major tiles still left a row of tiles between them.
#[derive(Debug, Clone)]
struct Tiling<const D: usize> {
    /// Tiles along each axis.
    tiles: [usize; D],
    /// Position along the curve of the tile at row-major index `sum_d t_d stride_d`.
    rank: Vec<u32>,
    /// Row-major index of the tile at each position along the curve.
    tile_at: Vec<u32>,
}

impl<const D: usize> Default for Tiling<D> {
    fn default() -> Self {
        Self {
            tiles: [0; D],
            rank: Vec::new(),
            tile_at: Vec::new(),
        }
    }
}

/// Interleaves the bits of the `D` coordinates: bit `b` of axis `d` becomes bit `b D + d`.
fn morton<const D: usize>(c: [usize; D]) -> u64 {
    let mut key = 0u64;
    for bit in 0..64 / D {
        for (d, &c) in c.iter().enumerate() {
            key |= ((c as u64 >> bit) & 1) << (bit * D + d);
        }
    }
    key
}

impl<const D: usize> Tiling<D> {
    const SIDE: usize = tile_side(D);
    /// Cells in a tile.
    const CELLS: usize = Self::SIDE.pow(D as u32);

    /// Makes the order for a grid of `counts` cells along the axes, reusing `self` when the
    /// grid is unchanged.
    fn update(&mut self, counts: [usize; D]) {
        let tiles = counts.map(|n| n.div_ceil(Self::SIDE));
        if tiles == self.tiles && !self.rank.is_empty() {
            return;
        }
        self.tiles = tiles;
        let count: usize = tiles.iter().product();
        self.tile_at.clear();
        self.tile_at.extend(0..count as u32);
        self.tile_at
            .sort_unstable_by_key(|&t| morton(Self::tile_coords(tiles, t as usize)));
        self.rank.clear();
        self.rank.resize(self.tile_at.len(), 0);
        for (position, &tile) in self.tile_at.iter().enumerate() {
            self.rank[tile as usize] = position as u32;
        }
    }

    /// The coordinates of the tile at row-major index `tile` among `tiles` tiles an axis.
    fn tile_coords(tiles: [usize; D], tile: usize) -> [usize; D] {
        let mut rest = tile;
        tiles.map(|n| {
            let c = rest % n;
            rest /= n;
            c
        })
    }

    /// Number of cell keys (some belong to cells past the grid's edge and stay empty).
    fn keys(&self) -> usize {
        self.tiles.iter().product::<usize>() * Self::CELLS
    }

    #[inline]
    fn key(&self, cell: [usize; D]) -> usize {
        let (mut tile, mut stride) = (0, 1);
        let (mut local, mut local_stride) = (0, 1);
        for d in 0..D {
            tile += (cell[d] / Self::SIDE) * stride;
            stride *= self.tiles[d];
            local += (cell[d] % Self::SIDE) * local_stride;
            local_stride *= Self::SIDE;
        }
        self.rank[tile] as usize * Self::CELLS + local
    }

    #[inline]
    fn coords(&self, key: usize) -> [usize; D] {
        let (position, mut local) = (key / Self::CELLS, key % Self::CELLS);
        let mut tile = self.tile_at[position] as usize;
        self.tiles.map(|n| {
            let c = (tile % n) * Self::SIDE + local % Self::SIDE;
            tile /= n;
            local /= Self::SIDE;
            c
        })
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
/// pairs), `s_i` each particle's share of the skin, in `D` dimensions.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList<const D: usize = 2> {
    /// The kernel's support (m).
    support: f64,
    /// The widest pair cutoff of the last build, `support + 2 max_i s_i`: the grid's cell (m).
    cutoff: f64,
    /// Each particle's share of the skin at the last build (m), in the store's order.
    shares: Vec<f32>,
    particles: usize,
    chunks: Vec<Chunk>,
    cell_start: Vec<u32>,
    tiling: Tiling<D>,
    /// The re-sort's buffer for the fluid flags (the other fields go through borrowed buffers).
    fluid_scratch: Vec<bool>,
    /// Chunks whose neighbours span at most this many indices store 16-bit differences
    /// (`u16::MAX`; tests lower it to exercise the 32-bit storage).
    max_narrow_span: u32,
}

impl<const D: usize> NeighbourList<D> {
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
    ///
    /// One function of about 140 lines: its passes (wrap, cell keys, the counting sort, the
    /// re-sort of the store, the shares, the chunked build) hand the same four scratch buffers on
    /// to each other by borrow; the comments mark the passes.
    pub fn rebuild(
        &mut self,
        particles: &mut Particles<D>,
        periodicity: &Periodicity<D>,
        skin: &SkinRule,
        scratch: [&mut Vec<f64>; 4],
    ) {
        let [f64_a, f64_b, sort_buffer, id_buffer] = scratch;
        for (coords, &axis) in particles.pos.iter_mut().zip(&periodicity.axes) {
            wrap_positions(coords, axis);
        }
        // The cell holds the widest pair's cutoff, summed as each pair's is below.
        let widest = {
            let p = &*particles;
            (0..p.len())
                .into_par_iter()
                .with_min_len(crate::lanes::MIN_LEN)
                .map(|i| skin.share(p, i))
                .reduce(|| 0.0, f32::max)
        };
        self.cutoff = (self.support + f64::from(widest)) + f64::from(widest);
        let grid: [AxisCells; D] = std::array::from_fn(|d| {
            AxisCells::new(periodicity.axes[d], &particles.pos[d], self.cutoff)
        });
        self.tiling.update(grid.map(|g| g.count));
        let tiles = &self.tiling;
        let n_cells = tiles.keys();
        let n = particles.len();

        // An f64 holds two u32: the cell keys and the sort order share one buffer.
        sort_buffer.resize(n, 0.0);
        let (cell_of, order) = bytemuck::cast_slice_mut::<f64, u32>(sort_buffer).split_at_mut(n);
        id_buffer.resize(n, 0.0);
        let id_scratch = &mut bytemuck::cast_slice_mut::<f64, u32>(id_buffer)[..n];

        // Counting sort of particles by cell (in the tiling's order).
        let pos = &particles.pos;
        cell_of.par_iter_mut().enumerate().for_each(|(i, c)| {
            *c = tiles.key(std::array::from_fn(|d| grid[d].cell(pos[d][i]))) as u32
        });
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
                .with_min_len(crate::lanes::MIN_LEN)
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
        let (pos, fluid) = (&particles.pos, &particles.fluid);
        let cell_start = &self.cell_start;
        let max_narrow_span = self.max_narrow_span;
        let min_image = periodicity.min_images();
        let periodic = periodicity.any();
        let (support, shares) = (self.support, &f64_a[..]);
        let candidates = Candidates {
            pos: pos.each_ref().map(|axis| &axis[..]),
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
                    candidate_ranges = CellRanges::around(cell, tiles, &grid, cell_start);
                }
                let own = Own {
                    index: i,
                    pos: std::array::from_fn(|d| pos[d][i]),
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
                        candidates.accept::<true>(a..b, &own, &min_image, out)
                    } else {
                        candidates.accept::<false>(a..b, &own, &min_image, out)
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

/// The candidates of a cell's particles: the particles of the (up to) `3^D` cells around it, as
/// ranges of the sorted store, the first axis fastest; ranges that touch (consecutive keys,
/// mostly: cells of one tile row) are one, so most rows are one loop instead of three.
#[derive(Debug, Default, Clone, Copy)]
struct CellRanges {
    ranges: [(usize, usize); 27],
    count: usize,
    /// Candidates in all the ranges.
    total: usize,
}

impl CellRanges {
    fn around<const D: usize>(
        cell: usize,
        tiles: &Tiling<D>,
        grid: &[AxisCells; D],
        cell_start: &[u32],
    ) -> Self {
        let centre = tiles.coords(cell);
        let mut r = Self::default();
        'cells: for k in 0..3usize.pow(D as u32) {
            let mut around = [0; D];
            let mut digits = k;
            for d in 0..D {
                let offset = (digits % 3) as isize - 1;
                digits /= 3;
                let Some(c) = grid[d].neighbour(centre[d], offset) else {
                    continue 'cells;
                };
                around[d] = c;
            }
            let key = tiles.key(around);
            let (a, b) = (cell_start[key] as usize, cell_start[key + 1] as usize);
            r.total += b - a;
            if r.count > 0 && r.ranges[r.count - 1].1 == a {
                r.ranges[r.count - 1].1 = b;
            } else {
                r.ranges[r.count] = (a, b);
                r.count += 1;
            }
        }
        r
    }

    fn ranges(&self) -> &[(usize, usize)] {
        &self.ranges[..self.count]
    }
}

/// The particle a list is built for.
struct Own<const D: usize> {
    index: usize,
    pos: [f64; D],
    fluid: bool,
    /// `support + s_i`: a pair's cutoff is this plus the neighbour's share.
    reach: f64,
}

/// What the list build reads of the sorted store's candidates: positions, fluid flags and
/// (widened) shares of the skin.
struct Candidates<'a, const D: usize> {
    pos: [&'a [f64]; D],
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

impl<const D: usize> Candidates<'_, D> {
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
        own: &Own<D>,
        min_image: &[MinImage; D],
        out: &mut [u32],
    ) -> usize {
        let (first, end) = (range.start, range.end);
        assert!(
            out.len() + 1 >= end - first + LANES,
            "room for every candidate and a group's overhang"
        );
        let (pos_i, reach_i) = (own.pos.map(Lanes::splat), Lanes::splat(own.reach));
        let mut kept = 0;
        // The accepted of the `count` first candidates from `j`.
        let mut group = |j: usize, count: usize, kept: &mut usize| {
            // One bounds check a slice: the loads merge into vector loads.
            let (sc, fc) = (&self.shares[j..j + LANES], &self.fluid[j..j + LANES]);
            let dr: [Lanes; D] = std::array::from_fn(|d| {
                let coords = &self.pos[d][j..j + LANES];
                let d_pos = pos_i[d] - Lanes::new(std::array::from_fn(|k| coords[k]));
                if PERIODIC {
                    min_image[d].wrap_lanes(d_pos)
                } else {
                    d_pos
                }
            });
            let sj = Lanes::new(std::array::from_fn(|k| sc[k]));
            let cutoff = reach_i + sj;
            let mut accept = norm2_lanes(dr).simd_lt(cutoff * cutoff).to_bitmask();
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
            if tail + LANES <= self.fluid.len() {
                group(tail, end - tail, &mut kept);
            } else {
                for j in tail..end {
                    let dr: [f64; D] =
                        std::array::from_fn(|d| min_image[d].wrap(own.pos[d] - self.pos[d][j]));
                    let cutoff = own.reach + self.shares[j];
                    let accept = (norm2(dr) < cutoff * cutoff)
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

    /// [`NeighbourList::rebuild`] with scratch buffers of its own.
    fn rebuild_with_fresh_scratch<const D: usize>(
        list: &mut NeighbourList<D>,
        p: &mut Particles<D>,
        periodicity: &Periodicity<D>,
        skin: &SkinRule,
    ) {
        let mut scratch: [Vec<f64>; 4] = Default::default();
        let [a, b, c, d] = &mut scratch;
        list.rebuild(p, periodicity, skin, [a, b, c, d]);
    }

    /// Each row of the append table lists the lanes of its mask's set bits, lowest first.
    #[test]
    fn accepted_lanes_list_each_masks_bits_in_order() {
        for (mask, row) in ACCEPTED_LANES.iter().enumerate() {
            let bits: Vec<u32> = (0..LANES as u32).filter(|l| mask & (1 << l) != 0).collect();
            assert_eq!(&row[..bits.len()], &bits[..], "mask {mask:#06b}");
        }
    }

    /// A box of particles at random with random velocities, a fifth of them walls: the list
    /// against a brute-force search of all pairs, with shares of the skin by speed.
    fn check_against_brute_force<const D: usize>(
        periodicity: Periodicity<D>,
        origin: [f64; D],
        extent: [f64; D],
        count: usize,
        support: f64,
        seed: u64,
    ) {
        let mut state = seed;
        let mut p = Particles::<D>::default();
        for _ in 0..count {
            let r = std::array::from_fn(|d| origin[d] + extent[d] * uniform(&mut state));
            // A fifth of the particles are walls, whose mutual pairs are left out.
            p.push(r, 1000.0, uniform(&mut state) > 0.2);
            let k = p.len() - 1;
            for v in &mut p.vel {
                v[k] = uniform(&mut state) - 0.5;
            }
        }
        // Shares from 0 (at rest) to 0.015 (the fastest particles), walls 0.005.
        let widest = 0.015;
        let skin = SkinRule::by_speed(0.03, 0.0, widest, 0.005);
        let mut list = NeighbourList::new(support);
        rebuild_with_fresh_scratch(&mut list, &mut p, &periodicity, &skin);
        let w = f64::from(widest as f32);
        assert_eq!(list.cutoff(), (support + w) + w);
        let shares = list.shares();
        let min_image = periodicity.min_images();
        let mut pairs_found = 0;
        for i in 0..p.len() {
            assert_eq!(shares[i], skin.share(&p, i));
            let mut expected: Vec<u32> = (0..p.len() as u32)
                .filter(|&j| {
                    let j = j as usize;
                    let dr: [f64; D] =
                        std::array::from_fn(|d| min_image[d].wrap(p.pos[d][i] - p.pos[d][j]));
                    let not_wall_pair = p.fluid[i] || p.fluid[j];
                    let cutoff = support + f64::from(shares[i]) + f64::from(shares[j]);
                    j != i && not_wall_pair && norm2(dr) < cutoff * cutoff
                })
                .collect();
            let mut got = list.of(i).to_vec();
            expected.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, expected, "particle {i}");
            pairs_found += got.len();
        }
        assert!(pairs_found > 10 * p.len(), "too few pairs to be a test");
        assert_eq!(list.pair_count(), pairs_found);
        let mut ids = p.id.clone();
        ids.sort_unstable();
        assert!(ids.iter().enumerate().all(|(k, &id)| id as usize == k));
        assert_cells_are_local(&list, &p, &periodicity);
    }

    /// The grid is what keeps the search linear: a list over cells too wide still equals the
    /// brute force, only slower. Each particle must sit in its cell's range of the sorted store,
    /// and every candidate of its cell lie within two cells' widths along each axis, a cell
    /// being the cutoff wide (closed axes) or the period split into as many cells as fit at
    /// least a cutoff wide (periodic).
    fn assert_cells_are_local<const D: usize>(
        list: &NeighbourList<D>,
        p: &Particles<D>,
        periodicity: &Periodicity<D>,
    ) {
        let cutoff = list.cutoff();
        let grid: [AxisCells; D] =
            std::array::from_fn(|d| AxisCells::new(periodicity.axes[d], &p.pos[d], cutoff));
        let width = grid.map(|g| 1.0 / g.inv_size);
        for (d, axis) in periodicity.axes.iter().enumerate() {
            // `L / floor(L / cutoff)` is below `cutoff L / (L - cutoff)`.
            let most = match axis {
                Some(a) => cutoff * a.length / (a.length - cutoff),
                None => cutoff,
            };
            assert!(
                width[d] >= cutoff && width[d] <= most * (1.0 + 1e-12),
                "axis {d}: cells {} wide for a cutoff of {cutoff}",
                width[d]
            );
        }
        let min_image = periodicity.min_images();
        let cell_start = &list.cell_start;
        for i in 0..p.len() {
            let key = list
                .tiling
                .key(std::array::from_fn(|d| grid[d].cell(p.pos[d][i])));
            assert!((cell_start[key] as usize..cell_start[key + 1] as usize).contains(&i));
            let around = CellRanges::around(key, &list.tiling, &grid, cell_start);
            for &(a, b) in around.ranges() {
                for j in a..b {
                    for d in 0..D {
                        let gap = min_image[d].wrap(p.pos[d][i] - p.pos[d][j]).abs();
                        assert!(
                            gap < 2.0 * width[d] * (1.0 + 1e-12),
                            "candidate {j} of particle {i} {gap} away along axis {d}"
                        );
                    }
                }
            }
        }
    }

    /// [`check_against_brute_force`] in 2D: 1,500 particles in 2 m by 1.3 m, support 0.08 m.
    fn check_2d(periodicity: Periodicity<2>, seed: u64) {
        check_against_brute_force(periodicity, [-0.3, 0.0], [2.0, 1.3], 1500, 0.08, seed);
    }

    /// [`check_against_brute_force`] in 3D: 4,000 particles in 1 m by 0.8 m by 0.6 m, support
    /// 0.15 m (the cell grid's 27 cells around each).
    fn check_3d(periodicity: Periodicity<3>, seed: u64) {
        let (origin, extent) = ([-0.3, 0.0, 0.1], [1.0, 0.8, 0.6]);
        check_against_brute_force(periodicity, origin, extent, 4000, 0.15, seed);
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
            p.push([x, y], 1000.0, true);
        }
        let cutoff = 0.03;
        let mut list = NeighbourList::new(cutoff);
        let no_skin = SkinRule::uniform(0.0);
        rebuild_with_fresh_scratch(&mut list, &mut p, &Periodicity::default(), &no_skin);
        let (wide, all) = list.wide_chunks();
        assert!(
            wide > 0 && wide < all,
            "{wide} of {all} chunks wide: the test needs both kinds"
        );
        let mut pairs_found = 0;
        for i in (0..p.len()).step_by(97) {
            let mut expected: Vec<u32> = (0..p.len() as u32)
                .filter(|&j| {
                    let dr = [0, 1].map(|d| p.pos[d][i] - p.pos[d][j as usize]);
                    j as usize != i && norm2(dr) < cutoff * cutoff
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

    /// Positions wrap into the half-open period `[origin, origin + length)`: one period or more
    /// outside on either side, and just below the origin, where `rem_euclid` rounds to the
    /// length itself.
    #[test]
    fn positions_wrap_into_the_half_open_period() {
        let axis = PeriodicAxis {
            origin: 0.5,
            length: 2.0,
        };
        let below = 0.5 - f64::EPSILON / 4.0;
        assert!(below < 0.5);
        let mut coords = vec![below, 0.5, 2.5, 3.0, 5.25, 0.0, -3.75, 2.4375];
        wrap_positions(&mut coords, Some(axis));
        // Dyadic values, so each wrap is exact.
        assert_eq!(coords, [0.5, 0.5, 0.5, 1.0, 1.25, 2.0, 2.25, 2.4375]);
        let mut closed = vec![-7.0, 9.0];
        wrap_positions(&mut closed, None);
        assert_eq!(closed, [-7.0, 9.0]);
    }

    /// A list for no particles is empty; of three, two within the support list each other and
    /// the third, far off, lists none.
    #[test]
    fn an_isolated_particle_lists_no_neighbours() {
        let mut list = NeighbourList::<2>::new(0.1);
        assert!(list.is_empty());
        let mut p = Particles::default();
        for x in [0.0, 0.05, 1.0] {
            p.push([x, 0.0], 1000.0, true);
        }
        let no_skin = SkinRule::uniform(0.0);
        rebuild_with_fresh_scratch(&mut list, &mut p, &Periodicity::default(), &no_skin);
        assert_eq!(list.len(), 3);
        assert!(!list.is_empty());
        for i in 0..3 {
            let isolated = p.pos[0][i] == 1.0;
            assert_eq!(
                list.of(i).is_empty(),
                isolated,
                "particle at {}",
                p.pos[0][i]
            );
            assert_eq!(list.of(i).len(), usize::from(!isolated));
        }
    }

    /// A coordinate falls in the cell that holds it; one outside the grid, NaN, or one a period
    /// rounds up to the period's end, in the nearest edge cell.
    #[test]
    fn coordinates_outside_the_grid_fall_in_its_edge_cells() {
        // Cells a quarter wide from 0: [0, 0.25), ..., [1, 1.25).
        let closed = AxisCells::new(None, &[0.5, 0.0, 1.0], 0.25);
        assert_eq!(closed.count, 5);
        for (c, cell) in [
            (0.3, 1),
            (0.0, 0),
            (1.0, 4),
            (-0.1, 0),
            (f64::NAN, 0),
            (7.0, 4),
        ] {
            assert_eq!(closed.cell(c), cell, "coordinate {c}");
        }
        // Four cells in a period of 0.9; the last coordinate below 0.9 times 4 / 0.9 is 4.0.
        let axis = PeriodicAxis {
            origin: 0.0,
            length: 0.9,
        };
        let periodic = AxisCells::new(Some(axis), &[], 0.2);
        assert_eq!(periodic.count, 4);
        let last = f64::from_bits(0.9f64.to_bits() - 1);
        assert_eq!(periodic.cell(last), 3);
        assert_eq!(periodic.cell(0.5), 2);
    }

    /// Every cell of a grid has one key, and the key gives the cell back.
    fn check_tiling<const D: usize>(t: &mut Tiling<D>, counts: [usize; D]) {
        t.update(counts);
        let mut seen = std::collections::HashSet::new();
        for cell in crate::lattice::block(counts) {
            let key = t.key(cell);
            assert!(key < t.keys());
            assert_eq!(t.coords(key), cell);
            assert!(seen.insert(key));
        }
    }

    /// Also for a tiling reused as the grid changes shape (each rebuild updates the list's).
    #[test]
    fn tiling_is_a_bijection() {
        let mut t = Tiling::default();
        for counts in [[19, 11], [19, 11], [40, 3], [5, 26]] {
            check_tiling(&mut t, counts);
        }
        let mut t = Tiling::default();
        for counts in [[9, 13, 6], [30, 2, 5], [4, 4, 17]] {
            check_tiling(&mut t, counts);
        }
    }

    /// The 2D order is the one the 2D-only core had: tiles of 8 x 8 along the Morton curve of
    /// `x` in the even bits and `y` in the odd ones; in 3D the curve interleaves three ways.
    #[test]
    fn the_2d_tiling_is_the_morton_order_of_8_by_8_tiles() {
        let mut t = Tiling::<2>::default();
        t.update([40, 20]);
        assert_eq!(morton([0b101, 0b011]), 0b01_10_11);
        // In 3D bit `b` of axis `d` goes to bit `3 b + d`, to the 21 bits an axis a u64 holds.
        assert_eq!(morton([0b11, 0, 0b10]), 0b101_001);
        assert_eq!(morton([0, 1 << 20, 0]), 1 << 61);
        assert_eq!(t.key([0, 0]), 0);
        assert_eq!(t.key([7, 0]), 7);
        assert_eq!(t.key([0, 1]), 8);
        // Tile (1, 0) is second on the curve, tile (0, 1) third, tile (1, 1) fourth.
        assert_eq!(t.key([8, 0]), 64);
        assert_eq!(t.key([0, 8]), 128);
        assert_eq!(t.key([9, 9]), 3 * 64 + 9);
    }

    #[test]
    fn equals_brute_force_open() {
        check_2d(Periodicity::default(), 1);
    }

    #[test]
    fn equals_brute_force_periodic_x() {
        let x = Some(PeriodicAxis {
            origin: -0.3,
            length: 2.0,
        });
        check_2d(Periodicity { axes: [x, None] }, 2);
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
        check_2d(Periodicity { axes: [x, y] }, 3);
    }

    #[test]
    fn equals_brute_force_in_3d_open_and_periodic() {
        check_3d(Periodicity::default(), 4);
        let x = Some(PeriodicAxis {
            origin: -0.3,
            length: 1.0,
        });
        let y = Some(PeriodicAxis {
            origin: 0.0,
            length: 0.8,
        });
        check_3d(Periodicity { axes: [x, y, None] }, 5);
        let z = Some(PeriodicAxis {
            origin: 0.1,
            length: 0.6,
        });
        check_3d(
            Periodicity {
                axes: [None, None, z],
            },
            6,
        );
    }
}
