//! The Verlet list's skin, a share for each particle: how wide it is, and when the list expires.
//!
//! A pair is listed when closer than `2h + s_i + s_j` ([`super::neighbours`]), where `s_i` is
//! particle `i`'s share of the skin. While no particle has moved more than its own share since
//! the build, no unlisted pair can have come inside the support `2h`: the distance of a pair
//! shrinks by at most the sum of the two displacements. Each share is sized from the particle's
//! own speed so that it lasts about [`REBUILD_INTERVAL`] steps; one skin for all, set by the
//! fastest particle, listed half again as many pairs as the support holds in the moving dam
//! break (at t = 0.8 s a jet at 11.9 m/s against a median speed of 2.6 m/s: 31.6 listed
//! neighbours a particle, 20.4 inside the support, measured).

use super::params::SimParams;
use super::particles::Particles;
use super::vector::norm2;
use crate::lanes::Lanes;

/// Steps a neighbour list should last at a particle's current speed, when its share of the skin
/// allows (the cost balance of rebuilds against longer lists, measured on the dam break).
pub const REBUILD_INTERVAL: f64 = 8.0;

/// How far a particle at speed `v` with acceleration `a` may move in a step before the step's
/// last evaluation, beyond the positions measured at its start: `per_speed v + extra`, with
/// `extra` at most `per_accel |a|`; a property of the integrator (its `Scheme::reach`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// (s)
    pub per_speed: f64,
    /// (m)
    pub extra: f64,
    /// (s^2)
    pub per_accel: f64,
}

/// The rule for the skin's shares and the list's expiry, fixed for a run.
#[derive(Debug, Clone, Copy)]
pub struct SkinRule {
    /// A share per unit speed (s): the time of `REBUILD_INTERVAL + 1/2` of the largest steps.
    per_speed: f64,
    /// Smallest and largest share of a fluid particle (m).
    min: f64,
    max: f64,
    /// The share of a wall particle (m): none in a run, where walls never move.
    wall: f64,
    /// The widest share the cell grid allows (m): a periodic axis needs three cells of the
    /// widest pair cutoff across its length; unbounded otherwise.
    hard_max: f64,
    /// How far a particle at speed `v` may move before the step's last evaluation, beyond the
    /// positions measured: `reach_per_speed v + reach_extra` (m).
    reach_per_speed: f64,
    reach_extra: f64,
    /// The schemes that evaluate at the step's end move a particle `dt^2/2 |a|` beyond
    /// `dt v`: `reach_extra` is at most this times the largest acceleration (s^2).
    reach_per_accel: f64,
}

impl SkinRule {
    /// The rule of a run: shares within `[skin / 2, max_skin / 2]` of the parameters (whose
    /// skins are of a pair, both shares), widened to twice the particle's reach where that is
    /// more (large CFL numbers, fast particles), up to what a periodic axis allows; walls never
    /// move and take none. `reach` is the run's integrator's.
    pub fn of<const D: usize>(params: &SimParams<D>, reach: Reach) -> Self {
        let dt_cap = params.dt_cap();
        let support = 2.0 * params.h;
        let hard_max = params
            .periodicity
            .axes
            .into_iter()
            .flatten()
            // Just below the limit, for the shares' rounding to `f32`.
            .map(|axis| 0.4995 * (axis.length / 3.0 - support))
            .fold(f64::INFINITY, f64::min);
        Self {
            per_speed: (REBUILD_INTERVAL + 0.5) * dt_cap,
            min: 0.5 * params.skin,
            max: 0.5 * params.max_skin,
            wall: 0.0,
            hard_max,
            reach_per_speed: reach.per_speed,
            reach_extra: reach.extra,
            reach_per_accel: reach.per_accel,
        }
    }

    /// The rule for a step whose starting rates have `max_accel` as their largest fluid
    /// acceleration (m/s^2): `dt^2 |a| / 2 <= dt_cap^2 max_accel / 2`, far below eq. 12's bound
    /// `CFL^2 h / 2` while the acoustic branch sets the step. Unknown rates keep that bound.
    pub fn at_acceleration(self, max_accel: Option<f64>) -> Self {
        let reach_extra = match max_accel {
            Some(a) => self.reach_extra.min(self.reach_per_accel * a),
            None => self.reach_extra,
        };
        Self {
            reach_extra,
            ..self
        }
    }

    /// A rule of one share for every particle, fluid or wall (for lists outside a run).
    pub fn uniform(share: f64) -> Self {
        Self {
            per_speed: 0.0,
            min: share,
            max: share,
            wall: share,
            hard_max: f64::INFINITY,
            reach_per_speed: 0.0,
            reach_extra: 0.0,
            reach_per_accel: 0.0,
        }
    }

    /// Shares of `per_speed` times the speed within `[min, max]` for fluid, `wall` for walls,
    /// and no reach beyond the positions (for tests of the list on arbitrary shares).
    #[cfg(test)]
    pub(crate) fn by_speed(per_speed: f64, min: f64, max: f64, wall: f64) -> Self {
        Self {
            per_speed,
            min,
            max,
            wall,
            hard_max: f64::INFINITY,
            reach_per_speed: 0.0,
            reach_extra: 0.0,
            reach_per_accel: 0.0,
        }
    }

