//! The checks of a liquid scene, one function a table: ranges, the
//! dimension of every vector, boxes inside the domain, and what each solver
//! and analysis needs; a failure names the key and what is allowed.

use super::*;

impl Scene {
    /// The `[solver]` table's ranges, and what the incompressible solvers refuse.
    fn validate_solver(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let s = &self.solver;
        if !(s.max_density_error > 0.0 && s.max_density_error <= 10.0) {
            return fail(
                "solver.max_density_error",
                format!("must be in (0, 10] percent, got {}", num(s.max_density_error)),
            );
        }
        if !(s.max_divergence_error > 0.0 && s.max_divergence_error <= 100.0) {
            return fail(
                "solver.max_divergence_error",
                format!("must be in (0, 100] percent, got {}", num(s.max_divergence_error)),
            );
        }
        if !(1..=100_000).contains(&s.max_iterations) {
            return fail("solver.max_iterations", format!("must be in [1, 100000], got {}", s.max_iterations));
        }
        if s.min_iterations > s.max_iterations {
            return fail(
                "solver.min_iterations",
                format!("{} is more than solver.max_iterations = {}", s.min_iterations, s.max_iterations),
            );
        }
        for (key, v) in [("solver.cfl", s.cfl), ("solver.force", s.force)] {
            if !(MIN_STEP_FACTOR..=1.0).contains(&v) {
                return fail(key, format!("must be in [{MIN_STEP_FACTOR}, 1], got {}", num(v)));
            }
        }
        if let Some(m) = s.max_dt {
            positive("solver.max_dt", m)?;
            let floor = self.end_time / crate::limits::MAX_STEPS;
            if m < floor {
                return fail(
                    "solver.max_dt",
                    format!(
                        "{} s would take more than 10⁹ steps to reach end_time: it must be ≥ {} s",
                        num(m),
                        short(floor)
                    ),
                );
            }
        }
        if s.method.is_incompressible() {
            let method = s.method;
            if self.xsph.epsilon > 0.0 {
                return fail("xsph.epsilon", format!("XSPH is for wcsph; the {method} solver needs epsilon = 0"));
            }
            if self.shifting.factor > 0.0 {
                return fail("shifting.factor", format!("shifting is for wcsph; the {method} solver needs factor = 0"));
            }
            if self.remeshing.every > 0 {
                return fail("remeshing.every", format!("remeshing is for wcsph; the {method} solver needs every = 0"));
            }
            if matches!(self.viscosity, ViscosityConfig::Muller2003 { .. }) {
                return fail(
                    "viscosity.type",
                    format!("the {method} solver takes none, artificial or morris-1997 viscosity, not muller-2003"),
                );
            }
        }
        Ok(())
    }

    /// Checks every range; returns the key path and message of the first failure.
    /// Every table of the scene, in order; the first failure names its key.
    pub(super) fn validate(&self) -> Result<(), (String, String)> {
        self.validate_particles_and_domain()?;
        self.validate_fluid()?;
        self.validate_walls()?;
        self.validate_layout()?;
        self.validate_physics()?;
        self.validate_stepping()?;
        self.validate_analysis()
    }

