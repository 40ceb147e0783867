//! Floating bodies inside the pressure solves: the body's velocity follows
//! the pressure the solve is finding, in every iteration (a strong, or
//! monolithic, coupling).
//!
//! Coupled explicitly, an incompressible solve sees a floating body move at
//! the velocity of the step's start, and the pressure it finds then kicks
//! the body. The pressure that keeps the fluid out of an accelerating body
//! carries the fluid's added mass `M_a`, so the lag feeds the body's
//! acceleration back with a gain up to `−M_a/M`, which makes such schemes
//! unstable for light bodies (Causin et al. 2005); with these solves' few
//! iterations it stayed stable in the floating box, but a box ten times
//! lighter than water settled three times more slowly (measured in the
//! README). Here the body's velocity is eliminated from the coupled system
//! instead. Each iteration takes the
//! load of the current pressure `k` on each body, its velocity
//! `V(k) = V₀ + dt (F(k) + F₀)/M + dt g` (and `ω(k)` from the torque,
//! Euler's equation with the fixed axes at zero), and gives the body's
//! particles the velocity `V + ω × r` of that state before the fluid's
//! pressure pass: the Jacobi iteration then runs on the Schur complement
//! `A + B M⁻¹ Bᵀ` of the fluid and body, the fluid's operator `A` with a
//! term of rank 6 (3 in 2D) per body. That term's largest eigenvalue over
//! the Jacobi diagonal is about `(ρ_fluid/ρ_body)(dx/L)` for a body of size
//! `L`, small beside the lattice's 2.1, so the solves converge as they do
//! without bodies. When the solve stops, the body has the velocity of its
//! final pressure, the same pressure the fluid's last iterate took: the
//! body's kick and the fluid's are one symplectic Euler step. Gissler et
//! al. 2019 couple rigid bodies strongly by a pressure solve of their own
//! boundary; this eliminates the body's six unknowns exactly instead, which
//! its few degrees of freedom allow.

use super::super::loads::{BodyPair, body_pairs, sum_over_pairs};
use super::super::{Ranks, Simulation};
use crate::bodies::{BodyKind, Load, Rigid};
use crate::math::Vector;

/// The floating bodies of one solve and their particles.
pub(super) struct Coupling<const D: usize> {
    /// Per body of the simulation: its state at the solve's start, and the
    /// load it takes besides the solve's pressure (`None`: it does not float).
    start: Vec<Option<(Rigid<D>, Load<D>)>>,
    /// Gravity on the bodies within the solve (zero for a divergence solve).
    gravity: Vector<D>,
    /// The fluid's pairs with the floating bodies' particles.
    pub(super) pairs: Vec<BodyPair>,
    /// The floating bodies' particles on this rank (owned and ghosts): the
    /// particle, its body.
    pub(super) particles: Vec<(usize, usize)>,
    /// The bodies' states for the current pressure.
    current: Vec<Option<Rigid<D>>>,
}

impl<const D: usize> Coupling<D> {
    /// The coupling of `sim`'s floating bodies, which take `other_loads`
    /// (per body; empty: none) and gravity `gravity` besides the pressure;
    /// `None` without floating bodies (the same on every rank: the bodies
    /// are).
    pub(super) fn new(sim: &Simulation<D>, other_loads: &[Load<D>], gravity: Vector<D>) -> Option<Self> {
        let floats = |kind: &BodyKind<D>| matches!(kind, BodyKind::Floating(_));
        if !sim.bodies.iter().any(|b| floats(&b.kind)) {
            return None;
        }
        let start: Vec<_> = sim
            .bodies
            .iter()
            .enumerate()
            .map(|(b, body)| match &body.kind {
                BodyKind::Floating(rigid) => Some((rigid.clone(), other_loads.get(b).copied().unwrap_or_default())),
                _ => None,
            })
            .collect();
        let pairs = body_pairs(sim, |body| floats(&body.kind));
        let p = &sim.particles;
        let particles = (0..p.len())
            .filter(|&i| sim.wall[i])
            .filter_map(|i| {
                let (b, _) = crate::bodies::owner_of(&sim.bodies, p.id[i])?;
                start[b].is_some().then_some((i, b))
            })
            .collect();
        let current = start.iter().map(|s| s.as_ref().map(|(rigid, _)| rigid.clone())).collect();
        Some(Self { start, gravity, pairs, particles, current })
    }

    /// The bodies' states under the pressure loads `loads` (per body, from
    /// [`sum_over_pairs`] on [`pairs`](Self::pairs)), and their particles'
    /// velocities at `position` into `velocity`.
    pub(super) fn follow(&mut self, loads: &[Load<D>], dt: f64, position: &[Vector<D>], velocity: &mut [Vector<D>]) {
        for ((current, start), pressure) in self.current.iter_mut().zip(&self.start).zip(loads) {
            if let (Some(current), Some((rigid, other))) = (current, start) {
                let load = Load {
                    force: pressure.force + other.force,
                    torque: std::array::from_fn(|k| pressure.torque[k] + other.torque[k]),
                };
                *current = rigid.clone();
                current.kick(&load, self.gravity, dt);
            }
        }
        for &(i, b) in &self.particles {
            if let Some(rigid) = &self.current[b] {
                velocity[i] = rigid.velocity_at(position[i]);
            }
        }
    }

    /// The loads on every body from `pair_acceleration` over the coupled pairs.
    pub(super) fn loads(
        &self,
        sim: (&[crate::bodies::Body<D>], &crate::particles::Particles<D>, crate::domain::Domain<D>),
        ranks: &mut dyn Ranks<D>,
        pair_acceleration: impl Fn(usize, usize) -> Vector<D> + Sync,
    ) -> Vec<Load<D>> {
        sum_over_pairs(sim, &self.pairs, ranks, pair_acceleration)
    }

    /// Gives the floating bodies of `sim` their states of the last
    /// [`follow`](Self::follow), and their particles those velocities.
    pub(super) fn finish(self, sim: &mut Simulation<D>) {
        for (body, current) in sim.bodies.iter_mut().zip(self.current) {
            if let (BodyKind::Floating(rigid), Some(current)) = (&mut body.kind, current) {
                *rigid = current;
            }
        }
        let p = &mut sim.particles;
        for &(i, b) in &self.particles {
            if let BodyKind::Floating(rigid) = &sim.bodies[b].kind {
                p.velocity[i] = rigid.velocity_at(p.position[i]);
            }
        }
    }
}
