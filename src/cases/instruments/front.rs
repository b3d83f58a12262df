//! The surge front along the floor (column `front_x`, m from the upstream wall): what the
//! dam-break experiments of Koshizuka & Oka (1996) and Martin & Moyce (1952) measured.

use super::Instrument;
use crate::config::DambreakCase;
use crate::sph::Simulation;

/// The front at each sample.
pub struct SurgeFront {
    dp: f64,
    /// Scratch: the fluid's positions along the bottom band.
    band: Vec<f64>,
}

impl SurgeFront {
    pub fn of(case: &DambreakCase) -> Self {
        Self {
            dp: case.dp,
            band: Vec::new(),
        }
    }
}

impl<const D: usize> Instrument<D> for SurgeFront {
    fn columns(&self) -> Vec<String> {
        vec!["front_x".to_string()]
    }

    fn sample(&mut self, sim: &Simulation<D>, row: &mut Vec<f64>) {
        row.push(surge_front(sim, self.dp, &mut self.band));
    }
}

/// The surge front (m from the upstream wall): the right edge of the fluid body along the
/// bottom. Fluid particles below `3 dp` are taken in order of x; the front is the last one
/// before a gap wider than the kernel support `2h` (so isolated spray ahead of the body is
/// ignored), plus half a spacing.
pub fn surge_front<const D: usize>(sim: &Simulation<D>, dp: f64, band: &mut Vec<f64>) -> f64 {
    let p = &sim.particles();
    band.clear();
    band.extend(
        (0..p.len())
            .filter(|&i| p.fluid[i] && p.height(i) < 3.0 * dp)
            .map(|i| p.pos[0][i]),
    );
    band.sort_by(f64::total_cmp);
    let gap = sim.kernel.support();
    let Some(&first) = band.first() else {
        return 0.0;
    };
    let mut front = first;
    for &x in &band[1..] {
        if x - front > gap {
            break;
        }
        front = x;
    }
    front + 0.5 * dp
}
