//! Open boundaries: velocity inlets, outflow zones and deletion zones.
//!
//! An **inlet** is a buffer of particles on the fluid's lattice in a box
//! upstream of the fluid, moving at the inflow velocity (Federico et al.
//! 2012; Tafuni et al. 2018). Buffer particles are walls to the solver: their
//! velocity is imposed, their pressure is extrapolated from the fluid beside
//! them (the wall condition of Adami et al. 2012), so the inlet prescribes the
//! velocity and lets the pressure follow (to the incompressible solvers they
//! are walls moving at the inflow velocity, in the divergence of their
//! solves). A buffer particle that crosses the
//! box's downstream face becomes fluid as it is, and a new buffer particle
//! enters one buffer length behind it: the lattice continues, and the mass
//! flux is that of the lattice, `ρ U` per unit area.
//!
//! Buffer particles are told apart by id: the buffers of all inlets hold
//! `buffer` particles with ids `first_id + k`, `k < buffer`, and the particle
//! that replaces id `i` is `i + buffer`; `(i − first_id) mod buffer` names its
//! slot and so its inlet. The ids of new particles follow from the old ones
//! alone: the same on any number of ranks and across restarts.
//!
//! An **outflow zone** is a buffer at the outlet: the fluid in it holds the
//! zone's pressure (a pressure outlet) and takes, instead of integrating
//! forces, the Shepard mean of the fluid velocities around it after each
//! step's rates, which carries the velocity of the fluid upstream into the
//! zone (a zero-gradient outlet for the velocity); it is removed where it
//! leaves the zone (WCSPH only). A **deletion zone** removes the fluid that
//! enters it at once (with every solver; to an incompressible solve its face
//! is a free surface, p = 0). Either way the removed
//! particles are listed in [`Simulation::removed`] and counted in the
//! diagnostics.

use super::Simulation;
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::scene::{OutletKind, Scene};
use rayon::prelude::*;

/// A velocity inlet.
#[derive(Clone, Debug, PartialEq)]
pub struct Inlet<const D: usize> {
    /// The buffer's lower corner (m).
    pub min: Vector<D>,
    /// Its upper corner (m).
    pub max: Vector<D>,
    /// The axis of the inflow.
    pub axis: usize,
    /// The inflow velocity (m/s), once ramped up.
    pub velocity: Vector<D>,
    /// The time the inflow takes to rise from rest (s; 0: at once).
    pub ramp: f64,
    /// The buffer's length along the inflow: its layers times the spacing (m).
    pub length: f64,
    /// Its first slot among all buffer particles.
    pub first: u64,
    /// Its particles.
    pub count: u64,
}

impl<const D: usize> Inlet<D> {
    /// The inflow velocity at `t`: `velocity · (1 − cos πt/ramp)/2` while it ramps up.
    pub fn velocity_at(&self, t: f64) -> Vector<D> {
        if t >= self.ramp {
            self.velocity
        } else {
            self.velocity * (0.5 * (1.0 - (std::f64::consts::PI * t / self.ramp).cos()))
        }
    }

    /// The downstream face's coordinate along [`axis`](Self::axis).
    pub fn face(&self) -> f64 {
        if self.velocity[self.axis] > 0.0 { self.max[self.axis] } else { self.min[self.axis] }
    }

    /// Whether `x` lies beyond the downstream face.
    pub fn crossed(&self, x: Vector<D>) -> bool {
        let (k, face) = (self.axis, self.face());
        if self.velocity[k] > 0.0 { x[k] >= face } else { x[k] <= face }
    }

    /// The unit vector along the inflow.
    pub fn direction(&self) -> Vector<D> {
        Vector::from_fn(|k| if k == self.axis { self.velocity[k].signum() } else { 0.0 })
    }
}

/// An outflow or deletion zone.
#[derive(Clone, Debug, PartialEq)]
pub struct Outlet<const D: usize> {
    /// The zone's lower corner (m).
    pub min: Vector<D>,
    /// Its upper corner (m).
    pub max: Vector<D>,
    /// What it does.
    pub kind: OutletKind,
    /// The pressure held in an outflow zone (Pa).
    pub pressure: f64,
}

impl<const D: usize> Outlet<D> {
    /// Whether `x` lies in the zone (its lower faces included).
    pub fn contains(&self, x: Vector<D>) -> bool {
        (0..D).all(|k| x[k] >= self.min[k] && x[k] < self.max[k])
    }
}

/// The open boundaries of a scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OpenBoundaries<const D: usize> {
    /// The inlets.
    pub inlets: Vec<Inlet<D>>,
    /// The outflow and deletion zones.
    pub outlets: Vec<Outlet<D>>,
    /// The id of the first buffer particle; every id from it on belongs to a
    /// buffer particle or to fluid that came through an inlet.
    pub first_id: u64,
    /// The buffer particles of all inlets.
    pub buffer: u64,
}

