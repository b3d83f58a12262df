//! The plain parameters of one run, fully resolved: the domain's bounds, the physical and
//! numerical parameters (`SimParams`) and the choice of integrator. Below every model that reads
//! them, so that a model never climbs up to the simulation for its parameters.

use std::ops::Range;

use super::boundary::WallPressure;
use super::diffusion::DensityDiffusion;
use super::lanes::Lanes;
use super::periodic::Periodicity;
use super::vector::vertical;

/// The domain of the fluid (non-periodic axes only), in `D` dimensions, the last vertical. Where
/// the walls have a finite top, a fluid particle outside the box above `wall_top`, or above the
/// box's top, has left the tank over its walls (a splash): physics, and removed from the run,
/// as DualSPHysics excludes its out-of-domain particles. Any other particle outside the box
/// went through a wall: a numerical failure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds<const D: usize = 2> {
    /// The box's lowest corner (m).
    pub min: [f64; D],
    /// The box's highest corner (m).
    pub max: [f64; D],
    /// Height of the walls' top (m); infinite where nothing can leave over a wall.
    pub wall_top: f64,
}

/// Where a fluid particle is with respect to the domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Place {
    Inside,
    /// Left over a wall's top or out of the top of the domain.
    Escaped,
    /// Through a wall or the bottom.
    Breached,
}

impl<const D: usize> Bounds<D> {
    /// Where a fluid particle at `r` is; `periodic` axes have no bounds.
    pub(crate) fn place(&self, r: [f64; D], periodic: [bool; D]) -> Place {
        let lanes = r.map(Lanes::splat);
        let inside = |axes| self.within(&lanes, periodic, axes).to_bitmask() & 1 == 1;
        let up = vertical(D);
        let inside_horizontally = inside(0..up);
        if inside_horizontally && inside(up..D) {
            Place::Inside
        } else if self.wall_top.is_finite()
            && !periodic[up]
            && (r[up] > self.max[up] || (!inside_horizontally && r[up] > self.wall_top))
        {
            Place::Escaped
        } else {
            Place::Breached
        }
    }

    /// The lanes whose coordinates on `axes` lie within the box (closed), as a mask; a
    /// `periodic` axis has no bounds. The one test of [`Bounds::place`] and of the step's
    /// statistics, which run it on a block of particles at once.
    #[inline(always)]
    pub(crate) fn within(&self, r: &[Lanes; D], periodic: [bool; D], axes: Range<usize>) -> Lanes {
        let every = Lanes::ZERO.simd_eq(Lanes::ZERO);
        axes.filter(|&d| !periodic[d]).fold(every, |inside, d| {
            inside
                & r[d].simd_ge(Lanes::splat(self.min[d]))
                & r[d].simd_le(Lanes::splat(self.max[d]))
        })
    }
}

/// Physical and numerical parameters of one simulation, fully resolved (SI units).
#[derive(Debug, Clone)]
pub struct SimParams<const D: usize = 2> {
    /// Smoothing length h (m).
    pub h: f64,
    /// Mass of every particle (kg).
    pub mass: f64,
    /// Reference density rho0 (kg/m^3).
    pub rho0: f64,
    /// Speed of sound c (m/s).
    pub sound_speed: f64,
    /// Gravitational acceleration vector at full strength (m/s^2).
    pub gravity: [f64; D],
    /// Gravity ramps in smoothly, `g (1 - cos(pi t / T)) / 2`, over this time T (s); 0 = none.
    pub gravity_ramp: f64,
    /// CFL number of eq. 12.
    pub cfl: f64,
    /// Fraction of the derivative term's and viscosity's stability bound that the time step's
    /// diffusive branch allows ([`super::time_step`]); 0 switches the branch off (the paper's eq. 12).
    pub diffusive_cfl: f64,
    /// Smallest Verlet-list skin of a pair of fluid particles (m): each has half of it at least
    /// ([`super::skin`]; the list holds pairs closer than `2h + s_i + s_j`).
    pub skin: f64,
    /// Largest skin of a pair (m), lowered where a periodic axis is too short for it. At each
    /// rebuild each fluid particle's share is chosen from its own speed so that it lasts about
    /// [`super::skin::REBUILD_INTERVAL`] steps, within `[skin / 2, max_skin / 2]`: a still
    /// column keeps the thinnest list, and a fast particle widens only its own pairs.
    pub max_skin: f64,
    pub integrator: Integrator,
    /// The pressure law of wall particles.
    pub walls: WallPressure,
    /// Density diffusion in the continuity equation.
    pub diffusion: DensityDiffusion,
    /// The EOS reads `drho/dt` of the previous force evaluation instead of the current one,
    /// so density and forces fuse into one pass.
    pub lagged_density_rate: bool,
    /// Height of a symmetric (mirror) floor, if any (m): fluid particles near it see their
    /// ghosts ([`super::forces::ghosts`]).
    pub mirror_floor: Option<f64>,
    pub periodicity: Periodicity<D>,
    /// Box that fluid must not leave.
    pub bounds: Bounds<D>,
}

impl<const D: usize> SimParams<D> {
    /// The largest time step eq. 12 can ever give, `CFL h / c` (s).
    pub fn dt_cap(&self) -> f64 {
        self.cfl * self.h / self.sound_speed
    }
}

/// The one list of time integrators (`numerics.integrator`). Each line `Variant: module` is a
/// scheme in its own file, `core/src/simulation/integrators/<module>.rs`, whose struct
/// `Variant` implements the integrators' `Scheme` there: its name, its step, how far a particle
/// moves in it (the Verlet skin's reach), its damping limit (the time step's diffusive branch),
/// its step linearised on a lattice mode and whether `auto` may take it. Adding a scheme is
/// writing its file and its line here (docs/extending.md): the enum [`Integrator`], its names,
/// the dispatch of every one of those questions and the tests run over every scheme all come
/// from this list. Its order is `pidsph list`'s and `auto`'s (of equal cost, the first wins).
macro_rules! with_integrators {
    ($then:ident) => {
        $then! {
            KickDriftKick: kick_drift_kick,
            Symplectic: symplectic,
            PaperVerlet: paper_verlet,
        }
    };
}
pub(crate) use with_integrators;

macro_rules! integrator_enum {
    ($($variant:ident: $module:ident,)*) => {
        /// A time integration scheme (`numerics.integrator`), one of [`with_integrators`]'
        /// list; each is described in its file, `core/src/simulation/integrators/<module>.rs`.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Integrator {
            $($variant,)*
        }

        impl Integrator {
            /// Every scheme, in the list's order.
            pub const ALL: &'static [Integrator] = &[$(Integrator::$variant,)*];
        }
    };
}
with_integrators!(integrator_enum);
