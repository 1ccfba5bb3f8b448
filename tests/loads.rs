//! The load model against conservation of energy. Along a smooth six-axis motion, the power the
//! six actuators deliver with the predicted loads, `sum_i tau_i p_dot_i`, must equal the rate of
//! change of the mechanism's energy (cockpit, sliders and links, kinetic plus potential). The
//! energy here is computed from positions alone (inverse kinematics at nearby times, velocities
//! by central differences), so it shares nothing with the virtual-work derivation of
//! `loads::link_loads` or with `J^T F` but the geometry.

mod common;

use common::{shipped, Rng};
use nalgebra::{Matrix3, Vector3, Vector6};
use sp120::kinematics::{inverse, Pose};
use sp120::motion::sinusoid::euler_motion;
use sp120::platform::Platform;

/// A six-axis sum of sinusoids about home: `x(t)` and its first two derivatives.
struct Wave {
    home: Vector6<f64>,
    amp: Vector6<f64>,
    omega: Vector6<f64>,
    phase: Vector6<f64>,
}

impl Wave {
    fn random(p: &Platform, rng: &mut Rng) -> Self {
        let h = p.cockpit.home.to_array();
        let scale = [0.06, 0.06, 0.04, 0.06, 0.06, 0.08];
        Self {
            home: Vector6::from_row_slice(&h),
            amp: Vector6::from_fn(|i, _| scale[i] * (0.3 + 0.7 * rng.unit())),
            omega: Vector6::from_fn(|_, _| std::f64::consts::TAU * (0.3 + 1.2 * rng.unit())),
            phase: Vector6::from_fn(|_, _| rng.sym(std::f64::consts::PI)),
        }
    }

    fn at(&self, t: f64) -> [Vector6<f64>; 3] {
        let s = Vector6::from_fn(|i, _| (self.omega[i] * t + self.phase[i]).sin());
        let c = Vector6::from_fn(|i, _| (self.omega[i] * t + self.phase[i]).cos());
        let x = self.home + self.amp.component_mul(&s);
        let xd = self.amp.component_mul(&self.omega).component_mul(&c);
        let xdd = -self
            .amp
            .component_mul(&self.omega.component_mul(&self.omega))
            .component_mul(&s);
        [x, xd, xdd]
    }

    fn pose(&self, t: f64) -> Pose {
        let x = self.at(t)[0];
        Pose::from_array(std::array::from_fn(|i| x[i]))
    }
}

/// Where every mass of the mechanism is at time `t`.
struct Configuration {
    cockpit_position: Vector3<f64>,
    cockpit_rotation: Matrix3<f64>,
    sliders_m: [f64; 6],
    lower_base: [Vector3<f64>; 6],
    upper_base: [Vector3<f64>; 6],
}

fn configuration(p: &Platform, pose: &Pose) -> Configuration {
    let ik = inverse(p, pose).expect("reachable");
    let lower_base = std::array::from_fn(|i| {
        let s = &p.sliders[i];
        let g = &p.guideways[s.guideway];
        g.origin_base.coords
            + g.rotation_base * (s.lower_joint_guideway + Vector3::y() * ik.sliders_m[i])
    });
    let upper_base = std::array::from_fn(|i| pose.position_base + ik.upper_arm_base[i]);
    Configuration {
        cockpit_position: pose.position_base,
        cockpit_rotation: pose.angles.rotation(),
        sliders_m: std::array::from_fn(|i| ik.sliders_m[i]),
        lower_base,
        upper_base,
    }
}

