//! The heap a run reports (`Simulation::heap_bytes`, the memory per particle of `pidsph bench`
//! and the README) against the bytes the allocator actually holds for it, counted by a global
//! allocator. One test in its own binary, so that no other test allocates while it counts.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

mod common;

use common::{box_params, RHO0};
use pidsph_core::eos::Tait;
use pidsph_core::viscosity::Artificial;
use pidsph_core::{
    Integrator, Particles, PeriodicAxis, Periodicity, SimParams, Simulation, Viscosity,
};

/// The system allocator, counting the bytes live on the heap.
struct Counting;

static LIVE: AtomicIsize = AtomicIsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, Ordering::SeqCst);
        System.alloc(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::SeqCst);
        System.dealloc(ptr, layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.fetch_add(new_size as isize - layout.size() as isize, Ordering::SeqCst);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// What the allocator holds for a run, beside what the run reports.
struct Heap {
    /// `Simulation::heap_bytes` at the end.
    reported: usize,
    /// Bytes freed when the run is dropped: what it owned.
    owned: usize,
    /// Bytes the run left allocated after it was dropped: the workers' list-building buffers.
    left: usize,
    particles: usize,
    pairs: usize,
}

/// A periodic box of `n^D` particles at spacing `dp` in a slow shear flow, `steps` steps of
/// `integrator` (Tait, artificial viscosity), then dropped.
fn measured<const D: usize>(n: usize, integrator: Integrator, steps: usize) -> Heap {
    let dp = 0.01;
    let c = 10.0;
    let h = (D as f64).sqrt() * dp;
    let live = || LIVE.load(Ordering::SeqCst);
    let before = live();
    let mut particles = Particles::<D>::default();
    let cells: usize = n.pow(D as u32);
    for k in 0..cells {
        let mut x = [0.0; D];
        let mut rest = k;
        for x in x.iter_mut() {
            *x = ((rest % n) as f64 + 0.5) * dp;
            rest /= n;
        }
        particles.push(x, RHO0, true);
        let phase = 2.0 * std::f64::consts::PI * x[D - 1] / (n as f64 * dp);
        particles.vel[0][k] = 0.01 * c * phase.sin();
    }
    let axis = Some(PeriodicAxis {
        origin: 0.0,
        length: n as f64 * dp,
    });
    let params = SimParams {
        periodicity: Periodicity { axes: [axis; D] },
        ..box_params(dp, c, integrator, Periodicity::default())
    };
    let viscosity = Viscosity::Artificial(Artificial::new(0.02, c, h));
    let eos = Box::new(Tait::new(RHO0, c, 7.0));
    let mut sim = Simulation::new(params, particles, eos, viscosity);
    for _ in 0..steps {
        sim.step();
    }
    let (reported, pairs) = (sim.heap_bytes(), sim.pair_count());
    let held = live();
    drop(sim);
    let after = live();
    Heap {
        reported,
        owned: (held - after) as usize,
        left: (after - before) as usize,
        particles: cells,
        pairs,
    }
}

/// A run reports the heap it owns, to the byte but for its equation of state's box, under each
/// scheme (each keeps another start state) and in both dimensions, on every worker and on one. Besides, each worker thread keeps
/// one buffer for building a chunk of the list, reused by every run on it: a second run of the
/// same size on the same worker leaves nothing more behind (within 5% of its heap; the
/// scheduler's queues may grow a little). On a shared pool that check would depend on which
/// workers happened to build chunks in each run: under load a second run built on a worker the
/// first had left idle, and so left that worker's new buffer behind.
#[test]
fn the_reported_heap_is_what_the_allocator_holds() {
    // Rayon's pools allocate their registries on first use; start them before counting.
    rayon::broadcast(|_| ());
    let one_worker = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool of one worker");
    one_worker.broadcast(|_| ());
    for integrator in [
        Integrator::Symplectic,
        Integrator::KickDriftKick,
        Integrator::PaperVerlet,
    ] {
        for dimensions in [2, 3] {
            let run = || match dimensions {
                2 => measured::<2>(48, integrator, 5),
                _ => measured::<3>(14, integrator, 3),
            };
            let pooled = run();
            let (first, again) = one_worker.install(|| (run(), run()));
            let what = format!("{integrator:?} {dimensions}D");
            // The report leaves out only the equation of state's box (its few parameters): a
            // relative tolerance would pass a buffer of a few hundred bytes left out or counted
            // twice, such as the tiling's (mutation testing found three).
            let unreported = std::mem::size_of::<Tait>();
            for r in [&pooled, &first, &again] {
                assert_eq!(
                    r.owned,
                    r.reported + unreported,
                    "{what}: reported {} B against {} B owned",
                    r.reported,
                    r.owned
                );
            }
            eprintln!(
                "{what}: {} B a particle; the workers' buffers {} B after a run on every worker, \
                 {} B after a run on one ({} pairs a particle), {} B more after a second",
                first.reported / first.particles,
                pooled.left,
                first.left,
                first.pairs / first.particles,
                again.left
            );
            assert!(
                again.left as f64 <= 0.05 * again.owned as f64,
                "{what}: a second run left {} B behind (its heap {} B)",
                again.left,
                again.owned
            );
        }
    }
}
