//! Scores of a run (the column names are a contract, DESIGN.md) and the verdicts: the stability
//! watch after every step ([`instability`]) and the grid-noise verdict over the scoring window
//! ([`noise_verdict`]). The columns themselves are one table, [`columns`].

pub mod columns;
pub mod series;

pub use columns::Scores;

use crate::config::Config;
use crate::sph::{Simulation, StepStats};

/// Outcome class of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Status {
    #[default]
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
    /// Stopped early because its scores so far already break a bound of `scoring.prune` for
    /// good ([`prune_verdict`]): infeasible, whatever the rest of the run would have done.
    Pruned,
}

impl Status {
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Unstable => "unstable",
            Status::Noisy => "noisy",
            Status::Timeout => "timeout",
            Status::Failed => "failed",
            Status::Pruned => "pruned",
        }
    }

    /// The status a word names, as [`Status::as_str`] writes it.
    pub fn parse(word: &str) -> Option<Status> {
        [
            Status::Ok,
            Status::Unstable,
            Status::Noisy,
            Status::Timeout,
            Status::Failed,
            Status::Pruned,
        ]
        .into_iter()
        .find(|s| s.as_str() == word)
    }
}

/// Time-weighted statistics of the step statistics over the scoring window (and, for
/// `density_error_compression`, `_expansion` and `_run`, over the whole run).
#[derive(Debug, Clone, Default)]
pub struct WindowStats {
    /// Start of the window (s).
    pub start: f64,
    run_weight: f64,
    compression_mean: f64,
    expansion_mean: f64,
    run_error_mean: f64,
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
        let run_w = dt / self.run_weight;
        self.compression_mean += run_w * (s.density_compression_mean - self.compression_mean);
        self.expansion_mean += run_w * (s.density_expansion_mean - self.expansion_mean);
        self.run_error_mean += run_w * (s.density_error_mean - self.run_error_mean);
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

