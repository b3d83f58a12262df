//! Wendland C2 kernel in two and three dimensions (paper eq. 5, exponent restored per NOTES.md
//! erratum 1).
//!
//! `W(q, h) = alpha_D (1 - q/2)^4 (2q + 1)` for `0 <= q <= 2`, zero beyond, `q = |r_i - r_j| /
//! h`, with `alpha_2 = 7 / (4 pi h^2)` (the paper's) and `alpha_3 = 21 / (16 pi h^3)` (Wendland
//! 1995; Dehnen & Aly 2012, table 1, for the support radius `2h`). The support radius is `2h`.

use std::f64::consts::PI;

use super::lanes::Lanes;

/// The Wendland C2 kernel in `D` dimensions (2 or 3) for one smoothing length, with its
/// constants precomputed. `WendlandC2` alone is the 2D kernel.
#[derive(Debug, Clone, Copy)]
pub struct WendlandC2<const D: usize = 2> {
    /// Smoothing length h (m).
    pub h: f64,
    inv_h: f64,
    /// `alpha_D`: `7 / (4 pi h^2)` (1/m^2) in 2D, `21 / (16 pi h^3)` (1/m^3) in 3D.
    alpha: f64,
    /// `-5 alpha_D / h^2`: the factor of `grad W = F(r) (r_i - r_j)` (1/m^(D+2)).
    grad_factor: f64,
    /// `(2h)^2` (m^2).
    support_sq: f64,
}

impl WendlandC2 {
    /// The 2D kernel for smoothing length `h` (m), `h > 0`.
    pub fn new(h: f64) -> Self {
        Self::in_dimensions(h)
    }
}

impl<const D: usize> WendlandC2<D> {
    /// The kernel in `D` dimensions for smoothing length `h` (m), `h > 0`.
    pub fn in_dimensions(h: f64) -> Self {
        const { assert!(D == 2 || D == 3, "the Wendland C2 kernel here is 2D or 3D") };
        let alpha = if D == 2 {
            7.0 / (4.0 * PI * h * h)
        } else {
            21.0 / (16.0 * PI * h * h * h)
        };
        Self {
            h,
            inv_h: 1.0 / h,
            alpha,
            grad_factor: -5.0 * alpha / (h * h),
            support_sq: 4.0 * h * h,
        }
    }

    /// Support radius `2h` (m).
    pub fn support(&self) -> f64 {
        2.0 * self.h
    }

    /// Square of the support radius (m^2).
    #[inline(always)]
    pub fn support_sq(&self) -> f64 {
        self.support_sq
    }

    /// `W(r)` for a distance `r` (m); zero for `r >= 2h`.
    #[inline(always)]
    pub fn value(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q >= 2.0 {
            return 0.0;
        }
        let t = 1.0 - 0.5 * q;
        let t2 = t * t;
        self.alpha * t2 * t2 * (2.0 * q + 1.0)
    }

    /// `F(r) / C` of one distance per lane, `(1 - r / 2h)^3`, with the constant
    /// `C =` [`WendlandC2::grad_scale`]: zero at and beyond the support, without a branch (the
    /// pair loops call it on every listed pair, some just outside the support). Every pair term
    /// but the kernel sum is linear in `F`, so the loops apply `C` once to each sum, with the
    /// mass: one multiplication a pair fewer.
    #[inline(always)]
    pub fn grad_shape_or_zero(&self, r: Lanes) -> Lanes {
        let t = Lanes::splat(-0.5 * self.inv_h)
            .mul_add(r, Lanes::ONE)
            .fast_max(Lanes::ZERO);
        t * t * t
    }

    /// The constant `C = -5 alpha_D / h^2` of `F(r) = C (1 - r / 2h)^3` (`-35 / (4 pi h^4)` in
    /// 2D, `-105 / (16 pi h^5)` in 3D).
    pub fn grad_scale(&self) -> f64 {
        self.grad_factor
    }

    /// `W(r)` of one distance per lane, zero at and beyond the support, without a branch.
    #[inline(always)]
    pub fn value_or_zero(&self, r: Lanes) -> Lanes {
        let q = Lanes::splat(self.inv_h) * r;
        let t = (Lanes::ONE - Lanes::splat(0.5) * q).fast_max(Lanes::ZERO);
        let t2 = t * t;
        Lanes::splat(self.alpha) * t2 * t2 * (q + q + Lanes::ONE)
    }

