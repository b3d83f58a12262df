//! Struct-of-arrays particle store: every persistent per-particle field is one `Vec`, a vector
//! field one `Vec` per axis, in `D` dimensions (2 or 3; the last axis is vertical, gravity's).
//!
//! Fluid and wall (boundary) particles share the store; `fluid[i]` tells them apart. The
//! neighbour search reorders the store by cell, so `id[i]` keeps each particle's original index.

/// All persistent particle fields of one run (SI units), in `D` dimensions.
#[derive(Debug, Clone)]
pub struct Particles<const D: usize = 2> {
    /// Original index of each particle (stable across re-sorting).
    pub id: Vec<u32>,
    /// `true` for fluid, `false` for a wall (dynamic boundary) particle.
    pub fluid: Vec<bool>,
    /// Position (m), one array an axis (`pos[0]` is x; `pos[D - 1]` the height).
    pub pos: [Vec<f64>; D],
    /// Velocity (m/s).
    pub vel: [Vec<f64>; D],
    /// Acceleration (m/s^2) from the last force evaluation.
    pub acc: [Vec<f64>; D],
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
    /// the fluid, less at a free surface or in a splash; from the last force evaluation, and for
    /// fluid only computed when the EOS asks for it (1 otherwise). A wall's is 1 when wet (fluid
    /// inside its support), 0 when dry, at every evaluation with a density pass.
    pub completeness: Vec<f64>,
}

impl<const D: usize> Default for Particles<D> {
    fn default() -> Self {
        Self {
            id: Vec::new(),
            fluid: Vec::new(),
            pos: std::array::from_fn(|_| Vec::new()),
            vel: std::array::from_fn(|_| Vec::new()),
            acc: std::array::from_fn(|_| Vec::new()),
            rho: Vec::new(),
            drho: Vec::new(),
            div: Vec::new(),
            p: Vec::new(),
            integral: Vec::new(),
            completeness: Vec::new(),
        }
    }
}

impl<const D: usize> Particles<D> {
    /// Number of particles, fluid and wall.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Particle `i`'s position (m).
    #[inline]
    pub fn position(&self, i: usize) -> [f64; D] {
        std::array::from_fn(|d| self.pos[d][i])
    }

    /// Particle `i`'s velocity (m/s).
    #[inline]
    pub fn velocity(&self, i: usize) -> [f64; D] {
        std::array::from_fn(|d| self.vel[d][i])
    }

    /// Particle `i`'s height (m): its coordinate on the vertical (last) axis.
    #[inline]
    pub fn height(&self, i: usize) -> f64 {
        self.pos[D - 1][i]
    }

    /// Heap memory the store holds (bytes): the capacity of every field.
    pub fn heap_bytes(&self) -> usize {
        self.f64_fields().map(heap_bytes).sum::<usize>()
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

    /// Every `f64` field: the vector fields' axes, then the scalar fields.
    fn f64_fields(&self) -> impl Iterator<Item = &Vec<f64>> {
        let scalars = [
            &self.rho,
            &self.drho,
            &self.div,
            &self.p,
            &self.integral,
            &self.completeness,
        ];
        self.pos
            .iter()
            .chain(&self.vel)
            .chain(&self.acc)
            .chain(scalars)
    }

    /// Every `f64` field, in the order of [`Particles::f64_fields`].
    fn f64_fields_mut(&mut self) -> impl Iterator<Item = &mut Vec<f64>> {
        let scalars = [
            &mut self.rho,
            &mut self.drho,
            &mut self.div,
            &mut self.p,
            &mut self.integral,
            &mut self.completeness,
        ];
        self.pos
            .iter_mut()
            .chain(&mut self.vel)
            .chain(&mut self.acc)
            .chain(scalars)
    }

    /// Number of fluid particles.
    pub fn fluid_count(&self) -> usize {
        self.fluid.iter().filter(|&&f| f).count()
    }

    /// Appends one particle at rest at `position` with density `rho`.
    pub fn push(&mut self, position: [f64; D], rho: f64, fluid: bool) {
        self.id.push(self.id.len() as u32);
        self.fluid.push(fluid);
        for (axis, &c) in self.pos.iter_mut().zip(&position) {
            axis.push(c);
        }
        for v in self.vel.iter_mut().chain(&mut self.acc).chain([
            &mut self.drho,
            &mut self.div,
            &mut self.p,
            &mut self.integral,
        ]) {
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
    /// in two parallel groups (the vector fields, the scalar ones), each through one of the two
    /// `f64s` buffers (any contents; they come back holding old fields' buffers, of the store's
    /// length); the ids through `u32s` (at least the store's length) and the flags through
    /// `bools`.
    pub fn permute(
        &mut self,
        order: &[u32],
        [f64s, f64s_b]: [&mut Vec<f64>; 2],
        u32s: &mut [u32],
        bools: &mut Vec<bool>,
    ) {
        debug_assert_eq!(order.len(), self.len());
        let Self {
            id,
            fluid,
            pos,
            vel,
            acc,
            rho,
            drho,
            div,
            p,
            integral,
            completeness,
        } = self;
        let kinematics = pos.iter_mut().chain(vel.iter_mut()).chain(acc.iter_mut());
        let rest = [rho, drho, div, p, integral, completeness];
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

/// Each of the `D` axes of a vector field in chunks of `size`, gathered by chunk: entry `c`
/// holds chunk `c` of every axis (for the parallel stages, which zip one entry a chunk).
pub fn axis_chunks_mut<const D: usize>(
    field: &mut [Vec<f64>; D],
    size: usize,
) -> Vec<[&mut [f64]; D]> {
    let mut axes = field.each_mut().map(|axis| axis.chunks_mut(size));
    let chunks = field_chunk_count(axes.each_ref().map(|a| a.len()));
    (0..chunks)
        .map(|_| axes.each_mut().map(|a| a.next().unwrap_or_default()))
        .collect()
}

/// [`axis_chunks_mut`] for reading.
pub fn axis_chunks<const D: usize>(field: &[Vec<f64>; D], size: usize) -> Vec<[&[f64]; D]> {
    let mut axes = field.each_ref().map(|axis| axis.chunks(size));
    let chunks = field_chunk_count(axes.each_ref().map(|a| a.len()));
    (0..chunks)
        .map(|_| axes.each_mut().map(|a| a.next().unwrap_or_default()))
        .collect()
}

fn field_chunk_count<const D: usize>(counts: [usize; D]) -> usize {
    debug_assert!(counts.iter().all(|&c| c == counts[0]), "axes of one length");
    counts.first().copied().unwrap_or(0)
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