    /// The least the score `score` ([`crate::config::PRUNABLE`]) can end at, given the run so
    /// far: `horizon` is the latest the run can end (s), `longest_step` the longest step (s; the
    /// window's first step may begin before it), `particles_left` the fluid particles that left
    /// so far. `None` for a score that is not prunable or has no value yet.
    pub fn floor(
        &self,
        score: &str,
        horizon: f64,
        longest_step: f64,
        particles_left: u64,
    ) -> Option<f64> {
        let over_run = |mean: f64| mean * self.run_weight / horizon;
        let window = horizon - self.start + longest_step;
        let in_window = |mean: f64| (self.weight > 0.0).then(|| mean * self.weight / window);
        match score {
            "density_error_run" => Some(over_run(self.run_error_mean)),
            "density_error_compression" => Some(over_run(self.compression_mean)),
            "density_error_expansion" => Some(over_run(self.expansion_mean)),
            "density_error_mean" => in_window(self.err_mean),
            "div_rms" => in_window(self.div_rms),
            "density_error_max" => (self.weight > 0.0).then_some(self.err_max),
            "particles_left" => Some(particles_left as f64),
            _ => None,
        }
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
            scores.density_error_expansion = Some(self.expansion_mean);
            scores.density_error_run = Some(self.run_error_mean);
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

/// How far `v` lies past its upper bound `limit`, relative to the bound (negative inside it); a
/// bound of zero (e.g. `particles_left = 0`) has no scale, so its excess counts as it is. The
/// one measure of a bound's excess: a study's ranking and solvers, and a pruned run's
/// `pruned_excess`.
pub fn margin(v: f64, limit: f64) -> f64 {
    let scale = if limit == 0.0 { 1.0 } else { limit.abs() };
    (v - limit) / scale
}

/// Why a run was pruned, and the [`margin`] of the floor it was stopped on past its bound.
#[derive(Debug, Clone, PartialEq)]
pub struct PruneVerdict {
    pub reason: String,
    /// The least excess the score could have ended at: `margin(floor, bound)`, positive.
    pub excess: f64,
}

/// The pruning verdict after a step: why the run cannot keep one of `scoring.prune`'s bounds
/// whatever the rest of it does, if so.
pub fn prune_verdict<const D: usize>(
    config: &Config,
    window: &WindowStats,
    sim: &Simulation<D>,
) -> Option<PruneVerdict> {
    // The last step may end past `end_time`, by at most one step.
    let longest_step = sim.dt_cap();
    let horizon = config.numerics.end_time + longest_step;
    config.scoring.prune.iter().find_map(|b| {
        let floor = window.floor(&b.score, horizon, longest_step, sim.escaped as u64)?;
        (floor > b.bound).then(|| PruneVerdict {
            reason: format!(
                "pruned: {} is at least {floor:.4e} whatever follows, past its bound {} (scoring.prune)",
                b.score, b.bound
            ),
            excess: margin(floor, b.bound),
        })
    })
}

/// The stability watch: why the state after a step is unstable, if it is. Particles that left
/// the tank over its walls are not a failure (the core removes them); particles through a wall,
/// non-finite values, speeds past the speed of sound, a density error past the bound and a
/// collapsing step are.
pub fn instability<const D: usize>(
    config: &Config,
    sim: &Simulation<D>,
    s: &StepStats,
) -> Option<String> {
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
    if let Some(short) = sim.list_uncovered() {
        return Some(format!(
            "the neighbour list cannot cover the step: a share of the skin is {:.3e} m short of its particle's reach (a periodic axis too short for the step; lower numerics.cfl)",
            short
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
    let floor = s.noise_floor * config.case.velocity_scale() / h;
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
            density_expansion_mean: (1.0 - mean_density).max(0.0),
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
        let run_mean =
            |f: &dyn Fn(f64) -> f64| samples.iter().map(|s| s.1 * f(s.2)).sum::<f64>() / run_total;
        let expansion = run_mean(&|m| (1.0 - m).max(0.0));
        let both = run_mean(&|m| (m - 1.0).abs());
        assert!(expansion > 0.0, "the samples expand too");
        let got = scores.density_error_expansion.unwrap();
        assert!((got - expansion).abs() < 1e-15, "{got} vs {expansion}");
        let got = scores.density_error_run.unwrap();
        assert!((got - both).abs() < 1e-15, "{got} vs {both}");
        assert!(scores.pressure_noise.is_none(), "no sample was taken");
    }

    /// Every prunable score's floor, taken after each step, is at most the score the whole run
    /// ends with (so no run that would keep its bound is pruned), and the last floor is the
    /// final value less at most the steps the floor allows for past the end. The samples'
    /// errors rise, fall and vary their steps, and the last step ends past the end time.
    #[test]
    fn a_prunable_scores_floor_never_passes_its_final_value() {
        let (end, start, longest) = (5.0, 3.75, 0.08);
        let mut samples = Vec::new();
        let mut t = 0.0;
        for k in 0.. {
            let dt = 0.03 + 0.05 * ((k % 5) as f64 / 4.0);
            t += dt;
            let mut s = stats(1.0 + 1e-3 * (0.3 * k as f64).sin().powi(3));
            s.div_rms = 0.1 + 0.05 * (0.2 * k as f64).cos();
            samples.push((t, dt, s));
            if t >= end {
                break;
            }
        }
        let mut w = WindowStats::new(start);
        let mut floors = Vec::new();
        for (k, (t, dt, s)) in samples.iter().enumerate() {
            w.add(*t, *dt, s);
            let left = (k / 20) as u64;
            floors.push(
                crate::config::PRUNABLE
                    .iter()
                    .map(|&(name, _)| (name, w.floor(name, end + longest, longest, left)))
                    .collect::<Vec<_>>(),
            );
        }
        let mut scores = Scores::empty();
        w.fill(&mut scores, 0.01);
        let last_left = ((samples.len() - 1) / 20) as u64;
        scores.particles_left = last_left;
        for &(name, _) in crate::config::PRUNABLE {
            let column = columns::column(name).expect("a prunable score is a column");
            let last = column.number(&scores).expect("the run filled it");
            let mut seen = 0;
            for step in &floors {
                let (_, floor) = step.iter().find(|f| f.0 == name).expect("each name");
                if let Some(floor) = floor {
                    seen += 1;
                    assert!(
                        *floor <= last * (1.0 + 1e-12),
                        "{name}: floor {floor} past the final {last}"
                    );
                }
            }
            assert!(seen > 0, "{name} never had a floor");
            let (_, final_floor) = floors.last().unwrap().iter().find(|f| f.0 == name).unwrap();
            let final_floor = final_floor.unwrap();
            // Tight but for the allowance of a step past the end (two for the window).
            let slack = 2.0 * longest / (end - start);
            assert!(
                final_floor >= (1.0 - slack) * last,
                "{name}: the floor at the end ({final_floor}) is far below the final value {last}"
            );
        }
        assert!(w.floor("pressure_noise", end, longest, 0).is_none());
        assert!(w.floor("mean_density_offset", end, longest, 0).is_none());
    }
}
