//! Adaptive smoothing lengths with grad-h terms (Springel & Hernquist 2002,
//! MNRAS 333, 649; Price 2012, J. Comput. Phys. 231, 759).
//!
//! Each particle's smoothing length `h_i` and density `ρ_i` are found
//! together, so that its kernel always holds about the same mass:
//! ```text
//! ρ_i = Σ_j m_j W(r_ij, h_i)   (the particle itself included)
//! ρ_i h_i^D = m_i η^D          (η = hfact)
//! ```
//! **Convention.** `h` is the smoothing length of the astrophysical codes and
//! the support radius of the project's kernels is `H = 2h` for every kernel
//! (the cubic spline's support is then `2h`, as in Phantom and GADGET); `η =
//! 1.2` gives the cubic spline about 58 neighbours in 3D, 18 in 2D, 5 in 1D.
//!
//! Each `h_i` solves `f(h) = ρ(h) − m_i (η/h)^D = 0` by Newton–Raphson, with
//! bisection wherever a Newton step leaves the bracket in which `f` changes
//! sign, to a relative change `tolerance`. Each particle's candidates come
//! from a search at its own scale, at least `2.4 h_i` (the levels of
//! [`for_each_level`]); a particle whose root lies beyond its search gets a
//! wider one in another round. The grad-h term
//! `Ω_i = 1 + h_i/(D ρ_i) Σ_j m_j ∂W_ij/∂h_i` (Price 2012, eq. 99) makes the
//! forces exact derivatives of the Lagrangian with variable `h`.

use crate::domain::Domain;
use crate::kernels::Kernel;
use crate::math::Vector;
use crate::neighbours::{LevelSearches, SearchError, for_each_level};
use rayon::prelude::*;
use std::fmt;

/// The support radius `H` of smoothing length `h`.
pub const SUPPORT_PER_H: f64 = 2.0;

/// How the smoothing lengths are found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothingLengthSettings {
    /// `η`: `h_i = η (m_i/ρ_i)^(1/D)`.
    pub hfact: f64,
    /// The relative change of `h` at which an iteration stops.
    pub tolerance: f64,
    /// Newton or bisection steps per particle and round, at most.
    pub max_iterations: u32,
}

impl Default for SmoothingLengthSettings {
    fn default() -> Self {
        Self { hfact: 1.2, tolerance: 1e-6, max_iterations: 60 }
    }
}

/// What the solve found, per particle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SmoothingLengths {
    /// `h_i`.
    pub h: Vec<f64>,
    /// `ρ_i` at `h_i`.
    pub density: Vec<f64>,
    /// `Ω_i`.
    pub omega: Vec<f64>,
    /// Searches run (rounds of the solve).
    pub rounds: u32,
    /// Newton and bisection steps over all particles.
    pub iterations: u64,
}

/// Why the smoothing lengths could not be found.
#[derive(Clone, Debug, PartialEq)]
pub enum SmoothingLengthError {
    /// The search refused the radius or the positions.
    Search(SearchError),
    /// A setting is out of range.
    Settings(String),
    /// Particles did not converge (the first named).
    NotConverged {
        /// The first such particle.
        particle: usize,
        /// Its last `h`.
        h: f64,
    },
}

impl fmt::Display for SmoothingLengthError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Search(e) => write!(f, "smoothing lengths: {e}"),
            Self::Settings(what) => write!(f, "smoothing lengths: {what}"),
            Self::NotConverged { particle, h } => {
                write!(f, "the smoothing length of particle {particle} did not converge (last h = {h})")
            }
        }
    }
}

impl std::error::Error for SmoothingLengthError {}

/// The search reaches this far beyond each particle's current `2h` (its
/// guess, drifted by its `∇·v`, is close: a wider reach only adds candidates).
const REACH: f64 = 1.02;

/// Where the root lies beyond the reach, the next round's guess is the reach
/// times this.
const WIDEN: f64 = 1.2;

/// Rounds of searching, at most (each widens the search by [`WIDEN`] or more).
const MAX_ROUNDS: u32 = 40;

/// Finds `h_i`, `ρ_i` and `Ω_i` for every particle, starting from the guesses
/// `h` (positive, e.g. the last step's).
pub fn solve<K: Kernel, const D: usize>(
    kernel: K,
    settings: SmoothingLengthSettings,
    domain: &Domain<D>,
    positions: &[Vector<D>],
    mass: &[f64],
    h: &[f64],
) -> Result<SmoothingLengths, SmoothingLengthError> {
    let ids: Vec<u64> = (0..positions.len() as u64).collect();
    let among =
        Among { owned: positions.len(), rows: None, ids: &ids, whole: None, reach: f64::INFINITY, largest: &|x| x };
    let mut levels = LevelSearches::default();
    match solve_among(kernel, settings, domain, positions, mass, h, &among, &(), &mut levels) {
        Ok((found, _)) => Ok(found),
        Err(Unsolved::Failed(e)) => Err(e),
        // One set: nothing lies beyond its reach, and no one else fails.
        Err(Unsolved::BeyondReach(_) | Unsolved::Elsewhere) => unreachable!("a solve of one whole set"),
    }
}

