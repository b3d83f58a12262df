//! The adaptive time step: paper eq. 12, `dt = CFL min(sqrt(h / max|a|), h / c)`, and our
//! extension, a diffusive branch for the derivative term and viscosity (docs/stability.md,
//! "The time-step limit of the derivative term").
//!
//! `p = ... + K_d drho/dt` acts on the discrete fluid as a bulk viscosity: a velocity mode of the
//! lattice decays at `mu = K_d lambda`, `lambda` the mode's eigenvalue of the discrete grad-div
//! operator, largest (`G_max^2`, about `1.25 / h^2` at `h = sqrt(2) dp`) for grid-scale modes.
//! An explicit step is stable for it only while `mu dt <= z`, with `z` the integrator's damping
//! limit ([`damping_limit`]); eq. 12 ignores this, so gains past it saturate in grid-scale noise
//! or blow up. The branch keeps `dt <= diffusive_cfl z / mu_max`, i.e.
//! `dt <= C h^2 / (K_d + nu_eff)` with `C = diffusive_cfl z / (G_max h)^2`.

use super::kernel::WendlandC2;
use super::simulation::Integrator;
use super::viscosity::Viscosity;

/// Which branch of the time step set a step's `dt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DtBranch {
    /// `CFL h / c` (eq. 12).
    Acoustic,
    /// `CFL sqrt(h / max|a|)` (eq. 12).
    Force,
    /// `diffusive_cfl z / mu_max` (our extension).
    Diffusive,
}

/// Steps whose `dt` each branch set, in the order of [`DtBranch`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DtBranchCounts(pub [u64; 3]);

impl DtBranchCounts {
    pub fn add(&mut self, branch: DtBranch) {
        self.0[branch as usize] += 1;
    }

    /// The share of steps each branch set, `[acoustic, force, diffusive]` (zeros before a step).
    pub fn shares(&self) -> [f64; 3] {
        let total = self.0.iter().sum::<u64>().max(1) as f64;
        self.0.map(|n| n as f64 / total)
    }
}

/// The largest eigenvalues, times `h^2`, of the discrete operators of the pair pass for the
/// modes `exp(i k.x)` of a square lattice of spacing `dp` (the grid-scale modes are the
/// fastest): the grad-div operator of the pressure and continuity terms (`(G_max h)^2`), and
/// the damping operators of the viscosity models (per `alpha c h` for Monaghan's, linearised as
/// if every pair approached, and per `nu` for the laminar one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeSpectrum {
    pub grad_div: f64,
    pub artificial: f64,
    pub laminar: f64,
}

