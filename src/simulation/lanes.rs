//! The fast pair loops of the common WCSPH model: Monaghan (1992) pressure,
//! artificial or Morris (1997) viscosity, the continuity equation with δ-SPH.
//!
//! The same physics as the reference loops in [`rates`](super::rates), which
//! call the terms of [`physics`](crate::physics) pair by pair; here a
//! particle's neighbours are taken eight at a time and every term is written
//! without branches (walls, approaching pairs and the free-slip switch become
//! factors of 0 or 1), so the lane loop compiles to vector instructions. Each
//! lane sums its own neighbours and the lanes are added in a fixed order: the
//! result does not depend on the number of threads. The tests check these
//! loops against the reference loops.

use crate::domain::Domain;
use crate::kernels::{Kernel, ScaledKernel};
use crate::math::Vector;

/// Lanes: neighbours taken together.
pub(crate) const LANES: usize = 8;

/// The viscosity of the fast path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum LaneViscosity {
    /// None.
    None,
    /// Monaghan's artificial viscosity `(α, β)`.
    Artificial(f64, f64),
    /// Morris et al. (1997) with dynamic viscosity `μ`.
    Morris(f64),
}

/// Per-particle quantities the loops read, gathered once per step.
pub(crate) struct LaneInputs<'a, const D: usize> {
    /// Positions.
    pub position: &'a [Vector<D>],
    /// Velocity in the continuity equation (the wall's own for walls).
    pub velocity: &'a [Vector<D>],
    /// Velocity in viscous terms (the wall's own for walls).
    pub viscous_velocity: &'a [Vector<D>],
    /// 1 where viscous terms apply (0 for free-slip walls).
    pub viscous_weight: &'a [f64],
    /// 1 for fluid, 0 for walls (density diffusion between fluid only).
    pub fluid: &'a [f64],
    /// Walls' face normals, into the fluid (zero for fluid).
    pub wall_normal: &'a [Vector<D>],
    /// Walls' depths below their face (zero for fluid).
    pub wall_depth: &'a [f64],
    /// Masses.
    pub mass: &'a [f64],
    /// Densities.
    pub density: &'a [f64],
    /// `p/ρ²`.
    pub pressure_over_density2: &'a [f64],
    /// Sound speeds.
    pub sound_speed: &'a [f64],
}

/// The constants of the loops.
pub(crate) struct LaneModel<K: Kernel, const D: usize> {
    /// The kernel at the support radius.
    pub kernel: ScaledKernel<K, D>,
    /// The box.
    pub domain: Domain<D>,
    /// Smoothing length `h`.
    pub h: f64,
    /// The closest a fluid particle is taken to be to a wall face in the
    /// no-slip continuation (half a spacing).
    pub closest_wall: f64,
    /// Morris's `η²`.
    pub morris_regulariser: f64,
    /// Whether walls are no-slip.
    pub no_slip: bool,
    /// The viscosity.
    pub viscosity: LaneViscosity,
    /// `δ h c₀` of δ-SPH (0 = off).
    pub diffusion: f64,
    /// `ρ₀ g / c₀²`, the hydrostatic correction of δ-SPH.
    pub hydrostatic: Vector<D>,
}

/// The separations `r_ij` and `|r_ij|²` of a group of neighbours, and
/// `dW/dr / r` (zero at `r = 0`), lane by lane; `positions` are the
/// neighbours' (indexed by `group`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn geometry<K: Kernel, const D: usize>(
    kernel: &ScaledKernel<K, D>,
    domain: &Domain<D>,
    x_i: Vector<D>,
    group: &[u32],
    positions: &[Vector<D>],
    d: &mut [[f64; LANES]; D],
    r2: &mut [f64; LANES],
    g: &mut [f64; LANES],
) {
    let (length, half, periodic) = (domain.length(), domain.length() * 0.5, domain.periodic());
    for (l, &j) in group.iter().enumerate() {
        let x_j = positions[j as usize];
        for k in 0..D {
            d[k][l] = x_i[k] - x_j[k];
        }
    }
    // Tail lanes: far away, so that the kernel gives them zero weight.
    for dk in d.iter_mut() {
        dk[group.len()..].fill(0.0);
    }
    for k in 0..D {
        if periodic[k] {
            for dk in d[k].iter_mut() {
                *dk = crate::domain::minimum_image(*dk, length[k], half[k]);
            }
        }
    }
    *r2 = [0.0; LANES];
    for dk in d.iter() {
        for l in 0..LANES {
            r2[l] += dk[l] * dk[l];
        }
    }
    for l in 0..LANES {
        let r = r2[l].sqrt();
        let g_r = kernel.dw_dr_over_r(r);
        g[l] = if r > 0.0 { g_r } else { 0.0 };
    }
}