/// The part of a particle set one rank solves: particles `0..owned` are
/// solved, the others (ghosts) are candidates only.
pub(crate) struct Among<'a, const D: usize> {
    /// The particles that may be solved, first in the set.
    pub owned: usize,
    /// Which of them are solved (`None`: all); the others keep their `h`
    /// and get no density (the inactive ones of a substep).
    pub rows: Option<&'a [usize]>,
    /// Every particle's id: the order of a cell's candidates.
    pub ids: &'a [u64],
    /// The whole set across ranks, which sizes the search's cells.
    pub whole: Option<crate::neighbours::Whole<D>>,
    /// The distance from each solved particle within which every candidate is present.
    pub reach: f64,
    /// The maximum of a value over every rank solving its part (collective).
    pub largest: &'a dyn Fn(f64) -> f64,
}

/// Why a rank's part was not solved.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Unsolved {
    /// This rank's particles failed.
    Failed(SmoothingLengthError),
    /// A round's search reaches `radius`, beyond the candidates present.
    BeyondReach(f64),
    /// Another rank's particles failed.
    Elsewhere,
}

/// A candidate neighbour `j` of a particle `i` being solved: its index, the
/// separation `x_i − x_j` and its length.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Candidate<const D: usize> {
    /// `j`.
    pub j: u32,
    /// `x_i − x_j` (the minimum image).
    pub r_ij: Vector<D>,
    /// `|x_i − x_j|`.
    pub r: f64,
}

/// A sum over a particle's neighbours at its solved `h`, taken while its
/// candidates are at hand: one search serves the solve and the sum.
pub(crate) trait AtSolved<const D: usize>: Sync {
    /// The sum's value; `Default` for the particles not solved.
    type Value: Send + Copy + Default;
    /// Whether the candidates are recorded for [`at_solved`](Self::at_solved).
    const CANDIDATES: bool = true;
    /// The value of particle `i` at its `h`, `ρ` and `Ω`, over its
    /// candidates: every particle within `2h` of it, and some farther ones.
    fn at_solved(&self, i: usize, h: f64, rho: f64, omega: f64, candidates: &[Candidate<D>]) -> Self::Value;
}

/// No sum.
impl<const D: usize> AtSolved<D> for () {
    type Value = ();
    const CANDIDATES: bool = false;
    fn at_solved(&self, _: usize, _: f64, _: f64, _: f64, _: &[Candidate<D>]) {}
}

/// How far the first round of a solve from guesses of at most `largest_h` searches.
pub(crate) fn first_reach(largest_h: f64) -> f64 {
    SUPPORT_PER_H * REACH * largest_h
}