/// The mechanism's energy at `t` (J), velocities by a fourth-order central difference of the
/// positions with step `h`.
fn energy(p: &Platform, wave: &Wave, t: f64, h: f64) -> f64 {
    let c0 = configuration(p, &wave.pose(t));
    let cs = [-2.0, -1.0, 1.0, 2.0].map(|k| configuration(p, &wave.pose(t + k * h)));
    let w = [1.0, -8.0, 8.0, -1.0].map(|x| x / (12.0 * h));
    let rate = |f: &dyn Fn(&Configuration) -> Vector3<f64>| -> Vector3<f64> {
        cs.iter().zip(w).map(|(c, w)| f(c) * w).sum()
    };
    let g = p.gravity_base;

    let ck = &p.cockpit;
    let v = rate(&|c| c.cockpit_position);
    let r_dot: Matrix3<f64> = cs.iter().zip(w).map(|(c, w)| c.cockpit_rotation * w).sum();
    let skew = r_dot * c0.cockpit_rotation.transpose();
    let omega = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
    let inertia_base = c0.cockpit_rotation * ck.inertia_cockpit * c0.cockpit_rotation.transpose();
    let mut e = 0.5 * ck.mass_kg * v.norm_squared() + 0.5 * omega.dot(&(inertia_base * omega))
        - ck.mass_kg * g.dot(&c0.cockpit_position);

    for (i, s) in p.sliders.iter().enumerate() {
        let rail = p.guideways[s.guideway].rotation_base * Vector3::y();
        let p_dot: f64 = cs.iter().zip(w).map(|(c, w)| c.sliders_m[i] * w).sum();
        e += 0.5 * s.moving_mass_kg * p_dot * p_dot
            - s.moving_mass_kg * g.dot(&rail) * c0.sliders_m[i];

        let l = &s.link;
        let (a, b) = (c0.lower_base[i], c0.upper_base[i]);
        let (a_dot, b_dot) = (rate(&|c| c.lower_base[i]), rate(&|c| c.upper_base[i]));
        let length = (b - a).norm();
        let u = (b - a) / length;
        let omega_link = u.cross(&(b_dot - a_dot)) / length;
        let com = a * (1.0 - l.com_fraction) + b * l.com_fraction;
        let com_dot = a_dot * (1.0 - l.com_fraction) + b_dot * l.com_fraction;
        e += 0.5 * l.mass_kg * com_dot.norm_squared()
            + 0.5 * l.inertia_transverse_kg_m2 * omega_link.norm_squared()
            - l.mass_kg * g.dot(&com);
    }
    e
}

/// The actuators' power with the predicted loads at `t` (W).
fn power(p: &Platform, wave: &Wave, t: f64, with_links: bool) -> f64 {
    let [x, xd, xdd] = wave.at(t);
    let l = common::loads(p, &euler_motion(&x, &xd, &xdd));
    let tau = if with_links {
        l.total()
    } else {
        l.cockpit_and_sliders
    };
    tau.dot(&l.rates)
}

#[test]
fn predicted_loads_deliver_the_power_the_mechanism_s_energy_takes() {
    let (_, p) = shipped();
    let mut rng = Rng::new(7);
    for trial in 0..3 {
        let wave = Wave::random(&p, &mut rng);
        let (big_h, h) = (1e-3, 1e-4);
        let (mut worst, mut worst_without, mut scale): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for k in 0..40 {
            let t = 0.05 * k as f64;
            let de_dt: f64 = [-2.0, -1.0, 1.0, 2.0]
                .iter()
                .zip([1.0, -8.0, 8.0, -1.0])
                .map(|(s, w)| energy(&p, &wave, t + s * big_h, h) * w / (12.0 * big_h))
                .sum();
            let with = power(&p, &wave, t, true);
            worst = worst.max((with - de_dt).abs());
            worst_without = worst_without.max((power(&p, &wave, t, false) - de_dt).abs());
            scale = scale.max(de_dt.abs());
        }
        eprintln!(
            "trial {trial}: peak power {scale:.1} W; worst |P - dE/dt| {worst:.2e} W with the links' term, {worst_without:.2e} W without"
        );
        assert!(
            worst < 1e-6 * scale,
            "power balance off by {worst:.3e} W of {scale:.1} W"
        );
        // The links' term is what is under test: without it the balance fails by far.
        assert!(worst_without > 1e-3 * scale);
    }
}
