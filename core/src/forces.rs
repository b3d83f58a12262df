//! The force evaluation's pair pass (paper eq. 7-8): each particle sums over its own
//! neighbours (gather form), `LANES` neighbours at a time in SIMD, from packed records, in `D`
//! dimensions (a constant of every loop: 2D compiles to the 2D core it always was).

use rayon::prelude::*;

use super::diffusion::{
    DensityDiffusion, DiffusionModel, NoDiffusion, Pair as DiffusionPair, WithDiffusion,
};
use super::kernel::WendlandC2;
use super::lanes::{lane_sum, transpose4, Lanes, LANES};
use super::neighbours::{MinImage, NeighbourIndex, NeighbourList, Neighbours};
use super::particles::{axis_chunks_mut, Particles};
use super::vector::{dot_lanes, norm2, vertical};
use super::viscosity::PairViscosity;

/// What a pair loop reads of a neighbour: position, velocity, `1 / rho` (for `V_j = m / rho_j`),
/// `p / rho^2`, `rho` and whether it is fluid, as rows of four values (one vector load each):
/// `[r, v, 1 / rho, p / rho^2, rho, fluid (1) or wall (0)]`, `2 D + 4` values in `D` rows
/// (2D: `[x, y, vx, vy]`, `[1 / rho, p / rho^2, rho, fluid]`, one 64-byte cache line; 3D: three
/// rows, the last two values zero, 128 bytes with the alignment). No division is left in the
/// loops for these, and a neighbour costs one cache line (two in 3D) instead of one per field.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(super) struct Packed<const D: usize> {
    rows: [[f64; 4]; D],
}

impl<const D: usize> Default for Packed<D> {
    fn default() -> Self {
        Self {
            rows: [[0.0; 4]; D],
        }
    }
}

impl<const D: usize> Packed<D> {
    /// The `2 D + 4` values fit in `D` rows of four for `D` = 2 and 3.
    const FITS: () = assert!(D == 2 || D == 3, "the core is two- or three-dimensional");
    /// Index of `1 / rho` (then `p / rho^2`, `rho`, the fluid flag).
    const AUX: usize = 2 * D;

    #[inline(always)]
    fn value(&self, k: usize) -> f64 {
        self.rows[k / 4][k % 4]
    }

    #[inline(always)]
    fn set(&mut self, k: usize, value: f64) {
        self.rows[k / 4][k % 4] = value;
    }

    /// Position and velocity.
    #[inline(always)]
    pub(super) fn set_kinematics(&mut self, r: [f64; D], v: [f64; D]) {
        let () = Self::FITS;
        for d in 0..D {
            self.set(d, r[d]);
            self.set(D + d, v[d]);
        }
    }

    /// `[1 / rho, p / rho^2, rho, 1 for fluid or 0 for a wall]`.
    #[inline(always)]
    pub(super) fn set_aux(&mut self, aux: [f64; 4]) {
        for (k, value) in aux.into_iter().enumerate() {
            self.set(Self::AUX + k, value);
        }
    }

    /// A record far below any floor, of density `1000` and no pressure: the mirror's padding
    /// lanes, whose ghosts lie outside every support.
    pub(super) fn far_below() -> Self {
        let mut far = Self::default();
        far.set(vertical(D), -1.0e6);
        far.set_aux([1.0e-3, 0.0, 1.0e3, 0.0]);
        far
    }
}

/// A wall whose fluid neighbours' kernel sum `sum_j V_j W_ij` is at most this is dry (the sum
/// less the padding lanes' exact `W(0) / rho_i` leaves round-off when nothing is in the support).
const DRY_SUM: f64 = 1e-9;

/// Particles per parallel work item of the pair loops.
const CHUNK: usize = 256;

/// Most chunks one task runs before the rest can be taken by an idle thread: rayon's own
/// splitting leaves tasks of up to a quarter of the particles on two threads, and a thread
/// delayed in one (a busy host, a dense region) holds up the whole pass.
const CHUNKS_PER_TASK: usize = 4;

