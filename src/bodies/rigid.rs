//! A floating rigid body: Newton's and Euler's equations for its centre of
//! mass and orientation under the fluid's force and torque and gravity,
//! integrated with the fluid's kicks and drifts.
//!
//! The translation is `M dV/dt = F + M g`. The rotation is Euler's equation
//! in the world frame, `I dω/dt = τ − ω × (I ω)` with `I = R I_b Rᵀ` the
//! body-frame inertia `I_b` turned by the orientation `R` (in 2D
//! `I_zz dω/dt = τ`). A kick advances `V` and `ω` by their rates over a
//! part of the step; a drift moves the centre by `V dt` and turns the
//! orientation by the exact rotation of `ω dt` (a unit quaternion, kept
//! unit). Fixed axes hold the components of `V` or `ω` at zero (a body in
//! heave only: `x` and `rz` fixed).
//!
//! The body's acceleration enters the pressure of its own walls (Adami et
//! al. 2012, eq. 27), and that pressure makes the load that accelerates it:
//! taken from the last load alone, the loop's gain is the ratio of the added
//! mass of the fluid to the body's, above one for light bodies. Each new load
//! therefore relaxes the acceleration rather than replacing it,
//! `a ← (a_load + r a) / (1 + r)` with `r = ρ_fluid/ρ_body`: the body's
//! equation with an artificial added mass `r M` (and `r I`) on both sides
//! (Förster et al. 2007; Idelsohn et al. 2009), which changes no steady
//! acceleration and keeps the loop's gain `(r M − M_a)/((1 + r) M)` inside
//! (−1, 1) for any added mass `M_a` below `(1 + 2r) M`.

use super::quaternion::{Quaternion, apply, apply_transposed, cross, from3, to3};
use crate::math::Vector;

/// The degrees of freedom a body keeps at rest: translations along x, y, z
/// and rotations about x, y, z (world axes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fixed {
    /// `x`, `y`, `z`.
    pub translation: [bool; 3],
    /// `rx`, `ry`, `rz`.
    pub rotation: [bool; 3],
}

/// The force and torque of the fluid on a body (SI), the torque about the
/// body's centre.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Load<const D: usize> {
    /// The force (N; per metre of depth in 2D).
    pub force: Vector<D>,
    /// The torque (N m), about z in 2D.
    pub torque: [f64; 3],
}

/// A rigid body's mass properties and state.
#[derive(Clone, Debug, PartialEq)]
pub struct Rigid<const D: usize> {
    /// The mass `M` (kg; per metre of depth in 2D).
    pub mass: f64,
    /// The inertia tensor `I_b` about the centre of mass in the body frame
    /// (the frame at `t = 0`), kg m²; in 2D only `I_zz` is used.
    pub inertia: [[f64; 3]; 3],
    /// The axes held fixed.
    pub fixed: Fixed,
    /// The centre of mass at `t = 0`.
    pub initial_centre: Vector<D>,
    /// The centre of mass now.
    pub centre: Vector<D>,
    /// The orientation relative to `t = 0`.
    pub orientation: Quaternion,
    /// The centre's velocity.
    pub velocity: Vector<D>,
    /// The angular velocity (rad/s, world frame; z only in 2D).
    pub angular_velocity: [f64; 3],
    /// The centre's acceleration from the loads so far (relaxed).
    pub acceleration: Vector<D>,
    /// The angular acceleration from the loads so far (rad/s², world frame; relaxed).
    pub angular_acceleration: [f64; 3],
    /// The relaxation `r` of each new load's acceleration (the artificial
    /// added mass over the body's mass, `ρ_fluid/ρ_body`; 0: none).
    pub relaxation: f64,
}

impl<const D: usize> Rigid<D> {
    /// A body at rest with its centre at `centre`.
    pub fn at_rest(mass: f64, inertia: [[f64; 3]; 3], centre: Vector<D>, fixed: Fixed) -> Self {
        Self {
            mass,
            inertia,
            fixed,
            initial_centre: centre,
            centre,
            orientation: Quaternion::IDENTITY,
            velocity: Vector::zeros(),
            angular_velocity: [0.0; 3],
            acceleration: Vector::zeros(),
            angular_acceleration: [0.0; 3],
            relaxation: 0.0,
        }
    }