/// [`solve`] for the particles `0..among.owned` of a part of a set: every
/// round's levels hang from the same largest radius on every rank (from the
/// largest pending `h` of all ranks), with the candidates of a cell in id
/// order and the whole set's cells, so each particle sums its candidates in
/// the order it would in the whole set, and gets the same bits. Every rank runs the same rounds; a
/// failure anywhere ends them everywhere. Returns the solved particles' values,
/// and `sum`'s value of each at its solved `h` (in particle order, `Default`
/// for the particles not solved). The level searches build into `levels`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_among<K: Kernel, const D: usize, A: AtSolved<D>>(
    kernel: K,
    settings: SmoothingLengthSettings,
    domain: &Domain<D>,
    positions: &[Vector<D>],
    mass: &[f64],
    h: &[f64],
    among: &Among<'_, D>,
    sum: &A,
    levels: &mut LevelSearches<D>,
) -> Result<(SmoothingLengths, Vec<A::Value>), Unsolved> {
    let s = settings;
    assert_eq!(positions.len(), mass.len(), "one mass per particle");
    assert_eq!(positions.len(), h.len(), "one guess per particle");
    assert_eq!(positions.len(), among.ids.len(), "one id per particle");
    let n = among.owned;
    let mut out =
        SmoothingLengths { h: h[..n].to_vec(), density: vec![0.0; n], omega: vec![0.0; n], ..Default::default() };
    let mut values = vec![A::Value::default(); n];
    let mut failure = if !(s.hfact > 0.0 && s.hfact.is_finite()) {
        Some(SmoothingLengthError::Settings(format!("hfact = {}; it must be positive", s.hfact)))
    } else if !(s.tolerance > 0.0 && s.tolerance < 0.1) {
        Some(SmoothingLengthError::Settings(format!("tolerance = {}; allowed (0, 0.1)", s.tolerance)))
    } else {
        (0..n).find(|&i| !(h[i] > 0.0 && h[i].is_finite())).map(|i| {
            SmoothingLengthError::Settings(format!(
                "the guess h = {} of particle {} must be positive",
                h[i], among.ids[i]
            ))
        })
    };
    let mut pending: Vec<usize> = match (&failure, among.rows) {
        (Some(_), _) => Vec::new(),
        (None, Some(rows)) => rows.to_vec(),
        (None, None) => (0..n).collect(),
    };
    loop {
        // A failure counts as an infinite h: it ends every rank's rounds.
        let local =
            if failure.is_some() { f64::INFINITY } else { pending.iter().map(|&i| out.h[i]).fold(0.0, f64::max) };
        let largest = (among.largest)(local);
        if largest == f64::INFINITY {
            return Err(failure.map_or(Unsolved::Elsewhere, Unsolved::Failed));
        }
        if largest == 0.0 {
            return Ok((out, values));
        }
        out.rounds += 1;
        let radius = SUPPORT_PER_H * REACH * largest;
        if radius > among.reach {
            return Err(Unsolved::BeyondReach(radius));
        }
        // Each pending particle searches its own `REACH · 2h`, in the level
        // of that radius; the reach bounds the h it may find in this round.
        let mut results: Vec<(usize, Outcome, A::Value)> = Vec::with_capacity(pending.len());
        let queries = pending.iter().map(|&i| (i, SUPPORT_PER_H * REACH * out.h[i]));
        let searched = for_each_level(
            domain,
            positions,
            among.ids,
            among.whole,
            radius,
            queries,
            None,
            levels,
            |search, _, members| {
                let solved = members.par_iter().map_init(
                    || (Vec::new(), Vec::new()),
                    |(masses, candidates): &mut (Vec<(f64, f64)>, Vec<Candidate<D>>), &i| {
                        masses.clear();
                        candidates.clear();
                        let radius = SUPPORT_PER_H * REACH * out.h[i];
                        search.for_each_neighbour_within(i, radius, |j, r_ij, r| {
                            masses.push((r, mass[j]));
                            if A::CANDIDATES {
                                candidates.push(Candidate { j: j as u32, r_ij, r });
                            }
                        });
                        let outcome = solve_one::<K, D>(kernel, s, mass[i], out.h[i], radius / SUPPORT_PER_H, masses);
                        let value = match outcome.result {
                            Some((rho, omega)) => sum.at_solved(i, outcome.h, rho, omega, candidates),
                            None => A::Value::default(),
                        };
                        (i, outcome, value)
                    },
                );
                results.par_extend(solved);
            },
        );
        if let Err(e) = searched {
            failure = Some(SmoothingLengthError::Search(e));
            pending.clear();
            continue;
        }
        // In particle order, whatever the levels: the first failure named is the lowest index's.
        results.sort_unstable_by_key(|&(i, ..)| i);
        pending.clear();
        for (i, outcome, value) in results {
            values[i] = value;
            out.iterations += outcome.iterations as u64;
            out.h[i] = outcome.h;
            match outcome.result {
                Some((rho, omega)) => {
                    out.density[i] = rho;
                    out.omega[i] = omega;
                }
                None if out.rounds < MAX_ROUNDS => pending.push(i),
                None => {
                    let particle = among.ids[i] as usize;
                    failure.get_or_insert(SmoothingLengthError::NotConverged { particle, h: outcome.h });
                }
            }
        }
        if failure.is_some() {
            pending.clear();
        }
    }
}

/// The particle mass for which a uniform lattice of spacing `dx` has the
/// summation density `rho` once its smoothing lengths solve the grad-h
/// relation: `ρ dx^D / S`, with `S` the lattice sum of the kernel at the
/// smoothing length the relation then gives, `η_eff dx` with
/// `η_eff = η S(η_eff)^(−1/D)` (a fixed point). With `m = ρ dx^D` instead, the
/// lattice's density comes out `S` times too high (1.0018 for the cubic
/// spline at `η = 1.2` in 1D), an error that does not fall with resolution.
pub fn lattice_mass<K: Kernel, const D: usize>(kernel: K, rho: f64, dx: f64, hfact: f64) -> f64 {
    let mut eta = hfact;
    let mut sum = 1.0;
    for _ in 0..50 {
        sum = crate::kernels::lattice_sum::<D>(kernel, SUPPORT_PER_H * eta);
        eta = hfact * sum.powf(-1.0 / D as f64);
    }
    rho * dx.powi(D as i32) / sum
}