/// Constants of one force evaluation.
pub(super) struct PairContext<V, const D: usize> {
    pub(super) kernel: WendlandC2<D>,
    pub(super) mass: f64,
    /// The minimum image of each axis.
    pub(super) min_image: [MinImage; D],
    pub(super) gravity: [f64; D],
    pub(super) visc: V,
    /// Density diffusion: `delta h c` (m^2/s) and the hydrostatic density gradient it discounts
    /// (kg/m^4, Fourtakas' only); `eta^2 = 0.01 h^2` (m^2) of the viscosity and diffusion.
    pub(super) delta_h_c: f64,
    pub(super) hydrostatic_gradient: f64,
    pub(super) eta2: f64,
    /// Height of a symmetric (mirror) floor ([`ghosts`], the mirror floor), if the case has one (m).
    pub(super) mirror_floor: Option<f64>,
}

/// What one particle's pair loop sums over its neighbours (before the factor `m C`, or `m` for
/// the kernel sum): the velocity divergence, the acceleration, the kernel sum and density
/// diffusion, one partial sum per lane.
#[derive(Clone, Copy)]
pub(super) struct Sums<const D: usize> {
    pub(super) div: Lanes,
    pub(super) acc: [Lanes; D],
    pub(super) kernel: Lanes,
    pub(super) diffusion: Lanes,
}

impl<const D: usize> Sums<D> {
    pub(super) const ZERO: Self = Self {
        div: Lanes::ZERO,
        acc: [Lanes::ZERO; D],
        kernel: Lanes::ZERO,
        diffusion: Lanes::ZERO,
    };

    /// Adds `other` to these sums, lane by lane.
    fn add(&mut self, other: &Self) {
        self.div += other.div;
        for (a, b) in self.acc.iter_mut().zip(other.acc) {
            *a += b;
        }
        self.kernel += other.kernel;
        self.diffusion += other.diffusion;
    }
}

/// The SPH sums in gather form, each particle over its own neighbours, `LANES` neighbours at a
/// time (deterministic whatever the thread count and SIMD width: each lane accumulates its own
/// sum, and the lanes are added in a fixed order):
/// - `DENSITY`: velocity divergence (eq. 7) `div_i = sum_j V_j (v_j - v_i) . grad_i W_ij` and
///   density rate (eq. 8) `drho_i = -rho_i div_i`, for all particles;
/// - `FORCE`: acceleration (eq. 8)
///   `a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij + viscosity + g` for fluid
///   particles (walls stay at zero);
/// - `Df` (with `DENSITY`, a [`DiffusionModel`]): the density diffusion term
///   added to the fluid's `drho_i` (not to `div_i`, which stays the velocity divergence).
///
/// A neighbour group shorter than `LANES` is padded with `i` itself, whose contribution is
/// exactly zero (`r_i - r_i = 0`, `v_i - v_i = 0`). Returns the largest fluid acceleration
/// magnitude (0 without `FORCE`).
///
/// One function of about 130 lines: the per-particle body reads one set of lane sums into each
/// output (divergence, density rate, diffusion, completeness, acceleration), each a branch on a
/// const generic that the compiler removes where it is off, so the pass is compiled once per
/// combination with its sums in registers.
pub(super) fn interact<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    Df: DiffusionModel,
    const D: usize,
