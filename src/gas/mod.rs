//! Compressible SPH for astrophysical gas dynamics: an ideal gas with
//! adaptive smoothing lengths, the energy equation, and shock-capturing
//! dissipation with switches, as Phantom and SWIFT's SPH schemes run it
//! (Price 2012, J. Comput. Phys. 231, 759, the formulation followed here).
//!
//! Kick–drift–kick leapfrog with individual time steps in power-of-two bins
//! ([`crate::integrate::time_bins`], with the limiter of
//! [`crate::integrate::saitoh_makino2009`]; one bin is a
//! global step). One span, from one synchronisation point to the next:
//! ```text
//! [x, v, u, α and their rates at t, every particle due]
//!   ─► each particle's step: the longest power-of-two fraction of the span within
//!        min(cfl h_i/v_sig,i, force √(h_i/|a_i|), cfl u_i/|du_i/dt| where it cools)
//!   ─► kick ½ step: v, u, α
//!   ─► substeps, to where the earliest step ends:
//!        drift every particle: x += v δt, ρ and h predicted by its ∇·v
//!        predict v, u, α of every particle to now
//!        for the particles due now: h_i, ρ_i, Ω_i (springel_hernquist2002)
//!          ─► P = (γ−1)ρu, c = √(γP/ρ) ─► ∇·v, |∇×v| ─► accelerations, du/dt, dα/dt
//!          ─► kick ½ step: v, u, α ─► the next step, limited to 2^limiter times any
//!             neighbour's; neighbours stepping longer are woken
//!          ─► kick ½ step
//! ```
//! The signal speed of the Courant condition is Phantom's (Price et al.
//! 2018), `v_sig,i = max_j (max(c_i, c_j) − 2 min(0, v_ij·r̂_ij))`, with the
//! neighbour's sound speed so that gas ahead of a shock steps as the shocked
//! gas does.
//! The pair terms, with `F_ij(h) ` the kernel's `dW/dr` at smoothing length
//! `h` (`∇_i W = r̂_ij F`), over neighbours within `max(H_i, H_j)`:
//! ```text
//! a_i     = −Σ_j m_j [P_i/(Ω_i ρ_i²) F_ij(h_i) + P_j/(Ω_j ρ_j²) F_ij(h_j)] r̂_ij − Σ_j m_j Π_ij F̄_ij r̂_ij
//! du_i/dt =  P_i/(Ω_i ρ_i²) Σ_j m_j (v_ij·r̂_ij) F_ij(h_i) + ½ Σ_j m_j Π_ij (v_ij·r̂_ij) F̄_ij + conduction
//! ```
//! with `F̄ = ½(F(h_i) + F(h_j))` and Monaghan's (1992) viscosity
//! `Π_ij = (−α_ij c̄ μ + 2α_ij μ²)/ρ̄` for approaching pairs, `μ = h̄ v_ij·r_ij/(r² +
//! 0.01 h̄²)`, `α_ij = ½(α_i + α_j)` from the switch of
//! [`morris_monaghan1997`], times the [`balsara1995`] limiter if chosen; the
//! conductivity is [`price2008`]'s. In pressure–energy SPH
//! ([`GasSettings::formulation`]) the pressure terms are [`hopkins2013`]'s:
//! `m_j k_i (u_j − ǔ_i)` in place of `m_j P_i/(Ω_i ρ_i²)`. Every pair term is antisymmetric, so
//! momentum is conserved to round-off and the total energy to the
//! integrator's accuracy (tests). Each particle sums its own neighbours in
//! the order of their ids, found by searches at each particle's own scale
//! ([`crate::neighbours::for_each_level`]): the same bits for any number of
//! threads or ranks.

pub mod balsara1995;
pub mod build;
pub mod cullen_dehnen2010;
mod distributed;
pub mod gingold_monaghan1977;
pub mod hopkins2013;
pub mod morris_monaghan1997;
mod pair_terms;
pub mod price2008;
pub mod problems;
pub mod self_gravity;
mod state;

use crate::comm::OneRank;
use crate::domain::Domain;
use crate::fields::FieldMut;
pub use crate::integrate::time_bins::{DEFAULT_LIMITER, DEFAULT_TIME_BINS, MAX_TIME_BINS};
use crate::integrate::{saitoh_makino2009, time_bins};
use crate::kernels::{Kernel, ScaledKernel};
use crate::math::Vector;
use crate::neighbours::{
    LevelSearches, NeighbourLists, Reach, SearchError, Whole, fill_adaptive_lists_in_levels,
    fill_symmetric_lists_of_rows,
};
pub use crate::physics::pressure::GasFormulation;
use crate::physics::springel_hernquist2002::{
    self as grad_h, Among, SUPPORT_PER_H, SmoothingLengthError, SmoothingLengthSettings, Unsolved,
};
pub use crate::physics::viscosity::ViscositySwitch;
use distributed::GasRanks;
pub use distributed::{GasDistributed, GatheredGas};
use pair_terms::{Pass, Thermal, VelocityGradients};
use rayon::prelude::*;
use std::fmt;

/// The scheme's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GasSettings {
    /// The ratio of specific heats `γ > 1`.
    pub gamma: f64,
    /// How the smoothing lengths are found (`η`, tolerance).
    pub smoothing: SmoothingLengthSettings,
    /// The Courant factor on the signal speed.
    pub cfl: f64,
    /// The force condition's factor: `dt ≤ force √(h/|a|)`.
    pub force: f64,
    /// The viscosity switch's floor `α_min` (the fixed `α` without a switch).
    pub alpha_min: f64,
    /// The viscosity switch's ceiling `α_max`.
    pub alpha_max: f64,
    /// The viscosity switch; without one `α = alpha_max` throughout.
    pub switch: ViscositySwitch,
    /// The Balsara (1995) limiter on the viscosity.
    pub balsara: bool,
    /// The artificial conductivity's `α_u` (0: none).
    pub conductivity: f64,
    /// With a viscosity switch, `α_u` of a pair times
    /// [`price2008::shock_limiter`] of the larger of its viscosities' `α`:
    /// no conduction where the switch has found a shock.
    pub conductivity_limiter: bool,
    /// Evolve the entropy function `A = P/ρ^γ` instead of `u` (as GADGET-2
    /// does): `dA/dt = (γ − 1)/ρ^(γ−1) · (du/dt of the dissipation)`, so that
    /// `A` is constant, exactly, wherever the flow is adiabatic; the total
    /// energy is then conserved to the accuracy of the density estimate only.
    pub entropy: bool,
    /// The pressure force's discretisation: the standard density–energy
    /// SPH or pressure–energy SPH ([`hopkins2013`]).
    pub formulation: GasFormulation,
    /// Self-gravity (3D), or none.
    pub gravity: Option<SelfGravity>,
    /// The number of power-of-two time bins of individual time steps (1: one
    /// global step), see [`crate::integrate::time_bins`].
    pub time_bins: u32,
    /// The limiter's level difference: a particle's step is at most
    /// `2^limiter` times its neighbours' ([`crate::integrate::saitoh_makino2009`]).
    pub limiter: u32,
}