    /// The dimension, the end time, the `[particles]` and `[domain]` tables.
    fn validate_particles_and_domain(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let d = self.dimension;
        if !(1..=3).contains(&d) {
            return fail("dimension", format!("must be 1, 2 or 3, got {d}"));
        }
        positive("end_time", self.end_time)?;
        let p = &self.particles;
        positive("particles.spacing", p.spacing)?;
        positive("particles.rest_density", p.rest_density)?;
        let min_ratio = (d as f64).sqrt();
        if !p.support_ratio.is_finite() {
            return fail(
                "particles.support_ratio",
                format!("H/spacing must be a finite number, got {}", num(p.support_ratio)),
            );
        }
        if p.support_ratio > MAX_SUPPORT_RATIO {
            return fail(
                "particles.support_ratio",
                format!("H/spacing = {} is too large: at most {MAX_SUPPORT_RATIO}", num(p.support_ratio)),
            );
        }
        if p.support_ratio < min_ratio {
            return fail(
                "particles.support_ratio",
                format!(
                    "H/spacing = {} is too small for the {} kernel in {d}D: it must be ≥ √{d} = {min_ratio:.3}, so that a particle's support reaches its diagonal lattice neighbours",
                    p.support_ratio, p.kernel
                ),
            );
        }
        if !p.kernel.is_finite_at_origin() {
            return fail(
                "particles.kernel",
                format!("the {} kernel cannot estimate densities; choose one of the others", p.kernel),
            );
        }
        vector("domain.min", &self.domain.min, d)?;
        vector("domain.max", &self.domain.max, d)?;
        for k in 0..d {
            if self.domain.max[k] <= self.domain.min[k] {
                return fail(
                    "domain.max",
                    format!(
                        "must exceed domain.min on every axis; axis {k}: {} ≤ {}",
                        self.domain.max[k], self.domain.min[k]
                    ),
                );
            }
        }
        if let Some(periodic) = &self.domain.periodic {
            if periodic.len() != d {
                return fail("domain.periodic", format!("needs {d} entries, got {}", periodic.len()));
            }
            let h = self.support_radius();
            for (k, &is_periodic) in periodic.iter().enumerate() {
                let length = self.domain.max[k] - self.domain.min[k];
                if is_periodic && h >= 0.5 * length {
                    return fail(
                        "domain.periodic",
                        format!("axis {k} is periodic with L = {length} m, so H = {h} m must be < L/2"),
                    );
                }
            }
        }
        Ok(())
    }

    /// The `[[fluid]]` blocks: boxes in the domain or meshes, and their initial velocities.
    fn validate_fluid(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let d = self.dimension;
        if let Some(g) = &self.gravity {
            vector("gravity", g, d)?;
        }
        if self.fluid.is_empty() {
            return fail("fluid", "at least one [[fluid]] block is needed".into());
        }
        for (i, f) in self.fluid.iter().enumerate() {
            let key = |k: &str| format!("fluid[{i}].{k}");
            if f.has_box() || f.mesh.is_none() {
                box_in_domain(&key(""), &f.min, &f.max, &self.domain)?;
            }
            if let Some(m) = &f.mesh {
                m.validate(&key("mesh"), d)?;
            }
            if let Some(plane) = &f.below {
                plane.validate(&key("below"), d)?;
            }
            if f.mesh.is_some() && matches!(f.velocity, Some(InitialVelocity::TaylorGreen { .. })) {
                return fail(&key("velocity.type"), "taylor-green needs a box block (min, max), not a mesh".into());
            }
            if f.hydrostatic && self.gravity.as_ref().is_none_or(|g| g.iter().all(|&x| x == 0.0)) {
                return fail(&key("hydrostatic"), "needs a non-zero `gravity`".into());
            }
            match &f.velocity {
                Some(InitialVelocity::Uniform { value }) => {
                    vector(&key("velocity.value"), value, d)?;
                    let speed = value.iter().map(|v| v * v).sum::<f64>().sqrt();
                    if !speed.is_finite() {
                        return fail(
                            &key("velocity.value"),
                            "the speed overflows: components must be below 1e150 m/s".into(),
                        );
                    }
                }
                Some(InitialVelocity::TaylorGreen { amplitude }) => {
                    finite(&key("velocity.amplitude"), *amplitude)?;
                    if !(amplitude * amplitude).is_finite() {
                        return fail(&key("velocity.amplitude"), "must be below 1e150 m/s".into());
                    }
                    if d != 2 {
                        return fail(&key("velocity.type"), format!("taylor-green is a 2D field, the scene is {d}D"));
                    }
                }
                None => {}
            }
        }
        Ok(())
    }

