//! Measured data embedded in the binary, and the reader of its tables: the dam-break surge
//! fronts of Koshizuka & Oka (1996) and Martin & Moyce (1952), Froude-scaled to a column. The
//! experiments with instruments of their own keep their series beside their scores
//! (`lobovsky.rs`, `spheric2.rs`).

/// Koshizuka & Oka (1996) surge front, Froude-scaled to a 1 m column: (t in s, x in m).
const KOSHIZUKA_OKA: &str = include_str!("../../data/reference/koshizuka_oka_1996_front.csv");
/// Martin & Moyce (1952) surge front, dimensionless: (a in inches, T = t sqrt(2g/a), Z = x/a).
const MARTIN_MOYCE: &str = include_str!("../../data/reference/martin_moyce_1952_front.csv");

/// Numeric rows of an embedded reference table (comment lines start with `#`, one header).
pub(crate) fn reference_rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| l.split(',').filter_map(|v| v.trim().parse().ok()).collect())
        .collect()
}

/// The Koshizuka & Oka front for a column of width `a` (m): (t in s, x in m).
pub fn koshizuka_oka_front(a: f64) -> Vec<(f64, f64)> {
    reference_rows(KOSHIZUKA_OKA)
        .into_iter()
        .map(|r| (r[0] * a.sqrt(), r[1] * a))
        .collect()
}

/// The Martin & Moyce front for a column of width `a` (m) under gravity `g`: (t in s, x in m).
pub fn martin_moyce_front(a: f64, g: f64) -> Vec<(f64, f64)> {
    let time_scale = (2.0 * g / a).sqrt();
    reference_rows(MARTIN_MOYCE)
        .into_iter()
        .map(|r| (r[1] / time_scale, r[2] * a))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scores::series::front_error;
    use std::path::Path;

    #[test]
    fn references_load_and_scale() {
        let ko = koshizuka_oka_front(1.0);
        assert!(ko.len() >= 10);
        assert!((ko[0].0 - 0.092031603).abs() < 1e-12 && (ko[0].1 - 1.128).abs() < 1e-12);
        let mm = martin_moyce_front(1.0, 9.81);
        assert_eq!(mm.len(), 25);
        // T = t sqrt(2 g / a): the first point T = 0.849 is t = 0.1917 s for a = 1 m.
        assert!((mm[0].0 - 0.849 / (2.0f64 * 9.81).sqrt()).abs() < 1e-12);
        // Both experiments stay below Ritter's inviscid bound x <= a + 2 sqrt(g H) t.
        for (t, x) in ko.iter().chain(&mm) {
            assert!(*x <= 1.0 + 2.0 * (9.81f64 * 2.0).sqrt() * t, "({t}, {x})");
        }
    }

    #[test]
    fn front_error_of_the_experiment_itself_is_zero() {
        let ko = koshizuka_oka_front(1.0);
        assert_eq!(front_error(&ko, &ko, 1.0, 4.0), Some(0.0));
        // A front 0.1 a ahead everywhere scores 0.1.
        let ahead: Vec<_> = ko.iter().map(|(t, x)| (*t, x + 0.1)).collect();
        let e = front_error(&ahead, &ko, 1.0, 10.0).unwrap();
        assert!((e - 0.1).abs() < 1e-12);
    }

    /// The shipped copies of the reference data equal `shared/reference/` where it is present.
    #[test]
    fn embedded_references_equal_the_shared_ones() {
        let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference");
        for (name, embedded) in [
            ("koshizuka_oka_1996_front.csv", KOSHIZUKA_OKA),
            ("martin_moyce_1952_front.csv", MARTIN_MOYCE),
        ] {
            if let Ok(text) = std::fs::read_to_string(shared.join(name)) {
                assert_eq!(text, embedded, "{name} differs from shared/reference");
            }
        }
    }
}