/// Self-gravity of a gas: the tree's forces, softened by each particle's
/// kernel at its own smoothing length, with the adaptive-softening term of
/// Price & Monaghan (2007); see [`self_gravity`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfGravity {
    /// The gravitational constant `G > 0`.
    pub constant: f64,
    /// The tree's opening angle `θ` in `[0, 1]` (0: direct summation).
    pub theta: f64,
}

impl Default for GasSettings {
    fn default() -> Self {
        Self {
            gamma: 1.4,
            smoothing: SmoothingLengthSettings::default(),
            cfl: 0.3,
            force: 0.25,
            alpha_min: 0.1,
            alpha_max: 1.0,
            switch: ViscositySwitch::MorrisMonaghan1997,
            balsara: false,
            conductivity: 1.0,
            conductivity_limiter: true,
            entropy: false,
            formulation: GasFormulation::DensityEnergy,
            gravity: None,
            time_bins: DEFAULT_TIME_BINS,
            limiter: DEFAULT_LIMITER,
        }
    }
}

/// The particles of a gas: what the scheme evolves.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GasParticles<const D: usize> {
    /// Positions.
    pub position: Vec<Vector<D>>,
    /// Velocities.
    pub velocity: Vec<Vector<D>>,
    /// Masses.
    pub mass: Vec<f64>,
    /// Specific internal energies `u`.
    pub internal_energy: Vec<f64>,
    /// Particles held in place with their state (a boundary), still felt by the others.
    pub fixed: Vec<bool>,
    /// Smoothing lengths `h` (support `H = 2h`); on input, the first guesses.
    pub smoothing_length: Vec<f64>,
    /// Stable ids, distinct (`0, 1, …` in the order of [`push`](Self::push)).
    pub id: Vec<u64>,
}

impl<const D: usize> GasParticles<D> {
    /// The number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds a moving particle at `x` with velocity `v`, mass `m`, specific
    /// internal energy `u` and first-guess smoothing length `h`.
    pub fn push(&mut self, x: Vector<D>, v: Vector<D>, m: f64, u: f64, h: f64) {
        self.position.push(x);
        self.velocity.push(v);
        self.mass.push(m);
        self.internal_energy.push(u);
        self.fixed.push(false);
        self.smoothing_length.push(h);
        self.id.push(self.id.len() as u64);
    }
}

/// Why the gas cannot be set up or stepped.
#[derive(Clone, Debug, PartialEq)]
pub enum GasError {
    /// A setting or a particle's value is out of range.
    Invalid(String),
    /// The smoothing lengths could not be found.
    SmoothingLength(SmoothingLengthError),
    /// The search refused the positions or the radius.
    Search(SearchError),
    /// Another rank failed; its failure is the one reported.
    Elsewhere,
    /// A failure on another rank, as this rank learns of it.
    OnRank {
        /// The rank that failed.
        rank: usize,
        /// Its message.
        message: String,
    },
    /// The caller asked the work to stop (a signal, through a progress
    /// callback).
    Interrupted,
    /// The run became non-physical (negative energy, non-finite values).
    Unphysical {
        /// Simulated time.
        time: f64,
        /// What happened.
        what: String,
    },
}

impl fmt::Display for GasError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GasError::Invalid(what) => write!(f, "{what}"),
            GasError::SmoothingLength(e) => write!(f, "{e}"),
            GasError::Search(e) => write!(f, "neighbour search: {e}"),
            GasError::Elsewhere => write!(f, "another rank failed"),
            GasError::OnRank { rank, message } => write!(f, "rank {rank}: {message}"),
            GasError::Interrupted => write!(f, "interrupted"),
            GasError::Unphysical { time, what } => write!(f, "at t = {time}: {what}; try a smaller cfl"),
        }
    }
}

impl std::error::Error for GasError {}

/// A gas in a box, stepped in time.
#[derive(Clone, Debug)]
pub struct GasSimulation<K: Kernel, const D: usize> {
    kernel: K,
    domain: Domain<D>,
    settings: GasSettings,
    /// The particles.
    pub particles: GasParticles<D>,
    /// `ρ_i` (summation at `h_i`).
    pub density: Vec<f64>,
    /// `Ω_i`, the grad-h correction.
    pub omega: Vec<f64>,
    /// `P_i = (γ − 1) ρ_i u_i`; in the pressure–energy scheme the smoothed
    /// pressure `P̄_i = (γ − 1) ρ_i ū_i`.
    pub pressure: Vec<f64>,
    /// `c_i = √(γ P_i/ρ_i)`.
    pub sound_speed: Vec<f64>,
    /// The viscosity parameters `α_i`.
    pub alpha: Vec<f64>,
    /// `∇·v_i`.
    pub divergence: Vec<f64>,
    /// `|∇×v_i|`.
    pub curl: Vec<f64>,
    /// The entropy functions `A_i = P_i/ρ_i^γ` the entropy variant evolves
    /// (empty otherwise).
    pub entropy: Vec<f64>,
    /// The pressure–energy scheme's smoothed energies `ū_i = P̄_i/((γ − 1) ρ_i)`
    /// and grad-h terms `ǔ_i` ([`hopkins2013`]; empty in the standard scheme).
    pub smoothed_energy: Vec<f64>,
    /// See [`smoothed_energy`](Self::smoothed_energy).
    pub energy_correction: Vec<f64>,
    /// The gravitational potentials `Φ_i` per unit mass, with `G` and the
    /// particle's own kernel (zero without self-gravity).
    pub potential: Vec<f64>,
    /// The adaptive-softening terms `ζ_i/Ω_i` (with self-gravity).
    softening_term: Vec<f64>,
    /// Each particle's current step: its first tick in the span, and its
    /// length in ticks (both 0 between spans, when every particle is due).
    step_start: Vec<u64>,
    step_ticks: Vec<u64>,
    /// What the last span did, over every rank.
    pub last_span: SpanReport,
    /// The particle updates since this simulation began (or was restored),
    /// over every rank.
    pub updates: u64,
    /// The substeps since this simulation began (or was restored).
    pub substeps: u64,
    /// Wall-clock seconds in each part of the steps so far (this rank's).
    pub timings: GasTimings,
    /// The softened gravity of the kernel (with self-gravity).
    softening: Option<std::sync::Arc<crate::gravity::Softening>>,
    rates: Rates<D>,
    /// The velocities, thermal variables and viscosities at the end of a
    /// step, predicted for its rates.
    predicted: Predicted<D>,
    lists: NeighbourLists,
    /// The level searches of the last smoothing-length solve and lists,
    /// whose memory (and, at the same radius, cell order) the next ones reuse.
    levels: LevelSearches<D>,
    /// Copies of other ranks' particles after the owned ones, during a step.
    ghosts: usize,
    /// The whole set across ranks, which sizes the searches' cells (`None`:
    /// these particles are the whole).
    whole: Option<Whole<D>>,
    /// Simulated time.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
}

