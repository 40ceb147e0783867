use super::*;
use crate::scene::Scene;

/// A periodic box of fluid on the lattice, without walls or gravity.
fn periodic_box(method: &str) -> Simulation<2> {
    periodic_lattice::<2>(method, 2.0, 0.1)
}

/// A periodic box of fluid on the lattice in `D` dimensions at `H/dx =
/// support_ratio`, without walls or gravity.
fn periodic_lattice<const D: usize>(method: &str, support_ratio: f64, spacing: f64) -> Simulation<D> {
    let corner = |v: f64| format!("[{}]", vec![v.to_string(); D].join(", "));
    let periodic = format!("[{}]", vec!["true"; D].join(", "));
    let text = format!(
        r#"
dimension = {D}
end_time = 1.0
gravity = {zero}
[particles]
spacing = {spacing}
support_ratio = {support_ratio}
kernel = "wendland-c2"
[domain]
min = {zero}
max = {one}
periodic = {periodic}
[[fluid]]
min = {zero}
max = {one}
[viscosity]
type = "none"
[solver]
method = "{method}"
"#,
        zero = corner(0.0),
        one = corner(1.0),
    );
    let scene = Scene::parse(&text, "box").unwrap();
    Simulation::<D>::from_scene(&scene).unwrap()
}

/// The passes' inputs at the simulation's state.
fn inputs<const D: usize>(sim: &Simulation<D>) -> PassInputs<'_, D> {
    let s = &sim.incompressible;
    PassInputs {
        position: &sim.particles.position,
        velocity: &s.velocity,
        volume: &s.volume,
        fluid: &s.fluid,
        wall_normal: &sim.wall_normal,
        wall_depth: &sim.wall_depth,
    }
}

/// The diagonal `S_i` is minus the derivative of the predicted density in
/// `k_i`, over `dt²`: checked by a finite difference of the passes.
#[test]
fn diagonal_is_the_derivative_of_the_predicted_density() {
    let mut sim = periodic_box("dfsph");
    // Disorder the lattice a little so that the sums are not symmetric.
    for (i, x) in sim.particles.position.iter_mut().enumerate() {
        let s = (i as f64 * 0.618).fract() - 0.5;
        let t = (i as f64 * 0.377).fract() - 0.5;
        *x = sim.domain.wrap(*x + Vector::from_fn(|k| 0.02 * if k == 0 { s } else { t }));
    }
    sim.incompressible_rates().unwrap();
    let kernel = crate::kernels::wendland::WendlandC2;
    let model = sim.pass_model(kernel);
    let n = sim.particles.len();
    let dt = 1e-3;
    let predicted = |sim: &Simulation<2>, k: &[f64]| -> Vec<f64> {
        let s = &sim.incompressible;
        let inputs = inputs(sim);
        let base = vec![Vector::zeros(); n];
        let pressure =
            PressurePass { model: &model, lists: &sim.lists, inputs: &inputs, stiffness: k, base: &base, dt };
        let u: Vec<Vector<2>> = (0..n).map(|i| passes::run(&pressure, i)).collect();
        let div = DivergencePass(&model, &sim.lists, &inputs, &u);
        (0..n).map(|i| s.density_ratio[i] + dt * passes::run(&div, i)).collect()
    };
    let zero = vec![0.0; n];
    let rho0 = predicted(&sim, &zero);
    for i in [0, 17, 55] {
        let mut k = zero.clone();
        k[i] = 1.0;
        let rho1 = predicted(&sim, &k);
        let derivative = (rho1[i] - rho0[i]) / (dt * dt);
        let s = sim.incompressible.diagonal[i];
        assert!((derivative + s).abs() < 1e-9 * s, "particle {i}: −∂ρ/∂k/dt² = {} but S = {s}", -derivative);
    }
}

