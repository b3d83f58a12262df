//! Linear stability of the PID equation of state (issue 7; derivation in docs/stability.md).
//!
//! Linearising continuity, momentum and the PID EOS about rest (`rho = rho0 + rho'`,
//! `p = c^2 rho' + K_i R + K_d drho'/dt`, `dR/dt = rho' - R / tau`) with a Laplacian viscosity `nu`
//! and a mode `exp(s t + i k.x)` gives the characteristic equation
//!
//! `(s^2 + (K_d + nu) k^2 s + c^2 k^2)(s + lambda) + K_i k^2 = 0`,   `lambda = 1 / tau`,
//!
//! which for `lambda = 0` (the paper's PID) is `s^3 + K_d k^2 s^2 + c^2 k^2 s + K_i k^2 = 0`. By
//! Routh-Hurwitz a cubic `s^3 + a2 s^2 + a1 s + a0` with positive coefficients is stable exactly
//! when `a2 a1 > a0`, here `D c^2 k^2 + lambda D^2 k^2 + lambda^2 D > K_i` with `D = K_d + nu`
//! (`K_d c^2 k^2 > K_i` without leak or viscosity). The condition is hardest for the smallest
//! wave number, the lowest mode of the fluid body: `k = pi / (2H)` for a column of height `H`
//! under a free surface, `k^2 = (pi / 2W)^2 + (pi / 2H)^2` for the dam break's initial column
//! (free surface on top and on the right).

use crate::config::{Config, EosModel};
use crate::output::num;

/// The linear prediction for one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Wave number of the lowest mode (1/m).
    pub k: f64,
    /// Speed of sound (m/s).
    pub c: f64,
    /// Smoothing length (m).
    pub h: f64,
    /// Kinematic viscosity equivalent of the viscosity model (m^2/s).
    pub nu: f64,
    /// Integral gain (m^2/s^3), at the largest multiplier a self-tuning gain may reach.
    pub ki: f64,
    /// Derivative gain (m^2/s).
    pub kd: f64,
    /// Leak rate 1/tau (1/s).
    pub leak: f64,
    /// `a2 a1 / a0`: stable above 1 (infinite without an integral term).
    pub margin: f64,
    /// Largest real part of the roots (1/s): the lowest mode grows when positive.
    pub growth_rate: f64,
    /// Largest stable `K_i` at this `K_d` (m^2/s^3).
    pub ki_critical: f64,
    /// `K_i` of `eos.ki_factor = 1` (m^2/s^3).
    pub ki_unit: f64,
    /// Rate at which the integral removes a steady offset, the slow root `~ K_i / c^2` (1/s).
    pub settling_rate: f64,
}

impl Prediction {
    pub fn stable(&self) -> bool {
        self.growth_rate < 0.0 || self.ki == 0.0
    }

    /// `ki_critical` as a multiple of what `eos.ki_factor = 1` gives (under the configuration's
    /// gain scaling).
    pub fn ki_factor_critical(&self) -> f64 {
        self.ki_critical / self.ki_unit
    }
}

/// Speed of sound (m/s), smoothing length (m) and the lowest mode's wave number (1/m) of a
/// configuration.
pub fn scales(config: &Config) -> (f64, f64, f64) {
    (
        config.case.sound_speed(),
        config.h(),
        config.case.lowest_wave_number(),
    )
}

/// The prediction for `config` with its gains replaced by `ki_factor`, `kd_factor`.
pub fn predict_with_gains(config: &Config, ki_factor: f64, kd_factor: f64) -> Prediction {
    let mut c = config.clone();
    c.eos.ki_factor = ki_factor;
    c.eos.kd_factor = kd_factor;
    if !c.eos.model.entry().controlled {
        c.eos.model = EosModel::pid();
    }
    predict(&c)
}

