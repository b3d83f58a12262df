//! `pidsph bench`: particle-steps per second per core of the core on the shipped cases, with a
//! breakdown of where the time goes and the memory per particle. A benchmark, never a test.

use std::time::Instant;

use crate::cases;
use crate::config::{Config, Setting};
use crate::error::Result;
use crate::sph::PhaseTimes;

/// One measured configuration.
#[derive(Debug, Clone)]
pub struct BenchResult {
    pub label: String,
    pub threads: usize,
    pub particles: usize,
    /// Listed neighbour pairs (both directions) at the end of the timed steps.
    pub pairs: usize,
    pub steps: u64,
    pub seconds: f64,
    /// Simulated time the timed steps advanced (s).
    pub simulated: f64,
    pub times: PhaseTimes,
    /// Resident memory added by building and running the case, per particle (bytes).
    pub bytes_per_particle: Option<f64>,
    /// Heap memory the run holds at the end, by capacity, per particle (bytes): exact, and
    /// unaffected by memory the allocator kept from earlier configurations.
    pub heap_bytes_per_particle: f64,
}

impl BenchResult {
    /// Particle-steps per second (all particles, fluid and wall).
    pub fn rate(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.seconds
    }

    /// Particle-steps per second per thread.
    pub fn rate_per_core(&self) -> f64 {
        self.rate() / self.threads as f64
    }

    /// Wall-clock seconds per simulated second over the timed steps: the figure a user
    /// compares between codes (it counts the time step as well as the cost of a step).
    pub fn wall_per_simulated_second(&self) -> f64 {
        self.seconds / self.simulated.max(1e-300)
    }

    /// Listed pairs per particle: the work per particle-step, which differs between
    /// geometries (walls list fewer pairs), so the rate per pair is the size-independent one.
    pub fn pairs_per_particle(&self) -> f64 {
        self.pairs as f64 / self.particles as f64
    }
}

/// Resident set size of this process (bytes), from `/proc/self/statm`, where available.
fn resident_bytes() -> Option<f64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: f64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096.0)
}

/// Builds the case of `case` with `settings` and times `steps` steps after `warmup` steps, or
/// with `steps = None` every step to the case's `numerics.end_time` (the steps `pidsph simulate`
/// takes, without its output), on a pool of `threads` threads.
pub fn measure(
    label: &str,
    case: &str,
    settings: &[Setting],
    warmup: u64,
    steps: Option<u64>,
    threads: usize,
) -> Result<BenchResult> {
    let config = Config::resolve(case, settings)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::input_error!("cannot start {threads} threads: {e}"))?;
    pool.install(|| match config.case.dimensions() {
        3 => measure_in::<3>(label, &config, warmup, steps, threads),
        _ => measure_in::<2>(label, &config, warmup, steps, threads),
    })
}

/// [`measure`] of a configuration in `D` dimensions, on the current thread pool.
fn measure_in<const D: usize>(
    label: &str,
    config: &Config,
    warmup: u64,
    steps: Option<u64>,
    threads: usize,
) -> Result<BenchResult> {
    {
        let before = resident_bytes();
        let mut setup = cases::build::<D>(config)?;
        let sim = &mut setup.sim;
        for _ in 0..warmup {
            sim.step();
        }
        let times_before = sim.times;
        let time_before = sim.time;
        let end = config.numerics.end_time;
        let start = Instant::now();
        let mut timed = 0;
        while steps.map_or(sim.time < end, |n| timed < n) {
            sim.step();
            timed += 1;
        }
        let seconds = start.elapsed().as_secs_f64();
        let simulated = sim.time - time_before;
        let t = sim.times;
        let times = PhaseTimes {
            neighbours: t.neighbours - times_before.neighbours,
            density_pass: t.density_pass - times_before.density_pass,
            force_pass: t.force_pass - times_before.force_pass,
            integration: t.integration - times_before.integration,
        };
        let after = resident_bytes();
        let particles = sim.particles().len();
        let pairs = sim.pair_count();
        let heap_bytes_per_particle = sim.heap_bytes() as f64 / particles as f64;
        Ok(BenchResult {
            label: label.to_string(),
            threads,
            particles,
            pairs,
            steps: timed,
            seconds,
            simulated,
            times,
            heap_bytes_per_particle,
            bytes_per_particle: before
                .zip(after)
                .map(|(b, a)| (a - b).max(0.0) / particles as f64),
        })
    }
}

/// Speed of a compute-only reference loop (independent fused multiply-adds in SIMD lanes, no
/// memory traffic) per thread, when `threads` threads run it at once (multiply-adds per second
/// per thread). On a machine whose cores are shared with other tenants this tells the
/// machine's own two-thread scaling at the moment apart from the code's.
pub fn reference_rate(threads: usize) -> Result<f64> {
    use crate::sph::lanes::{Lanes, LANES};
    const CHAINS: usize = 12;
    const ITERATIONS: usize = 80_000_000;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::input_error!("cannot start {threads} threads: {e}"))?;
    let start = Instant::now();
    let sums = pool.broadcast(|_| {
        let m = std::hint::black_box(Lanes::splat(0.999_999));
        let c = std::hint::black_box(Lanes::splat(1e-7));
        let mut acc: [Lanes; CHAINS] = std::array::from_fn(|k| Lanes::splat(k as f64));
        for _ in 0..ITERATIONS {
            for a in &mut acc {
                *a = a.mul_add(m, c);
            }
        }
        acc.iter().map(|a| a.reduce_add()).sum::<f64>()
    });
    std::hint::black_box(sums);
    let seconds = start.elapsed().as_secs_f64();
    Ok((CHAINS * ITERATIONS * LANES) as f64 / seconds)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The whole-run mode takes exactly the steps `pidsph simulate` takes to the end time, and
    /// the fixed-count mode exactly its count after the warm-up.
    #[test]
    fn whole_run_mode_takes_the_runs_steps() {
        let settings = [
            Setting::new("case.dp", 0.1),
            Setting::new("numerics.end_time", 0.02),
        ];
        let config = Config::resolve("dambreak", &settings).expect("valid settings");
        let run = crate::run::run(&config, None, None).expect("the run");
        let whole = measure("whole", "dambreak", &settings, 0, None, 1).expect("bench");
        assert!(run.steps > 10, "{} steps", run.steps);
        assert_eq!(whole.steps, run.steps);
        assert_eq!(whole.simulated, run.sim_time);
        let counted = measure("counted", "dambreak", &settings, 3, Some(7), 1).expect("bench");
        assert_eq!(counted.steps, 7);
        assert!(counted.simulated > 0.0 && counted.simulated < whole.simulated);
    }
}