/// The largest eigenvalue of `S⁻¹A` on the lattice of `sim`, by power
/// iteration, and `S⁻¹A` applied to `probe`.
fn largest_eigenvalue<const D: usize>(sim: &mut Simulation<D>, probe: &[f64]) -> (f64, Vec<f64>) {
    sim.incompressible_rates().unwrap();
    let kernel = crate::kernels::wendland::WendlandC2;
    let model = sim.pass_model(kernel);
    let n = sim.particles.len();
    let dt = 1e-3;
    // S⁻¹A k: the compression k makes, per unit of the diagonal.
    let apply = |sim: &Simulation<D>, k: &[f64]| -> Vec<f64> {
        let s = &sim.incompressible;
        let inputs = inputs(sim);
        let base = vec![Vector::zeros(); n];
        let pressure =
            PressurePass { model: &model, lists: &sim.lists, inputs: &inputs, stiffness: k, base: &base, dt };
        let u: Vec<Vector<D>> = (0..n).map(|i| passes::run(&pressure, i)).collect();
        let div = DivergencePass(&model, &sim.lists, &inputs, &u);
        (0..n).map(|i| -passes::run(&div, i) / (dt * s.diagonal[i])).collect()
    };
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut k: Vec<f64> = (0..n).map(|i| (i as f64 * 0.618).fract() - 0.5).collect();
    let mut lambda = 0.0;
    for _ in 0..300 {
        let y = apply(sim, &k);
        lambda = norm(&y) / norm(&k);
        k = y.iter().map(|v| v / norm(&y)).collect();
    }
    (lambda, apply(sim, probe))
}

