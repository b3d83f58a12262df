//! Conservation and stability of the SPH core on periodic boxes (no walls, no gravity), and the
//! pair pass against brute force, in two dimensions and, where marked, three.

use pidsph_core::diffusion::{Fourtakas, Molteni};
use pidsph_core::eos::{pid, Pid, Tait};
use pidsph_core::lattice;
use pidsph_core::viscosity::Artificial;
use pidsph_core::{
    DensityDiffusion, EquationOfState, Integrator, Particles, PeriodicAxis, Periodicity, SimParams,
    Simulation, Viscosity,
};

mod common;

use common::{box_params, RHO0};

/// A fully periodic box of `nx` by `ny` particles at spacing `dp`, with velocities from `velocity`.
fn periodic_box(
    (nx, ny): (usize, usize),
    dp: f64,
    c: f64,
    integrator: Integrator,
    eos: Box<dyn EquationOfState>,
    viscosity: Viscosity,
    velocity: impl Fn(f64, f64, usize) -> [f64; 2],
) -> Simulation {
    periodic_box_with((nx, ny), dp, c, integrator, eos, viscosity, |x, y, k| {
        let [vx, vy] = velocity(x, y, k);
        [vx, vy, RHO0, 0.0]
    })
}

/// [`periodic_box`] with every particle's `[vx, vy, rho, integral]` from `state`.
fn periodic_box_with(
    size: (usize, usize),
    dp: f64,
    c: f64,
    integrator: Integrator,
    eos: Box<dyn EquationOfState>,
    viscosity: Viscosity,
    state: impl Fn(f64, f64, usize) -> [f64; 4],
) -> Simulation {
    periodic_box_tuned(size, dp, c, integrator, eos, viscosity, state, |_, _| {})
}

/// [`periodic_box_with`] with the parameters and particles changed by `tune` before the
/// simulation starts.
#[allow(clippy::too_many_arguments)]
fn periodic_box_tuned(
    (nx, ny): (usize, usize),
    dp: f64,
    c: f64,
    integrator: Integrator,
    eos: Box<dyn EquationOfState>,
    viscosity: Viscosity,
    state: impl Fn(f64, f64, usize) -> [f64; 4],
    tune: impl FnOnce(&mut SimParams, &mut Particles),
) -> Simulation {
    let mut particles = Particles::default();
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = ((i as f64 + 0.5) * dp, (j as f64 + 0.5) * dp);
            let [vx, vy, rho, integral] = state(x, y, j * nx + i);
            particles.push([x, y], rho, true);
            let k = particles.len() - 1;
            particles.vel[0][k] = vx;
            particles.vel[1][k] = vy;
            particles.integral[k] = integral;
        }
    }
    let axis = |n: usize| {
        Some(PeriodicAxis {
            origin: 0.0,
            length: n as f64 * dp,
        })
    };
    let mut params = box_params(
        dp,
        c,
        integrator,
        Periodicity {
            axes: [axis(nx), axis(ny)],
        },
    );
    tune(&mut params, &mut particles);
    Simulation::new(params, particles, eos, viscosity)
}

/// [`box_params`] for a block `nx` particles wide, periodic in x only, under the symplectic
/// scheme.
fn periodic_in_x_params(nx: usize, dp: f64, c: f64) -> SimParams {
    let x = Some(PeriodicAxis {
        origin: 0.0,
        length: nx as f64 * dp,
    });
    box_params(
        dp,
        c,
        Integrator::Symplectic,
        Periodicity { axes: [x, None] },
    )
}

fn momentum<const D: usize>(sim: &Simulation<D>) -> [f64; D] {
    let m = sim.params.mass;
    std::array::from_fn(|d| sim.particles().vel[d].iter().map(|v| m * v).sum())
}

/// Runs `steps` steps of `sim` and asserts the total momentum conserved to 1e-12 of `sum m |v|`,
/// at least `rebuilds` list rebuilds (re-sorts) on the way, and every particle kept once.
fn assert_momentum_and_particles_kept<const D: usize>(
    sim: &mut Simulation<D>,
    steps: usize,
    rebuilds: u64,
    what: &str,
) {
    let p0 = momentum(sim);
    let p = sim.particles();
    let scale: f64 = (0..p.len())
        .map(|i| sim.params.mass * p.velocity(i).iter().map(|v| v * v).sum::<f64>().sqrt())
        .sum();
    let n = p.len();
    for _ in 0..steps {
        sim.step();
    }
    assert!(
        sim.rebuilds > rebuilds,
        "{what}: the test must exercise re-sorting"
    );
    let p1 = momentum(sim);
    for d in 0..D {
        assert!(
            (p1[d] - p0[d]).abs() < 1e-12 * scale,
            "{what}: momentum {p0:?} -> {p1:?}"
        );
    }
    let mut ids = sim.particles().id.clone();
    ids.sort_unstable();
    assert_eq!(ids, (0..n as u32).collect::<Vec<_>>(), "{what}");
    assert_eq!(sim.particles().fluid_count(), n, "{what}");
}

/// Pseudo-random but reproducible velocities.
fn noise(k: usize, salt: u64) -> f64 {
    let mut z = (k as u64).wrapping_mul(0x9E3779B97F4A7C15) ^ salt;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
    (z ^ (z >> 31)) as f64 / u64::MAX as f64 - 0.5
}

/// In a closed periodic box without gravity the pair forces are antisymmetric, so the total
/// momentum is conserved to round-off, for Tait and PID, with viscosity, under both integrators,
/// through many neighbour-list rebuilds; and no particle (no mass) is lost or duplicated by the re-sorting.
#[test]
fn momentum_and_mass_are_conserved() {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    for (use_pid, integrator) in [
        (false, Integrator::Symplectic),
        (true, Integrator::Symplectic),
        (true, Integrator::PaperVerlet),
        (false, Integrator::KickDriftKick),
        (true, Integrator::KickDriftKick),
    ] {
        let tait = Tait::new(RHO0, c, 7.0);
        let eos: Box<dyn EquationOfState> = if use_pid {
            Box::new(Pid::new(tait, pid::default_ki(c, h), pid::default_kd(c, h)))
        } else {
            Box::new(tait)
        };
        let mut sim = periodic_box(
            (24, 20),
            dp,
            c,
            integrator,
            eos,
            Viscosity::Artificial(Artificial::new(0.1, c, h)),
            |_, _, k| [0.3 + 0.5 * noise(k, 1), -0.2 + 0.5 * noise(k, 2)],
        );
        let what = format!("{integrator:?}, pid={use_pid}");
        assert_momentum_and_particles_kept(&mut sim, 400, 5, &what);
    }
}

/// [`momentum_and_mass_are_conserved`] in three dimensions: a cube of 14^3 particles periodic
/// on all three axes (the fewest that hold three cells of the widest cutoff), moving at random
/// about a mean drift, under Tait and PID and each integrator.
#[test]
fn momentum_and_mass_are_conserved_in_3d() {
    let (dp, c, n_side) = (0.01, 10.0, 14);
    for (use_pid, integrator) in [
        (false, Integrator::Symplectic),
        (true, Integrator::PaperVerlet),
        (true, Integrator::KickDriftKick),
    ] {
        let axis = Some(PeriodicAxis {
            origin: 0.0,
            length: n_side as f64 * dp,
        });
        let params = box_params(dp, c, integrator, Periodicity { axes: [axis; 3] });
        let h = params.h;
        let mut particles = Particles::<3>::default();
        for (k, cell) in lattice::block([n_side; 3]).enumerate() {
            particles.push(cell.map(|i| (i as f64 + 0.5) * dp), RHO0, true);
            for d in 0..3 {
                particles.vel[d][k] = [0.3, -0.2, 0.1][d] + 0.5 * noise(k, 1 + d as u64);
            }
        }
        let tait = Tait::new(RHO0, c, 7.0);
        let eos: Box<dyn EquationOfState> = if use_pid {
            Box::new(Pid::new(tait, pid::default_ki(c, h), pid::default_kd(c, h)))
        } else {
            Box::new(tait)
        };
        let viscosity = Viscosity::Artificial(Artificial::new(0.1, c, h));
        let mut sim = Simulation::new(params, particles, eos, viscosity);
        let what = format!("3D {integrator:?}, pid={use_pid}");
        assert_momentum_and_particles_kept(&mut sim, 150, 3, &what);
        let stats = sim.stats();
        assert!(
            stats.density_error_max < 0.05 && !stats.non_finite,
            "{integrator:?}: {stats:?}"
        );
    }
}

/// The schemes and density rates every damping-rate test runs: the symplectic scheme and the
/// kick-drift-kick that PID runs take by default, with the current and the previous rate.
const DAMPING_SCHEMES: [(Integrator, bool); 4] = [
    (Integrator::Symplectic, false),
    (Integrator::Symplectic, true),
    (Integrator::KickDriftKick, false),
    (Integrator::KickDriftKick, true),
];

/// Kinetic-energy peaks of an acoustic standing wave, one per period, over `periods` periods.
fn standing_wave_peaks(integrator: Integrator, periods: usize) -> Vec<f64> {
    let c = 10.0;
    wave_peaks(
        integrator,
        Box::new(Tait::new(RHO0, c, 7.0)),
        false,
        periods,
    )
}