impl<const D: usize> OpenBoundaries<D> {
    /// The open boundaries of a validated scene, without their buffers
    /// ([`first_id`](Self::first_id) and the inlets' slots are set as the
    /// buffers are filled).
    pub fn from_scene(scene: &Scene, rest_pressure: f64) -> Self {
        let vector = |v: &[f64]| Vector::<D>::from_fn(|k| v[k]);
        let dx = scene.particles.spacing;
        let inlets = (scene.inlet.iter())
            .map(|n| {
                let axis = (0..D).find(|&k| n.velocity[k] != 0.0).unwrap_or(0);
                let length = ((n.max[axis] - n.min[axis]) / dx).round().max(1.0) * dx;
                let (min, max, velocity) = (vector(&n.min), vector(&n.max), vector(&n.velocity));
                Inlet { min, max, axis, velocity, ramp: n.ramp, length, first: 0, count: 0 }
            })
            .collect();
        let outlets = (scene.outlet.iter())
            .map(|o| Outlet {
                min: vector(&o.min),
                max: vector(&o.max),
                kind: o.kind,
                pressure: o.pressure.unwrap_or(rest_pressure),
            })
            .collect();
        Self { inlets, outlets, first_id: 0, buffer: 0 }
    }

    /// Whether there are any.
    pub fn is_empty(&self) -> bool {
        self.inlets.is_empty() && self.outlets.is_empty()
    }

    /// The inlet whose buffer holds the particle `id`, if it is a buffer particle.
    pub fn inlet_of(&self, id: u64, wall: bool) -> Option<&Inlet<D>> {
        if !wall || self.buffer == 0 || id < self.first_id {
            return None;
        }
        let slot = (id - self.first_id) % self.buffer;
        self.inlets.iter().find(|n| (n.first..n.first + n.count).contains(&slot))
    }

    /// The outflow zone fluid at `x` is in, if any.
    pub fn outflow_at(&self, x: Vector<D>) -> Option<&Outlet<D>> {
        self.outlets.iter().find(|o| o.kind == OutletKind::Outflow && o.contains(x))
    }

    /// Whether fluid at `x` is removed at once (it lies in a deletion zone).
    pub fn deletes(&self, x: Vector<D>) -> bool {
        self.outlets.iter().any(|o| o.kind == OutletKind::Deletion && o.contains(x))
    }

    /// Whether fluid with id `id` came in through an inlet.
    pub fn came_in(&self, id: u64) -> bool {
        self.buffer > 0 && id >= self.first_id
    }
}

impl<const D: usize> Simulation<D> {
    /// Moves the buffer particles on from `t` to `t + dt` at their inlet's
    /// velocity (at `t + dt/2`); they take the velocity at `t + dt`.
    pub(crate) fn advance_inlets(&mut self, t: f64, dt: f64) {
        let open = &self.model.open;
        if open.inlets.is_empty() {
            return;
        }
        let domain = self.domain;
        let p = &mut self.particles;
        for i in 0..p.len() {
            if let Some(inlet) = open.inlet_of(p.id[i], self.wall[i]) {
                p.position[i] = domain.wrap(p.position[i] + inlet.velocity_at(t + 0.5 * dt) * dt);
                p.velocity[i] = inlet.velocity_at(t + dt);
            }
        }
    }

    /// Turns the buffer particles that crossed their inlet's face into fluid,
    /// each replaced by a new buffer particle one buffer length behind it;
    /// returns how many came in.
    pub(crate) fn feed(&mut self) -> usize {
        let open = &self.model.open;
        if open.inlets.is_empty() {
            return 0;
        }
        let p = &self.particles;
        let crossed: Vec<usize> = (0..p.len())
            .filter(|&i| open.inlet_of(p.id[i], self.wall[i]).is_some_and(|n| n.crossed(p.position[i])))
            .collect();
        if crossed.is_empty() {
            return 0;
        }
        let n = p.len();
        let order: Vec<usize> = (0..n).chain(crossed.iter().copied()).collect();
        self.select(&order);
        let open = &self.model.open;
        let (rest, volume) = (self.model.rest_density, self.model.particle_volume());
        for (k, &i) in crossed.iter().enumerate() {
            let inlet = open.inlet_of(self.particles.id[i], true).expect("a buffer particle").clone();
            // The buffer particle becomes fluid as it is: velocity, density, and the
            // mass of its density (as every lattice particle has).
            self.wall[i] = false;
            self.wall_normal[i] = Vector::zeros();
            self.wall_depth[i] = 0.0;
            let new = n + k;
            let p = &mut self.particles;
            p.id[new] += open.buffer;
            p.position[new] = self.domain.wrap(p.position[i] - inlet.direction() * inlet.length);
            p.velocity[new] = p.velocity[i];
            p.density[new] = rest;
            p.mass[new] = rest * volume;
            self.wall_normal[new] = inlet.direction();
            self.acceleration[new] = Vector::zeros();
        }
        self.rates_current = false;
        crossed.len()
    }