>(
    ctx: &PairContext<V, D>,
    list: &NeighbourList<D>,
    p: &mut Particles<D>,
    packed: &[Packed<D>],
) -> f64 {
    let Particles {
        fluid,
        acc,
        drho,
        div,
        completeness,
        ..
    } = p;
    let fluid = &*fluid;
    let n = packed.len();
    assert!(
        fluid.len() == n && list.len() == n,
        "particle arrays and neighbour list disagree in length"
    );
    let mass = ctx.mass;
    // The sums of gradient terms leave out the kernel's constant `C`
    // ([`WendlandC2::grad_shape_or_zero`]).
    let mass_grad = mass * ctx.kernel.grad_scale();
    let self_weight = ctx.kernel.value(0.0);
    let max_a2 = div
        .par_chunks_mut(CHUNK)
        .zip(drho.par_chunks_mut(CHUNK))
        .zip(axis_chunks_mut(acc, CHUNK))
        .zip(completeness.par_chunks_mut(CHUNK))
        .enumerate()
        .with_max_len(CHUNKS_PER_TASK)
        .map(|(chunk, (((div_c, drho_c), mut acc_c), completeness_c))| {
            let mut max_a2: f64 = 0.0;
            let base = chunk * CHUNK;
            for k in 0..div_c.len() {
                let i = base + k;
                let active = DENSITY || (FORCE && fluid[i]);
                if !active {
                    for a in &mut acc_c {
                        a[k] = 0.0;
                    }
                    continue;
                }
                let own = Own::new(&packed[i]);
                let neighbours = list.of(i);
                // A wall's acceleration stays zero: it needs the density sum, and the kernel
                // sum of its (fluid) neighbours to tell whether it is wet.
                let sums = if fluid[i] || !DENSITY {
                    let mut sums = neighbour_sums::<V, DENSITY, FORCE, SHEPARD, Df, false, D>(
                        ctx, &own, packed, i, neighbours, 0.0,
                    );
                    // Only fluid reaches here: walls take the density-only sums below, or
                    // are skipped without `DENSITY`.
                    if let Some(floor) = ctx.mirror_floor {
                        if own.height - floor < ctx.kernel.support() {
                            let ghosts = neighbour_sums::<V, DENSITY, FORCE, SHEPARD, Df, true, D>(
                                ctx, &own, packed, i, neighbours, floor,
                            );
                            sums.add(&ghosts);
                        }
                    }
                    sums
                } else {
                    neighbour_sums::<V, true, false, true, NoDiffusion, false, D>(
                        ctx, &own, packed, i, neighbours, 0.0,
                    )
                };
                // The padding lanes added W(0) / rho_i each.
                let pads = (LANES - neighbours.len() % LANES) % LANES;
                if DENSITY {
                    // (v_j - v_i) = -dv
                    let d = -mass_grad * lane_sum(sums.div);
                    div_c[k] = d;
                    drho_c[k] = -own.rho * d;
                    if Df::ACTIVE && fluid[i] {
                        drho_c[k] += ctx.delta_h_c * mass_grad * lane_sum(sums.diffusion);
                    }
                }
                if DENSITY && SHEPARD && fluid[i] {
                    // i itself counts once.
                    completeness_c[k] = mass
                        * (lane_sum(sums.kernel) + (1.0 - pads as f64) * self_weight / own.rho);
                }
                if DENSITY && !fluid[i] {
                    // 1 for a wet wall, 0 for a dry one (no fluid inside its support).
                    let fluid_sum =
                        mass * (lane_sum(sums.kernel) - pads as f64 * self_weight / own.rho);
                    completeness_c[k] = if fluid_sum > DRY_SUM { 1.0 } else { 0.0 };
                }
                if FORCE {
                    if fluid[i] {
                        let a: [f64; D] = std::array::from_fn(|d| {
                            mass_grad * lane_sum(sums.acc[d]) + ctx.gravity[d]
                        });
                        for (acc, a) in acc_c.iter_mut().zip(a) {
                            acc[k] = a;
                        }
                        max_a2 = max_a2.max(norm2(a));
                    } else {
                        for a in &mut acc_c {
                            a[k] = 0.0;
                        }
                    }
                }
            }
            max_a2
        })
        .reduce(|| 0.0, f64::max);
    max_a2.sqrt()
}

/// [`interact`] with `DENSITY`, compiled once per density diffusion model (the run's
/// `diffusion`, [`DensityDiffusion::visit`]): the default (none) pays nothing for the others.
pub(super) fn interact_density<
    V: PairViscosity,
    const FORCE: bool,
    const SHEPARD: bool,
    const D: usize,
>(
    diffusion: &DensityDiffusion,
    ctx: &PairContext<V, D>,
    list: &NeighbourList<D>,
    p: &mut Particles<D>,
    packed: &[Packed<D>],
) -> f64 {
    struct DensityPass<'a, V, const FORCE: bool, const SHEPARD: bool, const D: usize> {
        ctx: &'a PairContext<V, D>,
        list: &'a NeighbourList<D>,
        p: &'a mut Particles<D>,
        packed: &'a [Packed<D>],
    }
    impl<V: PairViscosity, const FORCE: bool, const SHEPARD: bool, const D: usize> WithDiffusion
        for DensityPass<'_, V, FORCE, SHEPARD, D>
    {
        type Output = f64;
        fn with<Df: DiffusionModel>(self, _: Df) -> f64 {
            interact::<V, true, FORCE, SHEPARD, Df, D>(self.ctx, self.list, self.p, self.packed)
        }
    }
    diffusion.visit(DensityPass::<V, FORCE, SHEPARD, D> {
        ctx,
        list,
        p,
        packed,
    })
}