/// The standing wave of [`standing_wave_peaks`] with any EOS, in a box 40 dp long.
fn wave_peaks(
    integrator: Integrator,
    eos: Box<dyn EquationOfState>,
    lagged_density_rate: bool,
    periods: usize,
) -> Vec<f64> {
    wave_peaks_with(
        integrator,
        eos,
        Viscosity::None(pidsph_core::viscosity::Inviscid),
        DensityDiffusion::None(pidsph_core::diffusion::NoDiffusion),
        lagged_density_rate,
        periods,
    )
}

/// [`wave_peaks`] with a viscosity model.
fn wave_peaks_with(
    integrator: Integrator,
    eos: Box<dyn EquationOfState>,
    viscosity: Viscosity,
    diffusion: DensityDiffusion,
    lagged_density_rate: bool,
    periods: usize,
) -> Vec<f64> {
    let (nx, ny, dp, c) = (40, 10, 0.01, 10.0);
    let length = nx as f64 * dp;
    let k = 2.0 * std::f64::consts::PI / length;
    let amplitude = 1e-3 * c;
    let mut sim = periodic_box((nx, ny), dp, c, integrator, eos, viscosity, |x, _, _| {
        [amplitude * (k * x).sin(), 0.0]
    });
    sim.params.lagged_density_rate = lagged_density_rate;
    sim.params.diffusion = diffusion;
    // The SPH sound speed on this lattice is within a few percent of c; a peak per period of
    // `length / c` still samples each cycle of the kinetic energy (which has half that period).
    let period = length / c;
    let mut peaks = Vec::new();
    for p in 1..=periods {
        let mut peak: f64 = 0.0;
        while sim.time < p as f64 * period {
            let s = sim.step();
            if !s.kinetic_energy.is_finite() || s.density_error_max > 0.5 {
                peaks.push(f64::INFINITY);
                return peaks;
            }
            peak = peak.max(s.kinetic_energy);
        }
        peaks.push(peak);
    }
    peaks
}

/// An undamped acoustic mode must not grow under the default (symplectic) integrator over 100
/// periods; under the kick-drift-kick it grows no faster than its linear amplification
/// `1 + tau^4 / 4` a step predicts (`tau = c k dt`; the symplectic's is `1 + tau^4 / 8`), about
/// 1% of the amplitude in 100 periods of this wave, which any viscosity removes; under the paper's
/// scheme (velocity Verlet with Euler density, eq. 10-11) it grows, as the amplification
/// determinant `1 + (c k dt)^2 / 2` of NOTES.md predicts.
#[test]
fn acoustic_standing_wave_does_not_grow_with_the_default_integrator() {
    let peaks = standing_wave_peaks(Integrator::Symplectic, 100);
    let first: f64 = peaks[..10].iter().sum::<f64>() / 10.0;
    let last: f64 = peaks[90..].iter().sum::<f64>() / 10.0;
    eprintln!("symplectic: mean kinetic-energy peak, periods 1-10 {first:e}, 91-100 {last:e}");
    assert!(first > 0.0);
    assert!(
        last <= 1.02 * first,
        "symplectic: kinetic-energy peaks grew from {first:e} to {last:e}"
    );
    // And the wave is still there (not damped away by the scheme): at most 5% loss.
    assert!(
        last >= 0.95 * first,
        "symplectic: wave decayed {first:e} -> {last:e}"
    );

    // The wave of `standing_wave_peaks`: 40 dp long, dt = 0.2 h / c, 90 periods apart.
    let kdk = standing_wave_peaks(Integrator::KickDriftKick, 100);
    let first_kdk: f64 = kdk[..10].iter().sum::<f64>() / 10.0;
    let last_kdk: f64 = kdk[90..].iter().sum::<f64>() / 10.0;
    let (dp, c) = (0.01, 10.0);
    let (length, dt) = (40.0 * dp, 0.2 * std::f64::consts::SQRT_2 * dp / c);
    let tau = c * 2.0 * std::f64::consts::PI / length * dt;
    let steps = 90.0 * (length / c) / dt;
    // Kinetic energy goes with the amplitude squared.
    let predicted = (1.0 + tau.powi(4) / 4.0).powf(2.0 * steps);
    eprintln!(
        "kick-drift-kick: periods 1-10 {first_kdk:e}, 91-100 {last_kdk:e} (x{:.4}; linear prediction x{predicted:.4})",
        last_kdk / first_kdk
    );
    assert!(
        last_kdk <= first_kdk * (1.0 + 1.25 * (predicted - 1.0)),
        "kick-drift-kick: kinetic-energy peaks grew from {first_kdk:e} to {last_kdk:e}"
    );
    // Nor less: the growth is the scheme's own, which a changed stage would move.
    assert!(
        last_kdk >= first_kdk * (1.0 + 0.75 * (predicted - 1.0)),
        "kick-drift-kick: kinetic-energy peaks grew less than predicted, {first_kdk:e} to {last_kdk:e}"
    );

    let paper = standing_wave_peaks(Integrator::PaperVerlet, 100);
    let first_paper: f64 = paper[..10].iter().sum::<f64>() / 10.0;
    let last_paper = *paper.last().unwrap();
    eprintln!(
        "paper scheme: periods 1-10 {first_paper:e}, after {} periods {last_paper:e}",
        paper.len()
    );
    // Predicted growth of the amplitude per step: sqrt(1 + theta^2/2), theta = c k dt.
    assert!(
        last_paper > 10.0 * first_paper,
        "the paper's integrator was expected to let the mode grow: {first_paper:e} -> {last_paper:e}"
    );
}

/// The Verlet list is rebuilt in time: after every step, every pair inside the kernel support
/// (brute force) is in the list, while fast particles make the skin grow and the list rebuild.
/// The kick-drift-kick and the paper's scheme evaluate at the step's end, so this checks the
/// very positions their evaluations read (with the reach bounded by the step's largest
/// acceleration).
#[test]
fn neighbour_list_never_misses_a_pair_inside_the_support() {
    for integrator in [
        Integrator::Symplectic,
        Integrator::KickDriftKick,
        Integrator::PaperVerlet,
    ] {
        list_covers_the_support(integrator);
    }
}

fn list_covers_the_support(integrator: Integrator) {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let mut sim = periodic_box(
        (30, 30),
        dp,
        c,
        integrator,
        Box::new(Tait::new(RHO0, c, 7.0)),
        Viscosity::Artificial(Artificial::new(0.1, c, h)),
        |_, _, k| [2.0 * noise(k, 3), 2.0 * noise(k, 4)],
    );
    for _ in 0..150 {
        sim.step();
        assert_list_covers_the_support(&sim, 30.0 * dp, &format!("{integrator:?}"));
    }
    assert!(
        sim.rebuilds > 10,
        "{integrator:?}: only {} rebuilds",
        sim.rebuilds
    );
}

/// Every pair of the periodic box of side `length` closer than the kernel support (brute
/// force) is in the list.
fn assert_list_covers_the_support(sim: &Simulation, length: f64, what: &str) {
    let wrap = |d: f64| d - length * (d / length).round();
    let support_sq = 4.0 * sim.params.h * sim.params.h;
    let p = &sim.particles();
    let list = sim.neighbour_list();
    for i in 0..p.len() {
        let listed = list.of(i).to_vec();
        for j in 0..p.len() {
            let (dx, dy) = (
                wrap(p.pos[0][i] - p.pos[0][j]),
                wrap(p.pos[1][i] - p.pos[1][j]),
            );
            if i != j && dx * dx + dy * dy < support_sq {
                assert!(
                    listed.contains(&(j as u32)),
                    "{what}: pair ({i}, {j}) missing at step {}",
                    sim.steps
                );
            }
        }
    }
}

