//! The pair passes of the incompressible solvers, in the lane form of
//! [`lanes`](super::super::lanes): a particle's neighbours eight at a time,
//! branch-free terms, lanes added in a fixed order (the same bits for any
//! number of threads). Each pass writes per fluid particle.
//!
//! With `V_j = m_j/ρ₀` and the normalised density `ρ̂ = ρ/ρ₀`:
//! - [`first`]: `ρ̂_i = Σ_j V_j W_ij` (with `i` itself), the diagonal `S_i` of
//!   the pressure operator, the velocity divergence `Σ_j V_j v_ij·∇W_ij`, and
//!   the viscous acceleration;
//! - [`pressure`]: `u_i = base_i + dt a_i`, `a_i = −Σ_j V_j (k_i + k_j) ∇W_ij`,
//!   a wall mirroring the fluid particle's `k_i`, continued hydrostatically
//!   to the wall particle (see the pass);
//! - [`divergence`]: `Σ_j V_j (u_i − u_j)·∇W_ij`, walls at rest;
//! - [`density_at`]: `ρ̂_i` at other positions over the same lists (PCISPH);
//! - [`pressure_from_table`] and [`divergence_from_table`]: the pressure and
//!   divergence passes on the [`PairTable`] that [`first`] fills, the
//!   iterations' fast path: the pairs' geometry is found once per step, and
//!   an iteration streams `V_j ∇W_ij` instead of finding distances and
//!   kernel gradients again (the tests check them against the passes above).
//!
//! `k = ρ₀ p/ρ²` is the pressure as the force uses it (m²/s²): the
//! Monaghan (1992) pressure force is `−Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²)∇W_ij
//! = −Σ_j V_j (k_i + k_j)∇W_ij`.

use super::super::lanes::{LANES, LaneViscosity, gather, gather_vector, geometry, reduce};
use crate::domain::Domain;
use crate::kernels::{Kernel, ScaledKernel};
use crate::math::Vector;

/// The constants of the passes.
pub(crate) struct PassModel<K: Kernel, const D: usize> {
    /// The lattice-normalised kernel at the support radius.
    pub kernel: ScaledKernel<K, D>,
    /// The box.
    pub domain: Domain<D>,
    /// Smoothing length `h` (m).
    pub h: f64,
    /// The viscosity.
    pub viscosity: LaneViscosity,
    /// Sound speed of the artificial viscosity (m/s).
    pub sound_speed: f64,
    /// `ρ₀` (kg/m³).
    pub rest_density: f64,
    /// Morris's `η²` (m²).
    pub morris_regulariser: f64,
    /// No-slip walls.
    pub no_slip: bool,
    /// The closest a fluid particle is taken to be to a wall face (m).
    pub closest_wall: f64,
    /// Body acceleration (m/s²), for the walls' hydrostatic pressure (zero in
    /// the divergence solve, whose field is no physical pressure).
    pub gravity: Vector<D>,
}

/// Per-particle inputs.
pub(crate) struct PassInputs<'a, const D: usize> {
    /// Positions.
    pub position: &'a [Vector<D>],
    /// Velocities (the wall's own for walls, zero for still ones).
    pub velocity: &'a [Vector<D>],
    /// `V = m/ρ₀`.
    pub volume: &'a [f64],
    /// 1 for fluid, 0 for walls.
    pub fluid: &'a [f64],
    /// Walls' face normals (zero for fluid).
    pub wall_normal: &'a [Vector<D>],
    /// Walls' depths below their face (zero for fluid).
    pub wall_depth: &'a [f64],
}

/// What [`first`] finds for one fluid particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct First<const D: usize> {
    /// `ρ̂_i`.
    pub density_ratio: f64,
    /// `S_i`, with `∂ρ̂_i^new/∂k_i = −dt² S_i`.
    pub diagonal: f64,
    /// `Σ_j V_j v_ij·∇W_ij` (1/s).
    pub divergence: f64,
    /// The viscous acceleration (m/s²).
    pub viscous: Vector<D>,
}

