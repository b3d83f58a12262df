//! The integrators' step, linearised about rest on a square lattice (docs/stability.md, "With
//! sound"): the theory behind the CFL number's acoustic limits, the integrators' damping limits
//! and `numerics.integrator = auto` ([`super::integrator_choice`]). Each scheme gives its own
//! linearised step (its `Scheme::linearised`, `simulation/integrators/`); this file holds what
//! they share: a mode's rates, the step's matrix and its spectral radius.
//!
//! A longitudinal lattice mode of wave number `k` carries a density perturbation `r` (in units of
//! `rho0`) and a velocity `u`: `dr/dt = g u - mu_d r` (continuity, `g` the mode's eigenvalue of
//! the discrete divergence, `mu_d` density diffusion's rate on it) and `du/dt = -g (c^2 r + K_d
//! rate) - mu_v u` (the pressure gradient of Tait linearised plus the derivative term of eq. 19
//! reading the `rate` of the evaluation the scheme uses, and the viscosity's rate `mu_v`). One
//! step of a scheme is a 4 by 4 matrix on `[r, u, stored rate, stored acceleration]`; the mode
//! is stable when its spectral radius is at most 1.

use super::time_step::LatticeSpectrum;

/// Amplifications below this count as stable: the spectral radius by repeated squaring is
/// accurate to about `1e-12`, and a growth of `1e-9` a step is a factor 1.001 in a million
/// steps.
pub const STABLE_AMPLIFICATION: f64 = 1.0 + 1e-9;

/// One mode's coefficients in the equations above: `g` (1/m), `c^2` (m^2/s^2), `K_d` (m^2/s),
/// the viscosity's and density diffusion's damping rates (1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeRates {
    pub g: f64,
    pub c2: f64,
    pub kd: f64,
    pub viscosity: f64,
    pub diffusion: f64,
}

impl ModeRates {
    /// The mode's `dr/dt` at `[r, u]`: `g u - mu_d r`.
    pub fn density_rate(&self, r: f64, u: f64) -> f64 {
        self.g * u - self.diffusion * r
    }

    /// The mode's `du/dt` at `[r, u]` with the derivative term reading `rate_read`:
    /// `-g (c^2 r + K_d rate_read) - mu_v u`.
    pub fn acceleration(&self, r: f64, u: f64, rate_read: f64) -> f64 {
        -self.g * (self.c2 * r + self.kd * rate_read) - self.viscosity * u
    }
}

/// A scheme's step on `[r, u, stored rate, stored acceleration]` for a mode's rates, whether
/// the derivative term reads the previous evaluation's density rate, and the step `dt` (s).
pub type LinearisedStep = fn(&ModeRates, bool, f64, [f64; 4]) -> [f64; 4];

/// A scheme as linearised: its step and whether the derivative term reads the previous
/// evaluation's density rate (`numerics.density_rate = previous`).
#[derive(Debug, Clone, Copy)]
pub struct LinearScheme {
    pub step: LinearisedStep,
    pub lagged_density_rate: bool,
}

/// One step of `scheme` at step `dt` (s) for a mode with `rates`, as a matrix on `[r, u, stored
/// rate, stored acceleration]` (the symplectic scheme stores only the rate).
pub fn step_matrix(scheme: LinearScheme, dt: f64, rates: ModeRates) -> [[f64; 4]; 4] {
    let mut m = [[0.0; 4]; 4];
    for j in 0..4 {
        let mut e = [0.0; 4];
        e[j] = 1.0;
        let column = (scheme.step)(&rates, scheme.lagged_density_rate, dt, e);
        for i in 0..4 {
            m[i][j] = column[i];
        }
    }
    m
}

/// The spectral radius of a 4 by 4 matrix, as `||M^n||^(1/n)` with `n = 2^40`, by repeated
/// squaring with the norm taken out at each squaring (no overflow).
pub fn spectral_radius(mut m: [[f64; 4]; 4]) -> f64 {
    const SQUARINGS: i32 = 40;
    let max_norm = |m: &[[f64; 4]; 4]| m.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
    let mut log_scale = 0.0;
    for _ in 0..SQUARINGS {
        let norm = max_norm(&m);
        if norm == 0.0 {
            return 0.0;
        }
        log_scale = 2.0 * (log_scale + norm.ln());
        let s = m.map(|row| row.map(|v| v / norm));
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..4).map(|k| s[i][k] * s[k][j]).sum();
            }
        }
    }
    ((log_scale + max_norm(&m).ln()) / 2f64.powi(SQUARINGS)).exp()
}

/// The physical rates of a run's lattice, for [`worst_amplification`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeRates {
    /// The lattice's spectrum, its eigenvalues times `h^2`.
    pub spectrum: LatticeSpectrum,
    /// Smoothing length (m).
    pub h: f64,
    /// Speed of sound (m/s).
    pub c: f64,
    /// Derivative gain `K_d` (m^2/s); 0 without a derivative term.
    pub kd: f64,
    /// The viscosity's damping rate on the grid-scale mode (1/s).
    pub viscosity: f64,
    /// Density diffusion's damping rate on the grid-scale mode (1/s).
    pub diffusion: f64,
}

/// Wave numbers sampled by [`worst_amplification`] from the longest to the lattice's largest.
pub const MODES: usize = 80;

/// The largest amplification per step of `modes` longitudinal lattice modes, with wave
/// numbers evenly up to the lattice's largest, under `scheme` at step `dt` (s). The divergence's
/// eigenvalue grows with the wave number as `G_max` times its fraction, the damping rates with
/// its square (both are the lattice maxima on the shortest mode).
pub fn worst_amplification(
    lattice: &LatticeRates,
    scheme: LinearScheme,
    dt: f64,
    modes: usize,
) -> f64 {
    let g_max = lattice.spectrum.grad_div.sqrt() / lattice.h;
    (1..=modes)
        .map(|s| {
            let fraction = s as f64 / modes as f64;
            let rates = ModeRates {
                g: g_max * fraction,
                c2: lattice.c * lattice.c,
                kd: lattice.kd,
                viscosity: lattice.viscosity * fraction.powi(2),
                diffusion: lattice.diffusion * fraction.powi(2),
            };
            spectral_radius(step_matrix(scheme, dt, rates))
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spectral radius of matrices whose eigenvalues are known: a diagonal one, a rotation
    /// scaled by 1.01 (complex pair of modulus 1.01) and a nilpotent one.
    #[test]
    fn spectral_radius_of_known_matrices() {
        let mut d = [[0.0; 4]; 4];
        for (i, v) in [0.5, -0.9, 0.2, 0.0].into_iter().enumerate() {
            d[i][i] = v;
        }
        assert!((spectral_radius(d) - 0.9).abs() < 1e-9);
        let (c, s) = (1.01 * 0.3f64.cos(), 1.01 * 0.3f64.sin());
        let mut r = [[0.0; 4]; 4];
        r[0] = [c, -s, 0.0, 0.0];
        r[1] = [s, c, 0.0, 0.0];
        r[2][2] = 0.5;
        assert!((spectral_radius(r) - 1.01).abs() < 1e-9);
        let mut n = [[0.0; 4]; 4];
        n[0][1] = 3.0;
        assert!(spectral_radius(n) < 1e-6);
    }
}