    /// `F(r)` such that `grad_i W_ij = F(r) (r_i - r_j)`, i.e. `(dW/dq) / (h r)`
    /// with `dW/dq = alpha_D (-5 q) (1 - q/2)^3` (NOTES.md erratum 1).
    /// Needs `r < 2h`; finite (and negative) at `r = 0`.
    #[inline(always)]
    pub fn grad_factor(&self, r: f64) -> f64 {
        let t = 1.0 - 0.5 * r * self.inv_h;
        self.grad_factor * t * t * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integral of W over the plane by a polar midpoint quadrature must be 1.
    #[test]
    fn integrates_to_one() {
        for h in [0.01, 0.3, 2.0] {
            let k = WendlandC2::new(h);
            let n = 20_000;
            let dr = 2.0 * h / n as f64;
            let integral: f64 = (0..n)
                .map(|i| {
                    let r = (i as f64 + 0.5) * dr;
                    2.0 * PI * r * k.value(r) * dr
                })
                .sum();
            assert!((integral - 1.0).abs() < 1e-8, "h={h}: {integral}");
        }
    }

    /// The analytic gradient equals a central finite difference of the value.
    #[test]
    fn gradient_matches_finite_difference() {
        let k = WendlandC2::new(0.7);
        for i in 1..100 {
            let r = 1.4 * i as f64 / 100.0;
            let eps = 1e-6;
            let fd = (k.value(r + eps) - k.value(r - eps)) / (2.0 * eps);
            // dW/dr = F(r) * r
            let analytic = k.grad_factor(r) * r;
            assert!(
                (fd - analytic).abs() < 1e-6 * (1.0 + analytic.abs()),
                "r={r}: fd {fd} analytic {analytic}"
            );
        }
        assert_eq!(k.value(1.4), 0.0);
        assert_eq!(k.value(2.0), 0.0);
    }

    /// The lane gradient factor equals the scalar one inside the support, zero outside.
    #[test]
    fn lane_gradient_matches_scalar() {
        let k = WendlandC2::new(0.3);
        let mut r = [0.7; super::super::lanes::LANES];
        r[..4].copy_from_slice(&[0.0, 0.1, 0.59, 0.61]);
        let lanes = (Lanes::splat(k.grad_scale()) * k.grad_shape_or_zero(Lanes::new(r))).to_array();
        let values = k.value_or_zero(Lanes::new(r)).to_array();
        for (l, &ri) in r.iter().enumerate() {
            let expected = if ri < 0.6 { k.grad_factor(ri) } else { 0.0 };
            assert!(
                (lanes[l] - expected).abs() <= 1e-12 * expected.abs(),
                "{ri}"
            );
            let value = k.value(ri);
            assert!((values[l] - value).abs() <= 1e-12 * value, "{ri}");
        }
    }

    /// On an interior square lattice at the default h = sqrt(2) dp, the discrete kernel sum
    /// `sum_j V_j W_ij` is close to 1 and `sum_j V_j grad W_ij` vanishes by symmetry.
    #[test]
    fn lattice_sums() {
        let dp = 0.01;
        let k = WendlandC2::new(std::f64::consts::SQRT_2 * dp);
        let v = dp * dp;
        let (mut sum_w, mut gx, mut gy) = (0.0, 0.0, 0.0);
        for a in -5i32..=5 {
            for b in -5i32..=5 {
                // r_i - r_j for particle i at the origin (j = i included: W(0) counts).
                let (dx, dy) = (-(a as f64) * dp, -(b as f64) * dp);
                let r = (dx * dx + dy * dy).sqrt();
                sum_w += v * k.value(r);
                if r < k.support() {
                    let f = k.grad_factor(r);
                    gx += v * f * dx;
                    gy += v * f * dy;
                }
            }
        }
        assert!((sum_w - 1.0).abs() < 1e-2, "sum V W = {sum_w}");
        assert!(
            gx.abs() < 1e-10 && gy.abs() < 1e-10,
            "sum V grad W = ({gx}, {gy})"
        );
    }

    /// The SPH gradient of a linear field is exact on the interior lattice to 1%: the first
    /// moment `sum_j V (r_j - r_i) (grad_i W_ij)^T` is the identity (the continuum's
    /// `int (r' - r) grad W dr' = I`, which fixes the gradient's size), at the default h and at
    /// `coefh` 1.3; and the gradient points towards the neighbour (`F(r) < 0` inside the support).
    #[test]
    fn gradient_of_a_linear_field_is_exact_on_the_lattice() {
        let dp = 0.01;
        for coefh in [1.0, 1.3] {
            let k = WendlandC2::new(coefh * std::f64::consts::SQRT_2 * dp);
            let v = dp * dp;
            let mut m = [[0.0; 2]; 2];
            for a in -6i32..=6 {
                for b in -6i32..=6 {
                    let d = [a as f64 * dp, b as f64 * dp];
                    let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
                    if r == 0.0 || r >= k.support() {
                        continue;
                    }
                    let f = k.grad_factor(r);
                    assert!(f < 0.0, "F({r}) = {f}");
                    // r_i - r_j = -d for the neighbour at d.
                    let grad = [-f * d[0], -f * d[1]];
                    for (row, &da) in m.iter_mut().zip(&d) {
                        for (cell, &g) in row.iter_mut().zip(&grad) {
                            *cell += v * da * g;
                        }
                    }
                }
            }
            for (a, row) in m.iter().enumerate() {
                for (b, &cell) in row.iter().enumerate() {
                    let identity = if a == b { 1.0 } else { 0.0 };
                    assert!((cell - identity).abs() < 1e-2, "coefh {coefh}: M = {m:?}");
                }
            }
        }
    }

    /// In 3D: the integral over space (a radial midpoint quadrature of `4 pi r^2 W`) is 1, the
    /// gradient is the value's derivative, and on the cubic lattice, at `h = sqrt(3) dp` (and
    /// 1.3 times it), `sum_j V W_ij` is 1 and the gradient's first moment the identity to 1%,
    /// `sum_j V grad W_ij` zero.
    #[test]
    fn three_dimensions() {
        for h in [0.01, 0.3, 2.0] {
            let k = WendlandC2::<3>::in_dimensions(h);
            let n = 20_000;
            let dr = 2.0 * h / n as f64;
            let integral: f64 = (0..n)
                .map(|i| {
                    let r = (i as f64 + 0.5) * dr;
                    4.0 * PI * r * r * k.value(r) * dr
                })
                .sum();
            assert!((integral - 1.0).abs() < 1e-8, "h={h}: {integral}");
            for i in 1..100 {
                let r = 2.0 * h * i as f64 / 100.0;
                let eps = 1e-6 * h;
                let fd = (k.value(r + eps) - k.value(r - eps)) / (2.0 * eps);
                let analytic = k.grad_factor(r) * r;
                assert!(
                    (fd - analytic).abs() < 1e-6 * analytic.abs().max(k.value(0.0) / h),
                    "r={r}: fd {fd} analytic {analytic}"
                );
            }
        }
        let dp = 0.01;
        for coefh in [1.0, 1.3] {
            let k = WendlandC2::<3>::in_dimensions(coefh * 3f64.sqrt() * dp);
            let v = dp * dp * dp;
            let mut sum_w = v * k.value(0.0);
            let mut sum_grad = [0.0; 3];
            let mut m = [[0.0; 3]; 3];
            for (d, r) in super::super::lattice::neighbours::<3>(dp, k.support()) {
                sum_w += v * k.value(r);
                let f = k.grad_factor(r);
                assert!(f < 0.0, "F({r}) = {f}");
                // r_i - r_j = -d for the neighbour at d.
                let grad = d.map(|c| -f * c);
                for (row, &da) in m.iter_mut().zip(&d) {
                    for (cell, &g) in row.iter_mut().zip(&grad) {
                        *cell += v * da * g;
                    }
                }
                for (s, g) in sum_grad.iter_mut().zip(grad) {
                    *s += v * g;
                }
            }
            assert!(
                (sum_w - 1.0).abs() < 1e-2,
                "coefh {coefh}: sum V W = {sum_w}"
            );
            assert!(sum_grad.iter().all(|g| g.abs() < 1e-9), "{sum_grad:?}");
            for (a, row) in m.iter().enumerate() {
                for (b, &cell) in row.iter().enumerate() {
                    let identity = if a == b { 1.0 } else { 0.0 };
                    assert!((cell - identity).abs() < 1e-2, "coefh {coefh}: M = {m:?}");
                }
            }
        }
    }
}
