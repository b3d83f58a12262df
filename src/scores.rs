//! Scores of a run (the column names are a contract, DESIGN.md) and the verdicts: the stability
//! watch after every step ([`instability`]) and the grid-noise verdict over the scoring window
//! ([`noise_verdict`]).

use crate::config::Config;
use crate::sph::{Simulation, StepStats};

/// Outcome class of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok,
    /// Stopped early by the stability watch; a result, not an error.
    Unstable,
    /// Ran to the end, but its velocity field is dominated by sustained grid-scale noise over
    /// the scoring window ([`noise_verdict`]): a result a reviewer would not accept.
    Noisy,
    /// Stopped at its wall-clock limit (`numerics.max_wall_s`) before its end time.
    Timeout,
    /// The run itself failed (a panic or an error), recorded with its message.
    Failed,
}

impl Status {
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Unstable => "unstable",
            Status::Noisy => "noisy",
            Status::Timeout => "timeout",
            Status::Failed => "failed",
        }
    }
}

/// The scores of one run. `None` is "not applicable" or "not reached" (an empty CSV cell).
#[derive(Debug, Clone, PartialEq)]
pub struct Scores {
    pub status: Status,
    pub status_reason: String,
    /// Simulated time at which the status was decided (s).
    pub status_time: Option<f64>,
    pub density_error_mean: Option<f64>,
    pub density_error_max: Option<f64>,
    /// The whole run's time average of `mean_i max(rho_i / rho0 - 1, 0)`: the density error of
    /// implicit solvers (SPlisHSPlasH's DFSPH), which count compression only.
    pub density_error_compression: Option<f64>,
    pub mean_density_offset: Option<f64>,
    pub div_rms: Option<f64>,
    pub density_oscillation: Option<f64>,
    /// Over the window, `div_rms h / v_rms`: the velocity field's wave number in units of
    /// `1/h`, about 0.01 for a flow resolved by the particles and about 1 for grid-scale noise.
    pub grid_noise: Option<f64>,
    /// Over the window, the mean of the RMS spread of fluid pressures about their neighbours'
    /// linear fit ([`crate::sph::pressure_noise`]), in units of `rho0 g H` (H the column's
    /// height): what density diffusion is for. Sampled at every time-series row.
    pub pressure_noise: Option<f64>,
    pub pressure_error: Option<f64>,
    pub front_error: Option<f64>,
    pub front_error_mm: Option<f64>,
    /// Against a study's reference run ([`REFERENCE_COLUMNS`]): the RMS of the surge front's
    /// difference, in units of the column's width, until either front reaches the far wall.
    pub front_deviation: Option<f64>,
    /// Against a study's reference run: the RMS difference of the first probe's pressure
    /// (its moving mean, [`crate::cases::dambreak::probe_deviation`]) in units of `rho0 g H`.
    pub probe_deviation: Option<f64>,
    pub particles: usize,
    /// Fluid particles that left the tank over its walls (removed, not scored).
    pub particles_left: usize,
    /// When the first of them left (s).
    pub first_left_time: Option<f64>,
    pub steps: u64,
    pub mean_dt: f64,
    /// The share of steps whose `dt` each branch of the time step set: `CFL h / c`,
    /// `CFL sqrt(h / |a|)` and the diffusive branch of the derivative term and viscosity.
    pub dt_acoustic_share: f64,
    pub dt_force_share: f64,
    pub dt_diffusive_share: f64,
    pub sim_time: f64,
    pub wall_s: f64,
}

/// The columns a study with a reference run (`[reference]`, [`crate::study::reference`]) adds
/// after [`SCORE_COLUMNS`]; a run's own `summary.csv` has no reference and not these.
pub const REFERENCE_COLUMNS: &[&str] = &["front_deviation", "probe_deviation"];

/// Column names of the scores, in table order (after `run_id` and the varied parameters).
pub const SCORE_COLUMNS: &[&str] = &[
    "status",
    "status_reason",
    "status_time",
    "density_error_mean",
    "density_error_max",
    "density_error_compression",
    "mean_density_offset",
    "div_rms",
    "density_oscillation",
    "grid_noise",
    "pressure_noise",
    "pressure_error",
    "front_error",
    "front_error_mm",
    "particles",
    "particles_left",
    "first_left_time",
    "steps",
    "mean_dt",
    "dt_acoustic_share",
    "dt_force_share",
    "dt_diffusive_share",
    "sim_time",
    "wall_s",
];

fn cell(v: Option<f64>) -> String {
    v.map(|x| format!("{x:e}")).unwrap_or_default()
}

