//! The SIMD width of the pair loops, in one place: `Lanes` holds `LANES` f64 values, one per
//! neighbour processed together. `wide` maps it to AVX or SSE2 registers, whichever the
//! build target has (`.cargo/config.toml` builds for the host CPU). Beside it, the grain of the
//! threads: [`MIN_LEN`].

/// Smallest parallel work item of the per-particle (not pair) loops: below it, threads cost more
/// than they save.
pub(crate) const MIN_LEN: usize = 4096;

/// One value per lane.
pub type Lanes = wide::f64x4;

/// Number of lanes.
pub const LANES: usize = 4;

/// Sum of the lanes in a fixed pairwise order, so results never depend on the SIMD path.
#[inline(always)]
pub fn lane_sum(v: Lanes) -> f64 {
    let s = v.to_array();
    (s[0] + s[1]) + (s[2] + s[3])
}

const _: () = assert!(LANES == 4, "transpose4 is written for four lanes");

/// Loads four rows of four values and returns the four columns: column `c` holds `rows[l][c]`
/// in lane `l`. With AVX this is four vector loads and eight shuffles, instead of sixteen
/// scalar loads.
#[inline(always)]
pub fn transpose4(rows: [&[f64; 4]; 4]) -> [Lanes; 4] {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    {
        use std::arch::x86_64::*;
        // SAFETY: each row is a valid `[f64; 4]` (unaligned loads), and the build enables AVX
        // (the cfg above); `__m256d` and `Lanes` (`wide::f64x4`) are both four f64 in order.
        unsafe {
            let r0 = _mm256_loadu_pd(rows[0].as_ptr());
            let r1 = _mm256_loadu_pd(rows[1].as_ptr());
            let r2 = _mm256_loadu_pd(rows[2].as_ptr());
            let r3 = _mm256_loadu_pd(rows[3].as_ptr());
            let t0 = _mm256_unpacklo_pd(r0, r1); // a0 b0 a2 b2
            let t1 = _mm256_unpackhi_pd(r0, r1); // a1 b1 a3 b3
            let t2 = _mm256_unpacklo_pd(r2, r3); // c0 d0 c2 d2
            let t3 = _mm256_unpackhi_pd(r2, r3); // c1 d1 c3 d3
            let columns = [
                _mm256_permute2f128_pd::<0x20>(t0, t2),
                _mm256_permute2f128_pd::<0x20>(t1, t3),
                _mm256_permute2f128_pd::<0x31>(t0, t2),
                _mm256_permute2f128_pd::<0x31>(t1, t3),
            ];
            std::mem::transmute::<[__m256d; 4], [Lanes; 4]>(columns)
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    {
        std::array::from_fn(|c| Lanes::new(std::array::from_fn(|l| rows[l][c])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transpose4_gives_columns() {
        let rows: [[f64; 4]; 4] =
            std::array::from_fn(|r| std::array::from_fn(|c| (10 * r + c) as f64));
        let columns = transpose4([&rows[0], &rows[1], &rows[2], &rows[3]]);
        for (c, column) in columns.iter().enumerate() {
            for (l, &v) in column.to_array().iter().enumerate() {
                assert_eq!(v, rows[l][c]);
            }
        }
        assert_eq!(lane_sum(Lanes::new([1.0, 2.0, 3.0, 4.0])), 10.0);
    }
}
