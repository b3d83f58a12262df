//! Struct-of-arrays particle store: every persistent per-particle field is one `Vec`.
//!
//! Fluid and wall (boundary) particles share the store; `fluid[i]` tells them apart. The
//! neighbour search reorders the store by cell, so `id[i]` keeps each particle's original index.

/// All persistent particle fields of one run (SI units).
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Original index of each particle (stable across re-sorting).
    pub id: Vec<u32>,
    /// `true` for fluid, `false` for a wall (dynamic boundary) particle.
    pub fluid: Vec<bool>,
    /// Position (m).
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Velocity (m/s).
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    /// Acceleration (m/s^2) from the last force evaluation.
    pub ax: Vec<f64>,
    pub ay: Vec<f64>,
    /// Density (kg/m^3).
    pub rho: Vec<f64>,
    /// Density rate `drho/dt` (kg/(m^3 s)), eq. 8, from the last force evaluation.
    pub drho: Vec<f64>,
    /// Velocity divergence (1/s), eq. 7, from the last force evaluation.
    pub div: Vec<f64>,
    /// Pressure (Pa) used by the last force evaluation.
    pub p: Vec<f64>,
    /// Integral of the density error `R_i` (kg s/m^3), eq. 20-21; zero for EOS without one.
    pub integral: Vec<f64>,
    /// Kernel completeness (Shepard sum) `sum_j V_j W_ij` including `j = i` (-): about 1 inside
    /// the fluid, less at a free surface or in a splash; from the last force evaluation, and only
    /// computed when the EOS asks for it (1 otherwise, and always 1 for walls).
    pub completeness: Vec<f64>,
}

/// The `f64` fields of a `&Particles` or `&mut Particles`, as an array of references of the
/// same kind (one list of the fields for both).
macro_rules! f64_fields_of {
    ($particles:expr) => {{
        let Particles {
            x,
            y,
            vx,
            vy,
            ax,
            ay,
            rho,
            drho,
            div,
            p,
            integral,
            completeness,
            ..
        } = $particles;
        [
            x,
            y,
            vx,
            vy,
            ax,
            ay,
            rho,
            drho,
            div,
            p,
            integral,
            completeness,
        ]
    }};
}

impl Particles {
    /// Number of particles, fluid and wall.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Heap memory the store holds (bytes): the capacity of every field.
    pub fn heap_bytes(&self) -> usize {
        self.f64_fields()
            .iter()
            .map(|v| heap_bytes(v))
            .sum::<usize>()
            + heap_bytes(&self.id)
            + heap_bytes(&self.fluid)
    }

    /// Drops the room that pushing one particle at a time left in every field (up to the next
    /// power of two).
    pub fn shrink_to_fit(&mut self) {
        self.id.shrink_to_fit();
        self.fluid.shrink_to_fit();
        for v in self.f64_fields_mut() {
            v.shrink_to_fit();
        }
    }

    fn f64_fields(&self) -> [&Vec<f64>; 12] {
        f64_fields_of!(self)
    }

    /// Every `f64` field, in the order of [`Particles::f64_fields`].
    fn f64_fields_mut(&mut self) -> [&mut Vec<f64>; 12] {
        f64_fields_of!(self)
    }

    /// Number of fluid particles.
    pub fn fluid_count(&self) -> usize {
        self.fluid.iter().filter(|&&f| f).count()
    }

    /// Appends one particle at rest with density `rho`.
    pub fn push(&mut self, x: f64, y: f64, rho: f64, fluid: bool) {
        self.id.push(self.x.len() as u32);
        self.fluid.push(fluid);
        self.x.push(x);
        self.y.push(y);
        for v in [
            &mut self.vx,
            &mut self.vy,
            &mut self.ax,
            &mut self.ay,
            &mut self.drho,
            &mut self.div,
            &mut self.p,
            &mut self.integral,
        ] {
            v.push(0.0);
        }
        self.rho.push(rho);
        self.completeness.push(1.0);
    }

    /// Keeps only the particles for which `keep(i)` holds, in their order.
    pub fn retain(&mut self, keep: impl Fn(usize) -> bool) {
        let kept: Vec<usize> = (0..self.len()).filter(|&i| keep(i)).collect();
        for v in self.f64_fields_mut() {
            *v = kept.iter().map(|&i| v[i]).collect();
        }
        self.id = kept.iter().map(|&i| self.id[i]).collect();
        self.fluid = kept.iter().map(|&i| self.fluid[i]).collect();
    }

    /// Reorders every field so that new index `k` holds old particle `order[k]`, the fields
    /// in two parallel groups, each through one of the two `f64s` buffers (any contents; they
    /// come back holding old fields' buffers, of the store's length); the ids through `u32s`
    /// (at least the store's length) and the flags through `bools`.
    pub fn permute(
        &mut self,
        order: &[u32],
        [f64s, f64s_b]: [&mut Vec<f64>; 2],
        u32s: &mut [u32],
        bools: &mut Vec<bool>,
    ) {
        debug_assert_eq!(order.len(), self.len());
        let (kinematics, rest) = (
            [
                &mut self.x,
                &mut self.y,
                &mut self.vx,
                &mut self.vy,
                &mut self.ax,
                &mut self.ay,
            ],
            [
                &mut self.rho,
                &mut self.drho,
                &mut self.div,
                &mut self.p,
                &mut self.integral,
                &mut self.completeness,
            ],
        );
        let (id, fluid) = (&mut self.id, &mut self.fluid);
        rayon::join(
            || {
                for field in kinematics {
                    permute_into(field, order, f64s);
                }
            },
            || {
                for field in rest {
                    permute_into(field, order, f64s_b);
                }
                let ids = &mut u32s[..id.len()];
                for (slot, &k) in ids.iter_mut().zip(order) {
                    *slot = id[k as usize];
                }
                id.copy_from_slice(ids);
                permute_into(fluid, order, bools);
            },
        );
    }
}

/// Heap memory a vector holds (bytes): its capacity, used or not.
pub fn heap_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

fn permute_into<T: Copy>(field: &mut Vec<T>, order: &[u32], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(order.iter().map(|&k| field[k as usize]));
    std::mem::swap(field, scratch);
}