/// The linear prediction of a configuration's lowest mode.
pub fn predict(config: &Config) -> Prediction {
    let (c, h, k) = scales(config);
    let e = &config.eos;
    let (ki, kd) = if e.model.entry().controlled {
        config.gains()
    } else {
        (0.0, 0.0)
    };
    let law = (e.model.entry().linear)(config, &config.eos_base(c, h));
    let ki = ki * law.ki_multiplier;
    let nu = config
        .viscosity(c, h)
        .equivalent_nu(config.case.dimensions());
    // Density diffusion as a Laplacian `D lap rho*` in continuity, `D = delta h c` (Brookshaw's
    // form of Molteni's and Fourtakas' sums); `rho* = rho + levelled K_i R / c^2`.
    let diffusion = if config.density_diffusion.model.diffuses() {
        config.density_diffusion.delta * h * c
    } else {
        0.0
    };
    let linear = Linear {
        k,
        c,
        nu,
        kd,
        ki,
        leak: law.leak_rate,
        diffusion,
        levelled: if law.levelled { 1.0 } else { 0.0 },
    };
    let (a2, a1, a0) = coefficients(&linear);
    let ki_critical = {
        // a1 and a0 are linear in K_i: a2 a1 = a0 solved for it (no bound when the margin
        // grows with K_i).
        let at = |ki| coefficients(&Linear { ki, ..linear });
        let (b2, b1, b0) = at(0.0);
        let (_, u1, u0) = at(1.0);
        let (slope1, slope0) = (u1 - b1, u0 - b0);
        let denominator = slope0 - b2 * slope1;
        if denominator > 0.0 {
            (b2 * b1 - b0) / denominator
        } else {
            f64::INFINITY
        }
    };
    let ki_unit = {
        let mut unit = config.clone();
        unit.eos.ki_factor = 1.0;
        unit.gains().0
    };
    Prediction {
        k,
        c,
        h,
        nu,
        ki,
        kd,
        leak: law.leak_rate,
        margin: if a0 > 0.0 {
            a2 * a1 / a0
        } else {
            f64::INFINITY
        },
        growth_rate: largest_real_part(a2, a1, a0),
        ki_critical,
        ki_unit,
        settling_rate: -slowest_real_root(a2, a1, a0),
    }
}

/// What the lowest mode's linearisation reads of a configuration.
#[derive(Clone, Copy)]
struct Linear {
    /// Wave number (1/m), speed of sound (m/s).
    k: f64,
    c: f64,
    /// Viscosity, derivative gain, density diffusion `D` (m^2/s).
    nu: f64,
    kd: f64,
    diffusion: f64,
    /// Integral gain (m^2/s^3), leak rate (1/s).
    ki: f64,
    leak: f64,
    /// 1 when the diffusion levels `rho + K_i R / c^2` (`pid-levelled`), 0 when `rho`.
    levelled: f64,
}

/// `(a2, a1, a0)` of the lowest mode's characteristic cubic `s^3 + a2 s^2 + a1 s + a0`:
/// continuity `s rho = -rho0 i k v - D k^2 rho*`, momentum `s v = -i k p / rho0 - nu k^2 v`,
/// `p = c^2 rho + K_i R + K_d s rho`, `s R = rho - lambda R`, `rho* = rho + levelled K_i R /
/// c^2`; eliminated, `s (s + lambda)(s + nu k^2) + k^2 (c^2 (s + lambda) + K_i + K_d s (s +
/// lambda)) + D k^2 (s + nu k^2)(s + lambda + levelled K_i / c^2) = 0`.
fn coefficients(m: &Linear) -> (f64, f64, f64) {
    let k2 = m.k * m.k;
    let c2 = m.c * m.c;
    let d = m.kd + m.nu;
    let shift = m.leak + m.levelled * m.ki / c2;
    let a2 = (d + m.diffusion) * k2 + m.leak;
    let a1 = c2 * k2 + m.leak * d * k2 + m.diffusion * k2 * (m.nu * k2 + shift);
    let a0 = m.leak * c2 * k2 + m.ki * k2 + m.diffusion * k2 * m.nu * k2 * shift;
    (a2, a1, a0)
}

