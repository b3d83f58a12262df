//! The square (2D) and cubic (3D) lattice of spacing `dp` on which a case's particles start:
//! the neighbour offsets within a reach, over which the kernel's lattice sums and the time
//! step's lattice spectrum are taken.

/// Every integer offset `n` in `[-reach, reach]^D`, the first axis slowest; the lattice point
/// is `n dp`.
pub fn offsets<const D: usize>(reach: i64) -> impl Iterator<Item = [i64; D]> {
    let side = (2 * reach + 1) as usize;
    (0..side.pow(D as u32)).map(move |mut index| {
        let mut n = [0; D];
        for axis in (0..D).rev() {
            n[axis] = (index % side) as i64 - reach;
            index /= side;
        }
        n
    })
}

/// The spacing of the lattice whose cells hold `volume` (m^D) each: its square root in 2D, its
/// cube root in 3D (m).
pub fn spacing<const D: usize>(volume: f64) -> f64 {
    match D {
        2 => volume.sqrt(),
        3 => volume.cbrt(),
        _ => volume.powf(1.0 / D as f64),
    }
}

/// The points of a block of `counts` lattice points along the axes, each as its index along
/// every axis, the first axis fastest (the order in which the cases build their particles).
pub fn block<const D: usize>(counts: [usize; D]) -> impl Iterator<Item = [usize; D]> {
    let total: usize = counts.iter().product();
    (0..total).map(move |k| {
        let mut rest = k;
        counts.map(|n| {
            let c = rest % n;
            rest /= n;
            c
        })
    })
}

/// The lattice points `n dp` closer to the origin than `radius` (m), the origin left out: the
/// neighbours of a particle within a kernel's support, as `(position, distance)`.
pub fn neighbours<const D: usize>(dp: f64, radius: f64) -> Vec<([f64; D], f64)> {
    let reach = (radius / dp).ceil() as i64;
    offsets::<D>(reach)
        .filter_map(|n| {
            let x = n.map(|a| a as f64 * dp);
            let r = x.iter().map(|c| c * c).sum::<f64>().sqrt();
            (r > 0.0 && r < radius).then_some((x, r))
        })
        .collect()
}

/// The largest eigenvalues, times `h^2`, of the discrete operators of the pair pass for the
/// modes `exp(i k.x)` of a square (2D) or cubic (3D) lattice of spacing `dp` (the grid-scale
/// modes are the fastest): the grad-div operator of the pressure and continuity terms
/// (`(G_max h)^2`), and the damping operators of the viscosity models (per `alpha c h` for
/// Monaghan's, linearised as if every pair approached, and per `nu` for the laminar one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeSpectrum {
    pub grad_div: f64,
    pub artificial: f64,
    pub laminar: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each offset once, in order, the count `(2 reach + 1)^D`; the neighbours within a radius
    /// (strictly) are the lattice's shells: in 2D `|n|^2` = 1, 2 (4 each) within 2 spacings, and
    /// 4, 5, 8 (4, 8, 4) more within 3; in 3D `|n|^2` = 1, 2, 3 (6, 12, 8) within 2, and 4, 5,
    /// 6, 8 (6, 24, 24, 12) more within 3.
    #[test]
    fn offsets_cover_the_cube_once_and_neighbours_lie_within_the_radius() {
        let all: Vec<[i64; 3]> = offsets::<3>(2).collect();
        assert_eq!(all.len(), 125);
        assert_eq!(all[0], [-2, -2, -2]);
        assert_eq!(all[1], [-2, -2, -1]);
        assert_eq!(all[124], [2, 2, 2]);
        assert!(all.windows(2).all(|w| w[0] < w[1]), "each once, in order");
        assert_eq!(neighbours::<2>(1.0, 2.0).len(), 8);
        assert_eq!(neighbours::<2>(1.0, 3.0).len(), 8 + 16);
        assert_eq!(neighbours::<3>(1.0, 2.0).len(), 26);
        assert_eq!(neighbours::<3>(1.0, 3.0).len(), 26 + 66);
        assert_eq!(neighbours::<3>(0.5, 1.5).len(), 26 + 66, "in units of dp");
        for (x, r) in neighbours::<3>(0.01, 0.0283) {
            assert!(r > 0.0 && r < 0.0283);
            assert!((x.iter().map(|c| c * c).sum::<f64>().sqrt() - r).abs() < 1e-15);
        }
    }
}