/// Gathers `values[j]` of a group into lanes (the tail lanes keep zero).
#[inline(always)]
pub(crate) fn gather(values: &[f64], group: &[u32], out: &mut [f64; LANES]) {
    *out = [0.0; LANES];
    for (l, &j) in group.iter().enumerate() {
        out[l] = values[j as usize];
    }
}

#[inline(always)]
pub(crate) fn gather_vector<const D: usize>(values: &[Vector<D>], group: &[u32], out: &mut [[f64; LANES]; D]) {
    *out = [[0.0; LANES]; D];
    for (l, &j) in group.iter().enumerate() {
        for k in 0..D {
            out[k][l] = values[j as usize][k];
        }
    }
}

/// The lanes added in a fixed tree order.
#[inline(always)]
pub(crate) fn reduce(lanes: &[f64; LANES]) -> f64 {
    let pairs = [lanes[0] + lanes[1], lanes[2] + lanes[3], lanes[4] + lanes[5], lanes[6] + lanes[7]];
    (pairs[0] + pairs[1]) + (pairs[2] + pairs[3])
}

/// The acceleration of fluid particle `i` (without body forces).
#[inline(always)]
pub(crate) fn acceleration<K: Kernel, const D: usize>(
    model: &LaneModel<K, D>,
    i: usize,
    neighbours: &[u32],
    inputs: &LaneInputs<D>,
) -> Vector<D> {
    let x_i = inputs.position[i];
    let v_i = inputs.viscous_velocity[i];
    let (rho_i, pr_i, c_i) = (inputs.density[i], inputs.pressure_over_density2[i], inputs.sound_speed[i]);
    let h = model.h;
    let eta2 = 0.01 * h * h;
    let mut acc = [[0.0f64; LANES]; D];
    let (mut d, mut r2, mut g) = ([[0.0; LANES]; D], [0.0; LANES], [0.0; LANES]);
    let (mut m, mut rho, mut pr, mut c, mut weight) =
        ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let mut v = [[0.0; LANES]; D];
    let (mut normal, mut depth) = ([[0.0; LANES]; D], [0.0; LANES]);
    for group in neighbours.chunks(LANES) {
        geometry(&model.kernel, &model.domain, x_i, group, inputs.position, &mut d, &mut r2, &mut g);
        gather(inputs.mass, group, &mut m);
        gather(inputs.density, group, &mut rho);
        gather(inputs.pressure_over_density2, group, &mut pr);
        gather(inputs.sound_speed, group, &mut c);
        gather(inputs.viscous_weight, group, &mut weight);
        gather_vector(inputs.viscous_velocity, group, &mut v);
        // Tail lanes: mass 0, density 1 (no division by zero), contribute nothing.
        rho[group.len()..].fill(1.0);
        // The viscous relative velocity β (v_i − v_j): β = 1 between fluid particles
        // (zero depth) and at free-slip walls (which have no viscous weight), and
        // for a no-slip wall moving at v_j the continuation of Morris et al. (1997),
        // β = 1 + d_w/d_f.
        let mut beta = [1.0; LANES];
        if model.no_slip {
            gather_vector(inputs.wall_normal, group, &mut normal);
            gather(inputs.wall_depth, group, &mut depth);
            for l in 0..LANES {
                let mut along = 0.0;
                for k in 0..D {
                    along += d[k][l] * normal[k][l];
                }
                beta[l] = 1.0 + depth[l] / (along - depth[l]).max(model.closest_wall);
            }
        }
        // Monaghan (1992): −m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W, ∇_i W = r_ij g.
        let mut radial = [0.0; LANES];
        for l in 0..LANES {
            radial[l] = -m[l] * (pr_i + pr[l]) * g[l];
        }
        let mut vr = [0.0; LANES];
        for k in 0..D {
            for l in 0..LANES {
                vr[l] += beta[l] * (v_i[k] - v[k][l]) * d[k][l];
            }
        }
        let mut along = [0.0; LANES];
        match model.viscosity {
            LaneViscosity::None => {}
            LaneViscosity::Artificial(alpha, beta) => {
                for l in 0..LANES {
                    // One division for μ = h v·r/(r² + η²) and 1/ρ̄ = 2/(ρ_i + ρ_j).
                    let (distance, density_sum) = (r2[l] + eta2, rho_i + rho[l]);
                    let inverse = 1.0 / (distance * density_sum);
                    let mu = h * vr[l] * density_sum * inverse;
                    let inverse_mean_density = 2.0 * distance * inverse;
                    let pi = (-alpha * 0.5 * (c_i + c[l]) * mu + beta * mu * mu) * inverse_mean_density;
                    let approaching = if vr[l] < 0.0 { weight[l] } else { 0.0 };
                    radial[l] -= m[l] * pi * g[l] * approaching;
                }
            }
            LaneViscosity::Morris(mu) if model.morris_regulariser == 0.0 => {
                // (r·∇W)/r² = (dW/dr)/r = g, finite at r = 0 for kernels flat there.
                for l in 0..LANES {
                    along[l] = m[l] * 2.0 * mu * g[l] / (rho_i * rho[l]) * weight[l];
                }
            }
            LaneViscosity::Morris(mu) => {
                let eta2 = model.morris_regulariser;
                for l in 0..LANES {
                    along[l] = m[l] * 2.0 * mu * r2[l] * g[l] / (rho_i * rho[l] * (r2[l] + eta2)) * weight[l];
                }
            }
        }
        for k in 0..D {
            for l in 0..LANES {
                acc[k][l] += d[k][l] * radial[l] + beta[l] * (v_i[k] - v[k][l]) * along[l];
            }
        }
    }
    Vector::from_fn(|k| reduce(&acc[k]))
}