/// One particle's solve over its candidates.
struct Outcome {
    /// The last `h` (the root, or where the search must widen to).
    h: f64,
    /// `(ρ, Ω)` at the root, or `None` for another round.
    result: Option<(f64, f64)>,
    iterations: u32,
}

/// `(ρ(h), ∂ρ/∂h)` over the candidates `(r, m)` and the particle itself.
fn density_and_derivative<K: Kernel, const D: usize>(
    kernel: K,
    m_i: f64,
    h: f64,
    candidates: &[(f64, f64)],
) -> (f64, f64) {
    let d = D as f64;
    // W(r, H = 2h) = C H^−D f(q) with q = r/H, and ∂W/∂h = −(D W + r dW/dr)/h
    // = −C H^−D (D f + q f′)/h: both sums are over the shape alone, scaled once.
    let inverse = 1.0 / (SUPPORT_PER_H * h);
    let scale = kernel.normalisation(D) * inverse.powi(D as i32);
    let own = kernel.shape(D, 0.0);
    let (mut sum, mut slope) = (m_i * own, m_i * d * own);
    for &(r, m) in candidates {
        let q = r * inverse;
        if q < 1.0 {
            let f = kernel.shape(D, q);
            sum += m * f;
            slope += m * (d * f + q * kernel.shape_derivative(D, q));
        }
    }
    (scale * sum, -scale * slope / h)
}

