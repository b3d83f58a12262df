//! Viscosity models, chosen by name (`viscosity.model`), one a file: `none` (`inviscid.rs`),
//! `artificial` (Monaghan 1992) and `laminar` (Morris et al. 1997, in the form of Lo & Shao 2002
//! used by DualSPHysics). The list [`with_viscosities`] makes [`Viscosity`] and its dispatch
//! (docs/extending.md).
//!
//! Each model gives the momentum term (pressure and viscous) of particle i due to j per unit
//! mass `m_j`; the pair loop is compiled once per model, so `none` costs nothing.

use super::lanes::Lanes;
use super::lattice::LatticeSpectrum;

/// What a viscosity model may be built from: the configuration's `viscosity.alpha` (-) and
/// `viscosity.nu` (m^2/s), and the run's speed of sound `c` (m/s) and smoothing length `h` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViscosityParameters {
    pub alpha: f64,
    pub nu: f64,
    pub c: f64,
    pub h: f64,
}

/// A viscosity model: one file of this folder, and its line in [`with_viscosities`].
///
/// Its pair term is the pair's momentum term: the acceleration of i due to j, divided by `m_j`,
/// pressure and viscosity together, for one neighbour per lane of the pair loop, as two
/// coefficients: `a = along_dr dr + along_dv dv`. The pressure term joins the viscosity here
/// because Monaghan's is along `dr` too, so the loop adds one product (fused) per component (it
/// is bound by floating-point throughput; measured 6% faster than the two terms apart).
pub trait PairViscosity: Copy + Send + Sync {
    /// The value of `viscosity.model` that selects it.
    const NAME: &'static str;
    /// What it is, in a line, with its file (`pidsph list`).
    const MEANING: &'static str;
    /// Whether `along_dv` can be nonzero (the loop skips it otherwise).
    const ALONG_DV: bool;

    /// The model of a run.
    fn new(parameters: &ViscosityParameters) -> Self;

    /// The largest damping rate (1/s) of a lattice mode under this model times `h^2` (m^2/s),
    /// from the lattice's spectrum: the time step's diffusive branch and the integrator's
    /// stability ([`crate::time_step`]).
    fn grid_damping(&self, spectrum: &LatticeSpectrum) -> f64;

    /// The kinematic viscosity (m^2/s) it acts as on the lowest mode in `dimensions`
    /// dimensions (the linear stability prediction, docs/stability.md).
    fn equivalent_nu(&self, dimensions: usize) -> f64;

    /// `[along_dr, along_dv]` from `dv = v_i - v_j`, `dr = r_i - r_j`, `r2 = |dr|^2`, `f` with
    /// `grad_i W_ij = C f dr` (the kernel constant `C` applied to the sums),
    /// `inv_den = 1 / ((rho_i + rho_j)(r^2 + eta^2))` with `eta^2 =` [`ETA2_PER_H2`]` h^2` (the
    /// denominator both models share with density diffusion: one division a pair for all
    /// three) and `p_terms = p_i / rho_i^2 + p_j / rho_j^2`: `along_dr = -p_terms f + (viscous)`
    /// (paper eq. 8).
    fn momentum<const D: usize>(
        &self,
        dv: [Lanes; D],
        dr: [Lanes; D],
        r2: Lanes,
        f: Lanes,
        inv_den: Lanes,
        p_terms: Lanes,
    ) -> [Lanes; 2];
}

/// The regularisation `eta^2 / h^2` of `1 / (r^2 + eta^2)` in both viscosity models and in
/// density diffusion (0.01, as DualSPHysics).
pub const ETA2_PER_H2: f64 = 0.01;

/// What is done with a run's model, whichever it is: [`Viscosity::visit`] calls `with` on the
/// model's own type, so the pair loop is compiled for it.
pub trait WithViscosity {
    type Output;
    fn with<V: PairViscosity>(self, model: V) -> Self::Output;
}

/// The one list of viscosity models: `Variant: module::Type`, in the order `pidsph list` shows
/// them (the module is the model's file, its type public here). Adding a model is writing its
/// file and its line here.
macro_rules! with_viscosities {
    ($then:ident) => {
        $then! {
            None: inviscid::Inviscid,
            Artificial: artificial::Artificial,
            Laminar: laminar::Laminar,
        }
    };
}

macro_rules! viscosity_enum {
    ($($variant:ident: $module:ident::$model:ident,)*) => {
        $(mod $module;
        pub use $module::$model;)*

        /// The viscosity model of a run: one of [`with_viscosities`]' models.
        #[derive(Debug, Clone, Copy)]
        pub enum Viscosity {
            $($variant($model),)*
        }

        impl Viscosity {
            /// The names `viscosity.model` gives the models, in the list's order.
            pub const NAMES: &'static [&'static str] = &[$(<$model as PairViscosity>::NAME,)*];

            /// The model named `name` of a run with these parameters.
            pub fn named(name: &str, parameters: &ViscosityParameters) -> Option<Self> {
                $(if name == <$model as PairViscosity>::NAME {
                    return Some(Viscosity::$variant(<$model as PairViscosity>::new(parameters)));
                })*
                Option::None
            }

            /// The meaning of the model named `name`.
            pub fn meaning_of(name: &str) -> Option<&'static str> {
                $(if name == <$model as PairViscosity>::NAME {
                    return Some(<$model as PairViscosity>::MEANING);
                })*
                Option::None
            }

            /// Its name.
            pub fn name(&self) -> &'static str {
                match self {
                    $(Viscosity::$variant(_) => <$model as PairViscosity>::NAME,)*
                }
            }

            /// [`PairViscosity::grid_damping`].
            pub fn grid_damping(&self, spectrum: &LatticeSpectrum) -> f64 {
                match self {
                    $(Viscosity::$variant(m) => m.grid_damping(spectrum),)*
                }
            }

            /// [`PairViscosity::equivalent_nu`].
            pub fn equivalent_nu(&self, dimensions: usize) -> f64 {
                match self {
                    $(Viscosity::$variant(m) => m.equivalent_nu(dimensions),)*
                }
            }

            /// `w` done with the model's own type.
            pub fn visit<W: WithViscosity>(&self, w: W) -> W::Output {
                match *self {
                    $(Viscosity::$variant(m) => w.with(m),)*
                }
            }
        }
    };
}
with_viscosities!(viscosity_enum);

#[cfg(test)]
mod tests {
    use super::*;

    /// Every listed model is found by its name, names are unique, and the first is inviscid.
    #[test]
    fn the_list_is_consistent() {
        let parameters = ViscosityParameters {
            alpha: 0.02,
            nu: 1e-6,
            c: 30.0,
            h: 0.01,
        };
        let spectrum = LatticeSpectrum {
            grad_div: 1.25,
            artificial: 1.0,
            laminar: 1.0,
        };
        for &name in Viscosity::NAMES {
            let model = Viscosity::named(name, &parameters).expect("listed");
            assert_eq!(model.name(), name);
            assert_eq!(Viscosity::NAMES.iter().filter(|&&n| n == name).count(), 1);
            assert!(Viscosity::meaning_of(name).is_some());
            assert!(model.grid_damping(&spectrum) >= 0.0);
        }
        let first = Viscosity::named(Viscosity::NAMES[0], &parameters).expect("listed");
        assert_eq!(first.grid_damping(&spectrum), 0.0);
        assert!(Viscosity::named("sps", &parameters).is_none());
    }
}