/// Wall-clock seconds spent in each part of the gas's steps so far.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GasTimings {
    /// The smoothing lengths: their candidates' search, the Newton–Raphson
    /// densities and the velocity gradients over the same candidates.
    pub smoothing: f64,
    /// The ghosts' solved values from their owners, pressures and sound
    /// speeds, and the symmetric neighbour lists of the force loop.
    pub lists: f64,
    /// The per-particle factors and the pair forces, energy and switch rates.
    pub forces: f64,
    /// Self-gravity: the tree, its walk and the softening terms.
    pub gravity: f64,
    /// The rest of a step: time bins, kicks, drifts, predictions, checks and
    /// the ranks' exchanges of ghosts.
    pub integrate: f64,
}

impl GasTimings {
    /// The parts, named, for a printed split (self-gravity only where the
    /// scene has it).
    pub fn parts(&self, self_gravity: bool) -> Vec<(&'static str, f64)> {
        let mut parts = vec![
            ("smoothing lengths and densities", self.smoothing),
            ("force lists", self.lists),
            ("forces", self.forces),
        ];
        if self_gravity {
            parts.push(("self-gravity", self.gravity));
        }
        parts.push(("integration", self.integrate));
        parts
    }

    fn computed(&self) -> f64 {
        self.smoothing + self.lists + self.forces + self.gravity
    }
}

/// What one span of individual time steps did, over every rank.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpanReport {
    /// The moving particles of each bin at the span's start (bin 0 steps the
    /// whole span, bin `k` a `2^−k` of it).
    pub occupancy: Vec<u64>,
    /// The substeps.
    pub substeps: u64,
    /// The particle updates (moving particles whose forces were computed).
    pub updates: u64,
}

/// The rates of every particle.
#[derive(Clone, Debug, Default, PartialEq)]
struct Rates<const D: usize> {
    acceleration: Vec<Vector<D>>,
    energy: Vec<f64>,
    /// The part of `du/dt` from viscosity and conduction.
    heating: Vec<f64>,
    alpha: Vec<f64>,
    /// The largest signal speed over the neighbours.
    signal: Vec<f64>,
}

impl<const D: usize> Rates<D> {
    fn zeros(n: usize) -> Self {
        Self {
            acceleration: vec![Vector::zeros(); n],
            energy: vec![0.0; n],
            heating: vec![0.0; n],
            alpha: vec![0.0; n],
            signal: vec![0.0; n],
        }
    }
}

/// The rates of one particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Rate<const D: usize> {
    acceleration: Vector<D>,
    energy: f64,
    heating: f64,
    alpha: f64,
    signal: f64,
}

/// What a rate evaluation is given besides the positions.
#[derive(Clone, Debug, Default, PartialEq)]
struct Predicted<const D: usize> {
    velocity: Vec<Vector<D>>,
    /// `u`, or `A` in the entropy variant (see [`Thermal`]).
    thermal: Vec<f64>,
    alpha: Vec<f64>,
}

