//! The plain parameters of one run, fully resolved: the domain's bounds, the physical and
//! numerical parameters (`SimParams`) and the choice of integrator. Below every model that reads
//! them, so that a model never climbs up to the simulation for its parameters.

use super::boundary::WallPressure;
use super::diffusion::DensityDiffusion;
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
        let inside = |d: usize| periodic[d] || (r[d] >= self.min[d] && r[d] <= self.max[d]);
        let up = vertical(D);
        let inside_horizontally = (0..up).all(inside);
        if inside_horizontally && inside(up) {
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

/// Time integration scheme (`numerics.integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Symplectic position-Verlet predictor-corrector (as DualSPHysics' "Symplectic"): a half
    /// step, forces at the half step, a full step; density closed with
    /// `rho^{n+1} = rho^n (2 - e) / (2 + e)`, `e = -(drho/dt)^{n+1/2} dt / rho^{n+1/2}`.
    /// Two force evaluations per step. Without damping its grid-scale acoustic amplification is
    /// 1.0003 per step at CFL 0.2 (docs/stability.md); any viscosity or `K_d` makes it stable,
    /// within the time step's diffusive branch.
    Symplectic,
    /// The paper's scheme, eq. 10-11: velocity Verlet for position and velocity, forward Euler for
    /// density and for the integral (eq. 20). One force evaluation per step; the density rate and
    /// viscosity at the new positions use the predicted velocity `v^n + dt a^n`. Kept for
    /// reproduction: undamped acoustic modes grow under it (NOTES.md).
    PaperVerlet,
    /// Kick-drift-kick leapfrog (velocity Verlet) for velocity, density and position, one force
    /// evaluation per step: half a kick `v + dt/2 a^n`, `rho + dt/2 drho^n`, a drift
    /// `x^{n+1} = x^n + dt v^{n+1/2}`, the evaluation at the end of the step with velocity and
    /// density predicted by the rest of the old kick (`v^n + dt a^n`, `rho^n + dt drho^n`), and
    /// the second half kick with its rates; the integral (eq. 20) by the midpoint rule. Unlike
    /// the paper's scheme (eq. 10-11) the density is kicked like the velocity, so an undamped
    /// grid-scale acoustic mode is amplified by 1.0007 per step at CFL 0.2 (the paper's scheme
    /// 1.013, the symplectic 1.0003); on the lattice the cases' viscosity keeps it stable to
    /// CFL 0.35, but Tait's dam break grows its divergence in a wall jet at CFL 0.2, so `auto`
    /// takes it only with a derivative term (docs/stability.md).
    KickDriftKick,
}

impl Integrator {
    /// The name `numerics.integrator` gives it.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Symplectic => "symplectic",
            Integrator::PaperVerlet => "paper-verlet",
            Integrator::KickDriftKick => "kick-drift-kick",
        }
    }

    /// Force evaluations a step takes.
    pub fn evaluations_per_step(self) -> u32 {
        match self {
            Integrator::Symplectic => 2,
            Integrator::PaperVerlet | Integrator::KickDriftKick => 1,
        }
    }
}
