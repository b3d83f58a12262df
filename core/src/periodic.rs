//! Periodic axes of a domain and the minimum-image convention along them: plain geometry that
//! the neighbour search, the pair passes and the run's parameters read.

use super::lanes::Lanes;

/// A periodic axis: positions wrap into `[origin, origin + length)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicAxis {
    pub origin: f64,
    pub length: f64,
}

/// Which axes of the domain are periodic, in `D` dimensions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodicity<const D: usize = 2> {
    pub axes: [Option<PeriodicAxis>; D],
}

impl<const D: usize> Default for Periodicity<D> {
    /// Every axis closed.
    fn default() -> Self {
        Self { axes: [None; D] }
    }
}

impl<const D: usize> Periodicity<D> {
    /// The minimum image of each axis.
    pub fn min_images(&self) -> [MinImage; D] {
        self.axes.map(MinImage::new)
    }

    /// Whether any axis is periodic.
    pub fn any(&self) -> bool {
        self.axes.iter().any(Option::is_some)
    }
}

/// Minimum-image convention along one axis: `d - L round(d / L)` on a periodic axis (length
/// `L`), `d` unchanged on a closed one (`L = 0`).
#[derive(Debug, Clone, Copy)]
pub struct MinImage {
    length: f64,
    inv_length: f64,
}

impl MinImage {
    pub fn new(axis: Option<PeriodicAxis>) -> Self {
        match axis {
            Some(a) => Self {
                length: a.length,
                inv_length: 1.0 / a.length,
            },
            None => Self {
                length: 0.0,
                inv_length: 0.0,
            },
        }
    }

    /// The shortest periodic image of a coordinate difference; `d` itself on a closed axis.
    #[inline(always)]
    pub fn wrap(&self, d: f64) -> f64 {
        if self.length == 0.0 {
            return d;
        }
        d - self.length * (d * self.inv_length).round_ties_even()
    }

    /// Whether the axis is periodic (its differences need the minimum image).
    pub fn is_periodic(&self) -> bool {
        self.length != 0.0
    }

    /// [`MinImage::wrap`] of one difference per lane. A closed axis returns `d` as it is, not
    /// `d - 0 round(0 d)`: the pair loops are bound by floating-point throughput, and skipping
    /// the wrap's four operations per axis made the first 0.02 s of the default dam break 18%
    /// faster (measured; the branch is the same for every pair of a run, so always predicted).
    #[inline(always)]
    pub fn wrap_lanes(&self, d: Lanes) -> Lanes {
        if self.length == 0.0 {
            return d;
        }
        d - Lanes::splat(self.length) * (d * Lanes::splat(self.inv_length)).round_ties_even()
    }
}
