//! The time integrators (`numerics.integrator`), one file each: what a scheme is
//! ([`Scheme`]: its name, its step around the force evaluations of [`Simulation::evaluate`],
//! how far it moves a particle, its damping limit, its linearised step, whether `auto` may take
//! it), the stages they share, and the dispatch of each question to the scheme of a run, made
//! from the one list of schemes, `params::with_integrators` (docs/extending.md).

use rayon::prelude::*;

use super::stages::{packing, stage_chunks, STEP_CHUNK};
use super::state::Simulation;
use crate::linear_step::{LinearScheme, ModeRates};
use crate::params::{with_integrators, Integrator, SimParams};
use crate::skin::Reach;

/// A time integration scheme: one file of this folder, and its line in
/// `params::with_integrators`.
pub(crate) trait Scheme {
    /// The value of `numerics.integrator` that selects it.
    const NAME: &'static str;
    /// What it is, in a line, with its stability and its file (`pidsph list`).
    const MEANING: &'static str;
    /// Force evaluations a step.
    const EVALUATIONS_PER_STEP: u32;
    /// Whether `numerics.integrator = auto` may take it.
    const AUTO: AutoUse;

    /// How far a particle moves in a step before the step's last evaluation (the Verlet skin
    /// must cover it, [`crate::skin`]).
    fn reach<const D: usize>(params: &SimParams<D>) -> Reach;

    /// The largest stable `z = mu dt` for a velocity mode damped at rate `mu` by the derivative
    /// term, with the density rate of the same evaluation or (`lagged_density_rate`) of the
    /// previous one: the time step's diffusive branch keeps `mu_max dt` below it
    /// ([`crate::time_step`]; docs/stability.md derives each).
    fn damping_limit(lagged_density_rate: bool) -> f64;

    /// One step on a lattice mode `[r, u, stored rate, stored acceleration]`
    /// ([`crate::linear_step`]), with the derivative term reading the previous evaluation's
    /// rate when `lagged`: the step of [`Scheme::step`] linearised about rest.
    fn linearised(mode: &ModeRates, lagged: bool, dt: f64, state: [f64; 4]) -> [f64; 4];

    /// Advances the run one step: takes `dt` from `Simulation::time_step` with the largest
    /// acceleration of the rates it starts from (`rates_at_start` for a scheme that reuses the
    /// last step's), runs its evaluations and updates with walls kept still, sums the step's
    /// statistics into `partial_stats` in its last pass (`StatsContext::chunk` per chunk, or
    /// `collect_stats`), sets `packed_current` to whether the packed records hold the new
    /// state, and ends with `end_step(dt, rates_current)`: whether the rates in the store
    /// start the next step.
    fn step<const D: usize>(sim: &mut Simulation<D>);
}

/// When `numerics.integrator = auto` may take a scheme ([`crate::integrator_choice`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AutoUse {
    /// Whenever it is stable and cheapest.
    Always,
    /// Only when the EOS has a derivative term (`K_d > 0`), for the reason `why`.
    WithDerivativeTerm { why: &'static str },
    /// Never (kept for reproduction).
    Never,
}

/// The reach of a scheme whose last evaluation is at the step's end, `x + dt v + dt^2/2 a`:
/// eq. 12 bounds `dt^2 |a| <= CFL^2 h`.
fn evaluated_at_the_end<const D: usize>(params: &SimParams<D>) -> Reach {
    let dt_cap = params.dt_cap();
    Reach {
        per_speed: dt_cap,
        extra: 0.5 * params.cfl * params.cfl * params.h,
        per_accel: 0.5 * dt_cap * dt_cap,
    }
}

