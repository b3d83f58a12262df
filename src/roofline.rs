//! The roofline of the pair pass (`pidsph bench --roofline`, docs/performance.md): the machine's
//! ceilings measured here (fused multiply-adds in four and in eight lanes, a stream copy and
//! triad), the pair pass's floating-point operations and bytes a pair counted from
//! `core/src/forces.rs`, and the fraction of the ceiling a benchmark's run reaches.

use std::time::Instant;

use crate::error::Result;

/// What the machine can do, per thread, when `threads` threads run at once.
#[derive(Debug, Clone, Copy)]
pub struct Ceilings {
    pub threads: usize,
    /// Floating-point operations a second (a fused multiply-add counts two) in four-lane
    /// (256-bit) registers, the pair pass's width.
    pub flops_4: f64,
    /// The same in eight-lane (512-bit) registers.
    pub flops_8: f64,
    /// Square roots and divisions a second, one of each at a time, in four lanes: the pair's
    /// distance and its shared division go to the same unit, so this bounds the pairs a
    /// second whatever else the pair costs.
    pub sqrt_div: f64,
    /// Bytes a second of `a = b` over arrays far larger than the caches (read and write).
    pub copy: f64,
    /// Bytes a second of `a = b + s c` (two reads, one write).
    pub triad: f64,
}

/// Floating-point operations of one listed pair of fluid particles in the pass that takes the
/// density rate and the force together, with artificial viscosity and without density
/// diffusion, the Shepard sum or periodic axes (the benchmark's dam breaks), as
/// `accumulate_records` and `Artificial::momentum` write them (an FMA two, a minimum or maximum
/// one, a square root and a division one each): `dr` and `dv` D each, `r^2` 2D - 1, `r` 1, the
/// kernel gradient's shape 5, the shared division with `rho_i + rho_j` and `r^2 + eta^2` 4, the
/// divergence 2D + 2, `p_i/rho_i^2 + p_j/rho_j^2` 1, the viscous and pressure coefficient
/// 2D + 4, the acceleration 2D: 10 D + 16 (36 in 2D, 46 in 3D). A wall's pairs take the
/// density's terms alone (about 6 D + 8), so over a tank with walls the flops a second below
/// are an upper bound.
pub const fn flops_per_pair(dimensions: usize) -> f64 {
    (10 * dimensions + 16) as f64
}

/// Bytes a pair loads: the neighbour's packed record (`D` rows of four f64: position,
/// velocity, `1/rho`, `p/rho^2`, `rho`, the fluid flag) and its two-byte offset in the list.
/// Neighbours are near in memory (the particles are sorted by cell), so most of it comes from
/// the first two cache levels; what comes from memory is a particle's own record, its list and
/// its outputs, once an evaluation.
pub const fn bytes_per_pair(dimensions: usize) -> f64 {
    (32 * dimensions + 2) as f64
}

/// Measures the ceilings on `threads` threads at once (each figure per thread).
pub fn measure(threads: usize) -> Result<Ceilings> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::input_error!("cannot start {threads} threads: {e}"))?;
    let per_thread = |rates: Vec<f64>| rates.iter().sum::<f64>() / rates.len() as f64;
    let flops_4 = per_thread(pool.broadcast(|_| fma_rate::<wide::f64x4, 4>()));
    let flops_8 = per_thread(pool.broadcast(|_| fma_rate::<wide::f64x8, 8>()));
    let sqrt_div = per_thread(pool.broadcast(|_| sqrt_div_rate()));
    let copy = per_thread(pool.broadcast(|_| stream_rate(Stream::Copy)));
    let triad = per_thread(pool.broadcast(|_| stream_rate(Stream::Triad)));
    Ok(Ceilings {
        threads,
        flops_4,
        flops_8,
        sqrt_div,
        copy,
        triad,
    })
}

/// The lane types of the FMA loop.
pub(crate) trait FmaLanes: Copy + std::ops::Add<Output = Self> {
    fn splat(v: f64) -> Self;
    fn fma(self, m: Self, c: Self) -> Self;
    fn total(self) -> f64;
}

impl FmaLanes for wide::f64x4 {
    fn splat(v: f64) -> Self {
        wide::f64x4::splat(v)
    }
    #[inline(always)]
    fn fma(self, m: Self, c: Self) -> Self {
        self.mul_add(m, c)
    }
    fn total(self) -> f64 {
        self.reduce_add()
    }
}

