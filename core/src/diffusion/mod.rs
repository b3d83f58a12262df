//! Density diffusion in the continuity equation (`density_diffusion.model`), for fluid-fluid
//! pairs only (Fourtakas et al. 2019 leave the boundary out; walls get none):
//!
//! `drho_i/dt = -rho_i div_i + delta h c sum_j psi_ij . grad_i W_ij V_j`,
//!
//! one model a file (`none.rs`, `molteni.rs`, `fourtakas.rs`), each a [`DiffusionModel`]: its
//! name, its `psi_ij` as a pair term of the pair loop (a type parameter of the loop, so the
//! default, none, pays nothing for the others) and the hydrostatic gradient it discounts. The
//! list [`with_diffusions`] makes [`DensityDiffusion`] and its dispatch (docs/extending.md).

use super::lanes::Lanes;

/// A density diffusion model: one file of this folder, and its line in [`with_diffusions`].
pub trait DiffusionModel: Copy + Send + Sync {
    /// The value of `density_diffusion.model` that selects it.
    const NAME: &'static str;
    /// What it is, in a line, with its file (`pidsph list`).
    const MEANING: &'static str;
    /// Whether it adds to the density rate: the pair loop leaves the term out otherwise.
    const ACTIVE: bool;

    /// The model at `delta h c` (m^2/s) in a fluid of `rho0 / c^2` (kg s^2/m^5).
    fn new(delta_h_c: f64, rho0_over_c2: f64) -> Self;

    /// `delta h c` (m^2/s); 0 without diffusion.
    fn delta_h_c(&self) -> f64;

    /// The hydrostatic density gradient `rho0 g / c^2` (kg/m^4) it discounts for gravity `g_y`
    /// (m/s^2, its vertical component); 0 for a model that discounts none.
    fn hydrostatic_gradient(&self, _g_y: f64) -> f64 {
        0.0
    }

    /// One pair's `psi_ij . grad_i W_ij V_j / (delta h c)` per lane, with the evaluation's
    /// `hydrostatic_gradient` (usually [`pair_term`] with its gradient).
    fn pair(hydrostatic_gradient: f64, pair: &Pair) -> Lanes;
}

/// What is done with a run's model, whichever it is: [`DensityDiffusion::visit`] calls
/// `with` on the model's own type, so the pair loop is compiled for it.
pub trait WithDiffusion {
    type Output;
    fn with<Df: DiffusionModel>(self, model: Df) -> Self::Output;
}

/// The one list of density diffusion models: `Variant: module::Type`, in the order `pidsph
/// list` shows them (the module is the model's file, its type public here). Adding a model is
/// writing its file and its line here.
macro_rules! with_diffusions {
    ($then:ident) => {
        $then! {
            None: none::NoDiffusion,
            Molteni: molteni::Molteni,
            Fourtakas: fourtakas::Fourtakas,
        }
    };
}