impl LatticeSpectrum {
    /// Computed from the kernel's lattice sums, with wave vectors sampled over the first
    /// Brillouin zone's quarter (the lattice is symmetric). With `g(k) = sum_j V sin(k.r_ij)
    /// grad W_ij`, the grad-div eigenvalue is `|g(k)|^2`; Monaghan's term gives the matrix
    /// `-sum_j V (1 - cos k.r) F r r^T / (r^2 + eta^2)`, the laminar one the scalar
    /// `-2 sum_j V (1 - cos k.r) F r^2 / (r^2 + eta^2)`, `eta^2 = 0.01 h^2`.
    pub fn of(kernel: &WendlandC2, dp: f64) -> Self {
        let h = kernel.h;
        let v = dp * dp;
        let eta2 = super::viscosity::ETA2_PER_H2 * h * h;
        let reach = (kernel.support() / dp).ceil() as i64;
        let mut pairs = Vec::new();
        for a in -reach..=reach {
            for b in -reach..=reach {
                let (x, y) = (a as f64 * dp, b as f64 * dp);
                let r = (x * x + y * y).sqrt();
                if r > 0.0 && r < kernel.support() {
                    pairs.push((x, y, r * r, kernel.grad_factor(r)));
                }
            }
        }
        const SAMPLES: usize = 64;
        let mut best = LatticeSpectrum {
            grad_div: 0.0,
            artificial: 0.0,
            laminar: 0.0,
        };
        let kmax = std::f64::consts::PI / dp;
        for s in 0..=SAMPLES {
            for t in 0..=s {
                let (kx, ky) = (
                    kmax * s as f64 / SAMPLES as f64,
                    kmax * t as f64 / SAMPLES as f64,
                );
                let (mut gx, mut gy) = (0.0, 0.0);
                let (mut axx, mut axy, mut ayy, mut lam) = (0.0, 0.0, 0.0, 0.0);
                for &(x, y, r2, f) in &pairs {
                    let phase = kx * x + ky * y;
                    gx += v * phase.sin() * f * x;
                    gy += v * phase.sin() * f * y;
                    let w = -v * (1.0 - phase.cos()) * f / (r2 + eta2);
                    axx += w * x * x;
                    axy += w * x * y;
                    ayy += w * y * y;
                    lam += 2.0 * w * r2;
                }
                let half_trace = 0.5 * (axx + ayy);
                let det = axx * ayy - axy * axy;
                let artificial = half_trace + (half_trace * half_trace - det).max(0.0).sqrt();
                best.grad_div = best.grad_div.max(gx * gx + gy * gy);
                best.artificial = best.artificial.max(artificial);
                best.laminar = best.laminar.max(lam);
            }
        }
        LatticeSpectrum {
            grad_div: best.grad_div * h * h,
            artificial: best.artificial * h * h,
            laminar: best.laminar * h * h,
        }
    }
}

/// The largest stable `z = mu dt` of an integrator for a velocity mode damped at rate `mu` by
/// the derivative term (docs/stability.md derives each):
/// - `symplectic`, either density rate: 2 (`current`: `v' = (1 - z + z^2/2) v`; `previous`:
///   the corrector's force reads the rate of the step's start, `v' = (1 - z) v`);
/// - `paper-verlet`, `current`: 1; `previous` (the rate a whole step old): `2 (sqrt 2 - 1)`;
/// - `kick-drift-kick`: the same as `paper-verlet` (its velocity update is the same; only the
///   density, which carries no damping, is updated differently).
pub fn damping_limit(integrator: Integrator, lagged_density_rate: bool) -> f64 {
    match (integrator, lagged_density_rate) {
        (Integrator::Symplectic, _) => 2.0,
        (Integrator::PaperVerlet | Integrator::KickDriftKick, false) => 1.0,
        (Integrator::PaperVerlet | Integrator::KickDriftKick, true) => {
            2.0 * (std::f64::consts::SQRT_2 - 1.0)
        }
    }
}

/// The diffusive branch `diffusive_cfl z / mu_max` (s), infinite when nothing damps or the
/// branch is off (`diffusive_cfl = 0`). `mu_max` (1/s) is the largest grid-scale damping rate of
/// the derivative term and the viscosity together.
pub fn diffusive_dt(diffusive_cfl: f64, limit: f64, mu_max: f64) -> f64 {
    if diffusive_cfl > 0.0 && mu_max > 0.0 {
        diffusive_cfl * limit / mu_max
    } else {
        f64::INFINITY
    }
}

/// The largest grid-scale damping rate `mu_max` (1/s) on a lattice of this spectrum and
/// smoothing length `h` (m): the derivative term's `K_d (G_max h)^2 / h^2` (`kd` in m^2/s, 0
/// without one), the viscosity's, and density diffusion's `delta h c` (m^2/s) times the laminar
/// operator's eigenvalue (core/src/diffusion.rs). Density diffusion's limit is z = 2
/// (symplectic, paper-verlet) or 1 (kick-drift-kick), not below the velocity modes' limits of
/// each scheme, so one sum of the rates is conservative.
pub fn grid_damping_rate(
    spectrum: &LatticeSpectrum,
    h: f64,
    kd: f64,
    viscosity: &Viscosity,
    diffusion_delta_h_c: f64,
) -> f64 {
    let diffusion = diffusion_delta_h_c * spectrum.laminar;
    (kd * spectrum.grad_div + viscosity.grid_damping(spectrum) + diffusion) / (h * h)
}