    /// Takes a new load: its accelerations under gravity `g` relax the
    /// body's (`a ← (a_load + r a) / (1 + r)`, see the module's notes).
    pub fn take_load(&mut self, load: &Load<D>, g: Vector<D>) {
        let (a, alpha) = self.accelerations(load, g);
        let r = self.relaxation;
        self.acceleration = (a + self.acceleration * r) * (1.0 / (1.0 + r));
        for (mine, new) in self.angular_acceleration.iter_mut().zip(alpha) {
            *mine = (new + r * *mine) / (1.0 + r);
        }
    }

    /// `V ← V + a dt`, `ω ← ω + α dt` with the accelerations of the loads taken.
    pub fn kick_taken(&mut self, dt: f64) {
        self.velocity += self.acceleration * dt;
        for (w, al) in self.angular_velocity.iter_mut().zip(self.angular_acceleration) {
            *w += al * dt;
        }
    }

    /// The acceleration of the body point now at `x` with the accelerations
    /// of the loads taken: `a + α × r + ω × (ω × r)`.
    pub fn point_acceleration(&self, x: Vector<D>) -> Vector<D> {
        let (r, w) = (to3(x - self.centre), self.angular_velocity);
        self.acceleration + from3(cross(self.angular_acceleration, r)) + from3(cross(w, cross(w, r)))
    }

    /// The centre's acceleration and the angular acceleration under `load`
    /// and gravity `g`, the fixed axes at zero.
    pub fn accelerations(&self, load: &Load<D>, g: Vector<D>) -> (Vector<D>, [f64; 3]) {
        let mut a = load.force * (1.0 / self.mass) + g;
        for k in 0..D {
            if self.fixed.translation[k] {
                a[k] = 0.0;
            }
        }
        let mut alpha = if D == 2 {
            [0.0, 0.0, load.torque[2] / self.inertia[2][2]]
        } else {
            // I = R I_b Rᵀ: I ω = R I_b (Rᵀ ω), and I⁻¹ τ = R I_b⁻¹ (Rᵀ τ).
            let r = self.orientation.matrix();
            let w = self.angular_velocity;
            let i_w = apply(&r, apply(&self.inertia, apply_transposed(&r, w)));
            let gyro = cross(w, i_w);
            let rhs: [f64; 3] = std::array::from_fn(|k| load.torque[k] - gyro[k]);
            apply(&r, solve3(&self.inertia, apply_transposed(&r, rhs)))
        };
        for (a, &fixed) in alpha.iter_mut().zip(&self.fixed.rotation) {
            if fixed {
                *a = 0.0;
            }
        }
        (a, alpha)
    }

    /// `V ← V + a dt`, `ω ← ω + α dt` under `load` and gravity `g`.
    pub fn kick(&mut self, load: &Load<D>, g: Vector<D>, dt: f64) {
        let (a, alpha) = self.accelerations(load, g);
        self.velocity += a * dt;
        for (w, al) in self.angular_velocity.iter_mut().zip(alpha) {
            *w += al * dt;
        }
    }

    /// Moves the centre by `V dt` and turns by `ω dt`.
    pub fn drift(&mut self, dt: f64) {
        self.centre += self.velocity * dt;
        let turn = Quaternion::from_rotation_vector(self.angular_velocity.map(|w| w * dt));
        self.orientation = turn.then_after(self.orientation).normalised();
    }

    /// Where the body point `p0` (its place at `t = 0`) is now.
    pub fn place(&self, p0: Vector<D>) -> Vector<D> {
        self.centre + self.orientation.rotate(p0 - self.initial_centre)
    }

    /// The velocity of the body point now at `x`: `V + ω × r`.
    pub fn velocity_at(&self, x: Vector<D>) -> Vector<D> {
        self.velocity + from3(cross(self.angular_velocity, to3(x - self.centre)))
    }