/// The real root of `s^3 + a2 s^2 + a1 s + a0` (positive coefficients) nearest zero: by
/// bisection on `[-(1 + max a), 0]`, where `f(0) = a0 >= 0` and `f` is negative at the bound.
fn slowest_real_root(a2: f64, a1: f64, a0: f64) -> f64 {
    let f = |s: f64| ((s + a2) * s + a1) * s + a0;
    if a0 == 0.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (-(1.0 + a2.max(a1).max(a0)), 0.0);
    // Walk down from 0 in growing steps to the first sign change (the Cauchy bound `lo` has
    // `f(lo) < 0`), then bisect.
    let mut step = a0 / a1.max(f64::MIN_POSITIVE) * 1e-3;
    let mut s = 0.0;
    while s > lo {
        let next = (s - step).max(lo);
        if f(next) <= 0.0 {
            lo = next;
            hi = s;
            break;
        }
        s = next;
        step *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Largest real part of the roots of `s^3 + a2 s^2 + a1 s + a0`: one real root `r` (found by
/// bisection), then the quadratic `s^2 + (a2 + r) s + (a1 + r (a2 + r))` left after deflation.
pub fn largest_real_part(a2: f64, a1: f64, a0: f64) -> f64 {
    let r = slowest_real_root(a2, a1, a0);
    let b1 = a2 + r;
    let b0 = a1 + r * b1;
    let disc = b1 * b1 - 4.0 * b0;
    let quadratic = if disc < 0.0 {
        -0.5 * b1
    } else {
        0.5 * (-b1 + disc.sqrt())
    };
    quadratic.max(r)
}

/// The prediction's columns, shared by the map and the per-run `stability.csv` of a study.
pub const PREDICTION_COLUMNS: &[&str] = &[
    "ki",
    "kd",
    "margin",
    "growth_rate",
    "predicted_stable",
    "ki_factor_critical",
    "settling_rate",
];

/// The cells of [`PREDICTION_COLUMNS`].
pub fn prediction_cells(p: &Prediction) -> Vec<String> {
    vec![
        num(p.ki),
        num(p.kd),
        num(p.margin),
        num(p.growth_rate),
        u8::from(p.stable()).to_string(),
        num(p.ki_factor_critical()),
        num(p.settling_rate),
    ]
}

/// Columns of the (K_i, K_d) map: the two factors, then [`PREDICTION_COLUMNS`].
pub fn map_columns() -> Vec<String> {
    ["ki_factor", "kd_factor"]
        .iter()
        .chain(PREDICTION_COLUMNS)
        .map(|c| c.to_string())
        .collect()
}

/// The predicted map over a log grid of gain factors, rows of [`map_columns`].
pub fn map(config: &Config, ki: (f64, f64), kd: (f64, f64), points: usize) -> Vec<Vec<String>> {
    let mut table = Vec::new();
    let axis = |(lo, hi): (f64, f64), i: usize| {
        if points == 1 {
            lo
        } else {
            lo * (hi / lo).powf(i as f64 / (points - 1) as f64)
        }
    };
    for a in 0..points {
        let kd_factor = axis(kd, a);
        for b in 0..points {
            let ki_factor = axis(ki, b);
            let p = predict_with_gains(config, ki_factor, kd_factor);
            let mut row = vec![num(ki_factor), num(kd_factor)];
            row.extend(prediction_cells(&p));
            table.push(row);
        }
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cubic of `coefficients` is `det(s I - M)` of the linear system itself, formed here
    /// from the equations (state `rho`, `q = i k rho0 v`, `R`): `rho' = -q - D k^2 rho*`,
    /// `q' = k^2 p - nu k^2 q`, `R' = rho - lambda R`, `p = c^2 rho + K_i R + K_d rho'`,
    /// `rho* = rho + levelled K_i R / c^2`, with and without each term; and the levelling only
    /// widens the stable region.
    #[test]
    fn the_cubic_is_the_linear_systems_determinant() {
        let det3 = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        for (nu, kd, diffusion, leak, levelled) in [
            (0.0, 0.7, 0.0, 0.0, 0.0),
            (0.01, 0.7, 0.0, 0.3, 0.0),
            (0.01, 0.7, 0.12, 0.0, 0.0),
            (0.01, 0.7, 0.12, 0.3, 1.0),
            (0.0, 0.0, 0.2, 0.0, 1.0),
        ] {
            let m = Linear {
                k: 2.5,
                c: 23.0,
                nu,
                kd,
                diffusion,
                ki: 900.0,
                leak,
                levelled,
            };
            let (k2, c2) = (m.k * m.k, m.c * m.c);
            let w = levelled * m.ki / c2;
            // rho' row, then q' = k^2 (c^2 rho + K_i R + K_d rho') - nu k^2 q.
            let rho_row = [-diffusion * k2, -1.0, -diffusion * k2 * w];
            let q_row = [
                k2 * (c2 + kd * rho_row[0]),
                k2 * kd * rho_row[1] - nu * k2,
                k2 * (m.ki + kd * rho_row[2]),
            ];
            let r_row = [1.0, 0.0, -leak];
            let system = [rho_row, q_row, r_row];
            let (a2, a1, a0) = coefficients(&m);
            for s in [-3.0, 0.5, 7.0, 40.0] {
                let mut shifted = system.map(|row| row.map(|v| -v));
                for (d, row) in shifted.iter_mut().enumerate() {
                    row[d] += s;
                }
                let cubic = s * s * s + a2 * s * s + a1 * s + a0;
                let det = det3(shifted);
                assert!(
                    (cubic - det).abs() < 1e-9 * det.abs().max(1.0),
                    "{nu} {kd} {diffusion} {leak} {levelled} at s = {s}: {cubic} against {det}"
                );
            }
        }
        let config = |eos: &str| {
            let settings = [
                crate::config::Setting::new("eos.model", eos),
                crate::config::Setting::new("density_diffusion.model", "fourtakas"),
            ];
            Config::resolve("dambreak", &settings).expect("valid")
        };
        let (pid, levelled) = (predict(&config("pid")), predict(&config("pid-levelled")));
        assert!(pid.ki_critical.is_finite());
        assert!(
            levelled.ki_critical > pid.ki_critical,
            "{levelled:?} against {pid:?}"
        );
        assert!(levelled.margin > pid.margin);
    }
    use crate::config::CaseConfig;

    /// Each listed model's linear law reaches the prediction: Tait has no gains, pid-leaky
    /// forgets at `c / (T h)` (core/src/eos/leaky.rs), pid-self-tuning is predicted at its
    /// largest multiplier once it adapts and as pid when it does not, pid-levelled's diffusion
    /// raises the margin, and the other variants are pid's law.
    #[test]
    fn each_models_linear_law_reaches_the_prediction() {
        let at = |settings: &[(&str, toml::Value)]| {
            let settings: Vec<crate::config::Setting> = settings
                .iter()
                .map(|(p, v)| crate::config::Setting::new(*p, v.clone()))
                .chain([crate::config::Setting::new(
                    "density_diffusion.model",
                    "molteni",
                )])
                .collect();
            predict(&Config::resolve("hydrostatic", &settings).expect("valid"))
        };
        let model = |name: &str| ("eos.model", toml::Value::from(name));
        let pid = at(&[model("pid")]);
        let tait = at(&[model("tait")]);
        assert_eq!((tait.ki, tait.kd), (0.0, 0.0));
        let leaky = at(&[model("pid-leaky"), ("eos.leak.time", 50.0.into())]);
        assert!((leaky.leak - pid.c / (50.0 * pid.h)).abs() < 1e-12 * leaky.leak);
        assert_eq!(pid.leak, 0.0);
        let tuning = at(&[model("pid-self-tuning"), ("eos.tuning.max", 4.0.into())]);
        assert!((tuning.ki - 4.0 * pid.ki).abs() < 1e-12 * pid.ki);
        let still = at(&[model("pid-self-tuning"), ("eos.tuning.rate", 0.0.into())]);
        assert_eq!(still, pid);
        assert!(at(&[model("pid-levelled")]).margin > pid.margin);
        for name in ["pid-clamped", "pid-conditional", "pid-scheduled"] {
            assert_eq!(at(&[model(name)]), pid, "{name}");
        }
    }

    /// The real root found satisfies the cubic, and the sign of the growth rate agrees with
    /// Routh-Hurwitz on both sides of the boundary.
    #[test]
    fn roots_and_routh_hurwitz_agree() {
        let (c, k) = (31.3_f64, std::f64::consts::FRAC_PI_2);
        for kd in [0.05, 0.3, 1.0] {
            let critical = kd * c * c * k * k;
            for (ki, stable) in [(0.9 * critical, true), (1.1 * critical, false)] {
                let (a2, a1, a0) = (kd * k * k, c * c * k * k, ki * k * k);
                let r = slowest_real_root(a2, a1, a0);
                let f = ((r + a2) * r + a1) * r + a0;
                assert!(f.abs() < 1e-9 * a0, "residual {f}");
                let g = largest_real_part(a2, a1, a0);
                assert_eq!(g < 0.0, stable, "kd {kd} ki {ki}: growth {g}");
            }
        }
    }

    /// The slow root is `-K_i / c^2` to first order when `K_i` is small.
    #[test]
    fn slow_root_is_the_integral_settling_rate() {
        let (c, k, kd, ki) = (30.0_f64, 1.5_f64, 0.5, 10.0);
        let r = slowest_real_root(kd * k * k, c * c * k * k, ki * k * k);
        assert!((r / (-ki / (c * c)) - 1.0).abs() < 1e-3, "{r}");
    }

    /// The figure: the paper's gains on a 1 m column are stable below H/h of about 50.
    #[test]
    fn paper_gains_lose_stability_near_h_over_h_50() {
        let mut config = Config::defaults("hydrostatic").expect("defaults");
        config.viscosity.model = crate::config::ViscosityModel::named("none").expect("listed");
        let stable_at = |ratio: f64| {
            let mut c = config.clone();
            if let CaseConfig::Hydrostatic(h) = &mut c.case {
                h.dp = 1.0 / (ratio * std::f64::consts::SQRT_2);
            }
            predict(&c).stable()
        };
        let bound = std::f64::consts::PI / (2.0 * 1e-3_f64.sqrt());
        assert!(stable_at(0.99 * bound));
        assert!(!stable_at(1.01 * bound));
    }

    /// With Monaghan's viscosity (alpha 0.02) the limit moves to `H/h = (pi / 2) sqrt((1 +
    /// alpha / (2 (d + 2))) / 1e-3)`: 49.735 in 2D, 49.723 in 3D (docs/stability.md, "The H/h
    /// limit in 3D"); a column just past the 3D limit, and still inside the 2D one, is
    /// predicted unstable in 3D and stable in 2D.
    #[test]
    fn the_h_over_h_limit_in_3d_has_monaghans_3d_viscosity() {
        let stable_at = |dimensions: i64, ratio: f64| {
            let mut c = Config::defaults("hydrostatic").expect("defaults");
            if let CaseConfig::Hydrostatic(h) = &mut c.case {
                h.dimensions = dimensions;
                h.dp = 1.0 / (ratio * (dimensions as f64).sqrt());
            }
            predict(&c).stable()
        };
        let alpha = Config::defaults("hydrostatic").unwrap().viscosity.alpha;
        let limit = |d: f64| {
            std::f64::consts::FRAC_PI_2 * ((1.0 + alpha / (2.0 * (d + 2.0))) / 1e-3).sqrt()
        };
        let (two, three) = (limit(2.0), limit(3.0));
        assert!((two - 49.735).abs() < 1e-3 && (three - 49.723).abs() < 1e-3);
        assert!(stable_at(3, 0.9999 * three) && !stable_at(3, 1.0001 * three));
        assert!(stable_at(2, 1.0001 * three) && !stable_at(2, 1.0001 * two));
    }
}
