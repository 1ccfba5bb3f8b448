//! The classical washout's own frequency response for the six direct tests, from its transfer
//! functions: the independent calculation that an OMCT on an ideal backend must reproduce.
//!
//! Small-signal, per axis, in the cockpit frame (see [`crate::cueing`] for the structure):
//! - rotation (roll, pitch): `s_r HP_r(s) + s_t LP(s)`: the rotational washout of the rate plus
//!   the tilt coordination of the gravity the rotation turns into the specific force (roll
//!   phi gives `g phi` of sway, which tilt renders as `s_t LP phi` of roll);
//! - yaw: `s_r HP_r(s)`;
//! - surge, sway: `s_t (LP(s) + HP_t(s) (1 - LP(s) z^-1))`: the tilt's gravity plus the
//!   translational washout of what the tilt leaves (the washout rotates the specific force by
//!   the attitude of the sample before, `z^-1`);
//! - heave: `s_t HP_t(s)`.
//!
//! `HP_r` is the rotational second-order high-pass, `HP_t` the translational one (times the
//! first-order break term when third order), `LP` the tilt's low-pass. Each is evaluated where
//! the Tustin transform maps the frequency, `w' = (2 / T) tan(w T / 2)`, so the comparison is
//! with the discrete filters the washout runs. The washout's filters output an angle
//! (`HP_r / s`) and a displacement (`HP_t / s^2`), whose true rate and acceleration at w are
//! `j w` and `-w^2` times them: so `HP_r` carries `w / w'` and `HP_t` `(w / w')^2`. The
//! look-ahead adds `e^{-j w M T}`.

use nalgebra::Complex;

use super::OmctTest;
use crate::cueing::{Analog, CueingSettings};

fn h(a: &Analog, w: f64) -> Complex<f64> {
    let (g, p) = a.response(w);
    Complex::from_polar(g, p)
}

/// The washout's response for a direct test at `w` rad/s, control period `period_s`, look-ahead
/// `lookahead` periods; `None` for a cross-coupling test.
pub fn direct_response(
    test: OmctTest,
    cueing: &CueingSettings,
    w: f64,
    period_s: f64,
    lookahead: usize,
) -> Option<Complex<f64>> {
    let c = cueing;
    let ww = 2.0 / period_s * (w * period_s / 2.0).tan();
    let hp_r = h(
        &Analog::high_pass2(c.rotation_hp_rad_s, c.rotation_hp_zeta),
        ww,
    );
    let lp = h(&Analog::low_pass2(c.tilt_lp_rad_s, c.tilt_lp_zeta), ww);
    let mut hp_t = h(
        &Analog::high_pass2(c.translation_hp_rad_s, c.translation_hp_zeta),
        ww,
    );
    if c.translation_hp_break_rad_s > 0.0 {
        hp_t *= h(&Analog::high_pass1(c.translation_hp_break_rad_s), ww);
    }
    let hp_r = hp_r * (w / ww);
    let hp_t = hp_t * (w / ww).powi(2);
    let z1 = Complex::from_polar(1.0, -w * period_s);
    let delay = Complex::from_polar(1.0, -w * period_s * lookahead as f64);
    let one = Complex::new(1.0, 0.0);
    let (sr, st) = (c.rotation_scale, c.translation_scale);
    let r = match test {
        OmctTest::Roll => hp_r * sr[0] + lp * st[1],
        OmctTest::Pitch => hp_r * sr[1] + lp * st[0],
        OmctTest::Yaw => hp_r * sr[2],
        OmctTest::Surge => (lp + hp_t * (one - lp * z1)) * st[0],
        OmctTest::Sway => (lp + hp_t * (one - lp * z1)) * st[1],
        OmctTest::Heave => hp_t * st[2],
        _ => return None,
    };
    Some(r * delay)
}

/// How far the chain departs from the washout's own response over the direct tests of
/// `points`: the RMS of `gain / TF - 1` (a fraction) and the mean of `phase - TF phase` (deg)
/// at the frequencies from 6 rad/s up, where a platform's lag shows; `None` without direct
/// points.
pub fn chain_deviation(
    points: &[super::OmctPoint],
    cueing: &CueingSettings,
    period_s: f64,
    lookahead: usize,
) -> Option<(f64, f64)> {
    let mut sq = 0.0;
    let mut n = 0usize;
    let mut lag = 0.0;
    let mut m = 0usize;
    for p in points {
        let Some(h) = direct_response(p.test, cueing, p.omega_rad_s, period_s, lookahead) else {
            continue;
        };
        sq += (p.gain / h.norm() - 1.0).powi(2);
        n += 1;
        if p.omega_rad_s >= 6.0 {
            let mut d = p.phase_deg - h.arg().to_degrees();
            d -= 360.0 * (d / 360.0).round();
            lag += d;
            m += 1;
        }
    }
    (n > 0).then(|| {
        (
            (sq / n as f64).sqrt(),
            if m > 0 { lag / m as f64 } else { 0.0 },
        )
    })
}