    /// The acceleration of the body point now at `x` under `load` and
    /// gravity: `a + α × r + ω × (ω × r)`.
    pub fn acceleration_at(&self, x: Vector<D>, load: &Load<D>, g: Vector<D>) -> Vector<D> {
        let (a, alpha) = self.accelerations(load, g);
        let (r, w) = (to3(x - self.centre), self.angular_velocity);
        a + from3(cross(alpha, r)) + from3(cross(w, cross(w, r)))
    }

    /// The kinetic energy `½ M V² + ½ ω·I ω`.
    pub fn kinetic_energy(&self) -> f64 {
        let r = self.orientation.matrix();
        let w = self.angular_velocity;
        let i_w = apply(&r, apply(&self.inertia, apply_transposed(&r, w)));
        let spin = if D == 2 { self.inertia[2][2] * w[2] * w[2] } else { (0..3).map(|k| w[k] * i_w[k]).sum() };
        0.5 * self.mass * self.velocity.norm_squared() + 0.5 * spin
    }
}

/// `M⁻¹ b` for a symmetric positive definite 3×3 `M` (Cramer's rule).
fn solve3(m: &[[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(*m);
    std::array::from_fn(|k| {
        let mut a = *m;
        for (row, &value) in a.iter_mut().zip(&b) {
            row[k] = value;
        }
        det(a) / d
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diagonal(a: f64, b: f64, c: f64) -> [[f64; 3]; 3] {
        [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]]
    }

    #[test]
    fn a_body_falls_freely_and_fixed_axes_hold() {
        let g = Vector::new([0.0, -9.81]);
        let mut body = Rigid::at_rest(2.0, diagonal(0.0, 0.0, 1.0), Vector::new([0.5, 1.0]), Fixed::default());
        let load = Load { force: Vector::new([4.0, 0.0]), torque: [0.0, 0.0, 3.0] };
        let dt = 1e-3;
        for _ in 0..1000 {
            body.kick(&load, g, 0.5 * dt);
            body.drift(dt);
            body.kick(&load, g, 0.5 * dt);
        }
        // Leapfrog is exact for constant accelerations: x = x0 + ½ a t².
        assert!((body.centre[0] - (0.5 + 0.5 * 2.0)).abs() < 1e-12, "{:?}", body.centre);
        assert!((body.centre[1] - (1.0 - 0.5 * 9.81)).abs() < 1e-12);
        assert!((body.angular_velocity[2] - 3.0).abs() < 1e-12);
        assert!((body.orientation.angle_about_z() - 1.5).abs() < 1e-12);
        let mut heave = Rigid::at_rest(
            2.0,
            diagonal(0.0, 0.0, 1.0),
            Vector::new([0.5, 1.0]),
            Fixed { translation: [true, false, false], rotation: [false, false, true] },
        );
        heave.kick(&load, g, 1.0);
        assert_eq!(heave.velocity[0], 0.0);
        assert_eq!(heave.angular_velocity[2], 0.0);
        assert!((heave.velocity[1] + 9.81).abs() < 1e-15);
    }

    #[test]
    fn a_free_spinning_body_keeps_its_energy_and_angular_momentum() {
        // A torque-free asymmetric top: Euler's equations conserve ½ω·Iω and |Iω|.
        let mut body = Rigid::<3>::at_rest(1.0, diagonal(1.0, 2.0, 3.0), Vector::zeros(), Fixed::default());
        body.angular_velocity = [0.1, 2.0, 0.1];
        let momentum = |b: &Rigid<3>| {
            let r = b.orientation.matrix();
            apply(&r, apply(&b.inertia, apply_transposed(&r, b.angular_velocity)))
        };
        let (e0, l0) = (body.kinetic_energy(), momentum(&body));
        let dt = 1e-4;
        let none = Load::default();
        for _ in 0..20_000 {
            body.kick(&none, Vector::zeros(), 0.5 * dt);
            body.drift(dt);
            body.kick(&none, Vector::zeros(), 0.5 * dt);
        }
        let (e, l) = (body.kinetic_energy(), momentum(&body));
        assert!((e / e0 - 1.0).abs() < 1e-3, "energy {e} vs {e0}");
        let dl = ((l[0] - l0[0]).powi(2) + (l[1] - l0[1]).powi(2) + (l[2] - l0[2]).powi(2)).sqrt();
        assert!(dl < 1e-3 * 4.0, "angular momentum {l:?} vs {l0:?}");
    }

    /// The loop through the body's own wall pressure, as a load that falls
    /// by the added mass `M_a` times the acceleration last taken: relaxed by
    /// `r = ρ_fluid/ρ_body` it converges to the coupled body's acceleration
    /// `(F₀ + M g)/(M + M_a)` for `M_a` below `(1 + 2r) M`; taken whole
    /// (`r = 0`) it diverges once `M_a > M`.
    #[test]
    fn relaxed_loads_converge_through_the_added_mass_loop() {
        let g = Vector::new([0.0, -9.81]);
        let (mass, f0) = (2.0, 30.0);
        let run = |relaxation: f64, added: f64| {
            let mut body = Rigid::at_rest(mass, diagonal(0.0, 0.0, 1.0), Vector::zeros(), Fixed::default());
            body.relaxation = relaxation;
            for _ in 0..400 {
                let load = Load { force: Vector::new([0.0, f0 - added * body.acceleration[1]]), torque: [0.0; 3] };
                body.take_load(&load, g);
            }
            body.acceleration[1]
        };
        for added in [0.5, 2.0, 8.0, 9.5] {
            let coupled = (f0 + mass * g[1]) / (mass + added);
            let a = run(2.0, added);
            assert!((a - coupled).abs() < 1e-9 * coupled.abs(), "M_a = {added}: {a} vs {coupled}");
        }
        let beyond = run(2.0, 10.5);
        assert!(beyond.is_nan() || beyond.abs() > 1e3, "beyond (1 + 2r) M the loop diverges: {beyond}");
        assert!((run(0.0, 3.0) / ((f0 + mass * g[1]) / 5.0) - 1.0).abs() > 1.0, "whole loads diverge");
        assert!((run(0.0, 1.5) / ((f0 + mass * g[1]) / 3.5) - 1.0).abs() < 1e-9, "below M they converge");
        // A constant load is taken at its own acceleration.
        let mut body = Rigid::at_rest(mass, diagonal(0.0, 0.0, 1.0), Vector::zeros(), Fixed::default());
        body.relaxation = 2.0;
        let load = Load { force: Vector::new([4.0, 0.0]), torque: [0.0, 0.0, 3.0] };
        for _ in 0..200 {
            body.take_load(&load, g);
        }
        assert!((body.acceleration - Vector::new([2.0, -9.81])).norm() < 1e-12, "{:?}", body.acceleration);
        assert!((body.angular_acceleration[2] - 3.0).abs() < 1e-12);
        body.kick_taken(0.5);
        assert!((body.velocity - Vector::new([1.0, -4.905])).norm() < 1e-12);
        assert!((body.angular_velocity[2] - 1.5).abs() < 1e-12);
        // A point at r = (1, 0) of a body spun at ω = 1.5 with α = 3: a + α × r + ω × (ω × r).
        let p = body.point_acceleration(Vector::new([1.0, 0.0]));
        assert!((p - Vector::new([2.0 - 2.25, -9.81 + 3.0])).norm() < 1e-12, "{p:?}");
    }

    #[test]
    fn points_of_the_body_move_with_its_centre_and_spin() {
        let mut body = Rigid::<2>::at_rest(1.0, diagonal(0.0, 0.0, 1.0), Vector::new([1.0, 1.0]), Fixed::default());
        body.velocity = Vector::new([0.5, 0.0]);
        body.angular_velocity = [0.0, 0.0, 2.0];
        let p0 = Vector::new([2.0, 1.0]);
        let (dt, x0) = (1e-6, body.place(p0));
        let v = body.velocity_at(x0);
        body.drift(dt);
        let moved = (body.place(p0) - x0) * (1.0 / dt);
        assert!((moved - v).norm() < 1e-5, "{moved:?} vs {v:?}");
        // Centripetal: a point at r = 1 spun at ω = 2 accelerates ω² r towards the centre.
        let a =
            body.acceleration_at(body.place(p0), &Load { force: Vector::zeros(), torque: [0.0; 3] }, Vector::zeros());
        assert!((a.norm() - 4.0).abs() < 1e-4, "{a:?}");
    }
}