/// Each scheme's module, and every question of [`Scheme`] asked of an [`Integrator`], answered
/// by its scheme.
macro_rules! register_schemes {
    ($($variant:ident: $module:ident,)*) => {
        $(mod $module;)*

        impl Integrator {
            /// The names `numerics.integrator` gives the schemes, in the list's order.
            pub const NAMES: &'static [&'static str] =
                &[$(<$module::$variant as Scheme>::NAME,)*];

            /// The name `numerics.integrator` gives it.
            pub fn name(self) -> &'static str {
                match self {
                    $(Integrator::$variant => <$module::$variant as Scheme>::NAME,)*
                }
            }

            /// The scheme of that name.
            pub fn named(name: &str) -> Option<Integrator> {
                Integrator::ALL.iter().copied().find(|i| i.name() == name)
            }

            /// What it is, in a line.
            pub fn meaning(self) -> &'static str {
                match self {
                    $(Integrator::$variant => <$module::$variant as Scheme>::MEANING,)*
                }
            }

            /// Force evaluations a step.
            pub fn evaluations_per_step(self) -> u32 {
                match self {
                    $(Integrator::$variant => <$module::$variant as Scheme>::EVALUATIONS_PER_STEP,)*
                }
            }

            /// When `auto` may take it.
            pub fn auto_use(self) -> AutoUse {
                match self {
                    $(Integrator::$variant => <$module::$variant as Scheme>::AUTO,)*
                }
            }

            /// How far it moves a particle in a step before its last evaluation.
            pub fn reach<const D: usize>(self, params: &SimParams<D>) -> Reach {
                match self {
                    $(Integrator::$variant => <$module::$variant as Scheme>::reach(params),)*
                }
            }

            /// Its damping limit ([`Scheme::damping_limit`]).
            pub fn damping_limit(self, lagged_density_rate: bool) -> f64 {
                match self {
                    $(Integrator::$variant => {
                        <$module::$variant as Scheme>::damping_limit(lagged_density_rate)
                    })*
                }
            }

            /// Its step linearised on a lattice mode.
            pub fn linearised(self, lagged_density_rate: bool) -> LinearScheme {
                let step = match self {
                    $(Integrator::$variant => <$module::$variant as Scheme>::linearised,)*
                };
                LinearScheme {
                    step,
                    lagged_density_rate,
                }
            }
        }

        impl<const D: usize> Simulation<D> {
            /// One step of the run's scheme.
            pub(super) fn integrate(&mut self) {
                match self.params.integrator {
                    $(Integrator::$variant => <$module::$variant as Scheme>::step(self),)*
                }
            }
        }
    };
}
with_integrators!(register_schemes);

/// Where an explicit integrator stage puts the positions, velocities and pressures it
/// produces.
#[derive(Debug, Clone, Copy)]
pub(super) enum StageTarget {
    /// Into the store and the packed records: the stage produces the step's new state.
    Store,
    /// Only into the packed records, for the evaluation that follows (the symplectic predictor:
    /// the corrector recomputes the store's from the start state). Saves writing four arrays
    /// and the pressures a step (and reading them in first).
    PackedOnly,
}

impl<const D: usize> Simulation<D> {
    /// Moves the clock on by the step `dt` just taken; `rates_current`: whether the rates in
    /// the store start the next step (the schemes of one evaluation a step).
    fn end_step(&mut self, dt: f64, rates_current: bool) {
        self.time += dt;
        self.dt = dt;
        self.forces_current = rates_current;
    }