fn solve_one<K: Kernel, const D: usize>(
    kernel: K,
    s: SmoothingLengthSettings,
    m_i: f64,
    guess: f64,
    reach: f64,
    candidates: &[(f64, f64)],
) -> Outcome {
    let d = D as f64;
    let target = |h: f64| m_i * (s.hfact / h).powi(D as i32);
    let f = |h: f64| {
        let (rho, drho) = density_and_derivative::<K, D>(kernel, m_i, h, candidates);
        (rho - target(h), drho + d * target(h) / h, rho, drho)
    };
    // f < 0 below the root, f > 0 above it. The search's edge bounds the
    // root until a step would leave it: only then is it checked (a particle
    // with too few neighbours even there widens the search).
    let (mut lo, mut hi) = (0.0, reach);
    let mut edge_checked = false;
    let mut h = guess.min(reach);
    let mut iterations = 0;
    while iterations < s.max_iterations {
        iterations += 1;
        let (value, slope, rho, drho) = f(h);
        if value < 0.0 {
            lo = h;
        } else {
            hi = h;
        }
        if h == reach {
            edge_checked = true;
            if value < 0.0 {
                return Outcome { h: reach * WIDEN, result: None, iterations };
            }
        }
        let newton = h - value / slope;
        if !(slope > 0.0 && newton < hi) && hi == reach && !edge_checked {
            edge_checked = true;
            let (value_at_reach, ..) = f(reach);
            if value_at_reach < 0.0 {
                return Outcome { h: reach * WIDEN, result: None, iterations };
            }
        }
        let next = if slope > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - h).abs() <= s.tolerance * h {
            // Converged: h is within the tolerance of the root; ρ, Ω at h.
            let omega = 1.0 + h / (d * rho) * drho;
            return Outcome { h, result: Some((rho, omega)), iterations };
        }
        h = next;
    }
    Outcome { h, result: None, iterations }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::ScaledKernel;
    use crate::kernels::bspline::Cubic;
    use crate::setup::BoxSetup;

    /// `h`, `ρ` and `Ω` against sums over every particle at the solved `h`.
    fn check_against_brute_force<const D: usize>(
        domain: &Domain<D>,
        x: &[Vector<D>],
        m: &[f64],
        found: &SmoothingLengths,
        hfact: f64,
    ) {
        for i in 0..x.len() {
            let h = found.h[i];
            let w = ScaledKernel::<Cubic, D>::new(Cubic, 2.0 * h);
            let rho: f64 = (0..x.len()).map(|j| m[j] * w.w(domain.separation(x[i], x[j]).norm())).sum();
            assert!((found.density[i] - rho).abs() < 1e-12 * rho, "particle {i}: ρ {} vs {rho}", found.density[i]);
            // The mass in the kernel: ρ h^D = m η^D, to the tolerance.
            let relation = rho * h.powi(D as i32) / (m[i] * hfact.powi(D as i32));
            assert!((relation - 1.0).abs() < 1e-5, "particle {i}: ρ h^D / m η^D = {relation}");
            // Ω by a central difference of ρ(h).
            let at = |h: f64| -> f64 {
                let w = ScaledKernel::<Cubic, D>::new(Cubic, 2.0 * h);
                (0..x.len()).map(|j| m[j] * w.w(domain.separation(x[i], x[j]).norm())).sum()
            };
            let e = 1e-6 * h;
            let omega = 1.0 + h / (D as f64 * rho) * (at(h + e) - at(h - e)) / (2.0 * e);
            assert!((found.omega[i] - omega).abs() < 1e-5, "particle {i}: Ω {} vs {omega}", found.omega[i]);
        }
    }

    #[test]
    fn a_lattice_gets_eta_times_the_spacing() {
        let (domain, p) = BoxSetup::new(16, 1.0).build::<2>().unwrap();
        let guess = vec![0.2; p.len()];
        let found = solve(Cubic, SmoothingLengthSettings::default(), &domain, &p.position, &p.mass, &guess).unwrap();
        let dx = 1.0 / 16.0;
        for i in 0..p.len() {
            // ρ(h) is the lattice's summation density, within a few per cent of 1.
            assert!((found.h[i] / (1.2 * dx) - 1.0).abs() < 0.03, "h = {}", found.h[i]);
            assert!((found.h[i] / found.h[0] - 1.0).abs() < 1e-9, "a periodic lattice is uniform");
        }
        check_against_brute_force(&domain, &p.position, &p.mass, &found, 1.2);
    }

    #[test]
    fn a_density_jump_of_eight_in_1d() {
        // Sod's set-up: equal masses, spacing 1/640 on the left, 8× wider on the right.
        let domain = Domain::<1>::periodic_cube(1.0).unwrap();
        let mut x = Vec::new();
        for k in 0..320 {
            x.push(Vector::new([(k as f64 + 0.5) / 640.0]));
        }
        for k in 0..40 {
            x.push(Vector::new([0.5 + (k as f64 + 0.5) / 80.0]));
        }
        let m = vec![1.0 / 640.0; x.len()];
        // A poor guess: the same h everywhere.
        let guess = vec![0.004; x.len()];
        let found = solve(Cubic, SmoothingLengthSettings::default(), &domain, &x, &m, &guess).unwrap();
        assert!(found.rounds > 1, "the right side needs a wider search");
        // Far from the jumps: h = η dx and ρ = m/dx, to the lattice sum's error in 1D (0.2%).
        let (left, right) = (found.h[160], found.h[340]);
        assert!((left / (1.2 / 640.0) - 1.0).abs() < 5e-3, "left h {left}");
        assert!((right / (1.2 / 80.0) - 1.0).abs() < 5e-3, "right h {right}");
        assert!((found.density[160] - 1.0).abs() < 5e-3 && (found.density[340] / 0.125 - 1.0).abs() < 5e-3);
        check_against_brute_force(&domain, &x, &m, &found, 1.2);
    }

    #[test]
    fn the_lattice_mass_gives_the_lattice_its_density() {
        let domain = Domain::<1>::periodic_cube(1.0).unwrap();
        let dx = 1.0 / 200.0;
        let x: Vec<Vector<1>> = (0..200).map(|k| Vector::new([(k as f64 + 0.5) * dx])).collect();
        let m = lattice_mass::<_, 1>(Cubic, 2.0, dx, 1.2);
        assert!((m / (2.0 * dx) - 1.0 / 1.0018).abs() < 1e-4, "mass {m}");
        let found =
            solve(Cubic, SmoothingLengthSettings::default(), &domain, &x, &vec![m; 200], &vec![0.01; 200]).unwrap();
        assert!((found.density[7] / 2.0 - 1.0).abs() < 1e-9, "density {}", found.density[7]);
    }

    #[test]
    fn bad_settings_are_refused() {
        let (domain, p) = BoxSetup::new(4, 1.0).build::<2>().unwrap();
        let guess = vec![0.2; p.len()];
        let bad = SmoothingLengthSettings { hfact: -1.0, ..Default::default() };
        assert!(matches!(
            solve(Cubic, bad, &domain, &p.position, &p.mass, &guess),
            Err(SmoothingLengthError::Settings(_))
        ));
        let zero = vec![0.0; p.len()];
        let good = SmoothingLengthSettings::default();
        assert!(matches!(
            solve(Cubic, good, &domain, &p.position, &p.mass, &zero),
            Err(SmoothingLengthError::Settings(_))
        ));
    }
}
