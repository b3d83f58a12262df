//! Vectors of `D` components (2 or 3), scalar and one per SIMD lane, summed in the order the 2D
//! core has always summed them (the first components first, fused where it fused), so that a 2D
//! run's results are the same bit for bit as before the core was made generic.

use super::lanes::Lanes;

/// The vertical axis of a `D`-dimensional run: the last (y in 2D, z in 3D), along which gravity
/// acts and the mirror floor lies.
pub const fn vertical(dimensions: usize) -> usize {
    dimensions - 1
}

/// `|v|^2`, summed from the first component (not fused).
#[inline(always)]
pub fn norm2<const D: usize>(v: [f64; D]) -> f64 {
    let mut sum = v[0] * v[0];
    for c in &v[1..] {
        sum += c * c;
    }
    sum
}

/// `|v|^2` of one vector per lane, summed from the first component (not fused, as the list
/// build's distance test always was).
#[inline(always)]
pub fn norm2_lanes<const D: usize>(v: [Lanes; D]) -> Lanes {
    let mut sum = v[0] * v[0];
    for &c in &v[1..] {
        sum += c * c;
    }
    sum
}

/// `a . b` of one pair of vectors per lane, fused from the last component:
/// `a0 b0 + (a1 b1 + (... + a_{D-1} b_{D-1}))`, each `+` a fused multiply-add.
#[inline(always)]
pub fn dot_lanes<const D: usize>(a: [Lanes; D], b: [Lanes; D]) -> Lanes {
    let mut sum = a[D - 1] * b[D - 1];
    for d in (0..D - 1).rev() {
        sum = a[d].mul_add(b[d], sum);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_are_the_2d_cores_and_extend_to_three_components() {
        let (a, b) = ([0.1, -0.7], [1.3, 0.4]);
        assert_eq!(norm2(a), a[0] * a[0] + a[1] * a[1]);
        let lanes = |v: [f64; 2]| v.map(Lanes::splat);
        let dot = dot_lanes(lanes(a), lanes(b)).to_array()[0];
        assert_eq!(dot, a[0].mul_add(b[0], a[1] * b[1]));
        assert_eq!(
            norm2_lanes(lanes(a)).to_array()[0],
            a[0] * a[0] + a[1] * a[1]
        );
        let c = [3.0, -4.0, 12.0];
        assert_eq!(norm2(c), 169.0);
        assert_eq!(norm2_lanes(c.map(Lanes::splat)).to_array()[3], 169.0);
        assert_eq!(
            dot_lanes(c.map(Lanes::splat), [1.0, 2.0, 3.0].map(Lanes::splat)).to_array()[1],
            31.0
        );
        assert_eq!(vertical(2), 1);
        assert_eq!(vertical(3), 2);
    }
}
