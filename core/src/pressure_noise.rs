//! Pressure noise: how far each fluid particle's pressure lies from the smooth field its
//! neighbours describe, the spurious high-wave-number pressure that density diffusion exists to
//! remove (Molteni & Colagrossi 2009; Fourtakas et al. 2019) and that a weakly compressible
//! fluid shows as a checkerboard of particle pressures.
//!
//! For each fluid particle `i` the smooth field is the linear moving-least-squares fit
//! `p(r) = a + b . (r - r_i)` to its fluid neighbours `j != i` (weights `V_j W_ij`), and the
//! particle's noise is `p_i - a`. A fit of first order reproduces any linear field exactly, so
//! a hydrostatic column, or the pressure near a free surface, has none; only the curvature of
//! the resolved field (order `h^2 lap p`) adds a floor. Particles whose neighbours do not span
//! the plane (fewer than [`MIN_NEIGHBOURS`], or nearly collinear, as in a thin jet) are left
//! out, and so are walls, whose pressure follows their own law.

use rayon::prelude::*;

use super::kernel::WendlandC2;
use super::neighbours::{NeighbourList, Periodicity};
use super::particles::Particles;
use super::simulation::Simulation;
use super::vector::norm2;

/// Fewest fluid neighbours within the kernel support for a particle to be measured.
pub const MIN_NEIGHBOURS: usize = 6;

/// The smallest `det(M) / (sum w)^(D+1)` of the fit's normal matrix `M` (in units of `h`) for a
/// particle to be measured: neighbours spread about one line (or plane) give nearly zero.
const MIN_SPREAD: f64 = 1e-4;

/// The RMS over the measured fluid particles of `p_i - a_i` (Pa) and the number measured, for
/// the pressures of the simulation's last force evaluation; `None` where no particle could be
/// measured.
pub fn rms<const D: usize>(sim: &Simulation<D>) -> Option<(f64, usize)> {
    rms_of(
        sim.particles(),
        sim.neighbour_list(),
        &sim.kernel,
        &sim.params.periodicity,
    )
}

/// [`rms`] of the pressures `p.p` of particles `p`, whose neighbour list `list` holds every
/// pair within the support of `kernel`.
pub fn rms_of<const D: usize>(
    p: &Particles<D>,
    list: &NeighbourList<D>,
    kernel: &WendlandC2<D>,
    periodicity: &Periodicity<D>,
) -> Option<(f64, usize)> {
    let min_image = periodicity.min_images();
    let inv_h = 1.0 / kernel.h;
    let residual = |i: usize| -> Option<f64> {
        if !p.fluid[i] {
            return None;
        }
        // Normal equations of the weighted fit in (1, dr/h), always four by four: in 2D the
        // last row and column are those of the identity, which leaves the determinants the
        // 3 x 3 ones exactly (`determinant` expands along the last row).
        let mut m = [[0.0f64; 4]; 4];
        let mut rhs = [0.0f64; 4];
        let mut count = 0;
        for j in list.of(i).to_vec() {
            let j = j as usize;
            if !p.fluid[j] {
                continue;
            }
            let dr: [f64; D] =
                std::array::from_fn(|d| min_image[d].wrap(p.pos[d][j] - p.pos[d][i]));
            let r = norm2(dr).sqrt();
            if r >= kernel.support() {
                continue;
            }
            count += 1;
            let w = kernel.value(r) / p.rho[j];
            let mut basis = [1.0, 0.0, 0.0, 0.0];
            for d in 0..D {
                basis[d + 1] = dr[d] * inv_h;
            }
            for a in 0..4 {
                for b in 0..4 {
                    m[a][b] += w * basis[a] * basis[b];
                }
                rhs[a] += w * p.p[j] * basis[a];
            }
        }
        if count < MIN_NEIGHBOURS {
            return None;
        }
        if D == 2 {
            m[3][3] = 1.0;
        }
        let det = determinant(&m);
        if det <= MIN_SPREAD * m[0][0].powi(D as i32 + 1) {
            return None;
        }
        // Cramer's rule for the constant term a.
        let mut first = m;
        for (row, value) in first.iter_mut().zip(rhs) {
            row[0] = value;
        }
        let a = determinant(&first) / det;
        Some(p.p[i] - a)
    };
    let residuals: Vec<Option<f64>> = (0..p.len()).into_par_iter().map(residual).collect();
    // Summed in particle order: the same figure whatever the thread count.
    let (sum, count) = residuals
        .iter()
        .flatten()
        .fold((0.0, 0usize), |(s, n), r| (s + r * r, n + 1));
    (count > 0).then(|| ((sum / count as f64).sqrt(), count))
}

