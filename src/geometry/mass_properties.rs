//! The mass properties of a closed mesh of uniform density: volume, centre
//! of mass and inertia tensor, exact for the polyhedron (polygon in 2D).
//!
//! Each face with the origin spans a simplex of signed volume
//! `det(A)/D!` (`A` the face's vertices as columns); the signed simplices
//! add up to the enclosed solid (the divergence theorem). Their first
//! moments are `det(A)/(D+1)! Σ vertices`, and their second moments
//! `C = ∫ x xᵀ dV = det(A) A C₀ Aᵀ`, with `C₀ᵢⱼ = (1 + δᵢⱼ)/(D+2)!` the
//! second moment of the unit simplex (Blow & Binstock 2004; Tonon 2004 gives
//! the same tensor in closed form). Moved to the centre of mass `c`,
//! `C_c = C − V c cᵀ`, and the inertia of density `ρ` is
//! `I = ρ (tr(C_c) 1 − C_c)` (in 2D `I_zz = ρ (C_xx + C_yy)`).

use super::Mesh;
use crate::math::Vector;

/// Volume (area in 2D), centre of mass and inertia about it of a solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProperties<const D: usize> {
    /// The volume (m³; m² in 2D).
    pub volume: f64,
    /// The centre of mass.
    pub centre: Vector<D>,
    /// The inertia tensor about the centre per unit density (m⁵; in 2D only
    /// `[2][2]`, m⁴).
    pub inertia_per_density: [[f64; 3]; 3],
}

impl<const D: usize> MassProperties<D> {
    /// Those of a box `[min, max]`.
    pub fn of_box(min: Vector<D>, max: Vector<D>) -> Self {
        let side = max - min;
        let volume = (0..D).map(|k| side[k]).product::<f64>();
        let sq = |k: usize| if k < D { side[k] * side[k] } else { 0.0 };
        let mut inertia = [[0.0; 3]; 3];
        for (k, row) in inertia.iter_mut().enumerate() {
            row[k] = volume * (sq((k + 1) % 3) + sq((k + 2) % 3)) / 12.0;
        }
        Self { volume, centre: (min + max) * 0.5, inertia_per_density: inertia }
    }

    /// Those of the solid a closed, outward mesh encloses.
    pub fn of_mesh(mesh: &Mesh<D>) -> Self {
        let factorial = |n: usize| (1..=n).map(|k| k as f64).product::<f64>();
        let (mut volume, mut first, mut second) = (0.0, [0.0f64; 3], [[0.0f64; 3]; 3]);
        for f in mesh.face_points() {
            let det = determinant(&f);
            volume += det / factorial(D);
            for k in 0..D {
                first[k] += det / factorial(D + 1) * f.iter().map(|v| v[k]).sum::<f64>();
            }
            // det A C₀ Aᵀ: (A C₀ Aᵀ)ᵢⱼ = (Σ_a v_a,i v_a,j + (Σ_a v_a,i)(Σ_a v_a,j))/(D+2)!.
            for i in 0..D {
                for j in 0..D {
                    let own: f64 = f.iter().map(|v| v[i] * v[j]).sum();
                    let (si, sj): (f64, f64) = (f.iter().map(|v| v[i]).sum(), f.iter().map(|v| v[j]).sum());
                    second[i][j] += det * (own + si * sj) / factorial(D + 2);
                }
            }
        }
        let centre = Vector::<D>::from_fn(|k| first[k] / volume);
        for i in 0..D {
            for j in 0..D {
                second[i][j] -= volume * centre[i] * centre[j];
            }
        }
        let trace = second[0][0] + second[1][1] + second[2][2];
        let mut inertia = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                inertia[i][j] = if i == j { trace } else { 0.0 } - second[i][j];
            }
        }
        Self { volume, centre, inertia_per_density: inertia }
    }
}

/// `det A` of the face's vertices as columns.
fn determinant<const D: usize>(f: &[Vector<D>; D]) -> f64 {
    match D {
        2 => f[0][0] * f[1][1] - f[0][1] * f[1][0],
        _ => {
            let (a, b, c) = (f[0], f[1], f[2]);
            a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])
        }
    }
}