impl Scores {
    /// Scores of a run that has not started: status ok, nothing measured.
    pub fn empty() -> Self {
        Scores {
            status: Status::Ok,
            status_reason: String::new(),
            status_time: None,
            density_error_mean: None,
            density_error_max: None,
            density_error_compression: None,
            mean_density_offset: None,
            div_rms: None,
            density_oscillation: None,
            grid_noise: None,
            pressure_noise: None,
            pressure_error: None,
            front_error: None,
            front_error_mm: None,
            front_deviation: None,
            probe_deviation: None,
            particles: 0,
            particles_left: 0,
            first_left_time: None,
            steps: 0,
            mean_dt: 0.0,
            dt_acoustic_share: 0.0,
            dt_force_share: 0.0,
            dt_diffusive_share: 0.0,
            sim_time: 0.0,
            wall_s: 0.0,
        }
    }

    /// The values of [`SCORE_COLUMNS`], as CSV cells.
    pub fn cells(&self) -> Vec<String> {
        vec![
            self.status.as_str().to_string(),
            self.status_reason.clone(),
            cell(self.status_time),
            cell(self.density_error_mean),
            cell(self.density_error_max),
            cell(self.density_error_compression),
            cell(self.mean_density_offset),
            cell(self.div_rms),
            cell(self.density_oscillation),
            cell(self.grid_noise),
            cell(self.pressure_noise),
            cell(self.pressure_error),
            cell(self.front_error),
            cell(self.front_error_mm),
            self.particles.to_string(),
            self.particles_left.to_string(),
            cell(self.first_left_time),
            self.steps.to_string(),
            format!("{:e}", self.mean_dt),
            format!("{:.4}", self.dt_acoustic_share),
            format!("{:.4}", self.dt_force_share),
            format!("{:.4}", self.dt_diffusive_share),
            format!("{:e}", self.sim_time),
            format!("{:.3}", self.wall_s),
        ]
    }

    /// The values of [`REFERENCE_COLUMNS`], as CSV cells.
    pub fn reference_cells(&self) -> Vec<String> {
        vec![cell(self.front_deviation), cell(self.probe_deviation)]
    }
}

/// Time-weighted statistics of the step statistics over the scoring window (and, for
/// `density_error_compression`, over the whole run).
#[derive(Debug, Clone, Default)]
pub struct WindowStats {
    /// Start of the window (s).
    pub start: f64,
    run_weight: f64,
    compression_mean: f64,
    pressure_noise_sum: f64,
    pressure_noise_samples: usize,
    weight: f64,
    err_mean: f64,
    err_max: f64,
    div_rms: f64,
    velocity_rms: f64,
    /// Weighted running mean and sum of squared deviations of `mean_density - 1` (West 1979).
    offset_mean: f64,
    offset_m2: f64,
}

impl WindowStats {
    pub fn new(start: f64) -> Self {
        Self {
            start,
            ..Default::default()
        }
    }

    /// Adds the state after a step ending at `t` of length `dt`.
    pub fn add(&mut self, t: f64, dt: f64, s: &StepStats) {
        if dt <= 0.0 {
            return;
        }
        self.run_weight += dt;
        self.compression_mean +=
            dt / self.run_weight * (s.density_compression_mean - self.compression_mean);
        if t < self.start {
            return;
        }
        self.weight += dt;
        let w = dt / self.weight;
        self.err_mean += w * (s.density_error_mean - self.err_mean);
        self.err_max = self.err_max.max(s.density_error_max);
        self.div_rms += w * (s.div_rms - self.div_rms);
        self.velocity_rms += w * (s.velocity_rms - self.velocity_rms);
        let offset = s.mean_density - 1.0;
        let delta = offset - self.offset_mean;
        self.offset_mean += w * delta;
        self.offset_m2 += dt * delta * (offset - self.offset_mean);
    }

    /// Whether `t` (s) is inside the window.
    pub fn contains(&self, t: f64) -> bool {
        t >= self.start
    }

    /// Adds a sample of the pressure noise (in units of the case's pressure scale) taken inside
    /// the window.
    pub fn add_pressure_noise(&mut self, noise: f64) {
        self.pressure_noise_sum += noise;
        self.pressure_noise_samples += 1;
    }

    /// Writes the window scores; leaves them `None` when the window was never reached. `h` is
    /// the smoothing length (m).
    pub fn fill(&self, scores: &mut Scores, h: f64) {
        if self.run_weight > 0.0 {
            scores.density_error_compression = Some(self.compression_mean);
        }
        if self.pressure_noise_samples > 0 {
            scores.pressure_noise =
                Some(self.pressure_noise_sum / self.pressure_noise_samples as f64);
        }
        if self.weight <= 0.0 {
            return;
        }
        scores.density_error_mean = Some(self.err_mean);
        scores.density_error_max = Some(self.err_max);
        scores.mean_density_offset = Some(self.offset_mean);
        scores.div_rms = Some(self.div_rms);
        scores.density_oscillation = Some((self.offset_m2 / self.weight).max(0.0).sqrt());
        scores.grid_noise = (self.velocity_rms > 0.0).then(|| self.div_rms * h / self.velocity_rms);
    }
}