/// Eq. 12 with the diffusive branch: the step and the branch that set it.
pub fn time_step(cfl: f64, h: f64, c: f64, max_accel: f64, diffusive: f64) -> (f64, DtBranch) {
    let acoustic = cfl * (h / c);
    let force = if max_accel > 0.0 {
        cfl * (h / max_accel).sqrt()
    } else {
        f64::INFINITY
    };
    if diffusive < acoustic.min(force) {
        (diffusive, DtBranch::Diffusive)
    } else if force < acoustic {
        (force, DtBranch::Force)
    } else {
        (acoustic, DtBranch::Acoustic)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `G_max h = 1.118` on the default lattice (`h = sqrt(2) dp`), the figure of the issue, and
    /// the eigenvalues scale as `1 / h^2` (their products with `h^2` do not depend on `dp`).
    #[test]
    fn grad_div_spectral_radius_of_the_default_lattice() {
        for dp in [0.01, 0.02, 1.0] {
            let k = WendlandC2::new(std::f64::consts::SQRT_2 * dp);
            let s = LatticeSpectrum::of(&k, dp);
            assert!((s.grad_div.sqrt() - 1.118).abs() < 2e-3, "{s:?}");
            assert!((s.artificial - 2.185).abs() < 5e-3, "{s:?}");
            assert!((s.laminar - 6.309).abs() < 1e-2, "{s:?}");
        }
    }

    /// The grid's damping rate is the sum of the models' largest lattice-mode rates (a
    /// conservative sum): the derivative term's `K_d G_max^2`, the viscosity's and density
    /// diffusion's `delta h c` times the laminar operator's eigenvalue, each alone, add up
    /// together.
    #[test]
    fn grid_damping_rate_sums_the_models_rates() {
        let (dp, c) = (0.01, 20.0);
        let h = std::f64::consts::SQRT_2 * dp;
        let s = LatticeSpectrum::of(&WendlandC2::new(h), dp);
        let viscosity = Viscosity::Artificial(crate::viscosity::Artificial::new(0.02, c, h));
        let (kd, delta_h_c) = (0.3 * c * h, 0.1 * h * c);
        let none = Viscosity::None;
        let alone = [
            grid_damping_rate(&s, h, kd, &none, 0.0),
            grid_damping_rate(&s, h, 0.0, &viscosity, 0.0),
            grid_damping_rate(&s, h, 0.0, &none, delta_h_c),
        ];
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        assert!(close(alone[0], kd * s.grad_div / (h * h)), "{alone:?}");
        assert!(
            close(alone[1], 0.02 * c * h * s.artificial / (h * h)),
            "{alone:?}"
        );
        assert!(
            close(alone[2], delta_h_c * s.laminar / (h * h)),
            "{alone:?}"
        );
        let together = grid_damping_rate(&s, h, kd, &viscosity, delta_h_c);
        assert!(close(together, alone.iter().sum()), "{together} {alone:?}");
    }

    /// `diffusive_cfl = 0` switches the diffusive branch off whatever damps, as does nothing
    /// damping; otherwise the step is `diffusive_cfl z / mu_max`.
    #[test]
    fn the_diffusive_branch_is_off_at_zero_and_without_damping() {
        assert_eq!(diffusive_dt(0.0, 2.0, 5.0), f64::INFINITY);
        assert_eq!(diffusive_dt(0.8, 2.0, 0.0), f64::INFINITY);
        assert_eq!(diffusive_dt(0.8, 2.0, 4.0), 0.4);
    }

    /// The long-wave limit of the grad-div eigenvalue is `k^2` (the SPH gradient is consistent):
    /// checked against the brute-force lattice sum at a small wave number.
    #[test]
    fn grad_div_is_k_squared_for_long_waves() {
        let dp = 0.01;
        let k = WendlandC2::new(std::f64::consts::SQRT_2 * dp);
        let kx = 0.05 / dp;
        let mut g = 0.0;
        for a in -6i64..=6 {
            for b in -6i64..=6 {
                let (x, y) = (a as f64 * dp, b as f64 * dp);
                let r = (x * x + y * y).sqrt();
                if r > 0.0 && r < k.support() {
                    g += dp * dp * (kx * x).sin() * k.grad_factor(r) * x;
                }
            }
        }
        assert!(
            (g * g / (kx * kx) - 1.0).abs() < 0.02,
            "{}",
            g * g / (kx * kx)
        );
    }

    /// Each branch sets the step where it is the smallest: the acoustic one at rest, the force
    /// one under a large acceleration, the diffusive one when it is below both.
    #[test]
    fn the_smallest_branch_sets_the_step() {
        let (cfl, h, c) = (0.2, 0.01, 10.0);
        assert_eq!(
            time_step(cfl, h, c, 0.0, f64::INFINITY),
            (cfl * (h / c), DtBranch::Acoustic)
        );
        // sqrt(h / a) < h / c once a > c^2 / h = 1e4.
        let (dt, branch) = time_step(cfl, h, c, 4e4, f64::INFINITY);
        assert_eq!(branch, DtBranch::Force);
        assert!((dt - cfl * (h / 4e4_f64).sqrt()).abs() < 1e-18);
        assert_eq!(time_step(cfl, h, c, 4e4, 1e-5), (1e-5, DtBranch::Diffusive));
        let mut counts = DtBranchCounts::default();
        for b in [
            DtBranch::Acoustic,
            DtBranch::Force,
            DtBranch::Force,
            DtBranch::Diffusive,
        ] {
            counts.add(b);
        }
        assert_eq!(counts.shares(), [0.25, 0.5, 0.25]);
    }

    use super::super::linear_step::{
        spectral_radius, worst_amplification, LatticeRates, ModeRates, Scheme,
    };

    /// One step's matrix of a scheme at `c = 1`, no density diffusion.
    fn step_matrix(
        integrator: Integrator,
        lagged: bool,
        dt: f64,
        g: f64,
        kd: f64,
        mu_v: f64,
    ) -> [[f64; 4]; 4] {
        let scheme = Scheme {
            integrator,
            lagged_density_rate: lagged,
        };
        let rates = ModeRates {
            g,
            c2: 1.0,
            kd,
            viscosity: mu_v,
            diffusion: 0.0,
        };
        super::super::linear_step::step_matrix(scheme, dt, rates)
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
        let scheme = Scheme {
            integrator,
            lagged_density_rate,
        };
        worst_amplification(&lattice, scheme, dt, modes)
    }

    const SCHEMES: [(Integrator, bool); 6] = [
        (Integrator::Symplectic, false),
        (Integrator::Symplectic, true),
        (Integrator::PaperVerlet, false),
        (Integrator::PaperVerlet, true),
        (Integrator::KickDriftKick, false),
        (Integrator::KickDriftKick, true),
    ];

    /// The damping limits: without sound, a mode with `z = mu dt` just below the limit keeps
    /// its amplitude bounded and one just above grows, for every scheme.
    #[test]
    fn damping_limits_bound_the_stable_steps() {
        for (integrator, lagged) in SCHEMES {
            let z = damping_limit(integrator, lagged);
            let radius = |z: f64| {
                // c -> 0: a tiny g with kd g^2 dt = z.
                let g = 1e-6;
                spectral_radius(step_matrix(integrator, lagged, 1.0, g, z / (g * g), 0.0))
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
        for (integrator, lagged) in SCHEMES {
            let limit = damping_limit(integrator, lagged);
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
                let off = spectral_radius(step_matrix(integrator, lagged, dt, g, kd, 0.0));
                assert!(off > 1.0, "{integrator:?} {lagged} cfl {cfl}: {off}");
            }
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
}