/// The list where a step moves particles past the shares the skin's parameters allow, for the
/// three schemes, with every pair inside the support checked against brute force after every
/// step:
/// - fast particles: a shear flow (the box's halves at `+-0.2 c`, `dt |v| = 0.04 h` a step at
///   CFL 0.2, 0.08 h relative) with the largest share 0.02 h (`max_neighbour_skin = 0.04`);
/// - large accelerations: a jittered lattice at rest with densities 10% off rest at CFL 0.3,
///   where a step moves a particle `dt^2 |a| / 2`, up to 0.005 h, beyond `dt v`, against
///   shares of 0.001 h (`neighbour_skin = max_neighbour_skin = 0.002`).
///
/// With shares of the parameters alone pairs are missed in both; the shares widened to twice
/// each particle's reach miss none, and no build is short of a reach (the box is wide enough).
#[test]
fn neighbour_list_covers_the_step_past_the_skin_parameters() {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let schemes = [
        Integrator::KickDriftKick,
        Integrator::PaperVerlet,
        Integrator::Symplectic,
    ];
    for integrator in schemes {
        let mut shear = tait_box_tuned(
            integrator,
            |_, y, _| {
                let side = if y < 0.15 { 1.0 } else { -1.0 };
                [side * 0.2 * c, 0.0, RHO0, 0.0]
            },
            |params, _| {
                params.skin = 0.04 * h;
                params.max_skin = 0.04 * h;
            },
        );
        let mut pushed = tait_box_tuned(
            integrator,
            |_, _, k| [0.0, 0.0, RHO0 * (1.0 + 0.2 * noise(k, 6)), 0.0],
            |params, particles| {
                params.cfl = 0.3;
                params.skin = 0.002 * h;
                params.max_skin = 0.002 * h;
                for k in 0..particles.len() {
                    particles.pos[0][k] += 0.6 * dp * noise(k, 7);
                    particles.pos[1][k] += 0.6 * dp * noise(k, 8);
                }
            },
        );
        // The symplectic scheme evaluates at a step's end only after the next step's check of
        // the list, so the state after a step is the one to check only for the other two.
        let mut runs = vec![(&mut shear, "shear flow")];
        if integrator != Integrator::Symplectic {
            runs.push((&mut pushed, "accelerations"));
        }
        for (sim, what) in runs {
            for _ in 0..40 {
                sim.step();
                assert_list_covers_the_support(sim, 30.0 * dp, &format!("{integrator:?}, {what}"));
            }
            assert_eq!(sim.list_uncovered(), None, "{integrator:?}, {what}");
            assert!(
                sim.rebuilds > 3,
                "{integrator:?}, {what}: {} rebuilds",
                sim.rebuilds
            );
        }
    }
}

/// A 30 by 30 periodic box at `dp = 0.01`, `c = 10` under Tait with the cases' viscosity
/// (alpha 0.02), its state from `state` and its parameters and particles changed by `tune`.
fn tait_box_tuned(
    integrator: Integrator,
    state: impl Fn(f64, f64, usize) -> [f64; 4],
    tune: impl FnOnce(&mut SimParams, &mut Particles),
) -> Simulation {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let eos = Box::new(Tait::new(RHO0, c, 7.0));
    let viscosity = Viscosity::Artificial(Artificial::new(0.02, c, h));
    periodic_box_tuned((30, 30), dp, c, integrator, eos, viscosity, state, tune)
}

/// The list lasts about `skin::REBUILD_INTERVAL` (8) steps at a particle's speed: in a box that
/// translates uniformly at 0.1 c (no relative motion, no acceleration) each share is 8.5 steps
/// of motion (0.17 h at CFL 0.2, within [0.05 h, 0.25 h]), and the list is rebuilt once the
/// displacement plus the next step's reach (a whole step under the kick-drift-kick and the
/// paper's scheme, half under the symplectic) passes it: every 8 steps under the first two,
/// every 9 under the symplectic.
#[test]
fn the_list_lasts_its_rebuild_interval_in_a_uniform_flow() {
    let c = 10.0;
    for (integrator, interval) in [
        (Integrator::KickDriftKick, 8),
        (Integrator::Symplectic, 9),
        (Integrator::PaperVerlet, 8),
    ] {
        let mut sim = tait_box_tuned(integrator, |_, _, _| [0.1 * c, 0.0, RHO0, 0.0], |_, _| {});
        let start = sim.rebuilds;
        for _ in 0..800 {
            sim.step();
        }
        let rebuilds = sim.rebuilds - start;
        let expected = 800 / interval;
        assert!(
            rebuilds.abs_diff(expected) <= 1,
            "{integrator:?}: {rebuilds} rebuilds in 800 steps, expected {expected}"
        );
    }
}

/// The acceleration's part of a share is the step's largest acceleration, not eq. 12's bound:
/// a box with small velocities (0.005 c) and densities 0.1% off rest at CFL 0.33 (inside the
/// kick-drift-kick's acoustic limit) keeps its shares near the skin's smallest (0.05 h), where
/// eq. 12's bound `CFL^2 h / 2` would make every share at least 0.11 h.
#[test]
fn small_accelerations_keep_the_shares_small() {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let mut sim = tait_box_tuned(
        Integrator::KickDriftKick,
        |_, _, k| {
            let rho = RHO0 * (1.0 + 2e-3 * noise(k, 9));
            [0.01 * c * noise(k, 3), 0.01 * c * noise(k, 4), rho, 0.0]
        },
        |params, _| params.cfl = 0.33,
    );
    let start = sim.rebuilds;
    for _ in 0..300 {
        sim.step();
    }
    assert!(
        sim.rebuilds > start + 2,
        "{} rebuilds",
        sim.rebuilds - start
    );
    let widest = sim
        .neighbour_list()
        .shares()
        .iter()
        .fold(0.0f32, |m, &s| m.max(s));
    assert!(
        f64::from(widest) < 0.08 * h,
        "widest share {} h",
        f64::from(widest) / h
    );
}

/// A periodic axis too short for the step's reach caps the shares below it: the run says so
/// ([`Simulation::list_uncovered`]) instead of silently missing pairs.
#[test]
fn a_share_capped_below_the_reach_is_reported() {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    // 9 dp across: three cells of the support 2h = 2.83 dp leave a share of at most 0.09 dp,
    // and one particle moves 0.6 c dt = 0.85 dp a step.
    let sim = periodic_box_tuned(
        (9, 9),
        dp,
        c,
        Integrator::KickDriftKick,
        Box::new(Tait::new(RHO0, c, 7.0)),
        Viscosity::Artificial(Artificial::new(0.1, c, h)),
        |_, _, k| {
            // 0.6 c at 45 degrees.
            let v = if k == 0 {
                0.6 * c / std::f64::consts::SQRT_2
            } else {
                0.0
            };
            [v, v, RHO0, 0.0]
        },
        |params, _| params.cfl = 1.0,
    );
    let short = sim
        .list_uncovered()
        .expect("the short axis must be reported");
    // The fast particle's reach at the first build, `dt_cap |v|` and eq. 12's bound
    // `CFL^2 h / 2` (no acceleration known yet), beyond its capped share.
    let p = sim.particles();
    let fast = (0..p.len()).find(|&i| p.id[i] == 0).unwrap();
    let share = f64::from(sim.neighbour_list().shares()[fast]);
    let expected = (h / c) * 0.6 * c + 0.5 * h - share;
    assert!(short > 0.5 * dp, "{short}");
    assert!(
        (short / expected - 1.0).abs() < 1e-6,
        "{short} against {expected}"
    );
}

/// Each particle's share of the skin follows its own speed: one fast particle in a box at rest
/// widens only its own pairs' cutoffs, so every other particle lists the same neighbours as at
/// rest, apart from the fast one (one skin for all, set by the fastest, would lengthen every
/// list: 0.5 h instead of 0.1 h: 36 lattice neighbours a particle instead of 24).
#[test]
fn a_fast_particle_widens_only_its_own_pairs() {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let fast_id = 15 * 30 + 15;
    let build = |speed: f64| {
        periodic_box(
            (30, 30),
            dp,
            c,
            Integrator::Symplectic,
            Box::new(Tait::new(RHO0, c, 7.0)),
            Viscosity::Artificial(Artificial::new(0.1, c, h)),
            |_, _, k| if k == fast_id { [speed, 0.0] } else { [0.0; 2] },
        )
    };
    // Neighbour ids of each particle by id, the fast one left out of the others' lists.
    let lists = |sim: &Simulation| {
        let (p, list) = (sim.particles(), sim.neighbour_list());
        let mut by_id = vec![Vec::new(); p.len()];
        for i in 0..p.len() {
            let mut ids: Vec<u32> = list
                .of(i)
                .to_vec()
                .iter()
                .map(|&j| p.id[j as usize])
                .collect();
            if p.id[i] as usize != fast_id {
                ids.retain(|&j| j as usize != fast_id);
            }
            ids.sort_unstable();
            by_id[p.id[i] as usize] = ids;
        }
        by_id
    };
    let (rest, moving) = (lists(&build(0.0)), lists(&build(10.0)));
    for id in (0..rest.len()).filter(|&id| id != fast_id) {
        assert_eq!(rest[id], moving[id], "particle {id}");
    }
    // The fast particle's own list reaches further, 2h + 0.25 h + 0.05 h
    // = 2.3 h instead of 2.1 h: the lattice distances 3 dp and sqrt(10) dp come in.
    assert_eq!(rest[fast_id].len(), 24);
    assert_eq!(moving[fast_id].len(), 36);
}

/// A damped acoustic mode: the PID derivative term alone (K_i = 0) is a bulk viscosity whose
/// linearised damping rate is `sigma = K_d k^2 / 2` (NOTES.md), so the kinetic-energy peaks fall
/// as `exp(-2 sigma t)`. Both density-rate variants (the current evaluation's and the lagged
/// one of the fused pass) must damp at that rate, never grow, under the symplectic scheme and
/// the kick-drift-kick (PID's default).
#[test]
fn pid_derivative_term_damps_an_acoustic_mode_at_the_linear_rate() {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let kd = 0.05 * pid::default_kd(c, h);
    let k = 2.0 * std::f64::consts::PI / (40.0 * dp);
    let sigma = kd * k * k / 2.0;
    let periods = 20;
    let period = 40.0 * dp / c;
    let expected = (-2.0 * sigma * (periods - 1) as f64 * period).exp();
    for (integrator, lagged) in DAMPING_SCHEMES {
        let eos = Box::new(Pid::new(Tait::new(RHO0, c, 7.0), 0.0, kd));
        let peaks = wave_peaks(integrator, eos, lagged, periods);
        let what = format!("{integrator:?} lagged={lagged}");
        assert_eq!(peaks.len(), periods, "{what}: blew up");
        assert!(
            peaks.windows(2).all(|w| w[1] <= w[0] * 1.001),
            "{what}: peaks grew: {peaks:?}"
        );
        let ratio = peaks[periods - 1] / peaks[0];
        eprintln!("{what}: decay {ratio:.4}, linear theory {expected:.4}");
        assert!(
            (ratio / expected - 1.0).abs() < 0.1,
            "{what}: kinetic energy fell to {ratio:.4} of its first peak, theory {expected:.4}"
        );
    }
}