/// The stability watch: why the state after a step is unstable, if it is. Particles that left
/// the tank over its walls are not a failure (the core removes them); particles through a wall,
/// non-finite values, speeds past the speed of sound, a density error past the bound and a
/// collapsing step are.
pub fn instability(config: &Config, sim: &Simulation, s: &StepStats) -> Option<String> {
    let n = &config.numerics;
    if s.non_finite {
        return Some("non-finite position, velocity or density (NaN or infinity)".into());
    }
    if s.breached > 0 {
        return Some(format!(
            "{} fluid particle(s) went through a wall",
            s.breached
        ));
    }
    let c = sim.params.sound_speed;
    if s.max_speed > c {
        return Some(format!(
            "runaway speed {:.3e} m/s, past the speed of sound {c:.3e} m/s",
            s.max_speed
        ));
    }
    if s.density_error_max > n.max_density_error {
        return Some(format!(
            "density error {:.3} exceeds numerics.max_density_error = {}",
            s.density_error_max, n.max_density_error
        ));
    }
    if sim.dt < n.min_dt_fraction * sim.dt_cap() {
        return Some(format!(
            "time step collapsed to {:.3e} s (below numerics.min_dt_fraction = {} of CFL h/c)",
            sim.dt, n.min_dt_fraction
        ));
    }
    None
}

/// The grid-noise verdict over the scoring window: why an `ok` run is `noisy`, if it is. Noisy
/// when the velocity field's wave number `grid_noise = div_rms h / v_rms` exceeds
/// `scoring.max_grid_noise` (a flow the particles resolve sits near 0.01, grid-scale noise
/// near 1) while the divergence itself is above `scoring.noise_floor U / h` (`U` the case's
/// velocity scale, `sqrt(g H)`): a fluid at rest with a negligible jitter is not flagged.
pub fn noise_verdict(config: &Config, scores: &Scores) -> Option<String> {
    let s = &config.scoring;
    let (noise, div) = (scores.grid_noise?, scores.div_rms?);
    let h = config.h();
    let floor = s.noise_floor * crate::cases::velocity_scale(config) / h;
    (noise > s.max_grid_noise && div > floor).then(|| {
        format!(
            "grid-scale noise: div_rms h / v_rms = {noise:.3} over the window (above scoring.max_grid_noise = {}) at div_rms = {div:.3e} 1/s (above scoring.noise_floor U/h = {floor:.3e})",
            s.max_grid_noise
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(mean_density: f64) -> StepStats {
        StepStats {
            mean_density,
            density_error_mean: (mean_density - 1.0).abs(),
            density_error_max: 2.0 * (mean_density - 1.0).abs(),
            density_compression_mean: (mean_density - 1.0).max(0.0),
            ..Default::default()
        }
    }

    /// The weighted statistics equal a brute-force computation with unequal weights.
    #[test]
    fn window_statistics_match_brute_force() {
        let samples: Vec<(f64, f64, f64)> = (0..50)
            .map(|k| {
                let t = 0.1 * k as f64;
                let dt = 0.05 + 0.01 * (k % 7) as f64;
                (t, dt, 1.0 + 1e-3 * (0.7 * k as f64).sin() + 2e-4)
            })
            .collect();
        let mut w = WindowStats::new(2.0);
        for &(t, dt, m) in &samples {
            w.add(t, dt, &stats(m));
        }
        let inside: Vec<_> = samples.iter().filter(|s| s.0 >= 2.0).collect();
        let total: f64 = inside.iter().map(|s| s.1).sum();
        let mean: f64 = inside.iter().map(|s| s.1 * (s.2 - 1.0)).sum::<f64>() / total;
        let var: f64 = inside
            .iter()
            .map(|s| s.1 * (s.2 - 1.0 - mean).powi(2))
            .sum::<f64>()
            / total;
        let mut scores = Scores::empty();
        w.fill(&mut scores, 0.01);
        assert!((scores.mean_density_offset.unwrap() - mean).abs() < 1e-15);
        assert!((scores.density_oscillation.unwrap() - var.sqrt()).abs() < 1e-12);
        let max = inside
            .iter()
            .map(|s| 2.0 * (s.2 - 1.0).abs())
            .fold(0.0, f64::max);
        assert_eq!(scores.density_error_max.unwrap(), max);
        // The compression error averages over the whole run, not the window.
        let run_total: f64 = samples.iter().map(|s| s.1).sum();
        let compression: f64 = samples
            .iter()
            .map(|s| s.1 * (s.2 - 1.0).max(0.0))
            .sum::<f64>()
            / run_total;
        let got = scores.density_error_compression.unwrap();
        assert!((got - compression).abs() < 1e-15, "{got} vs {compression}");
        assert!(scores.pressure_noise.is_none(), "no sample was taken");
    }
}