    /// The `[[wall]]`, `[[container]]` and `[[damping]]` tables.
    fn validate_walls(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let d = self.dimension;
        for (i, w) in self.wall.iter().enumerate() {
            let key = |k: &str| format!("wall[{i}].{k}");
            match (&w.mesh, !w.min.is_empty() || !w.max.is_empty()) {
                (Some(_), true) => return fail(&key("mesh"), "give a box (min, max) or a mesh, not both".into()),
                (Some(m), false) => m.validate(&key("mesh"), d)?,
                (None, _) => box_in_domain(&key(""), &w.min, &w.max, &self.domain)?,
            }
            if let Some(motion) = &w.motion {
                motion.validate(&key("motion"), d)?;
            }
            if let Some(floating) = &w.floating {
                if w.motion.is_some() {
                    return fail(&key("floating"), "a wall floats or follows a motion, not both".into());
                }
                floating.validate(&key("floating"), d)?;
                if w.mesh.is_some() && w.solid == SolidSide::Outside {
                    return fail(&key("solid"), "a floating body is the inside of its mesh: solid = \"inside\"".into());
                }
            }
            if let Some(name) = &w.name {
                let earlier = self.wall[..i].iter().filter_map(|o| o.name.as_deref());
                label(&key("name"), name, earlier, "wall")?;
            }
        }
        for (i, c) in self.container.iter().enumerate() {
            let key = |k: &str| format!("container[{i}].{k}");
            vector(&key("inner_min"), &c.inner_min, d)?;
            vector(&key("inner_max"), &c.inner_max, d)?;
            boxed(&key("inner_max"), &c.inner_min, &c.inner_max)?;
            if let Some(t) = c.thickness {
                positive(&key("thickness"), t)?;
                if t < self.support_radius() {
                    return fail(
                        &key("thickness"),
                        format!(
                            "{t} m is thinner than the support radius H = {} m: fluid near the wall would miss wall particles",
                            self.support_radius()
                        ),
                    );
                }
            }
        }
        for (i, z) in self.damping.iter().enumerate() {
            let key = |k: &str| format!("damping[{i}].{k}");
            vector(&key("start"), &z.start, d)?;
            vector(&key("end"), &z.end, d)?;
            if z.start == z.end {
                return fail(&key("end"), "must differ from `start`: the zone's length is |end − start|".into());
            }
            non_negative(&key("rate"), z.rate)?;
        }
        Ok(())
    }

    /// The open boundaries and probes, and the walls of the containers inside the domain, clear of the fluid boxes.
    fn validate_layout(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let d = self.dimension;
        self.validate_open_boundaries()?;
        for (i, probe) in self.probe.iter().enumerate() {
            let key = |k: &str| format!("probe[{i}].{k}");
            label(&key("name"), &probe.name, self.probe[..i].iter().map(|o| o.name.as_str()), "probe")?;
            vector(&key("at"), &probe.at, d)?;
        }
        if let Some(t) = self.output.probe_interval {
            positive("output.probe_interval", t)?;
            if t < self.end_time / MAX_FRAMES {
                return fail(
                    "output.probe_interval",
                    format!("{} s would sample more than 10⁶ times before end_time; raise it", num(t)),
                );
            }
        }
        // Every container's walls, with their thickness, inside the domain.
        let walls = self.wall_regions();
        for w in walls.iter().filter(|w| w.face.is_some()) {
            let name = &w.name;
            if let Some(k) =
                (0..d).find(|&k| w.min[k] < self.domain.min[k] - 1e-12 || w.max[k] > self.domain.max[k] + 1e-12)
            {
                return fail(
                    &format!("{name}.inner_max"),
                    format!(
                        "its walls reach [{}, {}] on axis {k}, beyond the domain [{}, {}]: enlarge `domain` or move the container",
                        w.min[k], w.max[k], self.domain.min[k], self.domain.max[k]
                    ),
                );
            }
        }
        // Fluid boxes must not overlap a wall box (fluid in or near a mesh
        // wall is left out when the scene is built).
        for (i, f) in self.fluid.iter().enumerate().filter(|(_, f)| f.has_box()) {
            for w in &walls {
                let (name, lo, hi) = (&w.name, &w.min, &w.max);
                let overlap = (0..d).all(|k| f.min[k] < hi[k] - 1e-12 && lo[k] < f.max[k] - 1e-12);
                if overlap {
                    return fail(
                        &format!("fluid[{i}]"),
                        format!("overlaps {name} ([{lo:?}, {hi:?}]); fluid and walls must not share space"),
                    );
                }
            }
        }
        Ok(())
    }

