//! `pidsph bench`: particle-steps per second per core of the core on the shipped cases, with a
//! breakdown of where the time goes and the memory per particle. A benchmark, never a test.

use std::time::Instant;

use crate::cases;
use crate::config::{Config, Setting};
use crate::error::Result;
use crate::input_error;
use crate::sph::{HeapBytes, PhaseTimes};

/// One measured configuration.
#[derive(Debug, Clone)]
pub struct BenchResult {
    pub label: String,
    pub threads: usize,
    pub particles: usize,
    /// Listed neighbour pairs (both directions) at the end of the timed steps.
    pub pairs: usize,
    pub steps: u64,
    /// Force evaluations (pair passes) a step of the run's scheme.
    pub evaluations: u32,
    /// The case's dimensions.
    pub dimensions: usize,
    pub seconds: f64,
    /// Simulated time the timed steps advanced (s).
    pub simulated: f64,
    pub times: PhaseTimes,
    /// Resident memory added by building and running the case, per particle (bytes).
    pub bytes_per_particle: Option<f64>,
    /// Heap memory the run holds at the end, by capacity, per particle (bytes): exact, and
    /// unaffected by memory the allocator kept from earlier configurations.
    pub heap_bytes_per_particle: f64,
    /// The same by what holds it (bytes, the whole run).
    pub heap: HeapBytes,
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