    /// One explicit stage from the start state (`saved`): the integral (eq. 20,
    /// `R = R0 + dt_rho dR/dt`), then forward Euler on the density (eq. 11,
    /// `rho = rho0 + dt_rho drho/dt`, wall densities kept at or above the reference density, the
    /// dynamic boundary's floor as in DualSPHysics), then for fluid particles
    /// `x = x0 + dt_x v0 + dt2_x a` and `v = v0 + dt_v a` (`[dt_x, dt2_x, dt_v]`); walls stay
    /// put. The rates are those of the last evaluation, at the start state. Packs the result
    /// for the next evaluation; the integral and density always go to the store, positions,
    /// velocities and pressures only for [`StageTarget::Store`].
    pub(super) fn explicit_stage(
        &mut self,
        dt_rho: f64,
        [dt_x, dt2_x, dt_v]: [f64; 3],
        target: StageTarget,
    ) {
        let eos = &*self.eos;
        let (rho0, walls) = (self.params.rho0, self.params.walls);
        let packing = packing(&*self.eos, &self.params);
        let start = self.saved.chunks();
        stage_chunks(&mut self.particles, &mut self.packed)
            .zip(start)
            .for_each(|(mut k, (r0, rho_start, pos0, vel0))| {
                // The rate reads the integral itself: start from R0 in place.
                k.integral.copy_from_slice(r0);
                eos.advance_integrals(k.integral, None, rho_start, k.drho, k.completeness, dt_rho);
                for ((rho, &rho_start), &drho) in k.rho.iter_mut().zip(rho_start).zip(k.drho) {
                    *rho = rho_start + dt_rho * drho;
                }
                k.update_walls(walls, rho0);
                // The two targets' loops are written out: one closure giving the new position and
                // velocity for both made these stages measurably slower in 2D (their share of the
                // column's time 1-2.5 points higher at every bench size).
                let n = k.len();
                let fluid = &k.fluid[..n];
                match target {
                    StageTarget::Store => {
                        for d in 0..D {
                            let (x0, v0, a) = (&pos0[d][..n], &vel0[d][..n], &k.acc[d][..n]);
                            let (x, v) = (&mut k.pos[d][..n], &mut k.vel[d][..n]);
                            for i in 0..n {
                                if fluid[i] {
                                    x[i] = x0[i] + (dt_x * v0[i] + dt2_x * a[i]);
                                    v[i] = v0[i] + dt_v * a[i];
                                } else {
                                    x[i] = x0[i];
                                    v[i] = v0[i];
                                }
                            }
                        }
                        k.pack(&packing);
                    }
                    StageTarget::PackedOnly => {
                        for i in 0..n {
                            let (r, v) = if fluid[i] {
                                (
                                    std::array::from_fn(|d| {
                                        pos0[d][i] + (dt_x * vel0[d][i] + dt2_x * k.acc[d][i])
                                    }),
                                    std::array::from_fn(|d| vel0[d][i] + dt_v * k.acc[d][i]),
                                )
                            } else {
                                (
                                    std::array::from_fn(|d| pos0[d][i]),
                                    std::array::from_fn(|d| vel0[d][i]),
                                )
                            };
                            k.packed[i].set_kinematics(r, v);
                        }
                        let mut pressure = [0.0; STEP_CHUNK];
                        k.pack_aux(&packing, Some(&mut pressure[..n]));
                    }
                }
            });
        self.packed_current = true;
    }