macro_rules! diffusion_enum {
    ($($variant:ident: $module:ident::$model:ident,)*) => {
        $(mod $module;
        pub use $module::$model;)*

        /// The density diffusion of a run: one of [`with_diffusions`]' models.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum DensityDiffusion {
            $($variant($model),)*
        }

        impl DensityDiffusion {
            /// The names `density_diffusion.model` gives the models, in the list's order.
            pub const NAMES: &'static [&'static str] = &[$(<$model as DiffusionModel>::NAME,)*];

            /// The model named `name` at `delta h c` (m^2/s) in a fluid of `rho0 / c^2`.
            pub fn named(name: &str, delta_h_c: f64, rho0_over_c2: f64) -> Option<Self> {
                $(if name == <$model as DiffusionModel>::NAME {
                    return Some(DensityDiffusion::$variant($model::new(delta_h_c, rho0_over_c2)));
                })*
                Option::None
            }

            /// The meaning of the model named `name`.
            pub fn meaning_of(name: &str) -> Option<&'static str> {
                $(if name == <$model as DiffusionModel>::NAME {
                    return Some(<$model as DiffusionModel>::MEANING);
                })*
                Option::None
            }

            /// Its name.
            pub fn name(&self) -> &'static str {
                match self {
                    $(DensityDiffusion::$variant(_) => <$model as DiffusionModel>::NAME,)*
                }
            }

            /// Whether it adds to the density rate.
            pub fn is_active(&self) -> bool {
                match self {
                    $(DensityDiffusion::$variant(_) => <$model as DiffusionModel>::ACTIVE,)*
                }
            }

            /// `delta h c` (m^2/s); 0 without diffusion.
            pub fn delta_h_c(&self) -> f64 {
                match self {
                    $(DensityDiffusion::$variant(m) => m.delta_h_c(),)*
                }
            }

            /// The hydrostatic density gradient (kg/m^4) it discounts for gravity `g_y`.
            pub fn hydrostatic_gradient(&self, g_y: f64) -> f64 {
                match self {
                    $(DensityDiffusion::$variant(m) => m.hydrostatic_gradient(g_y),)*
                }
            }

            /// `w` done with the model's own type.
            pub fn visit<W: WithDiffusion>(&self, w: W) -> W::Output {
                match *self {
                    $(DensityDiffusion::$variant(m) => w.with(m),)*
                }
            }
        }
    };
}
with_diffusions!(diffusion_enum);

/// What a pair of the loop gives the diffusion term, per lane: the densities `rho_i` and
/// `rho_j`, `1 / rho_j`, the height difference `dy = y_i - y_j` (of a ghost's source),
/// `regularised = r^2 / (r^2 + eta^2)` (from the denominator the loop shares with the
/// viscosity), `f` with `grad_i W_ij = C f r_ij`, and `fluid_j` (1 for a fluid neighbour, else 0).
#[derive(Clone, Copy)]
pub struct Pair {
    pub rho_i: Lanes,
    pub rho_j: Lanes,
    pub inv_rho_j: Lanes,
    pub dy: Lanes,
    pub regularised: Lanes,
    pub f: Lanes,
    pub fluid_j: Lanes,
}

/// One pair's `psi_ij . grad_i W_ij V_j / (delta h c)`, per lane, for a neighbour that is fluid:
/// `-2 (rho_j - rho_i - [rho^H_j - rho^H_i]) F r^2 / (r^2 + eta^2) / rho_j` (the mass `m` of
/// `V_j = m / rho_j` and the kernel constant `C` are applied to the sum), with
/// `rho^H_j - rho^H_i = gradient (y_i - y_j)` (`gradient` 0 for Molteni's).
#[inline(always)]
pub fn pair_term(p: &Pair, gradient: Lanes) -> Lanes {
    let difference = p.rho_j - p.rho_i - gradient * p.dy;
    Lanes::splat(-2.0) * difference * p.f * p.regularised * p.inv_rho_j * p.fluid_j
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every listed model is found by its name, names are unique, and the first is the one
    /// that adds nothing.
    #[test]
    fn the_list_is_consistent() {
        for &name in DensityDiffusion::NAMES {
            let model = DensityDiffusion::named(name, 0.5, 1e-4).expect("listed");
            assert_eq!(model.name(), name);
            assert_eq!(
                DensityDiffusion::NAMES
                    .iter()
                    .filter(|&&n| n == name)
                    .count(),
                1
            );
            assert!(DensityDiffusion::meaning_of(name).is_some());
            let expected = if model.is_active() { 0.5 } else { 0.0 };
            assert_eq!(model.delta_h_c(), expected, "{name}");
        }
        assert!(
            !DensityDiffusion::named(DensityDiffusion::NAMES[0], 0.5, 1e-4)
                .expect("listed")
                .is_active()
        );
        assert_eq!(DensityDiffusion::named("shepard", 0.5, 1e-4), Option::None);
    }
}
