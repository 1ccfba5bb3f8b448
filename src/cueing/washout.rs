//! The classical washout, one sample at a time (see the module docs of [`super`]).

use super::filter::{Analog, Cascade, Section};
use super::{AircraftState, CueingSettings, G};
use crate::settings::InvalidSetting;

/// What the washout asks of the platform at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cue {
    /// Time (s).
    pub t_s: f64,
    /// The platform's pose about home: x, y, z (base frame, m), roll, pitch, yaw (rad).
    pub pose_offset: [f64; 6],
    /// The tilt-coordination part of roll and pitch (rad).
    pub tilt_rad: [f64; 2],
    /// The specific force asked for after scale and limit, base frame FLU (m/s^2).
    pub demanded_specific_force_flu_m_s2: [f64; 3],
    /// The body rates asked for after scale and limit, FLU (rad/s).
    pub demanded_omega_flu_rad_s: [f64; 3],
}

/// The washout's filters and state.
#[derive(Debug, Clone)]
pub struct Washout {
    settings: CueingSettings,
    period_s: f64,
    translation: [Cascade; 3],
    tilt_lp: [Section; 2],
    rotation: [Section; 3],
    tilt_rad: [f64; 2],
    attitude_rad: [f64; 3],
}

/// A body-frame vector from FRD (the flight models') to FLU (the platform's).
pub fn flu(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[1], -v[2]]
}

impl Washout {
    /// A washout with `settings` stepping at `period_s`, at rest.
    pub fn new(settings: &CueingSettings, period_s: f64) -> Result<Self, InvalidSetting> {
        settings.validate()?;
        crate::settings::positive("cueing period", period_s, false)?;
        let s = settings;
        let translation = std::array::from_fn(|_| {
            let mut sections = vec![Section::new(
                Analog::high_pass2_twice_integrated(s.translation_hp_rad_s, s.translation_hp_zeta),
                period_s,
            )];
            if s.translation_hp_break_rad_s > 0.0 {
                sections.push(Section::new(
                    Analog::high_pass1(s.translation_hp_break_rad_s),
                    period_s,
                ));
            }
            Cascade(sections)
        });
        let lp = Section::new(Analog::low_pass2(s.tilt_lp_rad_s, s.tilt_lp_zeta), period_s);
        let hp = Section::new(
            Analog::high_pass2_integrated(s.rotation_hp_rad_s, s.rotation_hp_zeta),
            period_s,
        );
        Ok(Self {
            settings: settings.clone(),
            period_s,
            translation,
            tilt_lp: [lp; 2],
            rotation: [hp; 3],
            tilt_rad: [0.0; 2],
            attitude_rad: [0.0; 3],
        })
    }

    /// The scaled and limited specific force (FLU): the deviation from level flight is scaled,
    /// not gravity, which the platform feels in full anyway.
    fn specific_force(&self, a: &AircraftState) -> [f64; 3] {
        let f = flu(a.specific_force_frd_m_s2);
        let level = [0.0, 0.0, G];
        std::array::from_fn(|i| {
            let lim = self.settings.translation_limit_m_s2[i];
            let d = (self.settings.translation_scale[i] * (f[i] - level[i])).clamp(-lim, lim);
            level[i] + d
        })
    }

    fn omega(&self, a: &AircraftState) -> [f64; 3] {
        let w = flu(a.omega_frd_rad_s);
        std::array::from_fn(|i| {
            let lim = self.settings.rotation_limit_rad_s[i];
            (self.settings.rotation_scale[i] * w[i]).clamp(-lim, lim)
        })
    }

    /// The tilt (roll, pitch) at which gravity alone gives the low-passed surge and sway
    /// specific force `f` in the cockpit frame. With the attitude `Rx(roll) Ry(pitch)`, gravity's
    /// specific force `R^T (0, 0, g)` is `g (-sin(pitch) cos(roll), sin(roll), ...)`.
    fn tilt_target(&self, f: [f64; 2]) -> [f64; 2] {
        let max = self.settings.tilt_max_rad;
        let roll = (f[1] / G).clamp(-1.0, 1.0).asin().clamp(-max, max);
        let pitch = (-f[0] / (G * roll.cos()))
            .clamp(-1.0, 1.0)
            .asin()
            .clamp(-max, max);
        [roll, pitch]
    }