    /// The rates a step of one evaluation starts from (evaluated now unless the last step left
    /// them) and their largest fluid acceleration.
    pub(super) fn rates_at_start(&mut self, t: f64) -> f64 {
        if !self.forces_current {
            self.max_accel = self.evaluate(t);
            self.forces_current = true;
        }
        self.max_accel
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::WendlandC2;
    use crate::linear_step::{
        spectral_radius, step_matrix, worst_amplification, LatticeRates, STABLE_AMPLIFICATION,
    };
    use crate::time_step::{diffusive_dt, time_step, LatticeSpectrum};
    use std::f64::consts::SQRT_2;
    const SQRT_3: f64 = 1.732_050_807_568_877_2;

    /// The list is consistent: names unique and found by [`Integrator::named`], at least one
    /// scheme that `auto` always considers (its fallback), and every scheme's evaluations a
    /// step positive.
    #[test]
    fn the_list_is_consistent() {
        for &integrator in Integrator::ALL {
            assert_eq!(Integrator::named(integrator.name()), Some(integrator));
            let same = Integrator::NAMES
                .iter()
                .filter(|&&n| n == integrator.name());
            assert_eq!(same.count(), 1, "{integrator:?}");
            assert!(integrator.evaluations_per_step() >= 1);
        }
        assert!(Integrator::ALL
            .iter()
            .any(|i| i.auto_use() == AutoUse::Always));
        assert_eq!(Integrator::named("rk4"), None);
    }

    /// One step's matrix of a scheme at `c = 1`, no density diffusion.
    fn mode_matrix(
        integrator: Integrator,
        lagged: bool,
        dt: f64,
        g: f64,
        kd: f64,
        mu_v: f64,
    ) -> [[f64; 4]; 4] {
        let scheme = integrator.linearised(lagged);
        let rates = ModeRates {
            g,
            c2: 1.0,
            kd,
            viscosity: mu_v,
            diffusion: 0.0,
        };
        step_matrix(scheme, dt, rates)
    }

    /// The largest amplification of `modes` lattice modes at `c = 1`, no density diffusion.
    fn worst_mode(
        spectrum: &LatticeSpectrum,
        h: f64,
        (integrator, lagged_density_rate): (Integrator, bool),
        dt: f64,
        kd: f64,
        mu_v: f64,
        modes: usize,
    ) -> f64 {
        let lattice = LatticeRates {
            spectrum: *spectrum,
            h,
            c: 1.0,
            kd,
            viscosity: mu_v,
            diffusion: 0.0,
        };
        let scheme = integrator.linearised(lagged_density_rate);
        worst_amplification(&lattice, scheme, dt, modes)
    }

    /// Every listed scheme with either density rate.
    fn schemes() -> impl Iterator<Item = (Integrator, bool)> {
        Integrator::ALL
            .iter()
            .flat_map(|&i| [(i, false), (i, true)])
    }

    /// The damping limits: without sound, a mode with `z = mu dt` just below the limit keeps
    /// its amplitude bounded and one just above grows, for every scheme.
    #[test]
    fn damping_limits_bound_the_stable_steps() {
        for (integrator, lagged) in schemes() {
            let z = integrator.damping_limit(lagged);
            let radius = |z: f64| {
                // c -> 0: a tiny g with kd g^2 dt = z.
                let g = 1e-6;
                spectral_radius(mode_matrix(integrator, lagged, 1.0, g, z / (g * g), 0.0))
            };
            assert!(radius(0.99 * z) <= 1.0 + 1e-9, "{integrator:?} {lagged}");
            assert!(radius(1.01 * z) > 1.0 + 1e-4, "{integrator:?} {lagged}");
        }
    }

    /// With sound, viscosity and the time step's own bound: for every scheme, CFL number and
    /// derivative gain from the paper's upwards, every lattice mode is stable at the step that
    /// eq. 12 with the diffusive branch gives; with the branch off, large gains are unstable.
    #[test]
    fn the_diffusive_branch_keeps_every_mode_stable() {
        let (h, c) = (1.0, 1.0);
        let spectrum = LatticeSpectrum::of(&WendlandC2::new(h), h / std::f64::consts::SQRT_2);
        let alpha_c_h = 0.02 * c * h;
        for (integrator, lagged) in schemes() {
            let limit = integrator.damping_limit(lagged);
            for cfl in [0.1, 0.2, 0.4] {
                for kd_factor in [1.0, 3.0, 8.0, 20.0, 100.0] {
                    let kd = kd_factor * c * h;
                    let mu_v = alpha_c_h * spectrum.artificial / (h * h);
                    let mu_max = kd * spectrum.grad_div / (h * h) + mu_v;
                    let (dt, _) = time_step(cfl, h, c, 0.0, diffusive_dt(0.8, limit, mu_max));
                    let worst = worst_mode(&spectrum, h, (integrator, lagged), dt, kd, mu_v, 40);
                    assert!(
                        worst <= 1.0 + 1e-9,
                        "{integrator:?} lagged {lagged} cfl {cfl} kd {kd_factor}: {worst}"
                    );
                }
                let kd = 100.0 * c * h;
                let g = spectrum.grad_div.sqrt() / h;
                let dt = cfl * h / c;
                let off = spectral_radius(mode_matrix(integrator, lagged, dt, g, kd, 0.0));
                assert!(off > 1.0, "{integrator:?} {lagged} cfl {cfl}: {off}");
            }
        }
    }

    /// The largest value in `[lo, hi]` at which `stable` holds, by bisection to 1e-9 of the
    /// bracket (stable at `lo`, not at `hi`).
    fn largest_stable(stable: impl Fn(f64) -> bool, mut lo: f64, mut hi: f64) -> f64 {
        assert!(
            stable(lo) && !stable(hi),
            "[{lo}, {hi}] does not bracket the limit"
        );
        while hi - lo > 1e-9 * hi {
            let mid = 0.5 * (lo + hi);
            if stable(mid) {
                lo = mid
            } else {
                hi = mid
            }
        }
        lo
    }

    /// On the cubic lattice (`h = sqrt(3) dp`) the derivative gain's thresholds at CFL 0.2,
    /// with sound (bisection on the linearised step over 80 modes), are the closed form `z /
    /// ((G_max h)^2 CFL)` of the cubic spectrum to 8%, as on the square lattice, and below the
    /// square lattice's by the ratio of the two spectra, `1.25 / 1.342` (docs/stability.md,
    /// "On the cubic lattice"); the symplectic scheme's acoustic CFL limit, with the cases'
    /// artificial viscosity (alpha 0.02), is lower on the cubic lattice: 0.431 against 0.505
    /// without a derivative term, and lower with `K_d = c h` too.
    #[test]
    fn the_cubic_lattice_thresholds() {
        let (h, c, cfl) = (1.0, 1.0, 0.2);
        let square = LatticeSpectrum::of(&WendlandC2::new(h), h / SQRT_2);
        let cubic = LatticeSpectrum::of(&WendlandC2::<3>::in_dimensions(h), h / SQRT_3);
        let threshold = |spectrum: &LatticeSpectrum, scheme: (Integrator, bool)| {
            let stable = |kd_factor: f64| {
                worst_mode(spectrum, h, scheme, cfl * h / c, kd_factor * c * h, 0.0, 80)
                    <= 1.0 + 1e-9
            };
            largest_stable(stable, 0.5, 40.0)
        };
        for scheme in schemes() {
            let closed = scheme.0.damping_limit(scheme.1) / (cubic.grad_div * cfl);
            let (t3, t2) = (threshold(&cubic, scheme), threshold(&square, scheme));
            eprintln!("{scheme:?}: cubic {t3:.3} (closed form {closed:.3}), square {t2:.3}");
            assert!(
                (t3 / closed - 1.0).abs() < 0.08,
                "{scheme:?}: {t3} against {closed}"
            );
            let ratio = square.grad_div / cubic.grad_div;
            assert!(
                (t3 / t2 / ratio - 1.0).abs() < 0.03,
                "{scheme:?}: {t3} {t2}"
            );
        }
        let acoustic_limit = |spectrum: &LatticeSpectrum, lagged: bool, kd: f64| {
            let mu_v = 0.02 * c * h * spectrum.artificial / (h * h);
            let scheme = (Integrator::Symplectic, lagged);
            let stable =
                |cfl: f64| worst_mode(spectrum, h, scheme, cfl * h / c, kd, mu_v, 80) <= 1.0 + 1e-9;
            largest_stable(stable, 0.05, 2.0)
        };
        for lagged in [false, true] {
            for kd in [0.0, c * h] {
                let (l3, l2) = (
                    acoustic_limit(&cubic, lagged, kd),
                    acoustic_limit(&square, lagged, kd),
                );
                eprintln!("CFL limit, lagged {lagged}, K_d {kd}: cubic {l3:.3}, square {l2:.3}");
                assert!(l3 < l2, "lagged {lagged}, K_d {kd}: {l3} against {l2}");
            }
            let tait = acoustic_limit(&cubic, lagged, 0.0);
            assert!((0.42..0.44).contains(&tait), "Tait's CFL limit {tait}");
            let square_tait = acoustic_limit(&square, lagged, 0.0);
            assert!((0.5..0.51).contains(&square_tait), "{square_tait}");
        }
    }

    /// The CFL number's acoustic limit on the default lattice, with the artificial viscosity of
    /// the cases (alpha 0.02): the symplectic step is stable to CFL 0.5 and unstable from 0.6
    /// without a derivative term, and the derivative term at the paper's gain (`K_d = c h`)
    /// keeps every mode stable to CFL 0.8, lagged or not (docs/stability.md, "With sound"): the
    /// reason a PID run can take steps that a Tait run cannot.
    #[test]
    fn the_derivative_term_raises_the_acoustic_cfl_limit() {
        let (h, c) = (1.0, 1.0);
        let spectrum = LatticeSpectrum::of(&WendlandC2::new(h), h / std::f64::consts::SQRT_2);
        let mu_v = 0.02 * c * h * spectrum.artificial / (h * h);
        let worst = |lagged: bool, kd: f64, cfl: f64| {
            let scheme = (Integrator::Symplectic, lagged);
            worst_mode(&spectrum, h, scheme, cfl * h / c, kd, mu_v, 80)
        };
        for lagged in [false, true] {
            assert!(worst(lagged, 0.0, 0.5) <= 1.0 + 1e-9, "Tait, CFL 0.5");
            assert!(worst(lagged, 0.0, 0.6) > 1.001, "Tait, CFL 0.6");
            for cfl in [0.6, 0.8] {
                let radius = worst(lagged, c * h, cfl);
                assert!(
                    radius <= 1.0 + 1e-9,
                    "K_d = c h, lagged {lagged}, CFL {cfl}: {radius}"
                );
            }
        }
    }

    /// The kick-drift-kick's acoustic limit on the same lattice, one evaluation a step: with the
    /// cases' viscosity stable to CFL 0.35 and unstable from 0.4 without a derivative term, and
    /// stable to CFL 0.4 with the paper's gain (`K_d = c h`), lagged or not. Without any damping,
    /// at the default CFL 0.2, the grid-scale mode grows by less than 1.001 a step (symplectic:
    /// 1.0003; the paper's scheme, which kicks the density by forward Euler: above 1.01).
    #[test]
    fn the_kick_drift_kick_is_stable_at_the_default_cfl() {
        let (h, c) = (1.0, 1.0);
        let spectrum = LatticeSpectrum::of(&WendlandC2::new(h), h / std::f64::consts::SQRT_2);
        let mu_v = 0.02 * c * h * spectrum.artificial / (h * h);
        let worst = |integrator: Integrator, lagged: bool, kd: f64, cfl: f64, mu: f64| {
            worst_mode(&spectrum, h, (integrator, lagged), cfl * h / c, kd, mu, 80)
        };
        let kdk = Integrator::KickDriftKick;
        for lagged in [false, true] {
            for cfl in [0.1, 0.2, 0.3, 0.35] {
                let radius = worst(kdk, lagged, 0.0, cfl, mu_v);
                assert!(radius <= 1.0 + 1e-9, "Tait, CFL {cfl}: {radius}");
            }
            assert!(worst(kdk, lagged, 0.0, 0.4, mu_v) > 1.001, "Tait, CFL 0.4");
            for cfl in [0.2, 0.3, 0.4] {
                let radius = worst(kdk, lagged, c * h, cfl, mu_v);
                assert!(
                    radius <= 1.0 + 1e-9,
                    "K_d = c h, lagged {lagged}, CFL {cfl}: {radius}"
                );
            }
        }
        let undamped = |integrator| worst(integrator, false, 0.0, 0.2, 0.0);
        let (kdk, symplectic, paper) = (
            undamped(kdk),
            undamped(Integrator::Symplectic),
            undamped(Integrator::PaperVerlet),
        );
        assert!(kdk > 1.0 && kdk < 1.001, "kick-drift-kick undamped: {kdk}");
        assert!(symplectic < kdk, "symplectic undamped: {symplectic}");
        assert!(paper > 1.01, "paper's scheme undamped: {paper}");
    }

    /// The step matrix of the symplectic scheme for a pure density diffusion mode (no flow) is
    /// `1 - z + z^2/2` with `z = mu_d dt`, the closed form of docs/stability.md, and that of the
    /// kick-drift-kick has the paper-verlet's two-level recurrence, stable to `z = 1`.
    #[test]
    fn density_diffusion_modes_match_their_closed_forms() {
        let rates = |diffusion| ModeRates {
            g: 0.0,
            c2: 1.0,
            kd: 0.0,
            viscosity: 0.0,
            diffusion,
        };
        let symplectic = Integrator::Symplectic.linearised(true);
        for z in [0.3, 1.0, 1.9, 2.1] {
            let m = step_matrix(symplectic, 1.0, rates(z));
            assert!((m[0][0] - (1.0 - z + 0.5 * z * z)).abs() < 1e-12, "{z}");
        }
        let kdk = Integrator::KickDriftKick.linearised(true);
        let radius = |z| spectral_radius(step_matrix(kdk, 1.0, rates(z)));
        assert!(radius(0.99) <= STABLE_AMPLIFICATION);
        assert!(radius(1.01) > 1.0 + 1e-4);
    }
}