/// Densities, the diagonal, the divergence and viscosity of fluid particle `i`.
#[inline(always)]
pub(crate) fn first<K: Kernel, const D: usize>(
    m: &PassModel<K, D>,
    i: usize,
    neighbours: &[u32],
    x: &PassInputs<D>,
    mut row: PairRowMut<D>,
) -> First<D> {
    let (x_i, v_i, v_own) = (x.position[i], x.velocity[i], x.volume[i]);
    let (mut rho, mut q, mut div) = ([0.0f64; LANES], [0.0f64; LANES], [0.0f64; LANES]);
    // Σ V∇W over fluid and over walls, per lane.
    let (mut grad_fluid, mut grad_wall) = ([[0.0f64; LANES]; D], [[0.0f64; LANES]; D]);
    let mut acc = [[0.0f64; LANES]; D];
    let (mut d, mut r2, mut g) = ([[0.0; LANES]; D], [0.0; LANES], [0.0; LANES]);
    let (mut vol, mut fluid) = ([0.0; LANES], [0.0; LANES]);
    let mut v = [[0.0; LANES]; D];
    for (number, group) in neighbours.chunks(LANES).enumerate() {
        geometry(&m.kernel, &m.domain, x_i, group, x.position, &mut d, &mut r2, &mut g);
        gather(x.volume, group, &mut vol);
        gather(x.fluid, group, &mut fluid);
        gather_vector(x.velocity, group, &mut v);
        row.store(number * LANES, group.len(), &vol, &d, &g, m.gravity);
        for l in 0..LANES {
            rho[l] += vol[l] * m.kernel.w(r2[l].sqrt());
        }
        // ∇_i W_ij = r_ij g; v_ij·∇W = (v_i − v_j)·r_ij g.
        let mut vr = [0.0; LANES];
        for k in 0..D {
            for l in 0..LANES {
                vr[l] += (v_i[k] - v[k][l]) * d[k][l];
            }
        }
        for l in 0..LANES {
            div[l] += vol[l] * vr[l] * g[l];
            // V_j |∇W|² over fluid neighbours.
            q[l] += fluid[l] * vol[l] * r2[l] * g[l] * g[l];
        }
        for k in 0..D {
            for l in 0..LANES {
                let grad = vol[l] * d[k][l] * g[l];
                grad_fluid[k][l] += fluid[l] * grad;
                grad_wall[k][l] += (1.0 - fluid[l]) * grad;
            }
        }
        viscous_group(m, v_i, group, x, &d, &r2, &g, &vol, &fluid, &v, &mut acc);
    }
    let grad_f = Vector::<D>::from_fn(|k| reduce(&grad_fluid[k]));
    let grad_w = Vector::<D>::from_fn(|k| reduce(&grad_wall[k]));
    // −∂ρ̂_i/∂k_i / dt²: the wall terms count twice in the force (mirrored k_i).
    let mut diagonal = (grad_f + grad_w * 2.0).dot(grad_f + grad_w) + v_own * reduce(&q);
    if diagonal <= 0.0 {
        diagonal = v_own * reduce(&q);
    }
    First {
        density_ratio: v_own * m.kernel.w(0.0) + reduce(&rho),
        diagonal,
        divergence: reduce(&div),
        viscous: Vector::from_fn(|k| reduce(&acc[k])),
    }
}

