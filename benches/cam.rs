//! Benchmarks of the cam hot path: the time-index solve (Eq. 10-11 and 4-6
//! of Chang et al. 2006), the slave evaluations (Eq. 12, 7) and the in-place
//! profile rebuilds, against the 2 µs budget of a six-axis control cycle.

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use sp120::cam::{
    CamMethod, CamProfile, CamWindow, FallbackPolicy, Profile, SolveOptions, TimeIndexQuery,
};

const T: f64 = 0.01;
const AXES: usize = 6;

/// Six axes' plans: 0.5 Hz sinusoids with different phases, 0.1 m.
fn plans(len: usize) -> Vec<Vec<f64>> {
    (0..AXES)
        .map(|i| {
            (0..len)
                .map(|k| 0.1 * (PI * k as f64 * T + 0.7 * i as f64).sin())
                .collect()
        })
        .collect()
}

fn options() -> SolveOptions {
    SolveOptions {
        flat_velocity_m_s: 1e-3,
        no_root_fallback: FallbackPolicy::Closest,
        flat_fallback: FallbackPolicy::Nominal,
    }
}

/// One query per cycle position `k` of the window: the master predicted
/// 0.6 T past the k-th point, searched in (kT, (k+1)T].
fn queries(master: &Profile, n: usize) -> Vec<TimeIndexQuery> {
    let (t0, _) = master.domain();
    (0..n - 1)
        .map(|k| {
            let t_lo = t0 + k as f64 * T;
            let t = t_lo + 0.6 * T;
            TimeIndexQuery {
                x_hat_m: master.eval(t),
                v_hat_m_s: master.slope(t),
                t_lo_s: t_lo,
                t_hi_s: t_lo + T,
            }
        })
        .collect()
}

fn build(method: CamMethod, plans: &[Vec<f64>], start: usize, n: usize) -> Vec<Profile> {
    plans
        .iter()
        .map(|p| {
            let w = CamWindow::new(start as f64 * T, T, &p[start..start + n]).unwrap();
            Profile::new(method, &w).unwrap()
        })
        .collect()
}

/// Solve on axis 0, evaluate the five slaves: one control cycle's cam work.
fn cycle(profiles: &[Profile], q: &TimeIndexQuery, o: &SolveOptions) -> [f64; AXES - 1] {
    let r = profiles[0].time_index(q, o).unwrap();
    let mut out = [0.0; AXES - 1];
    for (s, p) in out.iter_mut().zip(&profiles[1..]) {
        *s = p.eval(r.t_s);
    }
    out
}

fn bench_solve(c: &mut Criterion) {
    let o = options();
    let plans = plans(400);
    // Start the windows near a peak of axis 0 so some queries straddle it.
    let start = 40;
    for (name, method, n) in [
        (
            "piecewise_n16_solve_plus_5_slaves",
            CamMethod::PiecewiseLinear,
            16,
        ),
        (
            "polynomial_n8_solve_plus_5_slaves",
            CamMethod::Polynomial,
            8,
        ),
    ] {
        let profiles = build(method, &plans, start, n);
        let qs = queries(&profiles[0], n);
        let mut i = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(cycle(black_box(&profiles), black_box(&qs[i]), &o))
            })
        });
    }
    let profiles = build(CamMethod::Polynomial, &plans, start, 8);
    let qs = queries(&profiles[0], 8);
    let mut i = 0;
    c.bench_function("polynomial_n8_solve", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(profiles[0].time_index(black_box(&qs[i]), &o).unwrap())
        })
    });
}

fn bench_rebuild(c: &mut Criterion) {
    let plans = plans(400);
    for (name, method, n) in [
        (
            "rebuild_6_axes_piecewise_n16",
            CamMethod::PiecewiseLinear,
            16,
        ),
        ("rebuild_6_axes_polynomial_n8", CamMethod::Polynomial, 8),
    ] {
        let mut profiles = build(method, &plans, 0, n);
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % 300;
                for (p, plan) in profiles.iter_mut().zip(&plans) {
                    let w = CamWindow::new(k as f64 * T, T, &plan[k..k + n]).unwrap();
                    p.rebuild(method, black_box(&w)).unwrap();
                }
                black_box(&profiles);
            })
        });
    }
}

criterion_group!(benches, bench_solve, bench_rebuild);
criterion_main!(benches);