/// The determinant of a 4 x 4 matrix, expanded along its last row (the zeros of a padded 2D
/// system add nothing, exactly).
fn determinant(m: &[[f64; 4]; 4]) -> f64 {
    let minor = |skip: usize| -> f64 {
        let columns = match skip {
            0 => [1, 2, 3],
            1 => [0, 2, 3],
            2 => [0, 1, 3],
            _ => [0, 1, 2],
        };
        let e = |r: usize, c: usize| m[r][columns[c]];
        e(0, 0) * (e(1, 1) * e(2, 2) - e(1, 2) * e(2, 1))
            - e(0, 1) * (e(1, 0) * e(2, 2) - e(1, 2) * e(2, 0))
            + e(0, 2) * (e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0))
    };
    let mut det = 0.0;
    for (k, &entry) in m[3].iter().enumerate() {
        let sign = if (3 + k) % 2 == 0 { 1.0 } else { -1.0 };
        det += sign * entry * minor(k);
    }
    det
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skin::SkinRule;

    /// A 20 x 20 lattice block (not periodic: it has edges and corners), dp = 0.01 m, h = sqrt(2)
    /// dp, jittered, with pressures `pressure(i, j, x, y)`: its noise (Pa) and the particles
    /// measured.
    fn noise_of(pressure: impl Fn(usize, usize, f64, f64) -> f64) -> (f64, usize) {
        let (n, dp) = (20, 0.01);
        let kernel = WendlandC2::new(std::f64::consts::SQRT_2 * dp);
        let mut p = Particles::default();
        for j in 0..n {
            for i in 0..n {
                let jitter = 0.1 * (((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.5);
                let (x, y) = (
                    (i as f64 + 0.5 + jitter) * dp,
                    (j as f64 + 0.5 - jitter) * dp,
                );
                p.push([x, y], 1000.0, true);
                let k = p.len() - 1;
                p.p[k] = pressure(i, j, x, y);
            }
        }
        let periodicity = Periodicity::default();
        let mut list = NeighbourList::new(kernel.support());
        let mut scratch: [Vec<f64>; 4] = Default::default();
        let [a, b, c, d] = &mut scratch;
        list.rebuild(&mut p, &periodicity, &SkinRule::uniform(0.0), [a, b, c, d]);
        rms_of(&p, &list, &kernel, &periodicity).expect("particles are measured")
    }

    /// A linear field (a hydrostatic column's, tilted) has no noise, at the block's edges and
    /// corners too; a checkerboard of 10 Pa measures about 10 Pa; and on top of the linear field
    /// it measures the same (the fit is linear in the pressures).
    #[test]
    fn linear_fields_are_noiseless_and_a_checkerboard_is_measured() {
        let linear = |x: f64, y: f64| 5000.0 + 3.0e5 * x - 2.0e5 * y;
        let checker = |i: usize, j: usize| if (i + j) % 2 == 0 { 10.0 } else { -10.0 };
        let (zero, count) = noise_of(|_, _, x, y| linear(x, y));
        assert!(count >= 396, "only {count} of 400 measured");
        assert!(zero < 1e-7, "linear field: {zero} Pa");
        let (pure, _) = noise_of(|i, j, _, _| checker(i, j));
        assert!(
            pure > 5.0 && pure < 30.0,
            "checkerboard of 10 Pa: {pure} Pa"
        );
        let (both, _) = noise_of(|i, j, x, y| checker(i, j) + linear(x, y));
        assert!((both - pure).abs() < 1e-7, "{both} vs {pure} Pa");
    }
}