/// The viscous acceleration of fluid particle `i` from one group of
/// neighbours (their geometry, volumes, fluid flags and velocities
/// gathered), added to `acc` lane by lane: Morris et al. (1997) or the
/// artificial viscosity with `ρ_i = ρ_j = ρ₀`, the wall's velocity
/// continued through its face for no-slip walls.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn viscous_group<K: Kernel, const D: usize>(
    m: &PassModel<K, D>,
    v_i: Vector<D>,
    group: &[u32],
    x: &PassInputs<D>,
    d: &[[f64; LANES]; D],
    r2: &[f64; LANES],
    g: &[f64; LANES],
    vol: &[f64; LANES],
    fluid: &[f64; LANES],
    v: &[[f64; LANES]; D],
    acc: &mut [[f64; LANES]; D],
) {
    let h = m.h;
    let eta2 = 0.01 * h * h;
    let inv_rho2 = 1.0 / (m.rest_density * m.rest_density);
    let (mut normal, mut depth) = ([[0.0; LANES]; D], [0.0; LANES]);
    // Viscosity, with ρ_i = ρ_j = ρ₀ (m_j/(ρ_i ρ_j) = V_j/ρ₀).
    let weight: [f64; LANES] = std::array::from_fn(|l| if m.no_slip { 1.0 } else { fluid[l] });
    let mut beta = [1.0; LANES];
    if m.no_slip {
        gather_vector(x.wall_normal, group, &mut normal);
        gather(x.wall_depth, group, &mut depth);
        for l in 0..LANES {
            let mut along = 0.0;
            for k in 0..D {
                along += d[k][l] * normal[k][l];
            }
            beta[l] = 1.0 + depth[l] / (along - depth[l]).max(m.closest_wall);
        }
    }
    let mut vr_visc = [0.0; LANES];
    for k in 0..D {
        for l in 0..LANES {
            vr_visc[l] += beta[l] * (v_i[k] - v[k][l]) * d[k][l];
        }
    }
    let (mut radial, mut along) = ([0.0; LANES], [0.0; LANES]);
    match m.viscosity {
        LaneViscosity::None => {}
        LaneViscosity::Artificial(alpha, beta2) => {
            for l in 0..LANES {
                let mu = h * vr_visc[l] / (r2[l] + eta2);
                let pi = (-alpha * m.sound_speed * mu + beta2 * mu * mu) / m.rest_density;
                let approaching = if vr_visc[l] < 0.0 { weight[l] } else { 0.0 };
                radial[l] = -vol[l] * m.rest_density * pi * g[l] * approaching;
            }
        }
        LaneViscosity::Morris(mu) => {
            let eta = m.morris_regulariser;
            for l in 0..LANES {
                let factor = if eta == 0.0 { 1.0 } else { r2[l] / (r2[l] + eta) };
                along[l] = vol[l] * m.rest_density * 2.0 * mu * g[l] * factor * inv_rho2 * weight[l];
            }
        }
    }
    for k in 0..D {
        for l in 0..LANES {
            acc[k][l] += d[k][l] * radial[l] + beta[l] * (v_i[k] - v[k][l]) * along[l];
        }
    }
}

/// The viscous acceleration of fluid particle `i` from `neighbours` (what
/// [`first`] finds over all of them): the fluid's viscous force on a body
/// from the body's particles.
#[inline(always)]
pub(crate) fn viscous<K: Kernel, const D: usize>(
    m: &PassModel<K, D>,
    i: usize,
    neighbours: &[u32],
    x: &PassInputs<D>,
) -> Vector<D> {
    let (x_i, v_i) = (x.position[i], x.velocity[i]);
    let mut acc = [[0.0f64; LANES]; D];
    let (mut d, mut r2, mut g) = ([[0.0; LANES]; D], [0.0; LANES], [0.0; LANES]);
    let (mut vol, mut fluid, mut v) = ([0.0; LANES], [0.0; LANES], [[0.0; LANES]; D]);
    for group in neighbours.chunks(LANES) {
        geometry(&m.kernel, &m.domain, x_i, group, x.position, &mut d, &mut r2, &mut g);
        gather(x.volume, group, &mut vol);
        gather(x.fluid, group, &mut fluid);
        gather_vector(x.velocity, group, &mut v);
        viscous_group(m, v_i, group, x, &d, &r2, &g, &vol, &fluid, &v, &mut acc);
    }
    Vector::from_fn(|k| reduce(&acc[k]))
}

