//! The adaptive time step: paper eq. 12, `dt = CFL min(sqrt(h / max|a|), h / c)`, and our
//! extension, a diffusive branch for the derivative term and viscosity (docs/stability.md,
//! "The time-step limit of the derivative term").
//!
//! `p = ... + K_d drho/dt` acts on the discrete fluid as a bulk viscosity: a velocity mode of the
//! lattice decays at `mu = K_d lambda`, `lambda` the mode's eigenvalue of the discrete grad-div
//! operator, largest (`G_max^2`, about `1.25 / h^2` at `h = sqrt(2) dp`) for grid-scale modes.
//! An explicit step is stable for it only while `mu dt <= z`, with `z` the integrator's damping
//! limit (each scheme's `damping_limit`, `simulation/integrators/`); eq. 12 ignores this, so gains past it saturate in grid-scale noise
//! or blow up. The branch keeps `dt <= diffusive_cfl z / mu_max`, i.e.
//! `dt <= C h^2 / (K_d + nu_eff)` with `C = diffusive_cfl z / (G_max h)^2`.

use super::kernel::WendlandC2;
use super::lattice;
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

pub use super::lattice::LatticeSpectrum;

impl LatticeSpectrum {
    /// Computed from the kernel's lattice sums, with wave vectors sampled over the wedge
    /// `pi/dp >= k_1 >= k_2 (>= k_3) >= 0` of the first Brillouin zone (the lattice's
    /// symmetries, permuting and reflecting the axes, map it onto the whole zone). With `g(k) =
    /// sum_j V sin(k.r_ij) grad W_ij`, `V = dp^D`, the grad-div eigenvalue is `|g(k)|^2`;
    /// Monaghan's term gives the matrix `-sum_j V (1 - cos k.r) F r r^T / (r^2 + eta^2)`, the
    /// laminar one the scalar `-2 sum_j V (1 - cos k.r) F r^2 / (r^2 + eta^2)`, `eta^2 = 0.01
    /// h^2`.
    pub fn of<const D: usize>(kernel: &WendlandC2<D>, dp: f64) -> Self {
        // 64 samples an axis in 2D; in 3D 32 (the wedge holds 6,545 vectors), the extremes
        // lying on the zone's axes and corners, which every sampling holds.
        let samples = if D == 2 { 64 } else { 32 };
        Self::sampled(kernel, dp, samples)
    }

    /// [`LatticeSpectrum::of`] with `samples` wave numbers an axis.
    pub fn sampled<const D: usize>(kernel: &WendlandC2<D>, dp: f64, samples: usize) -> Self {
        let h = kernel.h;
        let v = if D == 2 { dp * dp } else { dp * dp * dp };
        let eta2 = super::viscosity::ETA2_PER_H2 * h * h;
        let pairs: Vec<([f64; D], f64, f64)> = lattice::neighbours::<D>(dp, kernel.support())
            .into_iter()
            .map(|(x, r)| (x, r * r, kernel.grad_factor(r)))
            .collect();
        let mut best = LatticeSpectrum {
            grad_div: 0.0,
            artificial: 0.0,
            laminar: 0.0,
        };
        let kmax = std::f64::consts::PI / dp;
        let wedge = lattice::offsets::<D>(samples as i64)
            .filter(|n| n.iter().all(|&a| a >= 0) && n.windows(2).all(|w| w[0] >= w[1]));
        for n in wedge {
            let k = n.map(|a| kmax * a as f64 / samples as f64);
            let mut g = [0.0; D];
            let mut a = [[0.0; D]; D];
            let mut lam = 0.0;
            for (x, r2, f) in &pairs {
                let phase: f64 = k.iter().zip(x).map(|(k, x)| k * x).sum();
                for (g, x) in g.iter_mut().zip(x) {
                    *g += v * phase.sin() * f * x;
                }
                let w = -v * (1.0 - phase.cos()) * f / (r2 + eta2);
                for (row, xi) in a.iter_mut().zip(x) {
                    for (cell, xj) in row.iter_mut().zip(x) {
                        *cell += w * xi * xj;
                    }
                }
                lam += 2.0 * w * r2;
            }
            best.grad_div = best.grad_div.max(g.iter().map(|g| g * g).sum());
            best.artificial = best.artificial.max(largest_eigenvalue(&a));
            best.laminar = best.laminar.max(lam);
        }
        LatticeSpectrum {
            grad_div: best.grad_div * h * h,
            artificial: best.artificial * h * h,
            laminar: best.laminar * h * h,
        }
    }
}

