//! Pressure probes (columns `probe_<name>`, Pa): the kernel-interpolated pressure at each of
//! `case.probes`' sampling points, as DualSPHysics' MeasureTool reads a sensor.

use super::{middle_across, Instrument};
use crate::cases::setup::case_axis;
use crate::config::{Config, DambreakCase, Probe};
use crate::sph::vector::norm2;
use crate::sph::{Simulation, WendlandC2};

/// The case's probes at their sampling points.
pub struct Probes<const D: usize> {
    names: Vec<String>,
    points: Vec<[f64; D]>,
    kernel: WendlandC2<D>,
}

impl<const D: usize> Probes<D> {
    pub fn of(config: &Config, case: &DambreakCase) -> Self {
        Self {
            names: case.probes.iter().map(|p| p.name.clone()).collect(),
            points: probe_points::<D>(config, case),
            kernel: WendlandC2::<D>::in_dimensions(config.h()),
        }
    }
}

impl<const D: usize> Instrument<D> for Probes<D> {
    fn columns(&self) -> Vec<String> {
        self.names
            .iter()
            .map(|name| format!("probe_{name}"))
            .collect()
    }

    fn sample(&mut self, sim: &Simulation<D>, row: &mut Vec<f64>) {
        for &at in &self.points {
            row.push(probe_pressure(sim, &self.kernel, at));
        }
    }
}

/// Pressure at a point (Pa): the Shepard-normalised kernel interpolation of fluid pressure,
/// `sum_j V_j p_j W_j / sum_j V_j W_j`, as DualSPHysics' MeasureTool; zero where the kernel sum
/// is below 0.1 (no fluid near).
pub fn probe_pressure<const D: usize>(
    sim: &Simulation<D>,
    kernel: &WendlandC2<D>,
    at: [f64; D],
) -> f64 {
    let p = &sim.particles();
    let support_sq = kernel.support_sq();
    let (mut sum_w, mut sum_pw) = (0.0, 0.0);
    for i in 0..p.len() {
        if !p.fluid[i] {
            continue;
        }
        let r2 = norm2::<D>(std::array::from_fn(|d| p.pos[d][i] - at[d]));
        if r2 < support_sq {
            let vw = sim.params.mass / p.rho[i] * kernel.value(r2.sqrt());
            sum_w += vw;
            sum_pw += vw * p.p[i];
        }
    }
    if sum_w < 0.1 {
        0.0
    } else {
        sum_pw / sum_w
    }
}

/// Where each of the case's probes samples (m, the particles' axes), in `case.probes` order.
pub fn probe_points<const D: usize>(config: &Config, case: &DambreakCase) -> Vec<[f64; D]> {
    let middle = middle_across(config, case);
    case.probes
        .iter()
        .map(|probe| sampling_point::<D>(probe, middle, config.h()))
        .collect()
}

/// Where a probe samples (m, the particles' axes): [`Probe::sampled_at`] in the case's axes.
pub fn sampling_point<const D: usize>(probe: &Probe, middle: f64, h: f64) -> [f64; D] {
    let at = probe.sampled_at(middle, h);
    std::array::from_fn(|d| at[case_axis::<D>(d)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Inward;

    /// A probe on a face samples a smoothing length into the fluid along the face's case axis
    /// (x along, y up, across), mapped to the particles' axes (in 3D y across, z up); a probe
    /// off any face samples at its point, across on the middle plane unless given.
    #[test]
    fn a_probe_on_a_face_samples_h_into_the_fluid() {
        let probe = |face| Probe {
            name: "p".into(),
            x: 2.0,
            y: 0.1,
            across: Some(0.3),
            face,
        };
        let h = 0.05;
        let at = |face| sampling_point::<3>(&probe(face), 0.5, h);
        assert_eq!(at(None), [2.0, 0.3, 0.1]);
        assert_eq!(at(Some(Inward::MinusX)), [2.0 - h, 0.3, 0.1]);
        assert_eq!(at(Some(Inward::PlusY)), [2.0, 0.3, 0.1 + h]);
        assert_eq!(at(Some(Inward::PlusAcross)), [2.0, 0.3 + h, 0.1]);
        assert_eq!(at(Some(Inward::MinusAcross)), [2.0, 0.3 - h, 0.1]);
        let middle = Probe {
            across: None,
            ..probe(None)
        };
        assert_eq!(sampling_point::<3>(&middle, 0.5, h), [2.0, 0.5, 0.1]);
        assert_eq!(
            sampling_point::<2>(&probe(Some(Inward::MinusY)), 0.0, h),
            [2.0, 0.1 - h]
        );
        assert_eq!(
            sampling_point::<2>(&probe(Some(Inward::PlusX)), 0.0, h),
            [2.0 + h, 0.1]
        );
    }
}
