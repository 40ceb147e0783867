//! A gas simulation from a [`GasScene`]: the initial condition's particles
//! (the generators of [`crate::studies`]), the box and the settings.

use super::problems::{evrard1988, gresho_chan1990, lane_emden, noh, sedov_taylor, shock_tube};
use super::{GasError, GasParticles, GasSettings, GasSimulation};
use crate::domain::Domain;
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::physics::springel_hernquist2002::SmoothingLengthSettings;
use crate::scene::gas::{GasScene, InitialGas};

/// How far the search box reaches beyond an open side of the gas's box, as a
/// fraction of the box's length on that axis.
pub const OPEN_MARGIN: f64 = 0.25;

impl GasSettings {
    /// The settings a scene gives.
    pub fn from_scene(scene: &GasScene) -> Self {
        let g = &scene.gas;
        Self {
            gamma: g.gamma,
            smoothing: SmoothingLengthSettings {
                hfact: scene.particles.hfact,
                tolerance: scene.particles.tolerance,
                ..Default::default()
            },
            cfl: g.cfl,
            force: g.force_factor(scene.gravity.is_some()),
            alpha_min: g.alpha_min,
            alpha_max: g.alpha_max,
            switch: g.switch,
            balsara: g.balsara,
            conductivity: g.conductivity,
            conductivity_limiter: g.conductivity_limiter,
            entropy: g.entropy,
            formulation: g.formulation,
            time_bins: g.time_bins,
            limiter: g.limiter,
            gravity: scene
                .gravity
                .as_ref()
                .map(|gravity| super::SelfGravity { constant: gravity.constant(), theta: gravity.theta }),
        }
    }
}

/// The search box of a gas filling `[min, max]`: the box itself on periodic
/// axes, [`OPEN_MARGIN`] of its length beyond each open side.
pub fn search_box<const D: usize>(min: Vector<D>, max: Vector<D>, periodic: [bool; D]) -> Result<Domain<D>, GasError> {
    let margin = |k: usize| if periodic[k] { 0.0 } else { OPEN_MARGIN * (max[k] - min[k]) };
    let lo = Vector::from_fn(|k| min[k] - margin(k));
    let hi = Vector::from_fn(|k| max[k] + margin(k));
    Domain::new(lo, hi, periodic).map_err(|e| GasError::Invalid(format!("the box: {e}")))
}

/// `particles` in `A` dimensions as `B`-dimensional ones (`A == B`).
fn same_dimension<const A: usize, const B: usize>(p: GasParticles<A>) -> GasParticles<B> {
    assert_eq!(A, B, "a set-up of the scene's own dimension");
    let convert = |v: &Vec<Vector<A>>| v.iter().map(|x| Vector::from_fn(|k| x[k])).collect();
    GasParticles {
        position: convert(&p.position),
        velocity: convert(&p.velocity),
        mass: p.mass,
        internal_energy: p.internal_energy,
        fixed: p.fixed,
        smoothing_length: p.smoothing_length,
        id: p.id,
    }
}

impl<K: Kernel, const D: usize> GasSimulation<K, D> {
    /// The simulation a (validated) gas scene describes, with `kernel` (the
    /// scene's `particles.kernel`), at time 0.
    pub fn from_scene(scene: &GasScene, kernel: K) -> Result<Self, GasError> {
        Self::from_scene_reporting(scene, kernel, &mut |_| true)
    }