/// The largest eigenvalue of `S⁻¹A` on a lattice, by power iteration: above
/// 2, so that Jacobi with `ω = 1` diverges and `ω = ½` converges; the
/// checkerboard is in the null space (it makes no force).
#[test]
fn jacobi_needs_relaxation() {
    let mut sim = periodic_box("dfsph");
    let checkerboard: Vec<f64> = sim
        .particles
        .position
        .iter()
        .map(|x| if ((x[0] / 0.1).floor() + (x[1] / 0.1).floor()) as i64 % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let (lambda, applied) = largest_eigenvalue(&mut sim, &checkerboard);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(lambda > 2.0 && bender2017::DENSITY_ITERATION.relaxation * lambda < 2.0, "largest eigenvalue {lambda}");
    assert!(norm(&applied) < 1e-12 * norm(&checkerboard));
}

/// The relaxation of every method converges on the lattices of 1, 2 and 3
/// dimensions at support ratios 2 and 3: `ω λ_max < 2`, with `λ_max` by power
/// iteration on the passes equal to the lattice symbol's.
#[test]
fn every_relaxation_converges_in_every_dimension() {
    fn check<const D: usize>(support_ratio: f64) {
        for method in [SolverMethod::Dfsph, SolverMethod::Iisph, SolverMethod::Pcisph] {
            // Boxes of ten and twelve sites a side: between them, modes near the symbol's peak.
            let mut lambda = 0.0f64;
            let mut sim = periodic_lattice::<D>(&method.to_string(), support_ratio, 0.1);
            for sites in [10.0, 12.0] {
                sim = periodic_lattice::<D>(&method.to_string(), support_ratio, 1.0 / sites);
                let n = sim.particles.len();
                lambda = lambda.max(largest_eigenvalue(&mut sim, &vec![0.0; n]).0);
            }
            let omega = sim.relaxation(iteration(method));
            let symbol = sim.model.solve.lattice_eigenvalue;
            eprintln!(
                "{D}D, H/dx = {support_ratio}, {method}: λ_max = {lambda:.4} (symbol {symbol:.4}), ω = {omega:.3}"
            );
            // The symbol bounds every mode of the box (to its grid's resolution),
            // and the box has modes near its peak.
            assert!(
                lambda <= symbol * (1.0 + 1e-3) && lambda >= 0.97 * symbol,
                "{D}D, H/dx = {support_ratio}: symbol {symbol} against power iteration {lambda}"
            );
            assert!(omega * lambda < 1.95, "{D}D, H/dx = {support_ratio}, {method}: ω λ_max = {}", omega * lambda);
        }
    }
    for ratio in [2.0, 3.0] {
        check::<1>(ratio);
        check::<2>(ratio);
        check::<3>(ratio);
    }
}

/// A small tank with walls and gravity, its fluid disordered a little.
fn tank() -> Simulation<2> {
    let text = r#"
dimension = 2
end_time = 1.0
gravity = [0.0, -9.81]
[particles]
spacing = 0.02
support_ratio = 2.0
kernel = "wendland-c2"
[domain]
min = [-0.1, -0.1]
max = [0.4, 0.5]
[[fluid]]
min = [0.0, 0.0]
max = [0.3, 0.2]
[[container]]
inner_min = [0.0, 0.0]
inner_max = [0.3, 0.3]
[equation_of_state]
type = "tait"
max_speed = 1.5
[viscosity]
type = "artificial"
alpha = 0.1
[solver]
method = "dfsph"
"#;
    let scene = Scene::parse(text, "tank").unwrap();
    let mut sim = Simulation::<2>::from_scene(&scene).unwrap();
    for (i, x) in sim.particles.position.iter_mut().enumerate() {
        if !sim.wall[i] {
            let s = (i as f64 * 0.618).fract() - 0.5;
            let t = (i as f64 * 0.377).fract() - 0.5;
            *x += Vector::new([0.003 * s, 0.003 * t]);
        }
    }
    sim
}

/// The iterations' fast path (the pair table, in single precision) gives the
/// reference passes' accelerations and divergences to within its rounding,
/// with and without the walls' hydrostatic rise.
#[test]
fn table_passes_match_the_reference_passes() {
    for mut sim in [periodic_box("dfsph"), tank()] {
        sim.incompressible_rates().unwrap();
        let kernel = crate::kernels::wendland::WendlandC2;
        let n = sim.particles.len();
        let dt = 1e-3;
        // A pressure field with walls' own values irrelevant (they mirror).
        let k: Vec<f64> = (0..n).map(|i| 2.0 + (i as f64 * 0.618).fract()).collect();
        let base: Vec<Vector<2>> = (0..n).map(|i| Vector::new([(i as f64 * 0.3).sin(), 0.1])).collect();
        for (wall_rise, gravity) in [(1.0, sim.model.gravity), (0.0, Vector::zeros())] {
            let mut model = sim.pass_model(kernel);
            model.gravity = gravity;
            let s = &sim.incompressible;
            let inputs = inputs(&sim);
            let reference =
                PressurePass { model: &model, lists: &sim.lists, inputs: &inputs, stiffness: &k, base: &base, dt };
            let table = TablePressurePass {
                lists: &sim.lists,
                pairs: &s.pairs,
                fluid: &s.fluid,
                wall_rise,
                stiffness: &k,
                base: &base,
                dt,
            };
            let fluid: Vec<usize> = (0..n).filter(|&i| !sim.wall[i]).collect();
            let u: Vec<Vector<2>> = (0..n).map(|i| passes::run(&reference, i)).collect();
            // The scale of the pressure's velocity change (inside, the terms cancel).
            let largest = fluid.iter().map(|&i| (u[i] - base[i]).norm()).fold(0.0, f64::max);
            assert!(largest > 0.0, "the pressure field makes forces");
            for &i in &fluid {
                let fast = passes::run(&table, i);
                assert!((fast - u[i]).norm() <= 1e-6 * largest, "particle {i}: {fast:?} vs {:?}", u[i]);
            }
            let reference = DivergencePass(&model, &sim.lists, &inputs, &u);
            let table = TableDivergencePass(&sim.lists, &s.pairs, &u);
            // The divergence's scale: a speed over the spacing.
            let scale = u.iter().map(|u| u.norm()).fold(0.0, f64::max) / sim.model.spacing;
            for &i in &fluid {
                let (slow, fast) = (passes::run(&reference, i), passes::run(&table, i));
                assert!((fast - slow).abs() <= 1e-6 * scale, "particle {i}: {fast} vs {slow}");
            }
        }
    }
}