/// The state of particle i, broadcast to all lanes.
pub(super) struct Own<const D: usize> {
    rho: f64,
    /// Its height (m).
    pub(super) height: f64,
    r: [Lanes; D],
    v: [Lanes; D],
    rho4: Lanes,
    p_term: Lanes,
}

impl<const D: usize> Own<D> {
    #[inline(always)]
    fn new(me: &Packed<D>) -> Self {
        let aux = Packed::<D>::AUX;
        Self {
            rho: me.value(aux + 2),
            height: me.value(vertical(D)),
            r: std::array::from_fn(|d| Lanes::splat(me.value(d))),
            v: std::array::from_fn(|d| Lanes::splat(me.value(D + d))),
            rho4: Lanes::splat(me.value(aux + 2)),
            p_term: Lanes::splat(me.value(aux + 1)),
        }
    }
}

/// The [`Sums`] of particle `i` (`own`) over its `neighbours`, in either storage of the
/// list; with `MIRROR`, over their ghosts and its own in the mirror floor at height `floor`
/// ([`ghosts`], the mirror floor).
#[inline(always)]
fn neighbour_sums<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    Df: DiffusionModel,
    const MIRROR: bool,
    const D: usize,
>(
    ctx: &PairContext<V, D>,
    own: &Own<D>,
    packed: &[Packed<D>],
    i: usize,
    neighbours: Neighbours,
    floor: f64,
) -> Sums<D> {
    let closed = !ctx.min_image.iter().any(MinImage::is_periodic);
    // One storage of the list or the other, the list's own sums or the ghosts' (`MIRROR` is a
    // constant: each instance keeps one branch).
    match neighbours {
        Neighbours::Narrow { base, offsets } if MIRROR => {
            ghosts::<V, DENSITY, FORCE, SHEPARD, Df, D, _>(
                ctx, own, packed, i, base, offsets, floor,
            )
        }
        Neighbours::Wide(indices) if MIRROR => {
            ghosts::<V, DENSITY, FORCE, SHEPARD, Df, D, _>(ctx, own, packed, i, 0, indices, floor)
        }
        // Both axes closed (the dam break): no minimum image, nor its test in each group.
        _ if closed => {
            list_sums::<V, DENSITY, FORCE, SHEPARD, Df, false, D>(ctx, own, packed, i, neighbours)
        }
        _ => list_sums::<V, DENSITY, FORCE, SHEPARD, Df, true, D>(ctx, own, packed, i, neighbours),
    }
}

/// [`sums_over`] in either storage of the list.
#[inline(always)]
fn list_sums<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    Df: DiffusionModel,
    const PERIODIC: bool,
    const D: usize,
>(
    ctx: &PairContext<V, D>,
    own: &Own<D>,
    packed: &[Packed<D>],
    i: usize,
    neighbours: Neighbours,
) -> Sums<D> {
    match neighbours {
        Neighbours::Narrow { base, offsets } => {
            sums_over::<V, DENSITY, FORCE, SHEPARD, Df, PERIODIC, D, _>(
                ctx, own, packed, i, base, offsets,
            )
        }
        Neighbours::Wide(indices) => sums_over::<V, DENSITY, FORCE, SHEPARD, Df, PERIODIC, D, _>(
            ctx, own, packed, i, 0, indices,
        ),
    }
}

/// [`neighbour_sums`] over the neighbours `base + neighbours[k]`, `LANES` at a time.
#[inline(always)]
fn sums_over<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    Df: DiffusionModel,
    const PERIODIC: bool,
    const D: usize,
    N: NeighbourIndex,
>(
    ctx: &PairContext<V, D>,
    own: &Own<D>,
    packed: &[Packed<D>],
    i: usize,
    base: u32,
    neighbours: &[N],
) -> Sums<D> {
    let base = base as usize;
    let mut sums = Sums::ZERO;
    // Whole groups index the records straight from the list (a group of unknown length went
    // through a buffer on the stack, on the loads' critical path: measured slower).
    let groups = neighbours.chunks_exact(LANES);
    let rest = groups.remainder();
    for group in groups {
        let js = std::array::from_fn(|l| base + group[l].get());
        accumulate::<V, DENSITY, FORCE, SHEPARD, Df, PERIODIC, D>(ctx, own, packed, js, &mut sums);
    }
    if !rest.is_empty() {
        // Lanes past the end of the list point at the particle itself, whose contribution is
        // exactly zero.
        let js = std::array::from_fn(|l| rest.get(l).map_or(i, |j| base + j.get()));
        accumulate::<V, DENSITY, FORCE, SHEPARD, Df, PERIODIC, D>(ctx, own, packed, js, &mut sums);
    }
    sums
}