    /// The equation of state, density, viscosity, XSPH, shifting and remeshing tables.
    fn validate_physics(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        // The incompressible solvers use the equation of state only for the
        // sound speed of the artificial viscosity.
        if !self.solver.method.is_incompressible() || matches!(self.viscosity, ViscosityConfig::Artificial { .. }) {
            self.equation_of_state.validate()?;
        }
        let dens = &self.density;
        if !(0.0..=1.0).contains(&dens.diffusion) {
            return fail("density.diffusion", format!("δ must be in [0, 1], got {}", dens.diffusion));
        }
        if dens.diffusion > 0.0 && dens.method == DensityMethod::Summation {
            return fail(
                "density.diffusion",
                "density diffusion applies to the continuity equation; set method = \"continuity\" or diffusion = 0"
                    .into(),
            );
        }
        self.viscosity.validate()?;
        if !(0.0..=1.0).contains(&self.xsph.epsilon) {
            return fail("xsph.epsilon", format!("must be in [0, 1], got {}", self.xsph.epsilon));
        }
        if !(0.0..=100.0).contains(&self.shifting.factor) {
            return fail("shifting.factor", format!("must be in [0, 100], got {}", self.shifting.factor));
        }
        if self.remeshing.every > 0 {
            let periodic = self.domain.periodic.as_ref().is_some_and(|p| p.iter().all(|&x| x));
            if !periodic || !self.wall.is_empty() || !self.container.is_empty() {
                return fail(
                    "remeshing.every",
                    "remeshing needs a domain periodic on every axis, filled with fluid and without walls".into(),
                );
            }
        }
        Ok(())
    }

    /// The `[integrator]`, `[solver]` and `[output]` tables.
    fn validate_stepping(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let int = &self.integrator;
        for (key, v) in
            [("integrator.cfl", int.cfl), ("integrator.force", int.force), ("integrator.viscous", int.viscous)]
        {
            if !(MIN_STEP_FACTOR..=1.0).contains(&v) {
                return fail(key, format!("must be in [{MIN_STEP_FACTOR}, 1], got {}", num(v)));
            }
        }
        let floor = self.end_time / crate::limits::MAX_STEPS;
        if let Some(m) = int.max_dt {
            positive("integrator.max_dt", m)?;
            if m < floor {
                return fail(
                    "integrator.max_dt",
                    format!(
                        "{} s would take more than 10⁹ steps to reach end_time = {} s: it must be ≥ {} s",
                        num(m),
                        num(self.end_time),
                        short(floor)
                    ),
                );
            }
        }
        self.validate_solver()?;
        positive("output.interval", self.output.interval)?;
        hdf5_available(self.output.hdf5)?;
        let min_interval = self.end_time / MAX_FRAMES;
        if self.output.interval < min_interval {
            return fail(
                "output.interval",
                format!(
                    "{} s would write more than 10⁶ frames before end_time = {} s: it must be ≥ {} s",
                    num(self.output.interval),
                    num(self.end_time),
                    short(min_interval)
                ),
            );
        }
        let e = self.output.max_density_error;
        if !(e > 0.0 && e <= 10.0) {
            return fail("output.max_density_error", format!("must be in (0, 10], got {}", num(e)));
        }
        Ok(())
    }