    /// Gives the owned fluid in the outflow zones the Shepard mean of the
    /// fluid velocities in its support (itself included), over the lists of
    /// the rates just computed; the rates of this step used the velocities
    /// before (the ghosts' copies hold those).
    pub(crate) fn extend_into_outflow<K: Kernel>(&mut self, kernel: K) {
        let open = &self.model.open;
        if !open.outlets.iter().any(|o| o.kind == OutletKind::Outflow) {
            return;
        }
        let w = self.model.scaled_kernel(kernel);
        let (p, wall, lists, domain) = (&self.particles, &self.wall, &self.lists, self.domain);
        let owned = p.len() - self.ghosts;
        let volume = |j: usize| p.mass[j] / p.density[j];
        let updated: Vec<(usize, Vector<D>)> = (0..owned)
            .into_par_iter()
            .filter(|&i| !wall[i] && open.outflow_at(p.position[i]).is_some())
            .map(|i| {
                let own = w.w(0.0) * volume(i);
                let (mut sum, mut weight) = (p.velocity[i] * own, own);
                for &j in lists.neighbours(i) {
                    let j = j as usize;
                    if !wall[j] {
                        let wj = w.w(domain.separation(p.position[i], p.position[j]).norm()) * volume(j);
                        sum += p.velocity[j] * wj;
                        weight += wj;
                    }
                }
                (i, sum / weight)
            })
            .collect();
        for (i, v) in updated {
            self.particles.velocity[i] = v;
        }
    }

    /// Holds the pressure of the outflow zones on the fluid in them: the
    /// pressure, the density of the equation of state at it, and its sound speed.
    pub(crate) fn hold_outflow_pressure(&mut self, sound_speed: &mut [f64]) {
        let (open, eos) = (&self.model.open, self.model.eos);
        if !open.outlets.iter().any(|o| o.kind == OutletKind::Outflow) {
            return;
        }
        let p = &mut self.particles;
        for i in 0..p.len() {
            if self.wall[i] {
                continue;
            }
            if let Some(outlet) = open.outflow_at(p.position[i]) {
                p.pressure[i] = outlet.pressure;
                p.density[i] = eos.density(outlet.pressure);
                if let Some(c) = sound_speed.get_mut(i) {
                    *c = eos.sound_speed(p.density[i]);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inlet(velocity: [f64; 2]) -> Inlet<2> {
        Inlet {
            min: Vector::new([-0.2, 0.0]),
            max: Vector::new([0.0, 1.0]),
            axis: 0,
            velocity: Vector::new(velocity),
            ramp: 2.0,
            length: 0.2,
            first: 3,
            count: 4,
        }
    }

    #[test]
    fn an_inlet_is_crossed_at_its_downstream_face() {
        let forward = inlet([0.5, 0.0]);
        assert_eq!(forward.face(), 0.0);
        assert!(!forward.crossed(Vector::new([-1e-9, 0.5])));
        assert!(forward.crossed(Vector::new([0.0, 0.5])));
        assert_eq!(forward.direction().0, [1.0, 0.0]);
        let backward = inlet([-0.5, 0.0]);
        assert_eq!(backward.face(), -0.2);
        assert!(backward.crossed(Vector::new([-0.25, 0.5])));
        assert!(!backward.crossed(Vector::new([-0.1, 0.5])));
        assert_eq!(backward.direction().0, [-1.0, 0.0]);
        assert_eq!(forward.velocity_at(0.0).0, [0.0, 0.0]);
        assert!((forward.velocity_at(1.0)[0] - 0.25).abs() < 1e-15, "half way up: half the speed");
        assert_eq!(forward.velocity_at(2.0).0, [0.5, 0.0]);
        assert_eq!(forward.velocity_at(7.0).0, [0.5, 0.0]);
    }

    #[test]
    fn buffer_ids_name_their_inlet_in_every_generation() {
        let open = OpenBoundaries {
            inlets: vec![Inlet { first: 0, count: 3, ..inlet([1.0, 0.0]) }, inlet([1.0, 0.0])],
            outlets: Vec::new(),
            first_id: 100,
            buffer: 7,
        };
        assert!(open.inlet_of(99, true).is_none(), "below the first buffer id");
        assert!(open.inlet_of(101, false).is_none(), "fluid that came in is no buffer particle");
        for generation in 0..3 {
            for slot in 0..7 {
                let id = 100 + generation * 7 + slot;
                let which = open.inlet_of(id, true).map(|n| n.first);
                assert_eq!(which, Some(if slot < 3 { 0 } else { 3 }), "id {id}");
                assert!(open.came_in(id));
            }
        }
        assert!(!open.came_in(99));
    }

    #[test]
    fn zones_hold_their_lower_faces() {
        let zone = Outlet::<2> {
            min: Vector::new([1.0, 0.0]),
            max: Vector::new([2.0, 1.0]),
            kind: OutletKind::Deletion,
            pressure: 0.0,
        };
        assert!(zone.contains(Vector::new([1.0, 0.0])));
        assert!(!zone.contains(Vector::new([2.0, 0.5])));
        assert!(!zone.contains(Vector::new([0.99, 0.5])));
        let open = OpenBoundaries { outlets: vec![zone], ..Default::default() };
        assert!(open.deletes(Vector::new([1.5, 0.5])));
        assert!(open.outflow_at(Vector::new([1.5, 0.5])).is_none());
    }
}