/// `dρ_i/dt` of the continuity equation and δ-SPH for fluid particle `i`.
#[inline(always)]
pub(crate) fn density_rate<K: Kernel, const D: usize>(
    model: &LaneModel<K, D>,
    i: usize,
    neighbours: &[u32],
    inputs: &LaneInputs<D>,
) -> f64 {
    let x_i = inputs.position[i];
    let v_i = inputs.velocity[i];
    let rho_i = inputs.density[i];
    let mut rate = [0.0f64; LANES];
    let (mut d, mut r2, mut g) = ([[0.0; LANES]; D], [0.0; LANES], [0.0; LANES]);
    let (mut m, mut rho, mut fluid) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let mut v = [[0.0; LANES]; D];
    for group in neighbours.chunks(LANES) {
        geometry(&model.kernel, &model.domain, x_i, group, inputs.position, &mut d, &mut r2, &mut g);
        gather(inputs.mass, group, &mut m);
        gather(inputs.density, group, &mut rho);
        gather(inputs.fluid, group, &mut fluid);
        gather_vector(inputs.velocity, group, &mut v);
        rho[group.len()..].fill(1.0);
        // Continuity: m_j (v_i − v_j)·r_ij g; δ-SPH: ψ_ij·∇_i W = −2 (ρ_j − ρ_i + ρ₀ g·r_ij/c₀²) g,
        // fluid neighbours only.
        let (mut vd, mut hydro) = ([0.0; LANES], [0.0; LANES]);
        for k in 0..D {
            for l in 0..LANES {
                vd[l] += (v_i[k] - v[k][l]) * d[k][l];
                hydro[l] += model.hydrostatic[k] * d[k][l];
            }
        }
        for l in 0..LANES {
            let excess = rho[l] - rho_i + hydro[l];
            rate[l] += m[l] * vd[l] * g[l] + model.diffusion * (-2.0 * excess * g[l]) * m[l] / rho[l] * fluid[l];
        }
    }
    reduce(&rate)
}