    /// Listed pairs a second per thread inside the pair passes (their time alone, the
    /// pressures' packing included), at the list's length at the end of the timed steps.
    pub fn pair_pass_rate_per_core(&self) -> f64 {
        let pass = (self.times.density_pass + self.times.force_pass).as_secs_f64();
        self.pairs as f64 * (self.steps * u64::from(self.evaluations)) as f64
            / pass.max(1e-12)
            / self.threads as f64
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
        let heap = sim.heap_breakdown();
        let heap_bytes_per_particle = heap.total() as f64 / particles as f64;
        Ok(BenchResult {
            label: label.to_string(),
            threads,
            particles,
            pairs,
            steps: timed,
            evaluations: config.integrator().evaluations_per_step(),
            dimensions: D,
            seconds,
            simulated,
            times,
            heap_bytes_per_particle,
            heap,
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
    use crate::roofline::{fma_chains, FMA_CHAINS};
    use crate::sph::lanes::{Lanes, LANES};
    const ITERATIONS: usize = 80_000_000;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| crate::input_error!("cannot start {threads} threads: {e}"))?;
    // One clock over all threads at once: a thread the machine holds back shows.
    let start = Instant::now();
    std::hint::black_box(pool.broadcast(|_| fma_chains::<Lanes>(ITERATIONS)));
    let seconds = start.elapsed().as_secs_f64();
    Ok((FMA_CHAINS * ITERATIONS * LANES) as f64 / seconds)
}

/// One configuration of the benchmark's plan: its label, case, settings and threads.
pub struct Planned {
    pub label: String,
    pub case: &'static str,
    pub settings: Vec<Setting>,
    pub threads: usize,
}

/// The cases `pidsph bench --case` may name.
pub const BENCH_CASES: [&str; 2] = ["dambreak", "hydrostatic"];

/// What `pidsph bench` measures and how often.
pub struct BenchOptions<'a> {
    pub steps: Option<u64>,
    pub warmup: u64,
    pub eos: &'a str,
    pub quick: bool,
    pub only_case: Option<&'a str>,
    pub repeat: usize,
    pub dimensions: usize,
    /// Also measure the machine's ceilings and print each run's share of them.
    pub roofline: bool,
}

/// `pidsph bench`: the plan's configurations timed in rounds, the table of rates and time
/// shares, the two-thread speed-up, the machine's own two-core ratio and the cost against size.
pub fn run(options: &BenchOptions) -> Result<()> {
    check_options(options)?;
    let plan = plan(options);
    print_header(options);
    let (rounds, reference_ratios) = run_rounds(&plan, options)?;
    for k in 0..plan.len() {
        print_row(&rounds, k);
    }
    print_memory(&rounds[0]);
    print_thread_ratio(&plan, &rounds);
    println!(
        "the machine itself: a compute-only loop (no memory traffic) on two threads against one, per round: {}; 2.00 on two free cores",
        Spread::of(reference_ratios)
    );
    for case in BENCH_CASES {
        print_size_ratio(&plan, &rounds, case);
    }
    if options.roofline {
        print_roofline(&rounds)?;
    }
    Ok(())
}

/// The ceilings on one thread and on two at once, then each configuration's pair passes (the
/// median round's) against them: pairs a second, the flops and the record bytes they stand for
/// ([`roofline::flops_per_pair`], [`roofline::bytes_per_pair`]) and the fraction of the
/// four-lane FMA ceiling, of the eight-lane one, and of the pairs a second that the square root
/// and the division alone allow, on as many threads.
fn print_roofline(rounds: &[Vec<BenchResult>]) -> Result<()> {
    use crate::roofline;
    let ceilings = [roofline::measure(1)?, roofline::measure(2)?];
    println!("the machine's ceilings per thread (best of 3 FMA loops of 12 chains, best of 5 streams over 128 MiB arrays):");
    for c in &ceilings {
        println!(
            "  {} thread(s) at once: FMA {:.3e} flop/s in 4 lanes, {:.3e} in 8 lanes; a square root and a division {:.3e}/s in 4 lanes; copy {:.3e} B/s, triad {:.3e} B/s",
            c.threads, c.flops_4, c.flops_8, c.sqrt_div, c.copy, c.triad
        );
    }
    println!(
        "{:<28} {:>3} {:>14} {:>12} {:>12} {:>10} {:>10} {:>10}",
        "pair passes (median round)",
        "thr",
        "pairs/s/core",
        "flop/s/core",
        "B/s/core",
        "of FMA(4)",
        "of FMA(8)",
        "of sqrt+div"
    );
    for k in 0..rounds[0].len() {
        let runs = by_rate(rounds, k);
        let r = runs[runs.len() / 2];
        let ceiling = ceilings[(r.threads - 1).min(1)];
        let pairs = r.pair_pass_rate_per_core();
        let flops = pairs * roofline::flops_per_pair(r.dimensions);
        println!(
            "{:<28} {:>3} {:>14.4e} {:>12.4e} {:>12.4e} {:>9.1}% {:>9.1}% {:>9.1}%",
            r.label,
            r.threads,
            pairs,
            flops,
            pairs * roofline::bytes_per_pair(r.dimensions),
            100.0 * flops / ceiling.flops_4,
            100.0 * flops / ceiling.flops_8,
            100.0 * pairs / ceiling.sqrt_div
        );
    }
    Ok(())
}

/// Heap bytes per particle by what holds them (the first round's runs, at the end of their
/// timed steps), and the list's bytes per listed pair.
fn print_memory(round: &[BenchResult]) {
    println!(
        "{:<28} {:>3} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>10}",
        "heap bytes per particle",
        "thr",
        "total",
        "store",
        "list",
        "start",
        "packed",
        "at build",
        "pairs/p",
        "list B/pair"
    );
    for r in round {
        let per = |bytes: usize| bytes as f64 / r.particles as f64;
        println!(
            "{:<28} {:>3} {:>9.0} {:>9.0} {:>9.0} {:>9.0} {:>9.0} {:>9.0} {:>9.1} {:>10.2}",
            r.label,
            r.threads,
            per(r.heap.total()),
            per(r.heap.particles),
            per(r.heap.neighbour_list),
            per(r.heap.start_of_step),
            per(r.heap.packed),
            per(r.heap.at_last_build),
            r.pairs_per_particle(),
            r.heap.neighbour_list as f64 / r.pairs.max(1) as f64
        );
    }
}

fn check_options(options: &BenchOptions) -> Result<()> {
    if options.repeat == 0 {
        return Err(input_error!("--repeat must be at least 1"));
    }
    if options.steps == Some(0) {
        return Err(input_error!("--steps must be at least 1 (the timed steps)"));
    }
    if let Some(c) = options.only_case {
        if !BENCH_CASES.contains(&c) {
            return Err(input_error!(
                "--case {c}: unknown case; valid: {}",
                BENCH_CASES.join(", ")
            ));
        }
    }
    Ok(())
}

/// The configurations to time, the largest first (so its memory figure is clean): in 2D the
/// columns of 200,000 to 5,000 fluid particles (whether the cost per pair-step stays flat once
/// the state outgrows the caches) and the dam break at three sizes, the default on one and two
/// threads; in 3D [`plan_in_3d`]. `--quick` keeps the default dam break, `--case` one case.
fn plan(options: &BenchOptions) -> Vec<Planned> {
    let eos = Setting::new("eos.model", options.eos);
    let mut plan = if options.dimensions == 3 {
        plan_in_3d(&eos, options.quick)
    } else {
        plan_in_2d(&eos, options.quick)
    };
    if let Some(c) = options.only_case {
        plan.retain(|p| p.case == c);
    }
    plan
}

fn plan_in_2d(eos: &Setting, quick: bool) -> Vec<Planned> {
    let dambreak = |dp: f64, label: &str, threads: usize| Planned {
        label: label.into(),
        case: "dambreak",
        settings: vec![eos.clone(), Setting::new("case.dp", dp)],
        threads,
    };
    let hydrostatic = |width: f64| Planned {
        label: format!("hydrostatic dp=0.01 W={width}"),
        case: "hydrostatic",
        settings: vec![
            eos.clone(),
            Setting::new("case.dp", 0.01),
            Setting::new("case.width", width),
        ],
        threads: 1,
    };
    let mut plan = Vec::new();
    if !quick {
        plan.push(hydrostatic(20.0));
        plan.push(dambreak(0.005, "dambreak dp=0.005", 1));
    }
    plan.push(dambreak(0.01, "dambreak dp=0.01 (default)", 1));
    plan.push(dambreak(0.01, "dambreak dp=0.01 (default)", 2));
    if !quick {
        plan.push(dambreak(0.02, "dambreak dp=0.02", 1));
        for width in [8.0, 2.0, 0.5] {
            plan.push(hydrostatic(width));
        }
    }
    plan
}

fn print_header(options: &BenchOptions) {
    println!(
        "particle-steps per second (all particles), median and best of {}; time shares of the median run",
        options.repeat
    );
    println!(
        "{:<28} {:>3} {:>9} {:>6} {:>12} {:>12} {:>12} {:>6} {:>6} {:>6} {:>6} {:>8} {:>8} {:>8} {:>18} {:>12}",
        "case (EOS ".to_string() + options.eos + ")",
        "thr",
        "particles",
        "steps",
        "median",
        "per core",
        "best/core",
        "nbr%",
        "dens%",
        "force%",
        "integ%",
        "B/part",
        "heap B/p",
        "pairs/p",
        "pair-steps/s/core",
        "wall s/sim s"
    );
}

/// Repetitions in rounds over the whole plan, so that a configuration's repetitions are spread
/// over the benchmark's time, and the one- and two-thread runs of a case alternate: this
/// machine's speed drifts by 10-20% over minutes (other tenants share its memory). Each round
/// also times a compute-only loop on one and on two threads, beside the runs.
fn run_rounds(
    plan: &[Planned],
    options: &BenchOptions,
) -> Result<(Vec<Vec<BenchResult>>, Vec<f64>)> {
    let mut rounds = Vec::new();
    let mut reference_ratios = Vec::new();
    for _ in 0..options.repeat {
        let mut round = Vec::new();
        let one = reference_rate(1)?;
        for p in plan {
            round.push(measure(
                &p.label,
                p.case,
                &p.settings,
                options.warmup,
                options.steps,
                p.threads,
            )?);
        }
        reference_ratios.push(2.0 * reference_rate(2)? / one);
        rounds.push(round);
    }
    Ok((rounds, reference_ratios))
}

/// The runs of configuration `k` over the rounds, slowest first: the median is the middle one.
fn by_rate(rounds: &[Vec<BenchResult>], k: usize) -> Vec<&BenchResult> {
    let mut runs: Vec<_> = rounds.iter().map(|round| &round[k]).collect();
    runs.sort_by(|a, b| a.rate().total_cmp(&b.rate()));
    runs
}

/// The table's row of configuration `k`: the median round's rates and shares, the best rate,
/// the first round's memory.
fn print_row(rounds: &[Vec<BenchResult>], k: usize) {
    let memory = rounds[0][k].bytes_per_particle;
    let runs = by_rate(rounds, k);
    let best = runs[runs.len() - 1].rate_per_core();
    let r = runs[runs.len() / 2];
    let total = r.seconds.max(1e-12);
    let pct = |d: std::time::Duration| 100.0 * d.as_secs_f64() / total;
    println!(
        "{:<28} {:>3} {:>9} {:>6} {:>12.4e} {:>12.4e} {:>12.4e} {:>6.1} {:>6.1} {:>6.1} {:>6.1} {:>8} {:>8.0} {:>8.1} {:>18.4e} {:>12.1}",
        r.label,
        r.threads,
        r.particles,
        r.steps,
        r.rate(),
        r.rate_per_core(),
        best,
        pct(r.times.neighbours),
        pct(r.times.density_pass),
        pct(r.times.force_pass),
        pct(r.times.integration),
        memory
            .map(|b| format!("{b:.0}"))
            .unwrap_or_else(|| "-".into()),
        r.heap_bytes_per_particle,
        r.pairs_per_particle(),
        r.rate_per_core() * r.pairs_per_particle(),
        r.wall_per_simulated_second()
    );
}

/// Two threads against one on the default dam break, from the runs of the same round (back to
/// back); the fastest of each is the one least disturbed by other tenants.
fn print_thread_ratio(plan: &[Planned], rounds: &[Vec<BenchResult>]) {
    let index = |threads: usize| {
        plan.iter()
            .position(|p| p.label.contains("(default)") && p.threads == threads)
    };
    let (Some(one), Some(two)) = (index(1), index(2)) else {
        return;
    };
    let ratios = Spread::of(
        rounds
            .iter()
            .map(|round| round[two].rate() / round[one].rate())
            .collect(),
    );
    let best = |k: usize| {
        rounds
            .iter()
            .map(|round| round[k].rate())
            .fold(0.0, f64::max)
    };
    println!(
        "two threads against one on the default dam break, per round: {ratios}, {} rounds; fastest against fastest {:.2}",
        rounds.len(),
        best(two) / best(one)
    );
}

/// The plan of `pidsph bench --dimensions 3`: (label, case, settings, threads), the largest
/// first. Columns 1 m high at dp = 0.02 m (h = sqrt(3) dp, 53 layers with the walls), periodic
/// squares 0.28, 0.88, 2.8 and 4 m wide: 10,388, 102,608, 1,038,800 and 2,120,000 particles,
/// whether the cost per pair-step and the memory per particle stay flat from 10^4 to 2 10^6; the dam break in a tank 0.2 m wide, 2.2 m high
/// (192,880 particles, 50,000 of them fluid) on one and two threads.
fn plan_in_3d(eos: &Setting, quick: bool) -> Vec<Planned> {
    let three = |settings: &[Setting]| {
        let mut all = vec![eos.clone(), Setting::new("case.dimensions", 3)];
        all.extend_from_slice(settings);
        all
    };
    let column = |width: f64| Planned {
        label: format!("hydrostatic 3D dp=0.02 W={width}"),
        case: "hydrostatic",
        settings: three(&[
            Setting::new("case.dp", 0.02),
            Setting::new("case.width", width),
        ]),
        threads: 1,
    };
    let dambreak = |threads: usize| Planned {
        label: "dambreak 3D dp=0.02 (default)".to_string(),
        case: "dambreak",
        settings: three(&[
            Setting::new("case.dp", 0.02),
            Setting::new("case.tank_width", 0.2),
            Setting::new("case.tank_height", 2.2),
        ]),
        threads,
    };
    let mut plan = Vec::new();
    if !quick {
        plan.push(column(4.0));
        plan.push(column(2.8));
    }
    plan.push(dambreak(1));
    plan.push(dambreak(2));
    if !quick {
        plan.push(column(0.88));
        plan.push(column(0.28));
    }
    plan
}

/// Prints how much more a particle-step (and a pair-step) costs at the largest one-thread size
/// of `case` than at the smallest, per round (back to back, so the machine's drift cancels).
fn print_size_ratio(plan: &[Planned], rounds: &[Vec<BenchResult>], case: &str) {
    let sizes: Vec<usize> = (0..plan.len())
        .filter(|&k| plan[k].case == case && plan[k].threads == 1)
        .collect();
    let by_size = |k: &&usize| rounds[0][**k].particles;
    let (Some(&small), Some(&large)) = (
        sizes.iter().min_by_key(by_size),
        sizes.iter().max_by_key(by_size),
    ) else {
        return;
    };
    if small == large {
        return;
    }
    let per_particle = Spread::of(
        rounds
            .iter()
            .map(|r| r[small].rate() / r[large].rate())
            .collect(),
    );
    let per_pair = Spread::of(
        rounds
            .iter()
            .map(|r| {
                (r[small].rate() * r[small].pairs_per_particle())
                    / (r[large].rate() * r[large].pairs_per_particle())
            })
            .collect(),
    );
    let r = &rounds[0];
    println!(
        "{case}: cost at {} particles against {} (one thread), per round: per particle-step {per_particle}, per pair-step {per_pair}",
        r[large].particles,
        r[small].particles,
    );
}

/// The median and range of per-round ratios, printed as `median M (from A to B)`.
struct Spread {
    median: f64,
    lowest: f64,
    highest: f64,
}

impl Spread {
    /// Of at least one value.
    fn of(mut values: Vec<f64>) -> Self {
        values.sort_by(f64::total_cmp);
        Spread {
            median: values[values.len() / 2],
            lowest: values[0],
            highest: values[values.len() - 1],
        }
    }
}

impl std::fmt::Display for Spread {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "median {:.2} (from {:.2} to {:.2})",
            self.median, self.lowest, self.highest
        )
    }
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