impl<K: Kernel, const D: usize> GasSimulation<K, D> {
    /// A gas of `particles` in `domain`; finds the smoothing lengths,
    /// densities and rates of the start. Particles without ids get
    /// `0, 1, …` in their order.
    pub fn new(
        kernel: K,
        domain: Domain<D>,
        settings: GasSettings,
        mut particles: GasParticles<D>,
    ) -> Result<Self, GasError> {
        check_settings(&settings)?;
        if settings.gravity.is_some() && D != 3 {
            return Err(GasError::Invalid(format!("self-gravity is 3D; this gas is {D}D")));
        }
        let n = particles.len();
        if particles.id.is_empty() {
            particles.id = (0..n as u64).collect();
        }
        for (name, len) in [
            ("velocity", particles.velocity.len()),
            ("mass", particles.mass.len()),
            ("internal_energy", particles.internal_energy.len()),
            ("fixed", particles.fixed.len()),
            ("smoothing_length", particles.smoothing_length.len()),
            ("id", particles.id.len()),
        ] {
            if len != n {
                return Err(GasError::Invalid(format!("{len} values of {name} for {n} particles")));
            }
        }
        let mut sorted = particles.id.clone();
        sorted.sort_unstable();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(GasError::Invalid(format!("the id {} is given to two particles", w[0])));
        }
        for i in 0..n {
            let (m, u) = (particles.mass[i], particles.internal_energy[i]);
            let finite = m.is_finite() && u.is_finite() && particles.velocity[i].is_finite();
            if !(finite && m > 0.0 && u >= 0.0) {
                return Err(GasError::Invalid(format!(
                    "particle {i}: mass {m} must be positive, internal energy {u} non-negative, all finite"
                )));
            }
        }
        // Morris & Monaghan's α starts high and decays where nothing is
        // compressed; Cullen & Dehnen's starts low and rises ahead of a shock.
        let alpha = match settings.switch {
            ViscositySwitch::CullenDehnen2010 => vec![settings.alpha_min; n],
            _ => vec![settings.alpha_max; n],
        };
        let pressure_energy = settings.formulation == GasFormulation::PressureEnergy;
        let mut sim = Self {
            kernel,
            domain,
            settings,
            particles,
            density: vec![0.0; n],
            omega: vec![0.0; n],
            pressure: vec![0.0; n],
            sound_speed: vec![0.0; n],
            alpha,
            divergence: vec![0.0; n],
            curl: vec![0.0; n],
            entropy: Vec::new(),
            smoothed_energy: if pressure_energy { vec![0.0; n] } else { Vec::new() },
            energy_correction: if pressure_energy { vec![0.0; n] } else { Vec::new() },
            potential: vec![0.0; n],
            softening_term: vec![0.0; n],
            step_start: vec![0; n],
            step_ticks: vec![0; n],
            last_span: SpanReport::default(),
            updates: 0,
            substeps: 0,
            timings: GasTimings::default(),
            softening: settings.gravity.map(|_| std::sync::Arc::new(crate::gravity::Softening::new(kernel))),
            rates: Rates::zeros(n),
            predicted: Predicted::default(),
            lists: NeighbourLists::new(),
            levels: LevelSearches::default(),
            ghosts: 0,
            whole: None,
            time: 0.0,
            steps: 0,
        };
        sim.rates_of_current_state()?;
        Ok(sim)
    }

    /// Sets every particle's internal energy to give the pressure
    /// `pressure(x_i)` at its SPH density, `u_i = P(x_i)/((γ − 1) ρ_i)`, and
    /// evaluates the rates again: a set-up in pressure equilibrium starts
    /// without the pressure noise of the density estimate.
    pub fn set_pressure(&mut self, pressure: impl Fn(Vector<D>) -> f64) -> Result<(), GasError> {
        let g = self.settings.gamma;
        let p = &mut self.particles;
        for i in 0..p.len() {
            let value = pressure(p.position[i]);
            if !(value.is_finite() && value >= 0.0) {
                return Err(GasError::Invalid(format!("particle {i}: the pressure {value} must be finite and ≥ 0")));
            }
            p.internal_energy[i] = value / ((g - 1.0) * self.density[i]);
        }
        self.rates_of_current_state()
    }

    /// Sets every particle on the adiabat `P = K ρ^γ` at its SPH density,
    /// `u_i = K ρ_i^(γ−1)/(γ − 1)`, and evaluates the rates again: a
    /// polytrope in equilibrium at the densities SPH sees.
    pub fn set_adiabat(&mut self, adiabat: f64) -> Result<(), GasError> {
        if !(adiabat.is_finite() && adiabat > 0.0) {
            return Err(GasError::Invalid(format!("the adiabat K = {adiabat} must be positive and finite")));
        }
        let g = self.settings.gamma;
        for (u, rho) in self.particles.internal_energy.iter_mut().zip(&self.density) {
            *u = adiabat * rho.powf(g - 1.0) / (g - 1.0);
        }
        self.rates_of_current_state()
    }

    /// The rates of the current velocities, internal energies and
    /// viscosities (in one process), and in the entropy variant `A_i` from
    /// `u_i` and `ρ_i`.
    fn rates_of_current_state(&mut self) -> Result<(), GasError> {
        self.step_start.fill(0);
        self.step_ticks.fill(0);
        self.predicted = Predicted {
            velocity: self.particles.velocity.clone(),
            thermal: self.particles.internal_energy.clone(),
            alpha: self.alpha.clone(),
        };
        self.compute_rates(Thermal::Energy, &mut OneRank, 0)?;
        if self.settings.switch == ViscositySwitch::CullenDehnen2010 {
            // Cullen & Dehnen's d(∇·v)/dt reads the accelerations: again, with the first's.
            self.compute_rates(Thermal::Energy, &mut OneRank, 0)?;
        }
        if self.settings.entropy {
            let g = self.settings.gamma;
            let u = &self.particles.internal_energy;
            self.entropy = u.iter().zip(&self.density).map(|(u, rho)| (g - 1.0) * u / rho.powf(g - 1.0)).collect();
        }
        Ok(())
    }

    /// The rate of the evolved thermal variable of particle `i`: `du/dt`, or
    /// in the entropy variant `dA/dt = (γ − 1) ρ^(1−γ) · heating`.
    fn thermal_rate(&self, i: usize) -> f64 {
        if self.settings.entropy {
            let g = self.settings.gamma;
            (g - 1.0) * self.rates.heating[i] / self.density[i].powf(g - 1.0)
        } else {
            self.rates.energy[i]
        }
    }

    /// The settings.
    pub fn settings(&self) -> &GasSettings {
        &self.settings
    }

    /// The box.
    pub fn domain(&self) -> &Domain<D> {
        &self.domain
    }

    /// The longest step particle `i`'s own criteria allow (infinite for a
    /// fixed particle): the Courant condition on its signal speed, the force
    /// condition, and, where it cools, a `cfl` fraction of its cooling time.
    fn desired_dt(&self, i: usize) -> f64 {
        let (s, p, r) = (&self.settings, &self.particles, &self.rates);
        if p.fixed[i] {
            return f64::INFINITY;
        }
        let h = p.smoothing_length[i];
        let courant = if r.signal[i] > 0.0 { s.cfl * h / r.signal[i] } else { f64::INFINITY };
        let a = r.acceleration[i].norm();
        let force = if a > 0.0 { s.force * (h / a).sqrt() } else { f64::INFINITY };
        let cooling = if r.energy[i] < 0.0 { s.cfl * p.internal_energy[i] / -r.energy[i] } else { f64::INFINITY };
        courant.min(force).min(cooling)
    }

    /// The smallest of `values` over the ranks.
    fn smallest(ranks: &dyn GasRanks<K, D>, value: f64) -> f64 {
        let mut negative = [-value];
        ranks.max(&mut negative);
        -negative[0]
    }

    /// The next span (see [`crate::integrate::time_bins`]): with one bin, the global step.
    pub fn next_dt(&self, end_time: f64) -> f64 {
        self.next_span(end_time, &OneRank)
    }

    /// [`next_dt`](Self::next_dt) over every rank's particles.
    fn next_span(&self, end_time: f64, ranks: &dyn GasRanks<K, D>) -> f64 {
        let n = self.particles.len();
        let desired = (0..n).map(|i| self.desired_dt(i));
        let (shortest, longest) =
            desired.filter(|d| d.is_finite()).fold((f64::INFINITY, 0.0f64), |(lo, hi), d| (lo.min(d), hi.max(d)));
        let shortest = Self::smallest(ranks, shortest);
        let mut longest = [longest];
        ranks.max(&mut longest);
        // Nothing moves, or nothing limits the step: what is left.
        let longest = if shortest.is_finite() { longest[0] } else { f64::INFINITY };
        time_bins::span(shortest, longest, self.settings.time_bins, end_time - self.time)
    }

    /// One span of individual time steps towards `end_time` (with one bin, a
    /// kick–drift–kick step); returns its length. Runs on a worker of the
    /// current rayon pool (the caller waits once, not once per parallel pass).
    pub fn step(&mut self, end_time: f64) -> Result<f64, GasError> {
        rayon::scope(|_| self.step_with(end_time, &mut OneRank))
    }

    /// [`step`](Self::step) of this rank's particles, with the others'
    /// through `ranks` (collective).
    fn step_with(&mut self, end_time: f64, ranks: &mut dyn GasRanks<K, D>) -> Result<f64, GasError> {
        let (start, computed) = (std::time::Instant::now(), self.timings.computed());
        let result = self.span_with(end_time, ranks);
        // The step's time outside the timed computations.
        self.timings.integrate += start.elapsed().as_secs_f64() - (self.timings.computed() - computed);
        result
    }

    /// One span of individual steps (see [`step_with`](Self::step_with)).
    fn span_with(&mut self, end_time: f64, ranks: &mut dyn GasRanks<K, D>) -> Result<f64, GasError> {
        let span = self.next_span(end_time, ranks);
        if !(span > 0.0 && span.is_finite()) {
            return Err(GasError::Unphysical { time: self.time, what: format!("the time step is {span}") });
        }
        let bins = self.settings.time_bins;
        let total = 1u64 << (bins - 1);
        let tick = span / total as f64;
        // Every particle is due: its first step of the span, and its opening kick.
        let n = self.particles.len();
        let mut occupancy = vec![0.0; bins as usize];
        for i in 0..n {
            self.step_start[i] = 0;
            self.step_ticks[i] = 0;
            if !self.particles.fixed[i] {
                let ticks = time_bins::next_ticks(self.desired_dt(i), tick, 0, total);
                self.step_ticks[i] = ticks;
                occupancy[time_bins::bin_of(ticks, total)] += 1.0;
            }
        }
        self.kick_opening((0..n).collect(), tick);
        let mut report = SpanReport { occupancy: sum_over_ranks(ranks, occupancy), ..Default::default() };
        let mut updates = 0u64;
        let mut now = 0u64;
        while now < total {
            let p = &self.particles;
            let due = (0..p.len()).filter(|&i| !p.fixed[i]).map(|i| self.step_start[i] + self.step_ticks[i]).min();
            let next = Self::smallest(ranks, due.map_or(total as f64, |t| t as f64)) as u64;
            self.drift((next - now) as f64 * tick);
            now = next;
            self.predict(now, tick);
            let p = &self.particles;
            let lost = (0..p.len()).find(|&i| !p.position[i].is_finite()).map(|i| GasError::Unphysical {
                time: self.time + now as f64 * tick,
                what: format!("particle {} is at {:?}", p.id[i], p.position[i]),
            });
            ranks.agree_on(lost.map_or(Ok(()), Err))?;
            updates += self.substep(now, total, tick, ranks)?;
            report.substeps += 1;
        }
        report.updates = sum_over_ranks(ranks, vec![updates as f64])[0];
        self.updates += report.updates;
        self.substeps += report.substeps;
        self.last_span = report;
        self.time += span;
        self.steps += 1;
        Ok(span)
    }

    /// `(α_min, α_max, whether α is kicked by its rate)`: Morris & Monaghan's
    /// `dα/dt` is integrated with the particle; Cullen & Dehnen's `α` is set
    /// at each step's start instead.
    fn kicked_alpha(&self) -> (f64, f64, bool) {
        let s = &self.settings;
        (s.alpha_min, s.alpha_max, s.switch == ViscositySwitch::MorrisMonaghan1997)
    }

    /// Moves every moving particle by `v dt` (the velocity of its opening
    /// kick), and predicts its density and smoothing length by its last
    /// `∇·v`, `dρ/dt = −ρ ∇·v` with `ρ h^D` held (as GADGET and SWIFT drift
    /// them): what its neighbours read until it is due, and the first guess
    /// of its next smoothing length.
    fn drift(&mut self, dt: f64) {
        let p = &mut self.particles;
        for i in 0..p.len() {
            if !p.fixed[i] {
                p.position[i] = self.domain.wrap(p.position[i] + p.velocity[i] * dt);
                let compression = (-self.divergence[i] * dt).exp();
                self.density[i] *= compression;
                p.smoothing_length[i] /= compression.powf(1.0 / D as f64);
            }
        }
    }

    /// The velocities, thermal variables and viscosities of every particle
    /// predicted to tick `now` from their opening kicks: at a step's end, what
    /// its closing kick will start from.
    fn predict(&mut self, now: u64, tick: f64) {
        let (lo, hi, switch) = self.kicked_alpha();
        let n = self.particles.len();
        let thermal_rates: Vec<f64> = (0..n).map(|i| self.thermal_rate(i)).collect();
        let p = &self.particles;
        let thermal = if self.settings.entropy { &self.entropy } else { &p.internal_energy };
        let mut predicted =
            Predicted { velocity: p.velocity.clone(), thermal: thermal.clone(), alpha: self.alpha.clone() };
        for i in (0..n).filter(|&i| !p.fixed[i]) {
            let length = self.step_ticks[i] as f64 * tick;
            let lead = (now - self.step_start[i]) as f64 * tick - 0.5 * length;
            predicted.velocity[i] += self.rates.acceleration[i] * lead;
            predicted.thermal[i] += thermal_rates[i] * lead;
            if switch {
                predicted.alpha[i] = (self.alpha[i] + self.rates.alpha[i] * lead).clamp(lo, hi);
            }
        }
        self.predicted = predicted;
    }

    /// The opening half kicks of the particles `starting` (moving ones, whose
    /// `step_ticks` are set): `v`, the thermal variable and `α` by half their
    /// step's rates.
    fn kick_opening(&mut self, starting: Vec<usize>, tick: f64) {
        let (lo, hi, switch) = self.kicked_alpha();
        for i in starting {
            if self.particles.fixed[i] {
                continue;
            }
            let half = 0.5 * (self.step_ticks[i] as f64 * tick);
            let rate = self.thermal_rate(i);
            self.particles.velocity[i] += self.rates.acceleration[i] * half;
            if self.settings.entropy {
                self.entropy[i] += rate * half;
            } else {
                self.particles.internal_energy[i] += rate * half;
            }
            if switch {
                self.alpha[i] = (self.alpha[i] + self.rates.alpha[i] * half).clamp(lo, hi);
            } else if self.settings.switch == ViscositySwitch::CullenDehnen2010 {
                // The step's α, from the α_loc of its start (held in the rate's place).
                let (h, c) = (self.particles.smoothing_length[i], self.sound_speed[i]);
                self.alpha[i] = cullen_dehnen2010::next_alpha(self.alpha[i], self.rates.alpha[i], 2.0 * half, h, c);
            }
        }
    }

    /// One substep at tick `now` (collective): the rates of the particles due
    /// now, their closing kicks, their next steps under the limiter (which
    /// may wake neighbours), and their opening kicks. Returns the moving
    /// particles updated on this rank.
    fn substep(&mut self, now: u64, total: u64, tick: f64, ranks: &mut dyn GasRanks<K, D>) -> Result<u64, GasError> {
        let thermal = if self.settings.entropy { Thermal::Entropy } else { Thermal::Energy };
        let mut largest_h = [self.particles.smoothing_length.iter().copied().fold(0.0, f64::max)];
        ranks.max(&mut largest_h);
        ranks.attach_ghosts(self, grad_h::first_reach(largest_h[0]));
        let computed = self.rates_among_ghosts(thermal, ranks, now);
        let result = match ranks.agree_on(computed) {
            Ok(()) => {
                let closed = self.close_and_reopen(now, total, tick, ranks);
                let updated = *closed.as_ref().unwrap_or(&0);
                ranks.agree_on(closed.map(|_| ())).map(|()| updated)
            }
            Err(e) => Err(e),
        };
        ranks.detach_ghosts(self);
        result
    }

    /// With the ghosts attached, after the rates of tick `now`: closes the
    /// steps that end now, and opens the next ones (see [`substep`](Self::substep)).
    fn close_and_reopen(
        &mut self,
        now: u64,
        total: u64,
        tick: f64,
        ranks: &mut dyn GasRanks<K, D>,
    ) -> Result<u64, GasError> {
        let owned = self.particles.len() - self.ghosts;
        let due: Vec<usize> = (0..owned)
            .filter(|&i| !self.particles.fixed[i] && self.step_start[i] + self.step_ticks[i] == now)
            .collect();
        let (lo, hi, switch) = self.kicked_alpha();
        let (g, entropy) = (self.settings.gamma, self.settings.entropy);
        let mut failure = None;
        for &i in &due {
            let half = 0.5 * (self.step_ticks[i] as f64 * tick);
            let rate = self.thermal_rate(i);
            let p = &mut self.particles;
            p.velocity[i] += self.rates.acceleration[i] * half;
            if entropy {
                self.entropy[i] += rate * half;
                p.internal_energy[i] = self.entropy[i] * self.density[i].powf(g - 1.0) / (g - 1.0);
            } else {
                p.internal_energy[i] += rate * half;
            }
            if switch {
                self.alpha[i] = (self.alpha[i] + self.rates.alpha[i] * half).clamp(lo, hi);
            }
            let finite = p.velocity[i].is_finite() && p.position[i].is_finite();
            if !(finite && p.internal_energy[i] > 0.0) && failure.is_none() {
                failure = Some(GasError::Unphysical {
                    time: self.time + now as f64 * tick,
                    what: format!(
                        "particle {} has internal energy {} and velocity {:?}",
                        p.id[i], p.internal_energy[i], p.velocity[i]
                    ),
                });
            }
        }
        if let Some(e) = failure {
            return Err(e);
        }
        let updated = due.len() as u64;
        if now == total {
            return Ok(updated);
        }
        // The next steps by each particle's criteria, then the limiter: what
        // every due particle allows its neighbours, the ghosts' back to their owners.
        let next: Vec<u64> = due.iter().map(|&i| time_bins::next_ticks(self.desired_dt(i), tick, now, total)).collect();
        let mut allowed = vec![f64::INFINITY; self.particles.len()];
        let levels = self.settings.limiter;
        for (&i, &ticks) in due.iter().zip(&next) {
            let most = saitoh_makino2009::allowed_for_neighbours(ticks, levels) as f64;
            for &j in self.lists.neighbours(i) {
                let j = j as usize;
                allowed[j] = allowed[j].min(most);
            }
        }
        ranks.return_min(&mut allowed);
        for (&i, &ticks) in due.iter().zip(&next) {
            self.step_start[i] = now;
            self.step_ticks[i] = if allowed[i] < ticks as f64 { allowed[i] as u64 } else { ticks };
        }
        self.kick_opening(due, tick);
        // Woken particles: their steps end sooner, their opening kicks shrink to match.
        for i in (0..owned).filter(|&i| !self.particles.fixed[i] && allowed[i].is_finite()) {
            let (start, ticks) = (self.step_start[i], self.step_ticks[i]);
            if start == now {
                continue;
            }
            if let Some(end) = saitoh_makino2009::woken_end(start, ticks, now, allowed[i] as u64) {
                let taken_back = 0.5 * ((start + ticks - end) as f64 * tick);
                let rate = self.thermal_rate(i);
                self.particles.velocity[i] -= self.rates.acceleration[i] * taken_back;
                if entropy {
                    self.entropy[i] -= rate * taken_back;
                } else {
                    self.particles.internal_energy[i] -= rate * taken_back;
                }
                if switch {
                    self.alpha[i] = (self.alpha[i] - self.rates.alpha[i] * taken_back).clamp(lo, hi);
                }
                self.step_ticks[i] = end - start;
            }
        }
        Ok(updated)
    }

    /// `(kinetic, thermal)` energy of the moving particles.
    pub fn energies(&self) -> (f64, f64) {
        let p = &self.particles;
        (0..p.len()).filter(|&i| !p.fixed[i]).fold((0.0, 0.0), |(k, t), i| {
            (k + 0.5 * p.mass[i] * p.velocity[i].norm_squared(), t + p.mass[i] * p.internal_energy[i])
        })
    }

    /// The gravitational potential energy `½ Σ_i m_i Φ_i` (zero without
    /// self-gravity).
    pub fn potential_energy(&self) -> f64 {
        self.particles.mass.iter().zip(&self.potential).map(|(m, phi)| 0.5 * m * phi).sum()
    }

    /// The total energy: kinetic, thermal and gravitational.
    pub fn total_energy(&self) -> f64 {
        let (kinetic, thermal) = self.energies();
        kinetic + thermal + self.potential_energy()
    }

    /// The total momentum of the moving particles.
    pub fn momentum(&self) -> Vector<D> {
        let p = &self.particles;
        (0..p.len()).filter(|&i| !p.fixed[i]).fold(Vector::zeros(), |s, i| s + p.velocity[i] * p.mass[i])
    }

    /// Smoothing lengths, densities, pressures, and the rates at the current
    /// positions with the predicted velocities, thermal variables and
    /// viscosities: this rank's particles, with ghosts of the others' present
    /// while they are computed (collective).
    fn compute_rates(&mut self, thermal: Thermal, ranks: &mut dyn GasRanks<K, D>, now: u64) -> Result<(), GasError> {
        // The ghosts cover the first round of the smoothing-length search.
        let mut largest_h = [self.particles.smoothing_length.iter().copied().fold(0.0, f64::max)];
        ranks.max(&mut largest_h);
        ranks.attach_ghosts(self, grad_h::first_reach(largest_h[0]));
        let result = self.rates_among_ghosts(thermal, ranks, now);
        ranks.detach_ghosts(self);
        ranks.agree_on(result)
    }

    /// [`compute_rates`](Self::compute_rates) with the ghosts attached, of
    /// the particles due at tick `now` (and the fixed ones, whose densities
    /// their neighbours read); the others keep theirs.
    fn rates_among_ghosts(
        &mut self,
        thermal: Thermal,
        ranks: &mut dyn GasRanks<K, D>,
        now: u64,
    ) -> Result<(), GasError> {
        let s = self.settings;
        let pressure_energy = s.formulation == GasFormulation::PressureEnergy;
        let owned = self.particles.len() - self.ghosts;
        let rows: Vec<usize> =
            (0..owned).filter(|&i| self.particles.fixed[i] || self.step_start[i] + self.step_ticks[i] == now).collect();
        let every = rows.len() == owned;
        let mut clock = std::time::Instant::now();
        let mut lap = || std::mem::replace(&mut clock, std::time::Instant::now()).elapsed().as_secs_f64();
        let (found, gradients) = loop {
            let solved = {
                let p = &self.particles;
                let gather = &*ranks;
                let largest = |x: f64| {
                    let mut value = [x];
                    gather.max(&mut value);
                    value[0]
                };
                let among = Among {
                    owned,
                    rows: if every { None } else { Some(&rows) },
                    ids: &p.id,
                    whole: self.whole,
                    reach: ranks.reach(),
                    largest: &largest,
                };
                // ∇·v and |∇×v| at each solved h, over the solve's candidates:
                // the limiter of the viscosity needs them.
                let gradients = VelocityGradients {
                    kernel: self.kernel,
                    v: &self.predicted.velocity,
                    m: &p.mass,
                    u: pressure_energy.then_some(&self.predicted.thermal[..]),
                };
                grad_h::solve_among(
                    self.kernel,
                    s.smoothing,
                    &self.domain,
                    &p.position,
                    &p.mass,
                    &p.smoothing_length,
                    &among,
                    &gradients,
                    &mut self.levels,
                )
            };
            match solved {
                Ok(found) => break found,
                // Every rank's search reaches beyond its ghosts at once: widen the halo
                // with room to spare, and solve again.
                Err(Unsolved::BeyondReach(radius)) => ranks.widen(self, 2.0 * radius),
                Err(Unsolved::Failed(e)) => return Err(GasError::SmoothingLength(e)),
                Err(Unsolved::Elsewhere) => return Err(GasError::Elsewhere),
            }
        };
        for &i in &rows {
            self.particles.smoothing_length[i] = found.h[i];
            self.density[i] = found.density[i];
            self.omega[i] = found.omega[i];
            if pressure_energy {
                (self.smoothed_energy[i], self.energy_correction[i]) = gradients[i].energies;
            }
        }
        self.timings.smoothing += lap();
        // The ghosts' smoothing lengths, densities and factors, from their owners.
        ranks.share(self);
        if pressure_energy {
            ranks.share_field(FieldMut::Scalar(&mut self.smoothed_energy));
            ranks.share_field(FieldMut::Scalar(&mut self.energy_correction));
        }
        let g = s.gamma;
        let p = &self.particles;
        let energies: Vec<f64>;
        let u = match thermal {
            Thermal::Energy => &self.predicted.thermal,
            Thermal::Entropy => {
                let a = &self.predicted.thermal;
                energies = a.iter().zip(&self.density).map(|(a, rho)| a * rho.powf(g - 1.0) / (g - 1.0)).collect();
                &energies
            }
        };
        let thermal_energy = if pressure_energy { &self.smoothed_energy } else { u };
        self.pressure = self.density.iter().zip(thermal_energy).map(|(rho, u)| (g - 1.0) * rho * u).collect();
        self.sound_speed = self.pressure.iter().zip(&self.density).map(|(p, rho)| (g * p / rho).sqrt()).collect();
        let radii: Vec<f64> = p.smoothing_length.iter().map(|h| SUPPORT_PER_H * h).collect();
        let mut largest = [radii[..owned].iter().copied().fold(0.0, f64::max)];
        ranks.max(&mut largest);
        let listed = if every {
            fill_adaptive_lists_in_levels(
                &self.domain,
                &p.position,
                &p.id,
                self.whole,
                &radii,
                largest[0],
                Reach::Symmetric,
                owned,
                &mut self.lists,
                &mut self.levels,
            )
        } else {
            fill_symmetric_lists_of_rows(
                &self.domain,
                &p.position,
                &p.id,
                self.whole,
                &radii,
                largest[0],
                &rows,
                owned,
                &mut self.lists,
                &mut self.levels,
            )
        };
        // Every rank searches the same radius over finite positions: all
        // succeed or all fail alike.
        listed.map_err(GasError::Search)?;
        self.timings.lists += lap();
        let kernels: Vec<ScaledKernel<K, D>> =
            radii.iter().map(|&radius| ScaledKernel::new(self.kernel, radius)).collect();
        let mut pass = Pass {
            w: &kernels,
            domain: &self.domain,
            settings: &s,
            lists: &self.lists,
            x: &p.position,
            v: &self.predicted.velocity,
            u,
            alpha: &self.predicted.alpha,
            m: &p.mass,
            h: &p.smoothing_length,
            rho: &self.density,
            omega: &self.omega,
            inverse_omega: &[],
            pressure: &self.pressure,
            sound: &self.sound_speed,
            acceleration: &self.rates.acceleration,
            divergence: &[],
            curl: &[],
            pressure_term: &[],
            correction: &[],
            limiter: &[],
            zeta: &[],
            constant: 0.0,
        };
        let mut divergence = std::mem::take(&mut self.divergence);
        let mut curl = std::mem::take(&mut self.curl);
        for &i in &rows {
            (divergence[i], curl[i]) = (gradients[i].divergence, gradients[i].curl);
        }
        if s.balsara {
            // The limiter of a pair reads both particles' gradients.
            ranks.share_field(FieldMut::Scalar(&mut divergence));
            ranks.share_field(FieldMut::Scalar(&mut curl));
        }
        pass.divergence = &divergence;
        pass.curl = &curl;
        let pressure_terms = if pressure_energy {
            pair_terms::pressure_energy_factors(g, u, &self.density, &self.smoothed_energy)
        } else {
            pair_terms::pressure_terms(&self.pressure, &self.omega, &self.density)
        };
        let limiters = pair_terms::limiters(s.balsara, &divergence, &curl, &self.sound_speed, &p.smoothing_length);
        pass.pressure_term = &pressure_terms;
        if pressure_energy {
            pass.correction = &self.energy_correction;
        }
        pass.limiter = &limiters;
        let inverse_omega: Vec<f64> =
            if s.conductivity > 0.0 { self.omega.iter().map(|omega| 1.0 / omega).collect() } else { Vec::new() };
        pass.inverse_omega = &inverse_omega;
        // The adaptive-softening term of every particle, ghosts' from their owners.
        let mut zeta = std::mem::take(&mut self.softening_term);
        if let (Some(_), Some(softening)) = (s.gravity, &self.softening) {
            let terms: Vec<f64> = rows.par_iter().map(|&i| pass.softening_gradient(i, softening)).collect();
            for (&i, term) in rows.iter().zip(terms) {
                zeta[i] = term;
            }
            ranks.share_field(FieldMut::Scalar(&mut zeta));
        }
        if let Some(gravity) = s.gravity {
            pass.zeta = &zeta;
            pass.constant = gravity.constant;
        }
        let fixed = &p.fixed;
        let rates: Vec<Rate<D>> =
            rows.par_iter().map(|&i| if fixed[i] { Rate::default() } else { pass.rates(i) }).collect();
        let all = &mut self.rates;
        for (&i, r) in rows.iter().zip(rates) {
            all.acceleration[i] = r.acceleration;
            all.energy[i] = r.energy;
            all.heating[i] = r.heating;
            all.alpha[i] = r.alpha;
            all.signal[i] = r.signal;
        }
        self.timings.forces += lap();
        if let (Some(gravity), Some(softening)) = (s.gravity, &self.softening) {
            let mut due = vec![false; owned];
            for &i in &rows {
                due[i] = true;
            }
            let field = self_gravity::field(
                ranks,
                &p.position[..owned],
                &p.mass[..owned],
                &radii[..owned],
                &p.id[..owned],
                softening,
                gravity,
                &due,
            );
            for &i in &rows {
                let (a, phi) = field[i];
                if !fixed[i] {
                    all.acceleration[i] += a;
                }
                self.potential[i] = phi;
            }
            self.timings.gravity += lap();
        }
        self.divergence = divergence;
        self.curl = curl;
        self.softening_term = zeta;
        Ok(())
    }
}