/// Whether grid-scale noise grows in a periodic box at rest under PID's derivative term alone
/// (`K_i = 0`, no viscosity, the diffusive branch of the time step off, so `dt = CFL h / c`):
/// the RMS divergence after 600 steps against after the first; the box `cells` particles of
/// `dp = 0.01` m a side, in `D` dimensions (`h = sqrt(D) dp`).
fn noise_grows_in<const D: usize>(
    cells: [usize; D],
    integrator: Integrator,
    lagged: bool,
    kd_factor: f64,
) -> bool {
    let (dp, c) = (0.01, 10.0);
    let axes = cells.map(|n| {
        Some(PeriodicAxis {
            origin: 0.0,
            length: n as f64 * dp,
        })
    });
    let mut params = box_params(dp, c, integrator, Periodicity { axes });
    params.lagged_density_rate = lagged;
    let h = params.h;
    let mut particles = Particles::<D>::default();
    for (k, cell) in lattice::block(cells).enumerate() {
        particles.push(cell.map(|i| (i as f64 + 0.5) * dp), RHO0, true);
        for d in 0..D {
            particles.vel[d][k] = 1e-4 * c * noise(k, 5 + d as u64);
        }
    }
    let eos = Box::new(Pid::new(
        Tait::new(RHO0, c, 7.0),
        0.0,
        kd_factor * pid::default_kd(c, h),
    ));
    let mut sim = Simulation::new(
        params,
        particles,
        eos,
        Viscosity::None(pidsph_core::viscosity::Inviscid),
    );
    let first = sim.step().div_rms;
    let mut last = first;
    for _ in 0..600 {
        last = sim.step().div_rms;
        if !last.is_finite() {
            return true;
        }
    }
    last > first
}

/// The largest stable `kd_factor` of [`noise_grows_in`], by bisection from `[low, high]` (the
/// first stable, the second not: checked) over `halvings` halvings.
fn kd_threshold<const D: usize>(
    cells: [usize; D],
    integrator: Integrator,
    lagged: bool,
    [low, high]: [f64; 2],
    halvings: usize,
) -> f64 {
    let grows = |kd: f64| noise_grows_in(cells, integrator, lagged, kd);
    let (mut stable, mut unstable) = (low, high);
    assert!(
        !grows(stable),
        "{D}D {integrator:?}: {stable} must be stable"
    );
    assert!(grows(unstable), "{D}D {integrator:?}: {unstable} must not");
    for _ in 0..halvings {
        let mid = 0.5 * (stable + unstable);
        if grows(mid) {
            unstable = mid;
        } else {
            stable = mid;
        }
    }
    0.5 * (stable + unstable)
}

/// The derivative term's time-step limit (docs/stability.md): at `dt = CFL h / c` a periodic
/// box goes unstable at `kd_factor = z / ((G_max h)^2 CFL)`, `z` the integrator's damping limit
/// and `G_max` the lattice's grad-div spectral radius. Measured by bisection in simulation for
/// every listed integrator and density rate from a bracket twice as wide as the figure on each side
/// (half of it stable, twice it unstable), to 0.6%: the threshold lies within 8% of the derived
/// one (docs/stability.md: 1.6% to 5.5%, the rest the sound the derivation leaves out).
#[test]
fn derivative_gain_threshold_matches_the_derived_time_step_limit() {
    use pidsph_core::time_step::LatticeSpectrum;
    use pidsph_core::WendlandC2;
    let dp = 0.01;
    let spectrum = LatticeSpectrum::of(&WendlandC2::new(std::f64::consts::SQRT_2 * dp), dp);
    let schemes = Integrator::ALL
        .iter()
        .flat_map(|&i| [(i, false), (i, true)]);
    for (integrator, lagged) in schemes {
        let derived = integrator.damping_limit(lagged) / (spectrum.grad_div * 0.2);
        let bracket = [0.5 * derived, 2.0 * derived];
        let measured = kd_threshold([20, 20], integrator, lagged, bracket, 8);
        eprintln!("{integrator:?} lagged={lagged}: kd_factor threshold derived {derived:.3}, measured {measured:.3}");
        assert!(
            (measured / derived - 1.0).abs() < 0.08,
            "{integrator:?} lagged={lagged}: derived {derived}, measured {measured}"
        );
    }
}

/// The derivative term's time-step limit on the cubic lattice, measured by bisection in a 3D
/// periodic cube (14^3 particles, `h = sqrt(3) dp`) for the default scheme (kick-drift-kick with
/// the previous density rate) and the symplectic one with the current rate, against the same
/// bisection in 2D: the cubic lattice's grad-div spectral radius is larger, `(G_max h)^2` 1.342
/// against 1.250, so each threshold falls by their ratio, 0.931 (docs/stability.md, "On the
/// cubic lattice"; predicted from the linearised step 2.85 against 3.08 and 7.55 against 8.10).
/// The measured ratio agrees within 4%.
#[test]
fn derivative_gain_threshold_in_3d_falls_by_the_cubic_spectrum_ratio() {
    use pidsph_core::time_step::LatticeSpectrum;
    use pidsph_core::WendlandC2;
    let dp = 0.01;
    let square = LatticeSpectrum::of(&WendlandC2::new(2f64.sqrt() * dp), dp);
    let cubic = LatticeSpectrum::of(&WendlandC2::<3>::in_dimensions(3f64.sqrt() * dp), dp);
    let predicted = square.grad_div / cubic.grad_div;
    for (integrator, lagged, bracket) in [
        (Integrator::KickDriftKick, true, [2.0, 4.0]),
        (Integrator::Symplectic, false, [6.0, 10.0]),
    ] {
        let flat = kd_threshold([20, 20], integrator, lagged, bracket, 7);
        let cube = kd_threshold([14, 14, 14], integrator, lagged, bracket, 7);
        let ratio = cube / flat;
        eprintln!(
            "{integrator:?} lagged={lagged}: kd_factor threshold 2D {flat:.3}, 3D {cube:.3}, ratio {ratio:.3} (predicted {predicted:.3})"
        );
        assert!(
            (ratio / predicted - 1.0).abs() < 0.04,
            "{integrator:?} lagged={lagged}: 2D {flat}, 3D {cube}, ratio {ratio}, predicted {predicted}"
        );
    }
}

/// Prints a measured rate beside its theory and asserts they agree within `tolerance`.
fn assert_rate(what: &str, measured: f64, theory: f64, tolerance: f64) {
    eprintln!("{what}: measured {measured:.4} 1/s, theory {theory:.4}");
    assert!(
        (measured / theory - 1.0).abs() < tolerance,
        "{what}: measured {measured} against theory {theory}"
    );
}