    /// The `[analysis]` checks: what each needs of the scene.
    fn validate_analysis(&self) -> Result<(), (String, String)> {
        let fail = |key: &str, message: String| Err((key.to_string(), message));
        let d = self.dimension;
        if let Some(a) = self.analysis.dam_break_column_width {
            positive("analysis.dam_break_column_width", a)?;
        }
        let laminar = matches!(self.viscosity, ViscosityConfig::Morris1997 { .. } | ViscosityConfig::Muller2003 { .. });
        if self.analysis.taylor_green {
            let square = d == 2
                && (self.domain.max[0] - self.domain.min[0] - (self.domain.max[1] - self.domain.min[1])).abs() < 1e-12;
            let periodic = self.domain.periodic.as_ref().is_some_and(|p| p.iter().all(|&x| x));
            if !(square && periodic && laminar) {
                return fail(
                    "analysis.taylor_green",
                    "needs a 2D periodic square domain and a laminar viscosity (morris-1997 or muller-2003)".into(),
                );
            }
        }
        if self.analysis.poiseuille && !(laminar && d >= 2) {
            return fail(
                "analysis.poiseuille",
                "needs 2 or 3 dimensions and a laminar viscosity (morris-1997 or muller-2003)".into(),
            );
        }
        if let Some(x) = self.analysis.channel_section {
            finite("analysis.channel_section", x)?;
            let Some(inlet) = self.inlet.first() else {
                return fail("analysis.channel_section", "needs an [[inlet]]: the channel is the first inlet's".into());
            };
            if d < 2 || !laminar {
                return fail(
                    "analysis.channel_section",
                    "needs 2 or 3 dimensions and a laminar viscosity (morris-1997 or muller-2003)".into(),
                );
            }
            let axis = inlet.velocity.iter().position(|&v| v != 0.0).unwrap_or(0);
            let (lo, hi) = (self.domain.min[axis], self.domain.max[axis]);
            if !(lo..=hi).contains(&x) {
                return fail(
                    "analysis.channel_section",
                    format!(
                        "{} m lies outside the domain [{}, {}] along the inlet's axis {axis}",
                        num(x),
                        num(lo),
                        num(hi)
                    ),
                );
            }
        }
        if self.analysis.wave_maker {
            let piston = self.wall.iter().any(|w| matches!(w.motion, Some(MotionConfig::Piston { .. })));
            let gauge = self.probe.iter().any(|p| p.kind == ProbeKind::Elevation);
            let gravity = self.gravity.as_ref().is_some_and(|g| g.iter().any(|&x| x != 0.0));
            if !(piston && gauge && gravity && self.fluid.iter().any(|f| f.has_box())) {
                return fail(
                    "analysis.wave_maker",
                    "needs gravity, a wall with a piston motion, an elevation probe and a fluid box (the still water)"
                        .into(),
                );
            }
        }
        if self.analysis.hydrostatic && self.gravity.as_ref().is_none_or(|g| g.iter().all(|&x| x == 0.0)) {
            return fail("analysis.hydrostatic", "needs a non-zero `gravity`".into());
        }
        Ok(())
    }
}

impl EquationOfStateConfig {
    fn validate(&self) -> Result<(), (String, String)> {
        match *self {
            EquationOfStateConfig::Linear { stiffness, background_pressure } => {
                positive("equation_of_state.stiffness", stiffness)?;
                non_negative("equation_of_state.background_pressure", background_pressure)
            }
            EquationOfStateConfig::Tait { sound_speed, max_speed, gamma, background_pressure } => {
                non_negative("equation_of_state.background_pressure", background_pressure)?;
                match (sound_speed, max_speed) {
                    (Some(c), _) => positive("equation_of_state.sound_speed", c)?,
                    (None, Some(v)) => positive("equation_of_state.max_speed", v)?,
                    (None, None) => {
                        return Err((
                            "equation_of_state.sound_speed".into(),
                            "give sound_speed (m/s), or max_speed (m/s) to derive it as 10 × max_speed".into(),
                        ));
                    }
                }
                greater_than_one("equation_of_state.gamma", gamma)
            }
            EquationOfStateConfig::IdealGas { gamma, internal_energy } => {
                greater_than_one("equation_of_state.gamma", gamma)?;
                positive("equation_of_state.internal_energy", internal_energy)
            }
        }
    }
}