/// `base_i + dt a_i` with the pressure acceleration of the field `k`: the
/// reference for [`pressure_from_table`], and the fluid's pressure force on
/// a body from the body's particles.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn pressure<K: Kernel, const D: usize>(
    m: &PassModel<K, D>,
    i: usize,
    neighbours: &[u32],
    x: &PassInputs<D>,
    k: &[f64],
    base: Vector<D>,
    dt: f64,
) -> Vector<D> {
    let x_i = x.position[i];
    let k_i = k[i];
    let mut acc = [[0.0f64; LANES]; D];
    let (mut d, mut r2, mut g) = ([[0.0; LANES]; D], [0.0; LANES], [0.0; LANES]);
    let (mut vol, mut fluid, mut k_j) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for group in neighbours.chunks(LANES) {
        geometry(&m.kernel, &m.domain, x_i, group, x.position, &mut d, &mut r2, &mut g);
        gather(x.volume, group, &mut vol);
        gather(x.fluid, group, &mut fluid);
        gather(k, group, &mut k_j);
        // A wall mirrors k_i (Akinci et al. 2012), continued hydrostatically to the
        // wall particle, k_b = k_i + g·(x_b − x_i) (Adami et al. 2012's extrapolation
        // from one neighbour), and never pulls: k_b ≥ 0.
        let mut rise = [0.0; LANES];
        for (c, dc) in d.iter().enumerate() {
            for l in 0..LANES {
                rise[l] -= m.gravity[c] * dc[l];
            }
        }
        let mut radial = [0.0; LANES];
        for l in 0..LANES {
            let other = fluid[l] * k_j[l] + (1.0 - fluid[l]) * (k_i + rise[l]).max(0.0);
            radial[l] = -vol[l] * (k_i + other) * g[l];
        }
        for c in 0..D {
            for l in 0..LANES {
                acc[c][l] += d[c][l] * radial[l];
            }
        }
    }
    Vector::from_fn(|c| base[c] + dt * reduce(&acc[c]))
}

/// `Σ_j V_j (u_i − u_j)·∇W_ij` with `u` zero for walls: the reference for
/// [`divergence_from_table`].
#[cfg(test)]
#[inline(always)]
pub(crate) fn divergence<K: Kernel, const D: usize>(
    m: &PassModel<K, D>,
    i: usize,
    neighbours: &[u32],
    x: &PassInputs<D>,
    u: &[Vector<D>],
) -> f64 {
    let (x_i, u_i) = (x.position[i], u[i]);
    let mut div = [0.0f64; LANES];
    let (mut d, mut r2, mut g) = ([[0.0; LANES]; D], [0.0; LANES], [0.0; LANES]);
    let mut vol = [0.0; LANES];
    let mut u_j = [[0.0; LANES]; D];
    for group in neighbours.chunks(LANES) {
        geometry(&m.kernel, &m.domain, x_i, group, x.position, &mut d, &mut r2, &mut g);
        gather(x.volume, group, &mut vol);
        gather_vector(u, group, &mut u_j);
        let mut ur = [0.0; LANES];
        for c in 0..D {
            for l in 0..LANES {
                ur[l] += (u_i[c] - u_j[c][l]) * d[c][l];
            }
        }
        for l in 0..LANES {
            div[l] += vol[l] * ur[l] * g[l];
        }
    }
    reduce(&div)
}

/// `ρ̂_i = Σ_j V_j W(|y_i − y_j|)` at the positions `y`, over the lists of `x`.
#[inline(always)]
pub(crate) fn density_at<K: Kernel, const D: usize>(
    m: &PassModel<K, D>,
    i: usize,
    neighbours: &[u32],
    x: &PassInputs<D>,
    y: &[Vector<D>],
) -> f64 {
    let mut rho = [0.0f64; LANES];
    let (mut d, mut r2, mut g) = ([[0.0; LANES]; D], [0.0; LANES], [0.0; LANES]);
    let mut vol = [0.0; LANES];
    for group in neighbours.chunks(LANES) {
        geometry(&m.kernel, &m.domain, y[i], group, y, &mut d, &mut r2, &mut g);
        gather(x.volume, group, &mut vol);
        for l in 0..LANES {
            rho[l] += vol[l] * m.kernel.w(r2[l].sqrt());
        }
    }
    x.volume[i] * m.kernel.w(0.0) + reduce(&rho)
}

