//! The force evaluation's pair pass (paper eq. 7-8): each particle sums over its own
//! neighbours (gather form), `LANES` neighbours at a time in SIMD, from packed records.

use rayon::prelude::*;

use super::diffusion;
use super::kernel::WendlandC2;
use super::lanes::{lane_sum, transpose4, Lanes, LANES};
use super::mirror::ghosts;
use super::neighbours::{MinImage, NeighbourIndex, NeighbourList, Neighbours};
use super::particles::Particles;
use super::viscosity::PairViscosity;

/// What a pair loop reads of a neighbour, in one 64-byte cache line: position, velocity,
/// `1 / rho` (for `V_j = m / rho_j`), `p / rho^2` and `rho`. No division is left in the loops
/// for these, and a neighbour costs one cache line instead of one per field.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
pub(super) struct Packed {
    /// `[x, y, vx, vy]`.
    pub(super) kin: [f64; 4],
    /// `[1 / rho, p / rho^2, rho, 1 for fluid or 0 for a wall]`.
    pub(super) aux: [f64; 4],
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
pub(super) struct PairContext<V> {
    pub(super) kernel: WendlandC2,
    pub(super) mass: f64,
    pub(super) mx: MinImage,
    pub(super) my: MinImage,
    pub(super) gravity: [f64; 2],
    pub(super) visc: V,
    /// Density diffusion: `delta h c` (m^2/s) and the hydrostatic density gradient it discounts
    /// (kg/m^4, Fourtakas' only); `eta^2 = 0.01 h^2` (m^2) of the viscosity and diffusion.
    pub(super) delta_h_c: f64,
    pub(super) hydrostatic_gradient: f64,
    pub(super) eta2: f64,
    /// Height of a symmetric (mirror) floor ([`super::mirror`]), if the case has one (m).
    pub(super) mirror_floor: Option<f64>,
}

/// The SPH sums in gather form, each particle over its own neighbours, `LANES` neighbours at a
/// time (deterministic whatever the thread count and SIMD width: each lane accumulates its own
/// sum, and the lanes are added in a fixed order):
/// - `DENSITY`: velocity divergence (eq. 7) `div_i = sum_j V_j (v_j - v_i) . grad_i W_ij` and
///   density rate (eq. 8) `drho_i = -rho_i div_i`, for all particles;
/// - `FORCE`: acceleration (eq. 8)
///   `a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij + viscosity + g` for fluid
///   particles (walls stay at zero);
/// - `DIFFUSION` (with `DENSITY`, a [`super::diffusion`] constant): the density diffusion term
///   added to the fluid's `drho_i` (not to `div_i`, which stays the velocity divergence).
///
/// A neighbour group shorter than `LANES` is padded with `i` itself, whose contribution is
/// exactly zero (`r_i - r_i = 0`, `v_i - v_i = 0`). Returns the largest fluid acceleration
/// magnitude (0 without `FORCE`).
pub(super) fn interact<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    const DIFFUSION: u8,
>(
    ctx: &PairContext<V>,
    list: &NeighbourList,
    p: &mut Particles,
    packed: &[Packed],
) -> f64 {
    let Particles {
        fluid,
        ax,
        ay,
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
    let max_a2 =
        div.par_chunks_mut(CHUNK)
            .zip(drho.par_chunks_mut(CHUNK))
            .zip(ax.par_chunks_mut(CHUNK))
            .zip(ay.par_chunks_mut(CHUNK))
            .zip(completeness.par_chunks_mut(CHUNK))
            .enumerate()
            .with_max_len(CHUNKS_PER_TASK)
            .map(
                |(chunk, ((((div_c, drho_c), ax_c), ay_c), completeness_c))| {
                    let mut max_a2: f64 = 0.0;
                    let base = chunk * CHUNK;
                    for k in 0..div_c.len() {
                        let i = base + k;
                        let active = DENSITY || (FORCE && fluid[i]);
                        if !active {
                            ax_c[k] = 0.0;
                            ay_c[k] = 0.0;
                            continue;
                        }
                        let own = Own::new(&packed[i]);
                        let neighbours = list.of(i);
                        // A wall's acceleration stays zero: it needs the density sum, and the kernel
                        // sum of its (fluid) neighbours to tell whether it is wet.
                        let [sum_div, sum_ax, sum_ay, sum_w, sum_diffusion] =
                            if fluid[i] || !DENSITY {
                                let mut sums =
                                    neighbour_sums::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, false>(
                                        ctx, &own, packed, i, neighbours, 0.0,
                                    );
                                if let Some(floor) = ctx.mirror_floor {
                                    if fluid[i] && own.y_scalar - floor < ctx.kernel.support() {
                                        let ghosts = neighbour_sums::<
                                            V,
                                            DENSITY,
                                            FORCE,
                                            SHEPARD,
                                            DIFFUSION,
                                            true,
                                        >(
                                            ctx, &own, packed, i, neighbours, floor
                                        );
                                        for (sum, ghost) in sums.iter_mut().zip(ghosts) {
                                            *sum += ghost;
                                        }
                                    }
                                }
                                sums
                            } else {
                                neighbour_sums::<V, true, false, true, { diffusion::NONE }, false>(
                                    ctx, &own, packed, i, neighbours, 0.0,
                                )
                            };
                        // The padding lanes added W(0) / rho_i each.
                        let pads = (LANES - neighbours.len() % LANES) % LANES;
                        if DENSITY {
                            // (v_j - v_i) = -dv
                            let d = -mass_grad * lane_sum(sum_div);
                            div_c[k] = d;
                            drho_c[k] = -own.rho * d;
                            if DIFFUSION != diffusion::NONE && fluid[i] {
                                drho_c[k] += ctx.delta_h_c * mass_grad * lane_sum(sum_diffusion);
                            }
                        }
                        if DENSITY && SHEPARD && fluid[i] {
                            // i itself counts once.
                            completeness_c[k] = mass
                                * (lane_sum(sum_w) + (1.0 - pads as f64) * self_weight / own.rho);
                        }
                        if DENSITY && !fluid[i] {
                            // 1 for a wet wall, 0 for a dry one (no fluid inside its support).
                            let fluid_sum =
                                mass * (lane_sum(sum_w) - pads as f64 * self_weight / own.rho);
                            completeness_c[k] = if fluid_sum > DRY_SUM { 1.0 } else { 0.0 };
                        }
                        if FORCE {
                            if fluid[i] {
                                let a = [
                                    mass_grad * lane_sum(sum_ax) + ctx.gravity[0],
                                    mass_grad * lane_sum(sum_ay) + ctx.gravity[1],
                                ];
                                ax_c[k] = a[0];
                                ay_c[k] = a[1];
                                max_a2 = max_a2.max(a[0] * a[0] + a[1] * a[1]);
                            } else {
                                ax_c[k] = 0.0;
                                ay_c[k] = 0.0;
                            }
                        }
                    }
                    max_a2
                },
            )
            .reduce(|| 0.0, f64::max);
    max_a2.sqrt()
}

/// [`interact`] with `DENSITY`, compiled once per density-diffusion model (`kind`, a
/// [`super::diffusion`] constant): the default (none) pays nothing for the others.
pub(super) fn interact_density<V: PairViscosity, const FORCE: bool, const SHEPARD: bool>(
    kind: u8,
    ctx: &PairContext<V>,
    list: &NeighbourList,
    p: &mut Particles,
    packed: &[Packed],
) -> f64 {
    match kind {
        diffusion::MOLTENI => {
            interact::<V, true, FORCE, SHEPARD, { diffusion::MOLTENI }>(ctx, list, p, packed)
        }
        diffusion::FOURTAKAS => {
            interact::<V, true, FORCE, SHEPARD, { diffusion::FOURTAKAS }>(ctx, list, p, packed)
        }
        _ => interact::<V, true, FORCE, SHEPARD, { diffusion::NONE }>(ctx, list, p, packed),
    }
}

/// The state of particle i, broadcast to all lanes.
pub(super) struct Own {
    rho: f64,
    /// Its height (m).
    pub(super) y_scalar: f64,
    x: Lanes,
    y: Lanes,
    vx: Lanes,
    vy: Lanes,
    rho4: Lanes,
    p_term: Lanes,
}

impl Own {
    #[inline(always)]
    fn new(me: &Packed) -> Self {
        let [x, y, vx, vy] = me.kin.map(Lanes::splat);
        Self {
            rho: me.aux[2],
            y_scalar: me.kin[1],
            x,
            y,
            vx,
            vy,
            rho4: Lanes::splat(me.aux[2]),
            p_term: Lanes::splat(me.aux[1]),
        }
    }
}

/// The sums `[divergence, ax, ay, kernel sum, diffusion]` (before the factor `m C`, or `m` for
/// the kernel sum) of particle `i` (`own`) over its `neighbours`, in either storage of the
/// list; with `MIRROR`, over their ghosts and its own in the mirror floor at height `floor`
/// ([`super::mirror`]).
#[inline(always)]
fn neighbour_sums<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    const DIFFUSION: u8,
    const MIRROR: bool,
>(
    ctx: &PairContext<V>,
    own: &Own,
    packed: &[Packed],
    i: usize,
    neighbours: Neighbours,
    floor: f64,
) -> [Lanes; 5] {
    let closed = !ctx.mx.is_periodic() && !ctx.my.is_periodic();
    // One storage of the list or the other, the list's own sums or the ghosts' (`MIRROR` is a
    // constant: each instance keeps one branch).
    match neighbours {
        Neighbours::Narrow { base, offsets } if MIRROR => {
            ghosts::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, _>(
                ctx, own, packed, i, base, offsets, floor,
            )
        }
        Neighbours::Wide(indices) if MIRROR => ghosts::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, _>(
            ctx, own, packed, i, 0, indices, floor,
        ),
        // Both axes closed (the dam break): no minimum image, nor its test in each group.
        _ if closed => list_sums::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, false>(
            ctx, own, packed, i, neighbours,
        ),
        _ => list_sums::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, true>(
            ctx, own, packed, i, neighbours,
        ),
    }
}

/// [`sums_over`] in either storage of the list.
#[inline(always)]
fn list_sums<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    const DIFFUSION: u8,
    const PERIODIC: bool,
>(
    ctx: &PairContext<V>,
    own: &Own,
    packed: &[Packed],
    i: usize,
    neighbours: Neighbours,
) -> [Lanes; 5] {
    match neighbours {
        Neighbours::Narrow { base, offsets } => {
            sums_over::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, PERIODIC, _>(
                ctx, own, packed, i, base, offsets,
            )
        }
        Neighbours::Wide(indices) => {
            sums_over::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, PERIODIC, _>(
                ctx, own, packed, i, 0, indices,
            )
        }
    }
}

/// [`neighbour_sums`] over the neighbours `base + neighbours[k]`, `LANES` at a time.
#[inline(always)]
fn sums_over<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    const DIFFUSION: u8,
    const PERIODIC: bool,
    N: NeighbourIndex,
>(
    ctx: &PairContext<V>,
    own: &Own,
    packed: &[Packed],
    i: usize,
    base: u32,
    neighbours: &[N],
) -> [Lanes; 5] {
    let base = base as usize;
    let mut sums = [Lanes::ZERO; 5];
    // Whole groups index the records straight from the list (a group of unknown length went
    // through a buffer on the stack, on the loads' critical path: measured slower).
    let groups = neighbours.chunks_exact(LANES);
    let rest = groups.remainder();
    for group in groups {
        let js = std::array::from_fn(|l| base + group[l].get());
        accumulate::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, PERIODIC>(
            ctx, own, packed, js, &mut sums,
        );
    }
    if !rest.is_empty() {
        // Lanes past the end of the list point at the particle itself, whose contribution is
        // exactly zero.
        let js = std::array::from_fn(|l| rest.get(l).map_or(i, |j| base + j.get()));
        accumulate::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, PERIODIC>(
            ctx, own, packed, js, &mut sums,
        );
    }
    sums
}

/// Adds the contributions of the neighbours `js` (one per lane) of particle `own` to
/// `sums = [divergence, ax, ay, kernel sum, diffusion]` (before the factor `m C`, or `m` for the
/// kernel sum).
#[inline(always)]
fn accumulate<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    const DIFFUSION: u8,
    const PERIODIC: bool,
>(
    ctx: &PairContext<V>,
    own: &Own,
    packed: &[Packed],
    js: [usize; LANES],
    sums: &mut [Lanes; 5],
) {
    debug_assert!(js.iter().all(|&j| j < packed.len()));
    // SAFETY: every index in the neighbour list, and the padding `i`, is below the particle
    // count, the length of `packed` (`interact` checks that the list and the packed copy
    // describe the same store).
    let nb: [&Packed; LANES] = std::array::from_fn(|l| unsafe { packed.get_unchecked(js[l]) });
    accumulate_records::<V, DENSITY, FORCE, SHEPARD, DIFFUSION, PERIODIC, false>(
        ctx, own, nb, 0.0, sums,
    );
}

/// [`accumulate`] of the neighbours' records `nb` (the minimum image only with `PERIODIC`, which
/// must be set when either axis is periodic), or with `MIRROR` of their ghosts in the
/// mirror floor at height `floor` ([`super::mirror`]): position `(x_j, 2 floor - y_j)`, velocity
/// `(vx_j, -vy_j)`, the rest the neighbour's.
#[inline(always)]
pub(super) fn accumulate_records<
    V: PairViscosity,
    const DENSITY: bool,
    const FORCE: bool,
    const SHEPARD: bool,
    const DIFFUSION: u8,
    const PERIODIC: bool,
    const MIRROR: bool,
>(
    ctx: &PairContext<V>,
    own: &Own,
    nb: [&Packed; LANES],
    floor: f64,
    sums: &mut [Lanes; 5],
) {
    let [xj, yj, vxj, vyj] = transpose4([&nb[0].kin, &nb[1].kin, &nb[2].kin, &nb[3].kin]);
    let [inv_rho_j, p_term_j, rho_j, fluid_j] =
        transpose4([&nb[0].aux, &nb[1].aux, &nb[2].aux, &nb[3].aux]);
    let wrap = |m: &MinImage, d: Lanes| if PERIODIC { m.wrap_lanes(d) } else { d };
    let dx = wrap(&ctx.mx, own.x - xj);
    // `dy_source` is the height difference to the neighbour itself: a ghost carries its
    // source's density, so the hydrostatic part of density diffusion is the source's.
    let (dy, dy_source, vyj) = if MIRROR {
        let ghost_y = Lanes::splat(2.0 * floor) - yj;
        (own.y - ghost_y, own.y - yj, -vyj)
    } else {
        let dy = wrap(&ctx.my, own.y - yj);
        (dy, dy, vyj)
    };
    let dvx = own.vx - vxj;
    let dvy = own.vy - vyj;
    let r2 = dx.mul_add(dx, dy * dy);
    let r = r2.sqrt();
    // `F / C`, zero beyond the support: listed pairs just outside add nothing. The sums are
    // before the factor `C`, which `interact` applies with the mass.
    let f = ctx.kernel.grad_shape_or_zero(r);
    // The one division of a pair, shared by the viscosity and density diffusion (unused, and
    // compiled out, where neither is on).
    let rho_sum = own.rho4 + rho_j;
    let inv_den = Lanes::ONE / (rho_sum * (r2 + Lanes::splat(ctx.eta2)));
    if DENSITY {
        sums[0] = (dvx.mul_add(dx, dvy * dy) * f).mul_add(inv_rho_j, sums[0]);
    }
    if DENSITY && SHEPARD {
        sums[3] = ctx.kernel.value_or_zero(r).mul_add(inv_rho_j, sums[3]);
    }
    if DENSITY && DIFFUSION != diffusion::NONE {
        let gradient = if DIFFUSION == diffusion::FOURTAKAS {
            Lanes::splat(ctx.hydrostatic_gradient)
        } else {
            Lanes::ZERO
        };
        sums[4] += diffusion::pair_term(
            own.rho4,
            rho_j,
            inv_rho_j,
            dy_source,
            r2 * rho_sum * inv_den,
            f,
            gradient,
            fluid_j,
        );
    }
    if FORCE {
        let p_terms = own.p_term + p_term_j;
        let [along_dr, along_dv] = ctx
            .visc
            .momentum([dvx, dvy], [dx, dy], r2, f, inv_den, p_terms);
        sums[1] = along_dr.mul_add(dx, sums[1]);
        sums[2] = along_dr.mul_add(dy, sums[2]);
        if V::ALONG_DV {
            sums[1] = along_dv.mul_add(dvx, sums[1]);
            sums[2] = along_dv.mul_add(dvy, sums[2]);
        }
    }
}