impl ViscosityConfig {
    fn validate(&self) -> Result<(), (String, String)> {
        match *self {
            ViscosityConfig::None => Ok(()),
            ViscosityConfig::Artificial { alpha, beta } => {
                non_negative("viscosity.alpha", alpha)?;
                non_negative("viscosity.beta", beta)
            }
            ViscosityConfig::Morris1997 { dynamic_viscosity } | ViscosityConfig::Muller2003 { dynamic_viscosity } => {
                positive("viscosity.dynamic_viscosity", dynamic_viscosity)
            }
        }
    }
}

/// A box `[min, max]` of the key prefix `key` (`fluid[0].`) inside the domain.
impl Scene {
    /// `[[inlet]]` and `[[outlet]]`: boxes in the domain, inlets fed along one
    /// open axis through a buffer a whole number of spacings long that covers
    /// the support, clear of the fluid and wall boxes.
    fn validate_open_boundaries(&self) -> Result<(), (String, String)> {
        let (d, dx, h) = (self.dimension, self.particles.spacing, self.support_radius());
        let fail = |key: &str, why: String| Err((key.to_string(), why));
        let overlaps = |min: &[f64], max: &[f64], lo: &[f64], hi: &[f64]| {
            lo.len() == d && hi.len() == d && (0..d).all(|k| min[k] < hi[k] - 1e-12 && lo[k] < max[k] - 1e-12)
        };
        for (i, inlet) in self.inlet.iter().enumerate() {
            let key = |k: &str| format!("inlet[{i}].{k}");
            box_in_domain(&key(""), &inlet.min, &inlet.max, &self.domain)?;
            vector(&key("velocity"), &inlet.velocity, d)?;
            let axes: Vec<usize> = (0..d).filter(|&k| inlet.velocity[k] != 0.0).collect();
            let &[axis] = axes.as_slice() else {
                return fail(
                    &key("velocity"),
                    format!("must point along one axis (one non-zero component), got {:?}", inlet.velocity),
                );
            };
            non_negative(&key("ramp"), inlet.ramp)?;
            let speed = inlet.velocity[axis].abs();
            if speed > 1e150 {
                return fail(&key("velocity"), format!("{} m/s overflows the speeds; at most 1e150", num(speed)));
            }
            if self.domain.periodic.as_ref().is_some_and(|p| p[axis]) {
                return fail(
                    &key("velocity"),
                    format!("the domain is periodic along axis {axis}: an inlet feeds an open axis"),
                );
            }
            let length = inlet.max[axis] - inlet.min[axis];
            if length < h * (1.0 - 1e-9) {
                return fail(
                    &key("max"),
                    format!(
                        "the buffer is {} m long along axis {axis}, shorter than the support radius H = {} m: fluid at the inlet would miss buffer particles",
                        num(length),
                        num(h)
                    ),
                );
            }
            let layers = (length / dx).round();
            if ((length / dx) - layers).abs() > 1e-6 {
                return fail(
                    &key("max"),
                    format!(
                        "the buffer is {} m long along axis {axis}, not a whole number of spacings (dx = {} m): make it {} m, so that it continues the fluid's lattice",
                        num(length),
                        num(dx),
                        num(layers.max(1.0) * dx)
                    ),
                );
            }
            if let Some(b) = self.fluid.iter().position(|f| overlaps(&inlet.min, &inlet.max, &f.min, &f.max)) {
                return fail(&key("max"), format!("the buffer overlaps fluid[{b}]; the buffer is fluid of its own"));
            }
            if let Some(b) = self.wall.iter().position(|w| overlaps(&inlet.min, &inlet.max, &w.min, &w.max)) {
                return fail(&key("max"), format!("the buffer overlaps wall[{b}]"));
            }
        }
        for (i, outlet) in self.outlet.iter().enumerate() {
            let key = |k: &str| format!("outlet[{i}].{k}");
            box_in_domain(&key(""), &outlet.min, &outlet.max, &self.domain)?;
            match (outlet.kind, outlet.pressure) {
                (OutletKind::Deletion, Some(_)) => {
                    return fail(&key("pressure"), "a deletion zone holds no pressure: its fluid is removed".into());
                }
                (OutletKind::Outflow, Some(p)) => finite(&key("pressure"), p)?,
                _ => {}
            }
            if let Some(b) = self.inlet.iter().position(|n| overlaps(&outlet.min, &outlet.max, &n.min, &n.max)) {
                return fail(&key("max"), format!("the zone overlaps inlet[{b}]"));
            }
        }
        Ok(())
    }
}