/// `V_j ∇_i W_ij` and `g·(x_j − x_i)` of every pair in the fluid's lists, in
/// single precision (their relative rounding, 6e-8, is far below any solve
/// tolerance), stored component by component, row after row in particle
/// order. [`first`] fills it once per step.
#[derive(Clone, Debug)]
pub(crate) struct PairTable<const D: usize> {
    /// `offsets[i]..offsets[i + 1]`: particle `i`'s pairs.
    offsets: Vec<usize>,
    /// `V_j ∂W_ij/∂x_i` per component (1/m).
    gradient: [Vec<f32>; D],
    /// `g·(x_j − x_i)` (m²/s²): the hydrostatic rise to a wall neighbour.
    rise: Vec<f32>,
}

impl<const D: usize> Default for PairTable<D> {
    fn default() -> Self {
        Self { offsets: Vec::new(), gradient: std::array::from_fn(|_| Vec::new()), rise: Vec::new() }
    }
}

/// Particles per block of [`PairTable::rows_mut`].
pub(crate) const TABLE_BLOCK: usize = 256;

/// One particle's row of a [`PairTable`].
#[derive(Clone, Copy)]
pub(crate) struct PairRow<'a, const D: usize> {
    gradient: [&'a [f32]; D],
    rise: &'a [f32],
}

/// One particle's row of a [`PairTable`], to fill.
pub(crate) struct PairRowMut<'a, const D: usize> {
    gradient: [&'a mut [f32]; D],
    rise: &'a mut [f32],
}

impl<const D: usize> PairRowMut<'_, D> {
    /// Stores the `count` pairs of a group from index `at`.
    #[inline(always)]
    fn store(
        &mut self,
        at: usize,
        count: usize,
        volume: &[f64; LANES],
        d: &[[f64; LANES]; D],
        g: &[f64; LANES],
        gravity: Vector<D>,
    ) {
        for (out, d) in self.gradient.iter_mut().zip(d) {
            for (l, o) in out[at..at + count].iter_mut().enumerate() {
                *o = (volume[l] * d[l] * g[l]) as f32;
            }
        }
        for (l, o) in self.rise[at..at + count].iter_mut().enumerate() {
            let rise: f64 = d.iter().enumerate().map(|(c, d)| -gravity[c] * d[l]).sum();
            *o = rise as f32;
        }
    }
}

impl<const D: usize> PairTable<D> {
    /// Sizes the table for `lists` (walls' rows are empty).
    pub(crate) fn resize(&mut self, lists: &crate::neighbours::NeighbourLists) {
        self.offsets.clear();
        self.offsets.push(0);
        let mut total = 0;
        for i in 0..lists.len() {
            total += lists.neighbours(i).len();
            self.offsets.push(total);
        }
        for v in self.gradient.iter_mut().chain([&mut self.rise]) {
            v.resize(total, 0.0);
        }
    }

    /// Particle `i`'s row.
    #[inline(always)]
    pub(crate) fn row(&self, i: usize) -> PairRow<'_, D> {
        let range = self.offsets[i]..self.offsets[i + 1];
        PairRow { gradient: std::array::from_fn(|c| &self.gradient[c][range.clone()]), rise: &self.rise[range] }
    }

    /// The rows, in blocks of consecutive particles that can be filled in
    /// parallel: `(first particle, rows)`.
    pub(crate) fn rows_mut(&mut self) -> Vec<(usize, Vec<PairRowMut<'_, D>>)> {
        let n = self.offsets.len().saturating_sub(1);
        let offsets = &self.offsets;
        let mut gradient: [&mut [f32]; D] = self.gradient.each_mut().map(|v| v.as_mut_slice());
        let mut rise: &mut [f32] = &mut self.rise;
        let mut blocks = Vec::with_capacity(n.div_ceil(TABLE_BLOCK));
        for first in (0..n).step_by(TABLE_BLOCK) {
            let mut rows = Vec::with_capacity(TABLE_BLOCK);
            for i in first..(first + TABLE_BLOCK).min(n) {
                let len = offsets[i + 1] - offsets[i];
                let mut parts: [&mut [f32]; D] = std::array::from_fn(|_| Default::default());
                for c in 0..D {
                    let (head, tail) = std::mem::take(&mut gradient[c]).split_at_mut(len);
                    parts[c] = head;
                    gradient[c] = tail;
                }
                let (head, tail) = std::mem::take(&mut rise).split_at_mut(len);
                rise = tail;
                rows.push(PairRowMut { gradient: parts, rise: head });
            }
            blocks.push((first, rows));
        }
        blocks
    }
}