/// The real root of `s^3 + a2 s^2 + a1 s + a0` below zero (`a0 > 0`), by bisection.
fn negative_real_root(a2: f64, a1: f64, a0: f64, scale: f64) -> f64 {
    let f = |s: f64| ((s + a2) * s + a1) * s + a0;
    let (mut lo, mut hi) = (-scale, 0.0);
    assert!(f(lo) < 0.0 && f(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Largest real part of the roots of `s^3 + a2 s^2 + a1 s + a0` (`a0 > 0`): the negative real
/// root by bisection, then the quadratic left after dividing it out.
fn largest_real_part(a2: f64, a1: f64, a0: f64) -> f64 {
    let mut scale = 1.0;
    while ((-scale + a2) * -scale + a1) * -scale + a0 > 0.0 {
        scale *= 2.0;
    }
    let r = negative_real_root(a2, a1, a0, scale);
    let (b1, b0) = (a2 + r, a1 + r * (a2 + r));
    let disc = b1 * b1 - 4.0 * b0;
    let quadratic = if disc < 0.0 {
        -0.5 * b1
    } else {
        0.5 * (-b1 + disc.sqrt())
    };
    quadratic.max(r)
}

/// The integral's slow mode (docs/stability.md): a density-error integral held in pressure
/// balance, `R = R0 cos(k x)`, `rho' = -K_i R / c^2`, relaxes at the slow root of
/// `s^3 + K_d k^2 s^2 + c^2 k^2 s + K_i k^2 = 0`, about `-K_i / c^2`. Measured in a periodic box
/// (three times the paper's K_i, its K_d) from the integral's Fourier amplitude: within 5%.
#[test]
fn integral_settles_at_the_linear_theorys_slow_root() {
    let (nx, ny, dp, c) = (40, 10, 0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let (ki, kd) = (3.0 * pid::default_ki(c, h), pid::default_kd(c, h));
    let k = 2.0 * std::f64::consts::PI / (nx as f64 * dp);
    let r0 = 0.1 * c * c / ki;
    let eos = Box::new(Pid::new(Tait::new(RHO0, c, 7.0), ki, kd));
    let mut sim = periodic_box_with(
        (nx, ny),
        dp,
        c,
        Integrator::Symplectic,
        eos,
        Viscosity::None(pidsph_core::viscosity::Inviscid),
        |x, _, _| {
            let r = r0 * (k * x).cos();
            [0.0, 0.0, RHO0 - ki * r / (c * c), r]
        },
    );
    let amplitude = |sim: &Simulation| {
        let p = sim.particles();
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..p.len() {
            let w = (k * p.pos[0][i]).cos();
            num += w * p.integral[i];
            den += w * w;
        }
        num / den
    };
    let (t0, t1) = (0.1, 0.6);
    while sim.time < t0 {
        sim.step();
    }
    let (a0, s0) = (amplitude(&sim), sim.time);
    while sim.time < t1 {
        sim.step();
    }
    let measured = (amplitude(&sim) / a0).ln() / (sim.time - s0);
    let k2 = k * k;
    let theory = negative_real_root(kd * k2, c * c * k2, ki * k2, 100.0 * ki / (c * c));
    assert_rate("slow root", measured, theory, 0.05);
    // The slow root is close to -K_i / c^2.
    assert!((theory * c * c / -ki - 1.0).abs() < 0.01);
}

/// Past the Routh-Hurwitz limit (`K_i > K_d c^2 k^2`, the H/h ~ 50 limit of the column) the
/// integral pumps the acoustic mode: in a periodic box with four times the lowest mode's
/// critical K_i, the kinetic-energy peaks grow at twice the largest real part of the cubic's
/// roots (within 10%), as the linear theory predicts.
#[test]
fn acoustic_mode_grows_past_the_routh_hurwitz_limit_at_the_predicted_rate() {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let k = 2.0 * std::f64::consts::PI / (40.0 * dp);
    let kd = 0.05 * pid::default_kd(c, h);
    let ki = 4.0 * kd * c * c * k * k;
    let growth = largest_real_part(kd * k * k, c * c * k * k, ki * k * k);
    assert!(growth > 0.0);
    let periods = 20;
    let eos = Box::new(Pid::new(Tait::new(RHO0, c, 7.0), ki, kd));
    let peaks = wave_peaks(Integrator::Symplectic, eos, false, periods);
    assert_eq!(peaks.len(), periods);
    let period = 40.0 * dp / c;
    // Kinetic energy grows as exp(2 sigma t); fit over periods 5 to 20.
    let measured = (peaks[periods - 1] / peaks[4]).ln() / (2.0 * (periods - 5) as f64 * period);
    assert_rate("growth past the limit", measured, growth, 0.1);
}

/// Laminar viscosity (Morris et al. 1997) against an analytical flow: a shear wave
/// `v_x = U sin(k y)` in a periodic box decays as `exp(-nu k^2 t)`, its kinetic energy at twice
/// that rate (within 5%).
#[test]
fn laminar_viscosity_decays_a_shear_wave_at_the_analytical_rate() {
    let (n, dp, c) = (40, 0.01, 10.0);
    let nu = 5e-3;
    let k = 2.0 * std::f64::consts::PI / (n as f64 * dp);
    for integrator in [Integrator::Symplectic, Integrator::KickDriftKick] {
        let mut sim = periodic_box(
            (n, n),
            dp,
            c,
            integrator,
            Box::new(Tait::new(RHO0, c, 7.0)),
            Viscosity::Laminar(pidsph_core::viscosity::Laminar::new(nu)),
            |_, y, _| [1e-3 * c * (k * y).sin(), 0.0],
        );
        let e0 = sim.step().kinetic_energy;
        let t0 = sim.time;
        let mut e1 = e0;
        while sim.time < 0.4 {
            e1 = sim.step().kinetic_energy;
        }
        let measured = -(e1 / e0).ln() / (2.0 * (sim.time - t0));
        let theory = nu * k * k;
        assert_rate(
            &format!("shear wave, {integrator:?}"),
            measured,
            theory,
            0.05,
        );
    }
}

/// PID at the paper's gains (eq. 18: `K_i = 1e-3 c^3 / h`, `K_d = c h`), both density rates: an
/// acoustic mode decays at the rate of the cubic's acoustic roots (kinetic-energy peaks fall as
/// `exp(2 Re(s) t)`), within 10%; the integral term slows the decay a little.
#[test]
fn pid_at_the_papers_gains_damps_an_acoustic_mode_at_the_cubics_rate() {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let (ki, kd) = (pid::default_ki(c, h), pid::default_kd(c, h));
    let k = 2.0 * std::f64::consts::PI / (40.0 * dp);
    let k2 = k * k;
    let slow = negative_real_root(kd * k2, c * c * k2, ki * k2, 100.0 * ki / (c * c));
    // The acoustic pair's real part: the three roots sum to -K_d k^2.
    let theory = 0.5 * (-kd * k2 - slow);
    let period = 40.0 * dp / c;
    for (integrator, lagged) in DAMPING_SCHEMES {
        let eos = Box::new(Pid::new(Tait::new(RHO0, c, 7.0), ki, kd));
        let peaks = wave_peaks(integrator, eos, lagged, 6);
        let what = format!("paper gains, {integrator:?} lagged={lagged}");
        assert_eq!(peaks.len(), 6, "{what}: blew up");
        let measured = (peaks[5] / peaks[1]).ln() / (2.0 * 4.0 * period);
        assert_rate(&what, measured, theory, 0.1);
    }
}

/// Monaghan's artificial viscosity against its continuum limit: linearised, the pair term is
/// `alpha c h / 8 (lap v + 2 grad div v)` in 2D (the kernel's second moment), which damps a
/// longitudinal wave at `3 alpha c h k^2 / 16`; acting on approaching pairs only, it works during
/// the compression half of each cycle, so the amplitude decays at half that, `3 alpha c h k^2 / 32`
/// (kinetic-energy peaks at twice it). Measured on a standing wave, within 10%.
#[test]
fn artificial_viscosity_damps_an_acoustic_mode_at_its_continuum_rate() {
    let (dp, c, alpha) = (0.01, 10.0, 0.5);
    let h = std::f64::consts::SQRT_2 * dp;
    let k = 2.0 * std::f64::consts::PI / (40.0 * dp);
    let theory = 3.0 * alpha * c * h * k * k / 32.0;
    let periods = 10;
    for integrator in [Integrator::Symplectic, Integrator::KickDriftKick] {
        let peaks = wave_peaks_with(
            integrator,
            Box::new(Tait::new(RHO0, c, 7.0)),
            Viscosity::Artificial(Artificial::new(alpha, c, h)),
            DensityDiffusion::None(pidsph_core::diffusion::NoDiffusion),
            false,
            periods,
        );
        let period = 40.0 * dp / c;
        let measured =
            -(peaks[periods - 1] / peaks[1]).ln() / (2.0 * (periods - 2) as f64 * period);
        assert_rate(
            &format!("artificial viscosity, {integrator:?}"),
            measured,
            theory,
            0.1,
        );
    }
}

/// Density diffusion (Molteni & Colagrossi 2009) against its analytic damping: in the continuum
/// limit the term is `delta h c lap rho`, so with the continuity and momentum equations an
/// acoustic mode obeys `s^2 + delta h c k^2 s + c^2 k^2 = 0` and decays at `delta h c k^2 / 2`
/// (kinetic-energy peaks at twice it), within 10%, under the symplectic scheme and the
/// kick-drift-kick. (Without gravity Fourtakas' form is Molteni's; its hydrostatic part is
/// tested by `fourtakas_diffusion_leaves_the_hydrostatic_column_alone` and the mirror test.)
#[test]
fn density_diffusion_damps_an_acoustic_mode_at_its_analytic_rate() {
    let (dp, c, delta) = (0.01, 10.0, 0.1);
    let h = std::f64::consts::SQRT_2 * dp;
    let k = 2.0 * std::f64::consts::PI / (40.0 * dp);
    let theory = delta * h * c * k * k / 2.0;
    let periods = 12;
    let period = 40.0 * dp / c;
    for integrator in [Integrator::Symplectic, Integrator::KickDriftKick] {
        let peaks = wave_peaks_with(
            integrator,
            Box::new(Tait::new(RHO0, c, 7.0)),
            Viscosity::None(pidsph_core::viscosity::Inviscid),
            DensityDiffusion::Molteni(Molteni {
                delta_h_c: delta * h * c,
            }),
            false,
            periods,
        );
        assert_eq!(peaks.len(), periods);
        let measured =
            -(peaks[periods - 1] / peaks[1]).ln() / (2.0 * (periods - 2) as f64 * period);
        assert_rate(&format!("Molteni, {integrator:?}"), measured, theory, 0.1);
    }
}

/// Fourtakas et al. (2019) subtract the hydrostatic density difference from each pair's, so on
/// a column at rest in its (linearised) hydrostatic profile `rho0 (1 + g (H - y) / c^2)` the
/// term vanishes everywhere, next to the free surfaces too, where Molteni's, which diffuses
/// the hydrostatic gradient itself, does not: the density rates of the two (the only rate of
/// a fluid at rest) under gravity, a block periodic in x, free below or on the mirror floor
/// (whose ghosts carry their sources' densities, so the term reads their sources' heights).
#[test]
fn fourtakas_diffusion_leaves_the_hydrostatic_column_alone() {
    for mirror in [false, true] {
        fourtakas_leaves_the_column_alone(mirror);
    }
}

fn fourtakas_leaves_the_column_alone(mirror: bool) {
    let (nx, ny, dp, c, g) = (20, 20, 0.01, 10.0, 9.81);
    let h = std::f64::consts::SQRT_2 * dp;
    let height = ny as f64 * dp;
    let largest_rate = |diffusion: DensityDiffusion| {
        let mut particles = Particles::default();
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = ((i as f64 + 0.5) * dp, (j as f64 + 0.5) * dp);
                particles.push([x, y], RHO0 * (1.0 + g * (height - y) / (c * c)), true);
            }
        }
        let mut params = periodic_in_x_params(nx, dp, c);
        params.gravity = [0.0, -g];
        params.diffusion = diffusion;
        params.mirror_floor = mirror.then_some(0.0);
        let eos = Box::new(Tait::new(RHO0, c, 7.0));
        let mut sim = Simulation::new(
            params,
            particles,
            eos,
            Viscosity::None(pidsph_core::viscosity::Inviscid),
        );
        sim.refresh_forces();
        sim.particles()
            .drho
            .iter()
            .fold(0.0, |m: f64, d| m.max(d.abs()))
    };
    let delta_h_c = 0.1 * h * c;
    let molteni = largest_rate(DensityDiffusion::Molteni(Molteni { delta_h_c }));
    let fourtakas = largest_rate(DensityDiffusion::Fourtakas(Fourtakas {
        delta_h_c,
        rho0_over_c2: RHO0 / (c * c),
    }));
    eprintln!("mirror {mirror}: largest density rate: Molteni {molteni:e}, Fourtakas {fourtakas:e} kg/m^3/s");
    assert!(
        molteni > 1e-3,
        "mirror {mirror}: Molteni's term must see the gradient: {molteni:e}"
    );
    assert!(
        fourtakas < 1e-9 * molteni,
        "mirror {mirror}: Fourtakas {fourtakas:e} against Molteni {molteni:e}"
    );
}

/// The forces, density rates and kernel completeness `[ax, ay, drho, completeness]` of `nx` by
/// `ny` jittered fluid particles with random velocities and densities above the floor y = 0
/// (periodic in x), by particle id: with the floor a mirror (`mirror`), or with every
/// particle's ghost stored as a fluid particle (`explicit_ghosts`: at `(x, -y)`, velocity
/// `(vx, -vy)`, the same density), or neither. Under Tait (the fused pass), or with
/// `completeness_eos` a PID variant that reads the completeness (the separate density pass).
fn forces_above_the_floor(
    mirror: bool,
    explicit_ghosts: bool,
    diffusion: DensityDiffusion,
    floor: f64,
    completeness_eos: bool,
) -> Vec<[f64; 4]> {
    let (nx, ny, dp, c) = (20, 8, 0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let mut particles = Particles::default();
    let n = nx * ny;
    let mut states = Vec::with_capacity(n);
    for j in 0..ny {
        for i in 0..nx {
            let k = j * nx + i;
            let x = (i as f64 + 0.5 + 0.2 * noise(k, 3)) * dp;
            let y = (j as f64 + 0.5 + 0.2 * noise(k, 4)) * dp;
            let rho = RHO0 * (1.0 + 0.01 * noise(k, 5));
            states.push([x, y, 0.5 * noise(k, 1), 0.5 * noise(k, 2), rho]);
        }
    }
    let ghosts = if explicit_ghosts { 2 } else { 1 };
    for sign in [1.0, -1.0].into_iter().take(ghosts) {
        for &[x, y, vx, vy, rho] in &states {
            particles.push([x, floor + sign * y], rho, true);
            let k = particles.len() - 1;
            particles.vel[0][k] = vx;
            particles.vel[1][k] = sign * vy;
        }
    }
    let mut params = periodic_in_x_params(nx, dp, c);
    params.diffusion = diffusion;
    params.gravity = [0.0, -9.81];
    params.mirror_floor = mirror.then_some(floor);
    let eos = tait_or_completeness_pid(c, h, completeness_eos);
    let mut sim = Simulation::new(
        params,
        particles,
        eos,
        Viscosity::Artificial(Artificial::new(0.1, c, h)),
    );
    sim.refresh_forces();
    let p = sim.particles();
    let mut by_id = vec![[0.0; 4]; n];
    for k in 0..p.len() {
        let id = p.id[k] as usize;
        if id < n {
            by_id[id] = [p.acc[0][k], p.acc[1][k], p.drho[k], p.completeness[k]];
        }
    }
    by_id
}

/// The mirror floor (`case.bottom = "mirror"`, core/src/forces.rs, `ghosts`) against brute force: the
/// accelerations and density rates (pressure, artificial viscosity, gravity, Molteni's
/// diffusion) of the particles above it equal those with every ghost stored as a particle, to
/// round-off, with the floor at height 0 and raised to 0.37 m (the ghosts are mirrored in the
/// floor, not in 0); and the ghosts matter (without them the bottom rows' forces differ by far
/// more). Under Tait (one fused pass) and under a PID variant that reads the kernel
/// completeness (a density pass, then a force pass), whose completeness must count the ghosts
/// too.
/// (Fourtakas' hydrostatic term reads a ghost's source's height, not its own, as its density is
/// the source's: no stored particle does that; `fourtakas_diffusion_leaves_the_hydrostatic_
/// column_alone` tests it.)
#[test]
fn mirror_floor_matches_explicitly_stored_ghosts() {
    let (h, c) = (std::f64::consts::SQRT_2 * 0.01, 10.0);
    let diffusion = DensityDiffusion::Molteni(Molteni {
        delta_h_c: 0.1 * h * c,
    });
    for floor in [0.0, 0.37] {
        for completeness_eos in [false, true] {
            check_mirror_floor_at(floor, diffusion, completeness_eos);
        }
    }
}

/// [`mirror_floor_matches_explicitly_stored_ghosts`] with the floor at height `floor`.
fn check_mirror_floor_at(floor: f64, diffusion: DensityDiffusion, completeness_eos: bool) {
    let forces = |mirror, explicit| {
        forces_above_the_floor(mirror, explicit, diffusion, floor, completeness_eos)
    };
    let (mirrored, explicit, bare) = (
        forces(true, false),
        forces(false, true),
        forces(false, false),
    );
    // The completeness is computed only for an EOS that reads it.
    let quantities = if completeness_eos { 4 } else { 3 };
    for q in 0..quantities {
        let scale = explicit.iter().map(|f| f[q].abs()).fold(0.0, f64::max);
        let worst = |other: &[[f64; 4]]| {
            other
                .iter()
                .zip(&explicit)
                .map(|(a, b)| (a[q] - b[q]).abs())
                .fold(0.0, f64::max)
        };
        assert!(
            worst(&mirrored) <= 1e-10 * scale,
            "{diffusion:?}, floor {floor}, completeness EOS {completeness_eos}, quantity {q}: \
             mirror differs by {:e} (scale {scale:e})",
            worst(&mirrored)
        );
        assert!(
            worst(&bare) > 0.1 * scale,
            "{diffusion:?} quantity {q}: the ghosts should matter ({:e}, scale {scale:e})",
            worst(&bare)
        );
    }
}

/// Whether grid-scale density noise grows in a periodic box at rest under Tait with Molteni's
/// density diffusion of `delta` alone (no viscosity, the time step's diffusive branch off, so
/// `dt = CFL h / c`): the largest density error after 600 steps against after the first.
fn density_noise_grows(integrator: Integrator, delta: f64) -> bool {
    let (dp, c) = (0.01, 10.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let mut sim = periodic_box_with(
        (20, 20),
        dp,
        c,
        integrator,
        Box::new(Tait::new(RHO0, c, 7.0)),
        Viscosity::None(pidsph_core::viscosity::Inviscid),
        |_, _, k| [0.0, 0.0, RHO0 * (1.0 + 1e-5 * noise(k, 7)), 0.0],
    );
    sim.params.diffusion = DensityDiffusion::Molteni(Molteni {
        delta_h_c: delta * h * c,
    });
    let first = sim.step().density_error_max;
    let mut last = first;
    for _ in 0..600 {
        let stats = sim.step();
        // A NaN density drops out of the maximum: the flag tells.
        if stats.non_finite || !stats.density_error_max.is_finite() {
            return true;
        }
        last = stats.density_error_max;
    }
    last > first
}

/// Density diffusion's time-step limit: it damps a density mode with the laminar operator's
/// spectrum (`LatticeSpectrum::laminar`) at `delta h c` times it, so at `dt = CFL h / c` an
/// explicit step is stable below `delta = z / (laminar CFL)`, `z = 2` under the symplectic
/// scheme and `z = 1` under the kick-drift-kick (its density kick is the paper-verlet's velocity
/// update, `[[1 - z/2, (1 - z)/2], [-z, -z]]`); the time step's diffusive branch counts it.
/// Measured in simulation by bisection from a bracket twice as wide as the figure on each side
/// (half of it stable, twice it unstable), to 0.6%: within 5% of the derived delta (1.592
/// against 1.585 under the symplectic).
#[test]
fn density_diffusion_threshold_matches_the_derived_time_step_limit() {
    use pidsph_core::time_step::LatticeSpectrum;
    use pidsph_core::WendlandC2;
    let dp = 0.01;
    let spectrum = LatticeSpectrum::of(&WendlandC2::new(std::f64::consts::SQRT_2 * dp), dp);
    for (integrator, z) in [
        (Integrator::Symplectic, 2.0),
        (Integrator::KickDriftKick, 1.0),
    ] {
        let derived = z / (spectrum.laminar * 0.2);
        let grows = |delta: f64| density_noise_grows(integrator, delta);
        let (mut stable, mut unstable) = (0.5 * derived, 2.0 * derived);
        assert!(!grows(stable), "{integrator:?}");
        assert!(grows(unstable), "{integrator:?}");
        for _ in 0..8 {
            let mid = 0.5 * (stable + unstable);
            if grows(mid) {
                unstable = mid;
            } else {
                stable = mid;
            }
        }
        let measured = 0.5 * (stable + unstable);
        eprintln!("{integrator:?}: density diffusion's delta threshold at CFL 0.2 derived {derived:.3}, measured {measured:.3}");
        assert!(
            (measured / derived - 1.0).abs() < 0.05,
            "{integrator:?}: {measured} vs {derived}"
        );
    }
}

/// The pair pass (SIMD lanes over packed records, the kernel's constant applied to the sums,
/// walls' density-only sums) against a scalar brute-force sum over all pairs of eq. 7-8, with
/// fluid and wall particles (some walls dry), gravity, artificial viscosity and density
/// diffusion (Molteni's, and Fourtakas' with its hydrostatic term):
/// for the fused pass (Tait, lagged density rate) and for the separate density pass with the
/// kernel completeness (a PID variant that uses it), in two and three dimensions.
/// Accelerations, divergences, density rates and completeness agree to round-off.
#[test]
fn pair_pass_equals_the_brute_force_sums() {
    for completeness_eos in [false, true] {
        for fourtakas in [false, true] {
            check_pair_pass::<2>([16, 12], [0.3, -9.81], completeness_eos, fourtakas);
            check_pair_pass::<3>([8, 7, 6], [0.3, -0.2, -9.81], completeness_eos, fourtakas);
        }
    }
}

/// Tait (the fused pass), or with `completeness_eos` a PID variant at the paper's gains that
/// reads the kernel completeness (the separate density pass).
fn tait_or_completeness_pid(c: f64, h: f64, completeness_eos: bool) -> Box<dyn EquationOfState> {
    let tait = Tait::new(RHO0, c, 7.0);
    let eos: Box<dyn EquationOfState> = if completeness_eos {
        let pid = Pid::new(tait, pid::default_ki(c, h), pid::default_kd(c, h));
        Box::new(pidsph_core::eos::Scheduled::new(pid, 1.0))
    } else {
        Box::new(tait)
    };
    assert_eq!(eos.uses_completeness(), completeness_eos);
    eos
}

/// [`pair_pass_equals_the_brute_force_sums`] for a jittered block of `fluid` particles standing
/// on two layers of wall (a floor and the side at x = 0), with a patch of wall far from any
/// fluid (dry), under `gravity`, with Molteni's diffusion or (`fourtakas`) Fourtakas'.
fn check_pair_pass<const D: usize>(
    fluid: [usize; D],
    gravity: [f64; D],
    completeness_eos: bool,
    fourtakas: bool,
) {
    let (dp, c) = (0.01, 10.0);
    let up = D - 1;
    let mut particles = Particles::<D>::default();
    let mut k = 0;
    for cell in lattice::block(fluid) {
        let r = std::array::from_fn(|d| (cell[d] as f64 + 0.5 + 0.3 * noise(k, 1 + d as u64)) * dp);
        particles.push(r, RHO0 * (1.0 + 0.01 * noise(k, 4)), true);
        let n = particles.len() - 1;
        for d in 0..D {
            particles.vel[d][n] = 0.3 * noise(k, 5 + d as u64);
        }
        particles.integral[n] = 0.01 * noise(k, 9);
        k += 1;
    }
    for layer in 0..2 {
        let depth = -(layer as f64 + 0.5) * dp;
        // The floor, two particles wider than the block on each side.
        let mut floor = fluid;
        for cells in &mut floor[..up] {
            *cells += 4;
        }
        floor[up] = 1;
        for cell in lattice::block(floor) {
            let r = std::array::from_fn(|d| {
                if d == up {
                    depth
                } else {
                    (cell[d] as f64 - 1.5) * dp
                }
            });
            particles.push(r, RHO0 * (1.0 + 0.005 * noise(k, 10).abs()), false);
            k += 1;
        }
        // The side at x = 0, as high as the block.
        let mut side = fluid;
        side[0] = 1;
        for cell in lattice::block(side) {
            let r = std::array::from_fn(|d| {
                if d == 0 {
                    depth
                } else {
                    (cell[d] as f64 + 0.5) * dp
                }
            });
            particles.push(r, RHO0, false);
        }
    }
    for i in 0..6 {
        let mut r = [0.4; D];
        r[0] += i as f64 * dp;
        particles.push(r, RHO0, false);
    }
    let mut params = box_params(dp, c, Integrator::Symplectic, Periodicity::default());
    let h = params.h;
    params.gravity = gravity;
    let delta_h_c = 0.1 * h * c;
    params.diffusion = if fourtakas {
        DensityDiffusion::Fourtakas(Fourtakas {
            delta_h_c,
            rho0_over_c2: RHO0 / (c * c),
        })
    } else {
        DensityDiffusion::Molteni(Molteni { delta_h_c })
    };
    // `rho^H_j - rho^H_i = gradient (y_i - y_j)`, the hydrostatic part Fourtakas' discounts.
    let gradient = if fourtakas {
        RHO0 / (c * c) * gravity[up].abs()
    } else {
        0.0
    };
    params.lagged_density_rate = !completeness_eos;
    let eos = tait_or_completeness_pid(c, h, completeness_eos);
    let alpha_c_h = 0.1 * c * h;
    let mut sim = Simulation::new(
        params.clone(),
        particles,
        eos,
        Viscosity::Artificial(Artificial::new(0.1, c, h)),
    );
    sim.refresh_forces();
    let p = sim.particles();
    let kernel = pidsph_core::WendlandC2::<D>::in_dimensions(h);
    let m = params.mass;
    let eta2 = 0.01 * h * h;
    let n = p.len();
    let dot = |a: [f64; D], b: [f64; D]| (0..D).map(|d| a[d] * b[d]).sum::<f64>();
    // Accelerations, divergence, density rate, completeness.
    let (mut worst, mut scale) = ([0.0f64; 4], [0.0f64; 4]);
    for i in 0..n {
        let (mut div, mut diff, mut a, mut w) = (0.0, 0.0, [0.0; D], 0.0);
        for j in 0..n {
            let dr: [f64; D] = std::array::from_fn(|d| p.pos[d][i] - p.pos[d][j]);
            let r2 = dot(dr, dr);
            if j == i || r2 >= kernel.support_sq() || !(p.fluid[i] || p.fluid[j]) {
                continue;
            }
            let r = r2.sqrt();
            let f = kernel.grad_factor(r);
            let dv: [f64; D] = std::array::from_fn(|d| p.vel[d][i] - p.vel[d][j]);
            let vj = m / p.rho[j];
            div -= vj * dot(dv, dr) * f;
            w += vj * kernel.value(r);
            if p.fluid[i] && p.fluid[j] {
                let hydrostatic = gradient * dr[up];
                diff += vj * -2.0 * (p.rho[j] - p.rho[i] - hydrostatic) * r2 * f / (r2 + eta2);
            }
            let vr = dot(dv, dr).min(0.0);
            let pi = -alpha_c_h * vr / (r2 + eta2) / (0.5 * (p.rho[i] + p.rho[j]));
            let coefficient = p.p[i] / (p.rho[i] * p.rho[i]) + p.p[j] / (p.rho[j] * p.rho[j]) + pi;
            for d in 0..D {
                a[d] -= m * coefficient * f * dr[d];
            }
        }
        let drho = -p.rho[i] * div + 0.1 * h * c * diff;
        let completeness = if p.fluid[i] {
            w + m / p.rho[i] * kernel.value(0.0)
        } else if w > 1e-9 {
            1.0
        } else {
            0.0
        };
        for d in 0..D {
            let expected = if p.fluid[i] { a[d] + gravity[d] } else { 0.0 };
            worst[0] = worst[0].max((p.acc[d][i] - expected).abs());
            scale[0] = scale[0].max(expected.abs());
        }
        let others = [
            (div, p.div[i]),
            (drho, p.drho[i]),
            (completeness, p.completeness[i]),
        ];
        for (q, (expected, got)) in others.into_iter().enumerate() {
            if q == 2 && p.fluid[i] && !completeness_eos {
                // Not computed for an EOS that does not read it: left at 1 (particles.rs).
                assert_eq!(got, 1.0, "{D}D: fluid completeness computed unasked");
                continue;
            }
            worst[q + 1] = worst[q + 1].max((got - expected).abs());
            scale[q + 1] = scale[q + 1].max(expected.abs());
        }
    }
    for q in 0..4 {
        assert!(
            worst[q] <= 1e-10 * scale[q] && scale[q] > 0.0,
            "{D}D, completeness EOS {completeness_eos}, Fourtakas {fourtakas}, quantity {q}: \
             differs by {:e} (scale {:e})",
            worst[q],
            scale[q]
        );
    }
    let dry = (0..n)
        .filter(|&i| !p.fluid[i] && p.completeness[i] == 0.0)
        .count();
    let wet = (0..n)
        .filter(|&i| !p.fluid[i] && p.completeness[i] == 1.0)
        .count();
    assert!(dry >= 6 && wet > 20, "{D}D: {dry} dry and {wet} wet walls");
}

/// What an EOS reports of its gains: none without a derivative term, so with no viscosity
/// nothing damps and the time step's diffusive branch stays off (infinite) for Tait and for
/// PID with `K_d = 0`, and is finite with one; fixed gains report the scale 1 (the `ki_scale`
/// output).
#[test]
fn equations_of_state_report_their_derivative_gain_and_scale() {
    let c = 10.0;
    let tait = Tait::new(RHO0, c, 7.0);
    let cases: [(Box<dyn EquationOfState>, f64); 3] = [
        (Box::new(tait), 0.0),
        (Box::new(Pid::new(tait, 1.0, 0.0)), 0.0),
        (Box::new(Pid::new(tait, 1.0, 0.05)), 0.05),
    ];
    for (eos, kd) in cases {
        assert_eq!(eos.derivative_gain(), kd, "{eos:?}");
        assert_eq!(eos.gain_scale(), 1.0, "{eos:?}");
        let mut sim = periodic_box_tuned(
            (10, 10),
            0.01,
            c,
            Integrator::Symplectic,
            eos,
            Viscosity::None(pidsph_core::viscosity::Inviscid),
            |_, _, _| [0.0, 0.0, RHO0, 0.0],
            |params, _| params.diffusive_cfl = 0.5,
        );
        sim.step();
        assert_eq!(sim.dt_diffusive().is_finite(), kd > 0.0, "K_d = {kd}");
    }
}

/// One fluid particle at the origin of an open plane (the parameters of [`box_params`]) under
/// gravity `g` downwards, ramped up over `ramp` seconds.
fn lone_particle(dp: f64, c: f64, integrator: Integrator, g: f64, ramp: f64) -> Simulation {
    let mut particles = Particles::default();
    particles.push([0.0, 0.0], RHO0, true);
    let mut params = box_params(dp, c, integrator, Periodicity::default());
    params.gravity = [0.0, -g];
    params.gravity_ramp = ramp;
    Simulation::new(
        params,
        particles,
        Box::new(Tait::new(RHO0, c, 7.0)),
        Viscosity::None(pidsph_core::viscosity::Inviscid),
    )
}

/// A lone particle falls under the ramped gravity `g (1 - cos(pi t / T)) / 2` as the ramp's
/// integrals say, `v = -g (t/2 - T/(2 pi) sin(pi t/T))` and
/// `y = -g (t^2/4 + T^2/(2 pi^2) (cos(pi t/T) - 1))`, under every scheme: each evaluates its
/// forces at the times it names (the symplectic corrector's at the half step, the others' at
/// the step's end), so the fall is second order in the step (within 1e-3 of it at dt = T /
/// 177; measured 1.1e-4 at most), where forces taken a half step early are off by about 2 dt / T
/// (1.1e-2).
#[test]
fn a_lone_particle_falls_as_the_gravity_ramp_integrates() {
    let (dp, c, ramp, g) = (0.02, 10.0, 0.1, 9.81);
    let pi = std::f64::consts::PI;
    for integrator in [
        Integrator::Symplectic,
        Integrator::KickDriftKick,
        Integrator::PaperVerlet,
    ] {
        let mut sim = lone_particle(dp, c, integrator, g, ramp);
        while sim.time < 1.5 * ramp {
            sim.step();
            if sim.time > 0.5 * ramp && sim.time < ramp {
                let t = sim.time;
                let v = -g * (t / 2.0 - ramp / (2.0 * pi) * (pi * t / ramp).sin());
                let y = -g
                    * (t * t / 4.0 + ramp * ramp / (2.0 * pi * pi) * ((pi * t / ramp).cos() - 1.0));
                let p = sim.particles();
                assert!(
                    (p.vel[1][0] / v - 1.0).abs() < 1e-3,
                    "{integrator:?} t {t}: v {} against {v}",
                    p.vel[1][0]
                );
                assert!(
                    (p.pos[1][0] / y - 1.0).abs() < 1e-3,
                    "{integrator:?} t {t}: y {} against {y}",
                    p.pos[1][0]
                );
            }
        }
        assert!(sim.dt < ramp / 100.0, "{integrator:?}: dt {}", sim.dt);
    }
}

/// Two particles meet head on and push apart (Tait, the density integrated from rho0, no
/// viscosity): the schemes' order of accuracy, measured as the ratio of the positions' errors
/// at steps dt and dt / 2 against dt / 4 (5 for a second-order scheme, 3 for a first-order one).
/// The symplectic scheme and the kick-drift-kick are second order; the paper's scheme, whose
/// density is forward Euler (eq. 11), is first order.
#[test]
fn the_schemes_converge_at_their_order_on_a_head_on_meeting() {
    let (dp, c, speed) = (0.01, 50.0, 1.0);
    let h = std::f64::consts::SQRT_2 * dp;
    let end = 0.4 * h / speed;
    let separation = |integrator: Integrator, cfl: f64| -> f64 {
        let mut particles = Particles::default();
        particles.push([-0.9 * h, 0.0], RHO0, true);
        particles.push([0.9 * h, 0.1 * h], RHO0, true);
        particles.vel[0][0] = speed;
        particles.vel[0][1] = -speed;
        let mut params = box_params(dp, c, integrator, Periodicity::default());
        params.cfl = cfl;
        let eos = Box::new(Tait::new(RHO0, c, 7.0));
        let mut sim = Simulation::new(
            params,
            particles,
            eos,
            Viscosity::None(pidsph_core::viscosity::Inviscid),
        );
        let steps = (end / (cfl * h / c)).round() as usize;
        for _ in 0..steps {
            sim.step();
        }
        assert!(
            (sim.time / end - 1.0).abs() < 1e-9,
            "{integrator:?}: the step is not the acoustic one (t = {} after {steps} steps)",
            sim.time
        );
        let p = sim.particles();
        let (i, j) = if p.id[0] == 0 { (0, 1) } else { (1, 0) };
        p.pos[0][j] - p.pos[0][i]
    };
    for (integrator, order) in [
        (Integrator::Symplectic, 2),
        (Integrator::KickDriftKick, 2),
        (Integrator::PaperVerlet, 1),
    ] {
        let [coarse, middle, fine] = [0.2, 0.1, 0.05].map(|cfl| separation(integrator, cfl));
        let ratio = (coarse - fine) / (middle - fine);
        eprintln!("{integrator:?}: separation {coarse} {middle} {fine}, error ratio {ratio}");
        let expected = if order == 2 { 5.0 } else { 3.0 };
        assert!(
            (ratio - expected).abs() < 0.5,
            "{integrator:?}: error ratio {ratio}, expected {expected} for order {order}"
        );
    }
}

/// Under a gravity strong enough that `CFL sqrt(h / g)` is below `CFL h / c` (eq. 12), every
/// step of every scheme is the force branch's, from the first step on: a lone particle, whose
/// only acceleration is gravity, takes `dt = CFL sqrt(h / g)` each step.
#[test]
fn a_strong_gravity_sets_every_step_from_the_first() {
    let (dp, c, g) = (0.01, 10.0, 1e4);
    for integrator in [
        Integrator::Symplectic,
        Integrator::KickDriftKick,
        Integrator::PaperVerlet,
    ] {
        let mut sim = lone_particle(dp, c, integrator, g, 0.0);
        let (cfl, h) = (sim.params.cfl, sim.params.h);
        let expected = cfl * (h / g).sqrt();
        assert!(expected < cfl * h / c);
        for step in 0..5 {
            sim.step();
            assert!(
                (sim.dt / expected - 1.0).abs() < 1e-12,
                "{integrator:?} step {step}: dt {} against {expected}",
                sim.dt
            );
        }
        assert_eq!(sim.dt_branches.0, [0, 5, 0], "{integrator:?}");
    }
}