    /// Particle `i`'s share of the skin (m), stored as `f32` (the list build and the expiry
    /// read the same stored value, so its rounding is part of the rule, not an error): the
    /// speed's share within `[min, max]`, or twice the particle's reach of the next step when
    /// that is wider, so that a list just built covers at least that step
    /// ([`SkinRule::uncovered`] says where even the widest share the grid allows does not).
    #[inline]
    pub fn share<const D: usize>(&self, p: &Particles<D>, i: usize) -> f32 {
        if !p.fluid[i] {
            return self.wall as f32;
        }
        let speed = norm2(p.velocity(i)).sqrt();
        let by_speed = (self.per_speed * speed).clamp(self.min, self.max);
        by_speed.max(2.0 * self.reach(speed)).min(self.hard_max) as f32
    }

    /// How far a fluid particle at `speed` may move before the step's last evaluation, beyond
    /// the positions measured (m).
    #[inline]
    fn reach(&self, speed: f64) -> f64 {
        self.reach_per_speed * speed + self.reach_extra
    }

    /// How far a fluid particle has overrun its share: positive when the list no longer covers
    /// the step ahead (`displacement` since the build and `speed` now, `share` its stored share).
    #[inline]
    pub fn overrun(&self, displacement: f64, speed: f64, share: f32) -> f64 {
        displacement + self.reach(speed) - f64::from(share)
    }

    /// Whether each lane's fluid particle surely has not overrun its share ([`SkinRule::overrun`]
    /// not positive), as a lane mask, from the squares of its displacement and speed, without a
    /// square root: with `a` the reach per speed and `S` the share less the reach's constant
    /// part, `m + a v <= S` whenever `S >= 0` and `2 (m^2 + a^2 v^2) <= S^2` (Cauchy-Schwarz).
    /// The bound is off by at most `sqrt(2)`, and a particle it does not clear is measured
    /// exactly; taking `S` a billionth of the share short keeps the clearance true through the
    /// rounding of either side (a few parts in 1e16 of the share).
    #[inline]
    pub fn surely_covered(&self, displacement2: Lanes, speed2: Lanes, share: Lanes) -> Lanes {
        let room = share * Lanes::splat(1.0 - 1e-9) - Lanes::splat(self.reach_extra);
        let a2 = Lanes::splat(self.reach_per_speed * self.reach_per_speed);
        let bound = Lanes::splat(2.0) * (displacement2 + a2 * speed2);
        room.simd_ge(Lanes::splat(0.0)) & bound.simd_le(room * room)
    }

    /// How far the widest share falls short of a particle's reach right after a build (m), the
    /// largest over the fluid; positive only where the grid caps the share (a periodic axis
    /// shorter than the step's reach needs), and then the list cannot cover the step.
    pub fn uncovered<const D: usize>(&self, p: &Particles<D>, shares: &[f32]) -> f64 {
        (0..p.len())
            .filter(|&i| p.fluid[i])
            .map(|i| {
                let speed = norm2(p.velocity(i)).sqrt();
                self.overrun(0.0, speed, shares[i])
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force over displacements and speeds around a share's edge: the square-root-free
    /// clearance never clears a particle whose exact overrun is positive, and clears every one
    /// whose displacement and reach together stay within `1/sqrt(2)` of its share less the
    /// reach's constant part (the bound's worst case, `m = a v`).
    #[test]
    fn surely_covered_never_clears_an_overrun_and_clears_the_well_covered() {
        let rule = SkinRule {
            reach_per_speed: 2.0e-4,
            reach_extra: 3.0e-5,
            ..SkinRule::uniform(0.0)
        };
        let share = 1.2e-3_f32;
        let room = f64::from(share) - rule.reach_extra;
        let (mut cleared, mut well_covered) = (0, 0);
        for a in 0..=200 {
            for b in 0..=200 {
                let displacement = 1.5 * room * f64::from(a) / 200.0;
                let speed = 1.5 * room / rule.reach_per_speed * f64::from(b) / 200.0;
                let covered = rule
                    .surely_covered(
                        Lanes::splat(displacement * displacement),
                        Lanes::splat(speed * speed),
                        Lanes::splat(f64::from(share)),
                    )
                    .to_bitmask()
                    == 0b1111;
                let overrun = rule.overrun(displacement, speed, share);
                assert!(
                    !covered || overrun <= 0.0,
                    "cleared an overrun of {overrun:e} m (displacement {displacement:e} m, speed {speed:e} m/s)"
                );
                let reach = displacement + rule.reach_per_speed * speed;
                if reach < 0.999 * room / std::f64::consts::SQRT_2 {
                    well_covered += 1;
                    assert!(
                        covered,
                        "left a particle at {reach:e} m of {room:e} m unclear"
                    );
                }
                cleared += usize::from(covered);
            }
        }
        assert!(
            well_covered > 4000 && cleared >= well_covered,
            "{well_covered} well covered, {cleared} cleared"
        );
    }
}