/// Loads `count ≤ LANES` single-precision values as lanes (the rest zero).
#[inline(always)]
fn load(values: &[f32], at: usize, count: usize, out: &mut [f64; LANES]) {
    if count == LANES {
        let group: &[f32; LANES] = values[at..at + LANES].try_into().expect("a full group");
        *out = group.map(f64::from);
    } else {
        *out = [0.0; LANES];
        for l in 0..count {
            out[l] = f64::from(values[at + l]);
        }
    }
}

/// [`pressure`] on the pair table: `base_i + dt a_i`; `wall_rise` is 1 where
/// the walls' pressure rises hydrostatically (0 in the divergence solve).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn pressure_from_table<const D: usize>(
    i: usize,
    neighbours: &[u32],
    row: PairRow<D>,
    fluid: &[f64],
    wall_rise: f64,
    k: &[f64],
    base: Vector<D>,
    dt: f64,
) -> Vector<D> {
    let k_i = k[i];
    let mut acc = [[0.0f64; LANES]; D];
    let (mut c, mut rise, mut fl, mut k_j) = ([[0.0; LANES]; D], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for (number, group) in neighbours.chunks(LANES).enumerate() {
        let (at, count) = (number * LANES, group.len());
        for (comp, c) in c.iter_mut().enumerate() {
            load(row.gradient[comp], at, count, c);
        }
        load(row.rise, at, count, &mut rise);
        gather(fluid, group, &mut fl);
        gather(k, group, &mut k_j);
        let mut factor = [0.0; LANES];
        for l in 0..LANES {
            let other = fl[l] * k_j[l] + (1.0 - fl[l]) * (k_i + wall_rise * rise[l]).max(0.0);
            factor[l] = -(k_i + other);
        }
        for comp in 0..D {
            for l in 0..LANES {
                acc[comp][l] += c[comp][l] * factor[l];
            }
        }
    }
    Vector::from_fn(|comp| base[comp] + dt * reduce(&acc[comp]))
}

/// [`divergence`] on the pair table: `Σ_j V_j (u_i − u_j)·∇W_ij`.
#[inline(always)]
pub(crate) fn divergence_from_table<const D: usize>(
    i: usize,
    neighbours: &[u32],
    row: PairRow<D>,
    u: &[Vector<D>],
) -> f64 {
    let u_i = u[i];
    let mut div = [0.0f64; LANES];
    let (mut c, mut u_j) = ([[0.0; LANES]; D], [[0.0; LANES]; D]);
    for (number, group) in neighbours.chunks(LANES).enumerate() {
        let (at, count) = (number * LANES, group.len());
        for (comp, c) in c.iter_mut().enumerate() {
            load(row.gradient[comp], at, count, c);
        }
        gather_vector(u, group, &mut u_j);
        for comp in 0..D {
            for l in 0..LANES {
                div[l] += (u_i[comp] - u_j[comp][l]) * c[comp][l];
            }
        }
    }
    reduce(&div)
}

/// A per-particle pass, so that one AVX-512 entry point serves them all.
pub(crate) trait Pass: Sync {
    /// What the pass gives per particle.
    type Output: Send;
    /// The pass for fluid particle `i`.
    fn run(&self, i: usize) -> Self::Output;
}

/// Fluid particle `i` of a pass, as vectorisable work.
struct PassAt<'a, P>(&'a P, usize);

impl<P: Pass> crate::simd::LaneWork for PassAt<'_, P> {
    type Output = P::Output;
    #[inline(always)]
    fn run(self) -> P::Output {
        self.0.run(self.1)
    }
}

/// [`Pass::run`] with the best vector instructions of the CPU.
#[inline(always)]
pub(crate) fn run<P: Pass>(pass: &P, i: usize) -> P::Output {
    crate::simd::vectorised(PassAt(pass, i))
}