/// Adds the contributions of the neighbours `js` (one per lane) of particle `own` to `sums`.
#[inline(always)]
fn accumulate<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    Df: DiffusionModel,
    const PERIODIC: bool,
    const D: usize,
>(
    ctx: &PairContext<V, D>,
    own: &Own<D>,
    packed: &[Packed<D>],
    js: [usize; LANES],
    sums: &mut Sums<D>,
) {
    debug_assert!(js.iter().all(|&j| j < packed.len()));
    // SAFETY: every index in the neighbour list, and the padding `i`, is below the particle
    // count, the length of `packed` (`interact` checks that the list and the packed copy
    // describe the same store).
    let nb: [&Packed<D>; LANES] = std::array::from_fn(|l| unsafe { packed.get_unchecked(js[l]) });
    accumulate_records::<V, DENSITY, FORCE, SHEPARD, Df, PERIODIC, false, D>(
        ctx, own, nb, 0.0, sums,
    );
}

/// [`accumulate`] of the neighbours' records `nb` (the minimum image only with `PERIODIC`, which
/// must be set when any axis is periodic), or with `MIRROR` of their ghosts in the mirror floor
/// at height `floor` ([`ghosts`], the mirror floor): the height `2 floor - z_j`, the vertical velocity
/// reversed, the rest the neighbour's.
///
/// About 90 lines, one pair formula for all the sums of a group of `LANES` neighbours: the
/// distance, kernel gradient and shared division are computed once and every term reads them.
#[inline(always)]
pub(super) fn accumulate_records<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    Df: DiffusionModel,
    const PERIODIC: bool,
    const MIRROR: bool,
    const D: usize,
>(
    ctx: &PairContext<V, D>,
    own: &Own<D>,
    nb: [&Packed<D>; LANES],
    floor: f64,
    sums: &mut Sums<D>,
) {
    // Each row of the four records transposed: column `k` holds value `k` of each neighbour.
    let rows: [[Lanes; 4]; D] =
        std::array::from_fn(|row| transpose4(std::array::from_fn(|l| &nb[l].rows[row])));
    let column = |k: usize| rows[k / 4][k % 4];
    let aux = Packed::<D>::AUX;
    let (inv_rho_j, p_term_j, rho_j, fluid_j) = (
        column(aux),
        column(aux + 1),
        column(aux + 2),
        column(aux + 3),
    );
    let up = vertical(D);
    let mut rj: [Lanes; D] = std::array::from_fn(column);
    let mut vj: [Lanes; D] = std::array::from_fn(|d| column(D + d));
    // `dz_source` is the height difference to the neighbour itself: a ghost carries its
    // source's density, so the hydrostatic part of density diffusion is the source's.
    let dz_source = own.r[up] - rj[up];
    if MIRROR {
        rj[up] = Lanes::splat(2.0 * floor) - rj[up];
        vj[up] = -vj[up];
    }
    let dr: [Lanes; D] = std::array::from_fn(|d| {
        let delta = own.r[d] - rj[d];
        // Ghosts lie below a closed vertical axis; the minimum image is the list's own.
        if PERIODIC && !(MIRROR && d == up) {
            ctx.min_image[d].wrap_lanes(delta)
        } else {
            delta
        }
    });
    let dz_source = if MIRROR { dz_source } else { dr[up] };
    let dv: [Lanes; D] = std::array::from_fn(|d| own.v[d] - vj[d]);
    let r2 = dot_lanes(dr, dr);
    let r = r2.sqrt();
    // `F / C`, zero beyond the support: listed pairs just outside add nothing. The sums are
    // before the factor `C`, which `interact` applies with the mass.
    let f = ctx.kernel.grad_shape_or_zero(r);
    // The one division of a pair, shared by the viscosity and density diffusion (unused, and
    // compiled out, where neither is on).
    let rho_sum = own.rho4 + rho_j;
    let inv_den = Lanes::ONE / (rho_sum * (r2 + Lanes::splat(ctx.eta2)));
    if DENSITY {
        sums.div = (dot_lanes(dv, dr) * f).mul_add(inv_rho_j, sums.div);
    }
    if DENSITY && SHEPARD {
        sums.kernel = ctx.kernel.value_or_zero(r).mul_add(inv_rho_j, sums.kernel);
    }
    if DENSITY && Df::ACTIVE {
        let pair = DiffusionPair {
            rho_i: own.rho4,
            rho_j,
            inv_rho_j,
            dy: dz_source,
            regularised: r2 * rho_sum * inv_den,
            f,
            fluid_j,
        };
        sums.diffusion += Df::pair(ctx.hydrostatic_gradient, &pair);
    }
    if FORCE {
        let p_terms = own.p_term + p_term_j;
        let [along_dr, along_dv] = ctx.visc.momentum(dv, dr, r2, f, inv_den, p_terms);
        for d in 0..D {
            sums.acc[d] = along_dr.mul_add(dr[d], sums.acc[d]);
        }
        if V::ALONG_DV {
            for d in 0..D {
                sums.acc[d] = along_dv.mul_add(dv[d], sums.acc[d]);
            }
        }
    }
}