/// The largest eigenvalue of a symmetric 2x2 or 3x3 matrix, in closed form (3x3: the
/// trigonometric solution of the characteristic cubic, Smith 1961).
fn largest_eigenvalue<const D: usize>(a: &[[f64; D]; D]) -> f64 {
    if D == 2 {
        let half_trace = 0.5 * (a[0][0] + a[1][1]);
        let det = a[0][0] * a[1][1] - a[0][1] * a[0][1];
        return half_trace + (half_trace * half_trace - det).max(0.0).sqrt();
    }
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    let p2 = (0..3).map(|i| (a[i][i] - q).powi(2)).sum::<f64>() + 2.0 * off;
    if p2 <= 1e-30 * q * q {
        return q;
    }
    let p = (p2 / 6.0).sqrt();
    let b = |i: usize, j: usize| (a[i][j] - if i == j { q } else { 0.0 }) / p;
    let det_b = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
        - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
        + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
    let phi = (0.5 * det_b).clamp(-1.0, 1.0).acos() / 3.0;
    q + 2.0 * p * phi.cos()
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
    use std::f64::consts::SQRT_2;
    const SQRT_3: f64 = 1.732_050_807_568_877_2;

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
        let none = Viscosity::None(crate::viscosity::Inviscid);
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

    /// On the cubic lattice the long-wave grad-div eigenvalue is `k^2` too, along an axis and
    /// along the diagonal (the 3D gradient is consistent, with the 3D kernel's normalisation).
    #[test]
    fn grad_div_is_k_squared_for_long_waves_on_the_cubic_lattice() {
        let dp = 0.01;
        for h in [SQRT_3 * dp, 1.2 * SQRT_3 * dp] {
            let kernel = WendlandC2::<3>::in_dimensions(h);
            let pairs = lattice::neighbours::<3>(dp, kernel.support());
            for direction in [[1.0, 0.0, 0.0], [1.0 / SQRT_3; 3]] {
                let k = direction.map(|d: f64| 0.05 / dp * d);
                let mut g = [0.0; 3];
                for (x, r) in &pairs {
                    let phase = k[0] * x[0] + k[1] * x[1] + k[2] * x[2];
                    for (g, x) in g.iter_mut().zip(x) {
                        *g += dp.powi(3) * phase.sin() * kernel.grad_factor(*r) * x;
                    }
                }
                let ratio = g.iter().map(|g| g * g).sum::<f64>() / (0.05 / dp).powi(2);
                assert!((ratio - 1.0).abs() < 0.02, "h {h}, {direction:?}: {ratio}");
            }
        }
    }

    /// The largest eigenvalue in closed form is an eigenvalue (`det(A - l I) = 0`) and the
    /// largest (`x^T (A - l I) x <= 0` for every direction tried), on random symmetric
    /// matrices, a diagonal one and multiples of the identity.
    #[test]
    fn largest_eigenvalue_of_symmetric_matrices() {
        let mut seed = 12345u64;
        let mut random = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut matrices = vec![
            [[3.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 2.0]],
            [[2.5, 0.0, 0.0], [0.0, 2.5, 0.0], [0.0, 0.0, 2.5]],
        ];
        for _ in 0..200 {
            let [d0, d1, d2, o01, o02, o12] = [(); 6].map(|_| random());
            matrices.push([[d0, o01, o02], [o01, d1, o12], [o02, o12, d2]]);
        }
        for a in matrices {
            let l = largest_eigenvalue(&a);
            let m = |i: usize, j: usize| a[i][j] - if i == j { l } else { 0.0 };
            let det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
                - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
                + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
            assert!(det.abs() < 1e-9, "{a:?}: {l}, det {det}");
            for _ in 0..50 {
                let x = [random(), random(), random()];
                let quadratic: f64 = (0..3)
                    .flat_map(|i| (0..3).map(move |j| (i, j)))
                    .map(|(i, j)| x[i] * m(i, j) * x[j])
                    .sum();
                assert!(quadratic <= 1e-9, "{a:?}: {l} is not the largest");
            }
        }
        let a2 = [[2.0, 1.0], [1.0, 2.0]];
        assert!((largest_eigenvalue(&a2) - 3.0).abs() < 1e-15);
    }

    /// The wedge of wave vectors holds the cubic lattice's whole spectrum: the extremes over
    /// the whole zone `[-pi/dp, pi/dp]^3`, sampled alike, are the wedge's.
    #[test]
    fn the_wedge_holds_the_cubic_lattice_spectrum() {
        let dp = 0.01;
        let h = SQRT_3 * dp;
        let kernel = WendlandC2::<3>::in_dimensions(h);
        let samples = 8;
        let wedge = LatticeSpectrum::sampled(&kernel, dp, samples);
        let pairs = lattice::neighbours::<3>(dp, kernel.support());
        let eta2 = crate::viscosity::ETA2_PER_H2 * h * h;
        let v = dp.powi(3);
        let (mut grad_div, mut artificial, mut laminar) = (0.0f64, 0.0f64, 0.0f64);
        for n in lattice::offsets::<3>(samples as i64) {
            let k = n.map(|a| std::f64::consts::PI / dp * a as f64 / samples as f64);
            let (mut g, mut a, mut lam) = ([0.0; 3], [[0.0; 3]; 3], 0.0);
            for (x, r) in &pairs {
                let f = kernel.grad_factor(*r);
                let phase = k[0] * x[0] + k[1] * x[1] + k[2] * x[2];
                let w = -v * (1.0 - phase.cos()) * f / (r * r + eta2);
                for i in 0..3 {
                    g[i] += v * phase.sin() * f * x[i];
                    for j in 0..3 {
                        a[i][j] += w * x[i] * x[j];
                    }
                }
                lam += 2.0 * w * r * r;
            }
            grad_div = grad_div.max(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
            artificial = artificial.max(largest_eigenvalue(&a));
            laminar = laminar.max(lam);
        }
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b;
        assert!(
            close(wedge.grad_div, grad_div * h * h),
            "{wedge:?} {grad_div}"
        );
        assert!(close(wedge.artificial, artificial * h * h), "{wedge:?}");
        assert!(close(wedge.laminar, laminar * h * h), "{wedge:?}");
        // The default sampling finds no larger extreme than a finer one.
        let default = LatticeSpectrum::of(&kernel, dp);
        let fine = LatticeSpectrum::sampled(&kernel, dp, 48);
        for (a, b) in [
            (default.grad_div, fine.grad_div),
            (default.artificial, fine.artificial),
            (default.laminar, fine.laminar),
        ] {
            assert!((a - b).abs() <= 1e-3 * b, "{default:?} {fine:?}");
        }
        eprintln!("cubic lattice, h = sqrt(3) dp: {default:?}");
        let k2 = WendlandC2::<3>::in_dimensions(SQRT_2 * dp);
        eprintln!(
            "cubic lattice, h = sqrt(2) dp: {:?}",
            LatticeSpectrum::of(&k2, dp)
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
}