impl FmaLanes for wide::f64x8 {
    fn splat(v: f64) -> Self {
        wide::f64x8::splat(v)
    }
    #[inline(always)]
    fn fma(self, m: Self, c: Self) -> Self {
        self.mul_add(m, c)
    }
    fn total(self) -> f64 {
        self.reduce_add()
    }
}

/// Independent chains of fused multiply-adds in `T`'s lanes, no memory traffic: enough
/// chains ([`FMA_CHAINS`]) to hide the FMA's latency on two pipes, `iterations` rounds of
/// them. Returns a checksum (so that nothing is optimised away).
pub(crate) fn fma_chains<T: FmaLanes>(iterations: usize) -> f64 {
    let m = std::hint::black_box(T::splat(0.999_999));
    let c = std::hint::black_box(T::splat(1e-7));
    let mut acc: [T; FMA_CHAINS] = std::array::from_fn(|k| T::splat(k as f64));
    for _ in 0..iterations {
        for a in &mut acc {
            *a = a.fma(m, c);
        }
    }
    std::hint::black_box(acc.iter().fold(0.0, |s, a| s + a.total()))
}

/// The chains of [`fma_chains`].
pub(crate) const FMA_CHAINS: usize = 12;

/// Flops a second of [`fma_chains`] in `L` lanes. Best of three.
fn fma_rate<T: FmaLanes, const L: usize>() -> f64 {
    const ITERATIONS: usize = 40_000_000;
    (0..3)
        .map(|_| {
            let start = Instant::now();
            fma_chains::<T>(ITERATIONS);
            let seconds = start.elapsed().as_secs_f64();
            (2 * FMA_CHAINS * ITERATIONS * L) as f64 / seconds
        })
        .fold(0.0, f64::max)
}

/// Pairs of one square root and one division a second in four lanes (each lane one pair), over
/// twelve independent chains whose inputs change every iteration (so neither is hoisted out of
/// the loop), as in the pair formula: `r = sqrt(r^2)`, `1 / ((rho_i + rho_j)(r^2 + eta^2))`.
/// Best of three.
fn sqrt_div_rate() -> f64 {
    use wide::f64x4;
    const CHAINS: usize = 12;
    const ITERATIONS: usize = 4_000_000;
    (0..3)
        .map(|_| {
            let step = std::hint::black_box(f64x4::splat(1e-9));
            let mut x: [f64x4; CHAINS] = std::array::from_fn(|k| f64x4::splat(1.0 + k as f64));
            let mut acc = [f64x4::ZERO; CHAINS];
            let start = Instant::now();
            for _ in 0..ITERATIONS {
                for (x, acc) in x.iter_mut().zip(&mut acc) {
                    *x += step;
                    *acc += x.sqrt() + f64x4::ONE / *x;
                }
            }
            let seconds = start.elapsed().as_secs_f64();
            std::hint::black_box(acc.iter().fold(0.0, |s, a| s + a.reduce_add()));
            (CHAINS * ITERATIONS * 4) as f64 / seconds
        })
        .fold(0.0, f64::max)
}

#[derive(Clone, Copy)]
enum Stream {
    Copy,
    Triad,
}

/// Bytes a second of a stream kernel over three 128 MiB arrays of each thread (far beyond any
/// cache), counting the bytes the kernel reads and writes (16 a copied value, 24 a triad's).
/// Best of five.
fn stream_rate(kind: Stream) -> f64 {
    const LEN: usize = 1 << 24;
    let b = vec![1.0_f64; LEN];
    let c = vec![2.0_f64; LEN];
    let mut a = vec![0.0_f64; LEN];
    let s: f64 = std::hint::black_box(3.0);
    (0..5)
        .map(|_| {
            let start = Instant::now();
            match kind {
                Stream::Copy => a.copy_from_slice(&b),
                Stream::Triad => {
                    for ((a, b), c) in a.iter_mut().zip(&b).zip(&c) {
                        *a = s.mul_add(*c, *b);
                    }
                }
            }
            let seconds = start.elapsed().as_secs_f64();
            std::hint::black_box(&a);
            let bytes = match kind {
                Stream::Copy => 16.0,
                Stream::Triad => 24.0,
            };
            bytes * LEN as f64 / seconds
        })
        .fold(0.0, f64::max)
}