// The mirror floor.
// The symmetric (mirror) floor of the paper's hydrostatic column (section 4.1, Fig. 1: "periodic
// at the vertical and symmetric at the bottom boundaries"), `case.bottom = "mirror"`.
//
// Each fluid particle `j` within the kernel's support of the floor plane `z = z_f` (`z` the
// vertical axis: y in 2D) has a ghost `j'` at the height `2 z_f - z_j` with the velocity
// reflected, its vertical component reversed and the horizontal ones kept (a free-slip floor),
// and `j`'s mass, density and pressure.
// Ghosts are not stored. A fluid particle `i` near the floor adds the pairs `(i, j')` for the
// `j` of its own neighbour list and its own ghost `i'`: both above the floor, `|r_i - r_j'| >=
// |r_i - r_j|`, so every ghost within reach is the image of a listed neighbour and the Verlet
// list's skin covers ghosts as it covers their sources.
//
// Ghost pairs enter every sum of the pair pass: the divergence and continuity (eq. 7-8), the
// pressure and viscous force, the kernel completeness, and density diffusion, whose
// hydrostatic part (Fourtakas') is the source's: a ghost carries `j`'s density, the density at
// `j`'s depth. A mirror has no wall particles; wall particles get no ghosts.
//
// What the mirror gets wrong, and the reason DBC walls exist: the ghosts' pressure is the
// fluid's reflected, so the pressure gradient across the floor is zero in the SPH sum where
// the hydrostatic one is `rho g`; the bottom layer carries less than its weight and settles
// until the density jump makes up for it (measured in `results/paper-hydrostatic`).

/// The [`Sums`] (as `forces::neighbour_sums`, which calls this with `MIRROR`) of fluid
/// particle `i` (`own`) over the ghosts in the floor at height `floor` of its neighbours
/// `base + neighbours[k]` and of itself.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn ghosts<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    Df: DiffusionModel,
    const D: usize,
    N: NeighbourIndex,
>(
    ctx: &PairContext<V, D>,
    own: &Own<D>,
    packed: &[Packed<D>],
    i: usize,
    base: u32,
    neighbours: &[N],
    floor: f64,
) -> Sums<D> {
    let base = base as usize;
    let mut sums = Sums::ZERO;
    let far = Packed::far_below();
    let record = |j: usize| -> &Packed<D> { &packed[j] };
    for group in neighbours.chunks(LANES) {
        let nb: [&Packed<D>; LANES] =
            std::array::from_fn(|l| group.get(l).map_or(&far, |j| record(base + j.get())));
        accumulate_records::<V, DENSITY, FORCE, SHEPARD, Df, true, true, D>(
            ctx, own, nb, floor, &mut sums,
        );
    }
    // Its own ghost, at 2 (z_i - floor) below it.
    let nb = [record(i), &far, &far, &far];
    accumulate_records::<V, DENSITY, FORCE, SHEPARD, Df, true, true, D>(
        ctx, own, nb, floor, &mut sums,
    );
    sums
}