    /// Starts every filter in the steady state of `first` held for ever, so a flight that
    /// starts in level flight starts the platform at home without a transient.
    pub fn start(&mut self, first: &AircraftState) {
        let f = self.specific_force(first);
        for (i, lp) in self.tilt_lp.iter_mut().enumerate() {
            lp.settle(f[i]);
        }
        self.tilt_rad = self.tilt_target([f[0], f[1]]);
        self.attitude_rad = [self.tilt_rad[0], self.tilt_rad[1], 0.0];
        let a = self.base_accel(&f);
        for (i, t) in self.translation.iter_mut().enumerate() {
            t.settle(a[i]);
        }
        let w = self.omega(first);
        for (i, r) in self.rotation.iter_mut().enumerate() {
            r.settle(w[i]);
        }
    }

    /// The acceleration the platform must have for the pilot to feel `f` (FLU) at the
    /// current attitude: `R f - g`.
    fn base_accel(&self, f: &[f64; 3]) -> [f64; 3] {
        let r = crate::pose::EulerAngles::from_array(self.attitude_rad).rotation();
        let v = r * nalgebra::Vector3::new(f[0], f[1], f[2]);
        [v.x, v.y, v.z - G]
    }

    /// The tilt-coordination angles, roll and pitch (rad): after [`Washout::start`], those of
    /// the first state held for ever.
    pub fn tilt_rad(&self) -> [f64; 2] {
        self.tilt_rad
    }

    /// One sample: the cue for `a`.
    pub fn step(&mut self, a: &AircraftState) -> Cue {
        let f = self.specific_force(a);
        let w = self.omega(a);
        // Tilt coordination, rate-limited.
        let lp = [self.tilt_lp[0].step(f[0]), self.tilt_lp[1].step(f[1])];
        let target = self.tilt_target(lp);
        let step = self.settings.tilt_rate_limit_rad_s * self.period_s;
        for (t, goal) in self.tilt_rad.iter_mut().zip(target) {
            *t += (goal - *t).clamp(-step, step);
        }
        // Translation at the attitude of the last sample.
        let accel = self.base_accel(&f);
        let mut pose = [0.0; 6];
        for i in 0..3 {
            pose[i] = self.translation[i].step(accel[i]);
        }
        // Rotation washed out, plus the tilt.
        let angles: [f64; 3] = std::array::from_fn(|i| self.rotation[i].step(w[i]));
        pose[3] = angles[0] + self.tilt_rad[0];
        pose[4] = angles[1] + self.tilt_rad[1];
        pose[5] = angles[2];
        // Smoothly towards each excursion limit, never past it.
        for (p, e) in pose.iter_mut().zip(self.settings.excursion) {
            *p = soft_limit(*p, e);
        }
        self.attitude_rad = [pose[3], pose[4], pose[5]];
        Cue {
            t_s: a.t_s,
            pose_offset: pose,
            tilt_rad: self.tilt_rad,
            demanded_specific_force_flu_m_s2: f,
            demanded_omega_flu_rad_s: w,
        }
    }
}

/// Up to this share of an excursion limit the cue passes unchanged.
pub const SOFT_KNEE: f64 = 0.7;

/// `x` unchanged up to `SOFT_KNEE * e`, then bent smoothly (value and slope continuous) towards
/// `e`, never past it: the cue keeps its shape where the workspace allows it, and only
/// its largest excursions are compressed.
pub fn soft_limit(x: f64, e: f64) -> f64 {
    let knee = SOFT_KNEE * e;
    let room = e - knee;
    if x.abs() <= knee {
        x
    } else {
        x.signum() * (knee + room * ((x.abs() - knee) / room).tanh())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_soft_limit_is_the_identity_below_its_knee_smooth_at_it_and_bounded() {
        let e = 0.2;
        assert_eq!(soft_limit(0.1, e), 0.1);
        assert_eq!(soft_limit(-0.14, e), -0.14);
        let h = 1e-7;
        let knee = SOFT_KNEE * e;
        let slope = (soft_limit(knee + h, e) - soft_limit(knee, e)) / h;
        assert!((slope - 1.0).abs() < 1e-5, "{slope}");
        for x in [0.3, 1.0, 1e6] {
            assert!(soft_limit(x, e) <= e && soft_limit(-x, e) >= -e);
        }
    }
}