    /// [`from_scene`](Self::from_scene), calling `progress` with the fraction
    /// done of the relaxation the initial condition may take (a polytrope's);
    /// it returns whether to go on ([`GasError::Interrupted`] if not).
    pub fn from_scene_reporting(
        scene: &GasScene,
        kernel: K,
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Self, GasError> {
        if scene.dimension != D {
            return Err(GasError::Invalid(format!("a {}D scene run in {D}D", scene.dimension)));
        }
        let settings = GasSettings::from_scene(scene);
        let (gamma, hfact, dx) = (settings.gamma, settings.smoothing.hfact, scene.particles.spacing);
        let dom = &scene.domain;
        let min = Vector::<D>::from_fn(|k| dom.min[k]);
        let max = Vector::<D>::from_fn(|k| dom.max[k]);
        let periodic: [bool; D] = std::array::from_fn(|k| dom.is_periodic(k));
        let open = search_box(min, max, periodic)?;
        match &scene.initial {
            InitialGas::ShockTube { left, right, interface } => {
                let state = |s: &crate::scene::gas::GasStateConfig| crate::exact::GasState {
                    density: s.density,
                    velocity: s.velocity,
                    pressure: s.pressure,
                };
                let tube = shock_tube::Tube {
                    left: state(left),
                    right: state(right),
                    min: min[0],
                    max: max[0],
                    interface: interface.unwrap_or(0.5 * (min[0] + max[0])),
                };
                let (domain, p) = shock_tube::tube_particles(kernel, &tube, dx, gamma, hfact);
                let domain =
                    Domain::new(Vector::from_fn(|_| domain.min()[0]), Vector::from_fn(|_| domain.max()[0]), [false; D])
                        .map_err(|e| GasError::Invalid(format!("the tube: {e}")))?;
                Self::new(kernel, domain, settings, same_dimension(p))
            }
            InitialGas::Sedov { energy, centre, density, pressure } => {
                let blast = sedov_taylor::Blast {
                    min,
                    max,
                    centre: centre.as_ref().map_or(Vector::zeros(), |c| Vector::from_fn(|k| c[k])),
                    energy: *energy,
                    density: *density,
                    pressure: *pressure,
                };
                Self::new(kernel, open, settings, sedov_taylor::particles(kernel, &blast, dx, gamma, hfact))
            }
            InitialGas::Noh { density, speed, pressure_ratio } => {
                let p = noh::particles(kernel, min, max, dx, *density, *speed, *pressure_ratio, gamma, hfact);
                Self::new(kernel, open, settings, p)
            }
            InitialGas::Gresho {} => {
                let box2 = Domain::<2>::new(Vector::new([min[0], min[1]]), Vector::new([max[0], max[1]]), [true, true])
                    .map_err(|e| GasError::Invalid(format!("the box: {e}")))?;
                let p = gresho_chan1990::particles(kernel, &box2, dx, gamma, hfact);
                let mut sim = Self::new(kernel, open, settings, same_dimension(p))?;
                sim.set_pressure(|x| gresho_chan1990::pressure_at(&box2, Vector::new([x[0], x[1]])))?;
                Ok(sim)
            }
            InitialGas::Evrard { mass, radius, energy } => {
                let constant = settings.gravity.map_or(1.0, |g| g.constant);
                let sphere = evrard1988::Sphere { mass: *mass, radius: *radius, energy: *energy, constant };
                Self::new(kernel, open, settings, same_dimension(sphere.particles(dx, hfact)))
            }
            InitialGas::Polytrope { mass, radius, relaxation } => {
                let constant = settings.gravity.map_or(1.0, |g| g.constant);
                let star = lane_emden::Polytrope { mass: *mass, radius: *radius, constant };
                let mut sim = Self::new(kernel, open, settings, same_dimension(star.particles(dx, hfact)))?;
                sim.relax(&star.relaxation(*relaxation), progress)?;
                Ok(sim)
            }
            InitialGas::KelvinHelmholtz { .. } => {
                let layer = scene
                    .initial
                    .shear_layer()
                    .ok_or_else(|| GasError::Invalid("not a kelvin-helmholtz scene".into()))?;
                let p = layer.particles(dx, gamma, hfact);
                let mut sim = Self::new(kernel, open, settings, same_dimension(p))?;
                sim.set_pressure(|_| layer.pressure)?;
                Ok(sim)
            }
        }
    }
}