/// Element-wise sums of `values` over the ranks (whole numbers, exact).
fn sum_over_ranks<K: Kernel, const D: usize>(ranks: &dyn GasRanks<K, D>, values: Vec<f64>) -> Vec<u64> {
    let len = values.len();
    let (all, _) = ranks.all_gather(values);
    let mut sums = vec![0u64; len];
    for (k, v) in all.into_iter().enumerate() {
        sums[k % len] += v as u64;
    }
    sums
}

fn check_settings(s: &GasSettings) -> Result<(), GasError> {
    let bad =
        |key: &str, value: f64, allowed: &str| Err(GasError::Invalid(format!("{key} = {value}; allowed {allowed}")));
    if !(s.gamma > 1.0 && s.gamma.is_finite()) {
        return bad("gamma", s.gamma, "> 1");
    }
    if !(s.cfl > 0.0 && s.cfl <= 1.0) {
        return bad("cfl", s.cfl, "(0, 1]");
    }
    if !(s.force > 0.0 && s.force <= 1.0) {
        return bad("force", s.force, "(0, 1]");
    }
    if !(s.alpha_min >= 0.0 && s.alpha_min <= s.alpha_max && s.alpha_max.is_finite()) {
        return bad("alpha_min", s.alpha_min, "0 ≤ alpha_min ≤ alpha_max");
    }
    if !(s.conductivity >= 0.0 && s.conductivity.is_finite()) {
        return bad("conductivity", s.conductivity, "≥ 0");
    }
    if !(1..=MAX_TIME_BINS).contains(&s.time_bins) {
        return bad("time_bins", s.time_bins as f64, &format!("1 to {MAX_TIME_BINS}"));
    }
    if s.limiter > MAX_TIME_BINS {
        return bad("limiter", s.limiter as f64, &format!("0 to {MAX_TIME_BINS}"));
    }
    if s.entropy && s.formulation == GasFormulation::PressureEnergy {
        return Err(GasError::Invalid(
            "the pressure–energy formulation evolves u: it cannot be combined with entropy = true".into(),
        ));
    }
    if let Some(g) = s.gravity {
        if !(g.constant > 0.0 && g.constant.is_finite()) {
            return bad("gravity.constant", g.constant, "> 0");
        }
        if !(0.0..=1.0).contains(&g.theta) {
            return bad("gravity.theta", g.theta, "[0, 1]");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
