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
//! forces, the velocity of the fluid at the zone's entry, carried in layer
//! by layer with each step's rates (a zero-gradient outlet for the
//! velocity; see `extend_into_outflow`); it is removed where it
//! leaves the zone. An incompressible solve starts the zone's fluid from
//! that velocity and from the zone's pressure, which it raises only where the
//! zone is compressed. A **deletion zone** removes the fluid that enters it at once (with every
//! solver; to an incompressible solve its face is a free surface, p = 0). Either way the removed
//! particles are listed in [`Simulation::removed`] and counted in the
//! diagnostics.

use super::{Ranks, Simulation};
use crate::fields::FieldMut;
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

    /// Whether any outlet is an outflow zone.
    pub fn has_outflow(&self) -> bool {
        self.outlets.iter().any(|o| o.kind == OutletKind::Outflow)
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

    /// Carries the velocity of the fluid upstream into the outflow zones (a
    /// zero-gradient outlet), layer by layer from the zone's entry: the zone's
    /// owned fluid with fluid outside the zones in its support takes the
    /// Shepard mean of their velocities, `Σ_j m_j W_ij v_j / Σ_j m_j W_ij`
    /// (weighted by mass, the volume at the rest density, so that it depends
    /// on the positions and the velocities outside the zones alone: a run
    /// restarted from a checkpoint finds the same);
    /// then the zone's fluid beside that first layer takes the mean over both,
    /// and so on, each layer from those before it over the current lists. No particle's old
    /// velocity enters, so the zone holds the fluid's velocity at its entry
    /// with no lag while the flow changes: lagging velocities would compress
    /// the zone. The ghosts take their owners' layers and velocities after
    /// each layer: the same bits on any number of ranks. Zone fluid that no
    /// layer reaches keeps its velocity.
    pub(crate) fn extend_into_outflow<K: Kernel>(&mut self, kernel: K, ranks: &mut dyn Ranks<D>) {
        let open = &self.model.open;
        if !open.has_outflow() {
            return;
        }
        let w = self.model.scaled_kernel(kernel);
        let (n, owned) = (self.particles.len(), self.particles.len() - self.ghosts);
        // The layer each particle joined: −1 outside the zones, NaN for walls
        // (which no comparison admits), infinity while not yet reached.
        let mut layer: Vec<f64> = (0..n)
            .map(|i| match (self.wall[i], open.outflow_at(self.particles.position[i])) {
                (true, _) => f64::NAN,
                (false, Some(_)) => f64::INFINITY,
                (false, None) => -1.0,
            })
            .collect();
        let zone: Vec<usize> = (0..owned).filter(|&i| layer[i] == f64::INFINITY).collect();
        let mut current = 0.0;
        loop {
            let (p, lists, domain) = (&self.particles, &self.lists, self.domain);
            let joining: Vec<(usize, Vector<D>)> = zone
                .par_iter()
                .filter(|&&i| layer[i] == f64::INFINITY)
                .filter_map(|&i| {
                    let (mut sum, mut weight) = (Vector::zeros(), 0.0);
                    for &j in lists.neighbours(i) {
                        let j = j as usize;
                        if layer[j] < current {
                            let r = domain.separation(p.position[i], p.position[j]).norm();
                            let wj = w.w(r) * p.mass[j];
                            sum += p.velocity[j] * wj;
                            weight += wj;
                        }
                    }
                    (weight > 0.0).then(|| (i, sum / weight))
                })
                .collect();
            let mut joined = [joining.len() as f64];
            ranks.max(&mut joined);
            if joined[0] == 0.0 {
                break;
            }
            for (i, v) in joining {
                self.particles.velocity[i] = v;
                layer[i] = current;
            }
            ranks.share_field(FieldMut::Scalar(&mut layer));
            ranks.share_field(FieldMut::Vector(&mut self.particles.velocity));
            current += 1.0;
        }
    }

    /// Holds the pressure of the outflow zones on the fluid in them: the
    /// pressure, the density of the equation of state at it, and its sound speed.
    pub(crate) fn hold_outflow_pressure(&mut self, sound_speed: &mut [f64]) {
        let (open, eos) = (&self.model.open, self.model.eos);
        if !open.has_outflow() {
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

    /// The shipped channel with its outflow zone held at 0.01 Pa, with `solver` lines.
    fn channel(solver: &str) -> Simulation<2> {
        let (_, _, text) = crate::scene::BUILT_IN.iter().find(|b| b.0 == "channel-2d").unwrap();
        let mut text = text.replace("pressure = 0.0", "pressure = 0.01");
        if !solver.is_empty() {
            text = text
                .replace("[density]\nmethod = \"summation\"", solver)
                .replace("[equation_of_state]\ntype = \"tait\"\nsound_speed = 0.03", "");
        }
        let scene = Scene::parse(&text, "test").unwrap_or_else(|e| panic!("{e}"));
        Simulation::from_scene(&scene).unwrap()
    }

    /// A uniform flow runs on through an outflow zone at once, whatever
    /// velocity the zone's fluid had: each layer of the zone takes the mean
    /// of those before it (a Shepard mean over the zone's own old
    /// velocities would lag behind the flow), and WCSPH holds the zone's
    /// pressure. The incompressible solves start the zone's fluid from it:
    /// `k ≥ p/ρ₀`, equal where the zone is not compressed.
    #[test]
    fn an_outflow_zone_takes_the_velocity_at_its_entry_at_once() {
        for solver in ["", "[solver]\nmethod = \"dfsph\""] {
            let mut sim = channel(solver);
            let u = Vector::new([1e-3, 2e-4]);
            let open = sim.model.open.clone();
            let zone: Vec<usize> = (0..sim.particles.len())
                .filter(|&i| !sim.wall[i] && open.outflow_at(sim.particles.position[i]).is_some())
                .collect();
            assert_eq!(zone.len(), 80, "four columns of twenty");
            for i in (0..sim.particles.len()).filter(|&i| !sim.wall[i]) {
                sim.particles.velocity[i] = if zone.contains(&i) { Vector::zeros() } else { u };
            }
            if solver.is_empty() { sim.compute_rates() } else { sim.incompressible_rates() }.unwrap();
            for &i in &zone {
                let v = sim.particles.velocity[i];
                assert!(
                    (v - u).norm() <= 1e-15 * u.norm(),
                    "{solver}: particle {i} at {:?}: {v:?}",
                    sim.particles.position[i]
                );
                if solver.is_empty() {
                    assert_eq!(sim.particles.pressure[i], 0.01);
                }
            }
            if solver.is_empty() {
                continue;
            }
            let ids: Vec<u64> = zone.iter().map(|&i| sim.particles.id[i]).collect();
            sim.step(f64::INFINITY).unwrap();
            let p = &sim.particles;
            let held: Vec<usize> = (0..p.len()).filter(|&i| ids.contains(&p.id[i])).collect();
            assert!(held.len() >= 60, "the zone's particles stay a step: {}", held.len());
            let k = |i: usize| sim.pressure_stiffness[i];
            for &i in &held {
                assert!(k(i) >= 0.01 / 1000.0, "particle {} in the zone: k = {}", p.id[i], k(i));
            }
            let at = held.iter().filter(|&&i| k(i) == 0.01 / 1000.0).count();
            assert!(2 * at >= held.len(), "most of the zone holds its pressure: {at} of {}", held.len());
        }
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