pub(super) fn box_in_domain(
    key: &str,
    min: &[f64],
    max: &[f64],
    domain: &DomainConfig,
) -> Result<(), (String, String)> {
    let d = domain.min.len();
    vector(&format!("{key}min"), min, d)?;
    vector(&format!("{key}max"), max, d)?;
    boxed(&format!("{key}max"), min, max)?;
    inside(&format!("{key}max"), min, max, domain)
}

/// A name for outputs: letters, digits, `-` and `_`, unlike the `earlier`
/// names of the same kind of `what`.
pub(super) fn label<'a>(
    key: &str,
    name: &str,
    mut earlier: impl Iterator<Item = &'a str>,
    what: &str,
) -> Result<(), (String, String)> {
    let valid = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if !valid {
        return Err((key.into(), format!("`{name}`: use letters, digits, `-` and `_` only")));
    }
    if earlier.any(|o| o == name) {
        return Err((key.into(), format!("`{name}` names an earlier {what} too; names must differ")));
    }
    Ok(())
}

pub(super) fn finite(key: &str, v: f64) -> Result<(), (String, String)> {
    if v.is_finite() { Ok(()) } else { Err((key.into(), format!("must be a finite number, got {}", num(v)))) }
}

pub(super) fn positive(key: &str, v: f64) -> Result<(), (String, String)> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err((key.into(), format!("must be finite and > 0, got {}", num(v)))) }
}

pub(super) fn non_negative(key: &str, v: f64) -> Result<(), (String, String)> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err((key.into(), format!("must be finite and ≥ 0, got {}", num(v))))
    }
}

pub(super) fn greater_than_one(key: &str, v: f64) -> Result<(), (String, String)> {
    if v.is_finite() && v > 1.0 { Ok(()) } else { Err((key.into(), format!("must be finite and > 1, got {}", num(v)))) }
}

pub(super) fn vector(key: &str, v: &[f64], d: usize) -> Result<(), (String, String)> {
    if v.len() != d {
        return Err((key.into(), format!("needs {d} components (the scene's dimension), got {}", v.len())));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err((key.into(), format!("components must be finite, got {}", num(*x))));
    }
    Ok(())
}

pub(super) fn boxed(key: &str, min: &[f64], max: &[f64]) -> Result<(), (String, String)> {
    match (0..min.len()).find(|&k| max[k] <= min[k]) {
        Some(k) => {
            Err((key.into(), format!("must exceed the box's min on every axis; axis {k}: {} ≤ {}", max[k], min[k])))
        }
        None => Ok(()),
    }
}

pub(super) fn inside(key: &str, min: &[f64], max: &[f64], domain: &DomainConfig) -> Result<(), (String, String)> {
    match (0..min.len()).find(|&k| min[k] < domain.min[k] || max[k] > domain.max[k]) {
        Some(k) => Err((
            key.into(),
            format!(
                "the block [{}, {}] on axis {k} leaves the domain [{}, {}]",
                min[k], max[k], domain.min[k], domain.max[k]
            ),
        )),
        None => Ok(()),
    }
}
