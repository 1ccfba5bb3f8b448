//! Integration tests of `sp120::cam`: cam profiles (Eq. 1-2, 8-9 of Chang et
//! al. 2006), the time-index solve (Eq. 3-6, 10-11) and the method choice.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use sp120::cam::{
    abs_basis_coefficients, abs_basis_matrix, eval_abs_basis, monomial_vandermonde,
    predict_master_position_m, select_method, solve_time_index, CamMethod, CamMethodSetting,
    CamProfile, CamWindow, FallbackPolicy, PiecewiseLinearProfile, PolynomialProfile, Profile,
    SolveOptions, SolveOutcome, TimeIndexQuery, MAX_POLYNOMIAL_POINTS,
};

/// Counts this thread's heap allocations, so the allocation-free test is not
/// disturbed by tests running on other threads.
struct CountingAlloc;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count_alloc() {
    // try_with: TLS may already be torn down while a thread exits.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: forwards every call unchanged to the system allocator.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_alloc();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_alloc();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_alloc();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// Control period of the SP-120 controller, s.
const T: f64 = 0.01;

/// The planned master motion: a 0.5 Hz, 0.1 m sinusoid.
fn plan_m(t_s: f64) -> f64 {
    0.1 * (2.0 * PI * 0.5 * t_s).sin()
}

fn window_values(t0_s: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| plan_m(t0_s + k as f64 * T)).collect()
}

fn options(policy: FallbackPolicy) -> SolveOptions {
    SolveOptions {
        flat_velocity_m_s: 1e-3,
        no_root_fallback: policy,
        flat_fallback: policy,
    }
}

fn query(x_hat_m: f64, v_hat_m_s: f64, t_lo_s: f64, t_hi_s: f64) -> TimeIndexQuery {
    TimeIndexQuery {
        x_hat_m,
        v_hat_m_s,
        t_lo_s,
        t_hi_s,
    }
}

fn xorshift(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn profiles_are_send_sync_objects() {
    fn assert_send_sync<P: Send + Sync + ?Sized>() {}
    assert_send_sync::<dyn CamProfile>();
    assert_send_sync::<Profile>();
    let y = window_values(0.3, 8);
    let w = CamWindow::new(0.3, T, &y).unwrap();
    let boxed: Vec<Box<dyn CamProfile>> = vec![
        w.build_boxed(CamMethod::Polynomial).unwrap(),
        w.build_boxed(CamMethod::PiecewiseLinear).unwrap(),
    ];
    for p in &boxed {
        assert_eq!(p.domain(), (0.3, 0.3 + 7.0 * T));
        assert!((p.eval(0.3 + 3.0 * T) - y[3]).abs() < 1e-12);
    }
}

#[test]
fn polynomial_reproduces_planned_sinusoid_for_every_n() {
    // Absolute window start of 123 s: the solve must not depend on t0 ~ 0.
    for n in 2..=MAX_POLYNOMIAL_POINTS {
        let t0 = 123.0;
        let y = window_values(t0, n);
        let p = PolynomialProfile::new(t0, T, &y).unwrap();
        for (k, &yk) in y.iter().enumerate() {
            let err = (p.eval(t0 + k as f64 * T) - yk).abs();
            assert!(err < 1e-9, "n={n} k={k} err={err:e}");
        }
        // Between the points it follows the smooth plan (interpolation error).
        if n >= 6 {
            let mid = t0 + 2.5 * T;
            assert!((p.eval(mid) - plan_m(mid)).abs() < 1e-9);
        }
    }
}

#[test]
fn monomial_vandermonde_of_eq2_is_ill_conditioned() {
    let n = 16;
    let v = monomial_vandermonde(n, T);
    let sv = v.clone().singular_values();
    let rcond_raw = sv.min() / sv.max();
    let tm = abs_basis_matrix(n, T);
    let sv = tm.singular_values();
    let cond_tmatrix = sv.max() / sv.min();
    // The monomial basis on the window mapped to [-1, 1], the basis the root
    // finder works in.
    let h = (n - 1) as f64 / 2.0;
    let vu = DMatrix::from_fn(n, n, |i, j| ((i as f64 - h) / h).powi(j as i32));
    let sv = vu.singular_values();
    let cond_scaled = sv.max() / sv.min();
    println!(
        "N=16, T=10 ms: 1/cond(Eq. 2 Vandermonde) = {rcond_raw:e}, \
         cond(scaled Vandermonde on [-1,1]) = {cond_scaled:e}, cond(Eq. 9 T_matrix) = {cond_tmatrix:e}"
    );
    // Numerically singular: the reciprocal condition is below f64 epsilon.
    assert!(rcond_raw < f64::EPSILON);
    assert!(cond_scaled < 1e7);
    assert!(cond_tmatrix < 1e3);

    // Consequence 1: rough (worst-case) data, Eq. 2 solved by LU misses the
    // planned points by micrometres; the Newton form hits them.
    let mut rnd = xorshift(0x2545_f491_4f6c_dd1d);
    let y: Vec<f64> = (0..n).map(|_| 0.2 * rnd() - 0.1).collect();
    let c = v
        .clone()
        .lu()
        .solve(&DVector::from_column_slice(&y))
        .unwrap();
    let raw_err = (0..n)
        .map(|k| {
            let tk = k as f64 * T;
            let f: f64 = (0..n).map(|j| c[j] * tk.powi(j as i32)).sum();
            (f - y[k]).abs()
        })
        .fold(0.0, f64::max);
    let p = PolynomialProfile::new(0.0, T, &y).unwrap();
    let newton_err = (0..n)
        .map(|k| (p.eval(k as f64 * T) - y[k]).abs())
        .fold(0.0, f64::max);
    println!("rough data: Eq. 2 LU node error {raw_err:e} m, Newton form {newton_err:e} m");
    assert!(raw_err > 1e-9);
    assert!(newton_err < 1e-9);

    // Consequence 2: the coefficients c_n of Eq. 1 move by ~1e12 when one
    // planned point moves by 1 nm.
    let ys = window_values(0.0, n);
    let c1 = v
        .clone()
        .lu()
        .solve(&DVector::from_column_slice(&ys))
        .unwrap();
    let mut ys2 = ys.clone();
    ys2[7] += 1e-9;
    let c2 = v.lu().solve(&DVector::from_column_slice(&ys2)).unwrap();
    let dc = (&c2 - &c1).amax();
    println!("1 nm on one point moves the monomial coefficients by {dc:e}");
    assert!(dc > 1e9);
}

#[test]
fn t_matrix_solution_equals_linear_interpolant() {
    let t0 = 40.0;
    let n = 16;
    let y: Vec<f64> = (0..n)
        .map(|k| 0.1 * (2.0 * PI * 6.0 * k as f64 * T).sin() + 0.35)
        .collect();
    let c = abs_basis_coefficients(T, &y).unwrap();
    let p = PiecewiseLinearProfile::new(t0, T, &y).unwrap();
    let mut worst = 0.0f64;
    for i in 0..=3000 {
        let t = t0 + i as f64 * (n - 1) as f64 * T / 3000.0;
        let lin = {
            let s = (t - t0) / T;
            let k = (s.floor() as usize).min(n - 2);
            y[k] + (s - k as f64) * (y[k + 1] - y[k])
        };
        worst = worst.max((eval_abs_basis(c.as_slice(), t0, T, t) - lin).abs());
        worst = worst.max((p.eval(t) - lin).abs());
    }
    assert!(worst < 1e-9, "worst {worst:e}");
    // Outside [0, (N-1)T] Eq. (8) is linear with slope +sum c_n to the right,
    // which is not the last segment's slope.
    let sum_c: f64 = c.iter().sum();
    let end = t0 + (n - 1) as f64 * T;
    let beyond = eval_abs_basis(c.as_slice(), t0, T, end + 0.02);
    assert!((beyond - (y[n - 1] + sum_c * 0.02)).abs() < 1e-9);
    let last_slope = (y[n - 1] - y[n - 2]) / T;
    assert!((sum_c - last_slope).abs() > 1e-3);
    assert!((p.eval(end + 0.02) - (y[n - 1] + last_slope * 0.02)).abs() < 1e-12);
}

#[test]
fn fig6_dual_solution_piecewise() {
    // A V in the region (kT, (k+2)T]: 0.01 m is crossed falling at kT + T/2
    // and rising at kT + 3T/2 (the root near the region's end, as in Fig. 6).
    let t0 = 2.0;
    let y = [0.03, 0.02, 0.0, 0.02, 0.03];
    let p = PiecewiseLinearProfile::new(t0, T, &y).unwrap();
    let (lo, hi) = (t0 + T, t0 + 3.0 * T);
    let o = options(FallbackPolicy::Hold);
    let up = solve_time_index(&p, &query(0.01, 0.2, lo, hi), &o).unwrap();
    assert_eq!(up.outcome, SolveOutcome::Unique);
    assert!((up.t_s - (t0 + 2.5 * T)).abs() < 1e-12);
    let down = solve_time_index(&p, &query(0.01, -0.2, lo, hi), &o).unwrap();
    assert_eq!(down.outcome, SolveOutcome::Unique);
    assert!((down.t_s - (t0 + 1.5 * T)).abs() < 1e-12);
    for r in [up, down] {
        assert!((p.eval(r.t_s) - 0.01).abs() < 1e-12);
    }
}

#[test]
fn fig6_dual_solution_polynomial() {
    // The plan's trough falls mid-region in (kT, (k+1)T]; the interpolant of
    // the symmetric points is symmetric, so the two roots are mirror images.
    let t0 = 0.7;
    let trough = t0 + 3.5 * T;
    let plan = |t: f64| 0.1 - 0.1 * (PI * (t - trough)).cos();
    let y: Vec<f64> = (0..8).map(|k| plan(t0 + k as f64 * T)).collect();
    let p = PolynomialProfile::new(t0, T, &y).unwrap();
    let (lo, hi) = (t0 + 3.0 * T, t0 + 4.0 * T);
    let x = p.eval(trough + 0.3 * T);
    assert!(
        (p.eval(trough - 0.3 * T) - x).abs() < 1e-9,
        "symmetric roots"
    );
    let o = options(FallbackPolicy::Hold);
    let up = solve_time_index(&p, &query(x, 0.05, lo, hi), &o).unwrap();
    let down = solve_time_index(&p, &query(x, -0.05, lo, hi), &o).unwrap();
    assert_eq!(up.outcome, SolveOutcome::Unique);
    assert_eq!(down.outcome, SolveOutcome::Unique);
    assert!(
        (up.t_s - (trough + 0.3 * T)).abs() < 1e-8,
        "{}",
        up.t_s - trough
    );
    assert!((down.t_s - (trough - 0.3 * T)).abs() < 1e-8);
    assert!(p.slope(up.t_s) > 0.0 && p.slope(down.t_s) < 0.0);
}

#[test]
fn unique_roots_are_exact_and_in_region() {
    // Sweep windows over a whole period of the plan, both methods, including
    // the velocity reversals at 0.5 s and 1.5 s.
    let o = options(FallbackPolicy::Nominal);
    let mut unique = 0;
    for (method, n) in [(CamMethod::Polynomial, 8), (CamMethod::PiecewiseLinear, 16)] {
        for w in 0..40 {
            let t0 = w as f64 * 0.05;
            let y = window_values(t0, n);
            let p = CamWindow::new(t0, T, &y).unwrap().build(method).unwrap();
            for k in 0..n - 1 {
                let t_lo = t0 + k as f64 * T;
                let t_true = t_lo + 0.6 * T;
                let x_hat = p.eval(t_true);
                let v_hat = p.slope(t_true);
                let r = p
                    .time_index(&query(x_hat, v_hat, t_lo, t_lo + T), &o)
                    .unwrap();
                if v_hat.abs() <= o.flat_velocity_m_s {
                    assert!(matches!(r.outcome, SolveOutcome::Flat { .. }));
                    continue;
                }
                assert_eq!(r.outcome, SolveOutcome::Unique, "{method:?} t0={t0} k={k}");
                assert!(r.t_s > t_lo && r.t_s <= t_lo + T);
                let res = (p.eval(r.t_s) - x_hat).abs();
                assert!(res < 1e-12, "{method:?} residual {res:e}");
                assert!((r.t_s - t_true).abs() < 1e-9);
                unique += 1;
            }
        }
    }
    assert!(unique > 800, "{unique}");
}

#[test]
fn tracking_loop_solutions_stay_in_region() {
    // A master lagging the plan by 15 ms and overshooting its peaks by 0.5%:
    // every cycle's index lies in (t_k, (k+1)T] or is a documented fallback.
    let n = 10;
    for policy in [
        FallbackPolicy::Nominal,
        FallbackPolicy::Hold,
        FallbackPolicy::Closest,
    ] {
        let o = options(policy);
        let mut t_k: f64 = 0.0;
        let mut counts = [0usize; 4];
        for k in 0..300 {
            let now = k as f64 * T;
            let t0 = now.min(t_k).max(now - 0.05);
            let y = window_values(t0, n);
            let p = CamWindow::new(t0, T, &y)
                .unwrap()
                .build(CamMethod::PiecewiseLinear)
                .unwrap();
            let x_k = 1.005 * plan_m(now - 0.015);
            let v_hat = 0.1 * PI * (PI * now).cos();
            let x_hat = predict_master_position_m(x_k, v_hat, T);
            let t_hi = now + T;
            let r = p.time_index(&query(x_hat, v_hat, t_k, t_hi), &o).unwrap();
            match r.outcome {
                SolveOutcome::Unique | SolveOutcome::Chosen { .. } => {
                    assert!(r.t_s > t_k && r.t_s <= t_hi);
                    assert!((p.eval(r.t_s) - x_hat).abs() < 1e-12);
                    counts[0] += 1;
                }
                SolveOutcome::NoRoot { applied, .. } | SolveOutcome::Flat { applied } => {
                    assert!(r.t_s >= t_k && r.t_s <= t_hi);
                    if applied == FallbackPolicy::Nominal {
                        assert_eq!(r.t_s, (t_k + T).min(t_hi));
                    }
                    counts[if matches!(r.outcome, SolveOutcome::Flat { .. }) {
                        2
                    } else {
                        1
                    }] += 1;
                }
            }
            t_k = r.t_s;
        }
        // The overshoot produces reversal cycles with no right-sign root.
        assert!(counts[1] > 0, "{policy:?}: {counts:?}");
        println!(
            "{policy:?}: roots {} no-root {} flat {}",
            counts[0], counts[1], counts[2]
        );
    }
}

/// Runs 6 s of a master following the plan `gain * f(t - lag)` against a
/// piecewise-linear cam; returns (max index lag behind wall clock in s, mean
/// |x_k - f(t_k)| in m, NoRoot count).
fn track(policy: FallbackPolicy, lag_s: f64, gain: f64) -> (f64, f64, usize) {
    let o = SolveOptions {
        flat_velocity_m_s: 1e-3,
        no_root_fallback: policy,
        flat_fallback: FallbackPolicy::Nominal,
    };
    let n = 10;
    let mut t_k: f64 = 0.0;
    let (mut max_lag, mut err_sum, mut no_root) = (0.0f64, 0.0, 0);
    let cycles = 600;
    for k in 0..cycles {
        let now = k as f64 * T;
        let t0 = now.min(t_k).max(now - 0.05);
        let y = window_values(t0, n);
        let p = PiecewiseLinearProfile::new(t0, T, &y).unwrap();
        let x_k = gain * plan_m(now - lag_s);
        let v_hat = 0.1 * PI * (PI * now).cos();
        let x_hat = predict_master_position_m(x_k, v_hat, T);
        let r = p
            .time_index(&query(x_hat, v_hat, t_k, now + T), &o)
            .unwrap();
        no_root += usize::from(matches!(r.outcome, SolveOutcome::NoRoot { .. }));
        t_k = r.t_s;
        max_lag = max_lag.max(now - t_k);
        err_sum += (x_k - plan_m(t_k)).abs();
    }
    (max_lag, err_sum / cycles as f64, no_root)
}

#[test]
fn literal_hold_stalls_closest_tracks() {
    // A master exactly on its plan: x_hat overshoots f((k+1)T) on every
    // concave-rising / convex-falling cycle, so about half the cycles have no
    // root in the region.
    let (hold_lag, hold_err, hold_no_root) = track(FallbackPolicy::Hold, 0.0, 1.0);
    let (cl_lag, cl_err, _) = track(FallbackPolicy::Closest, 0.0, 1.0);
    let (nom_lag, _, _) = track(FallbackPolicy::Nominal, 0.0, 1.0);
    println!("perfect master: Hold lag {hold_lag} s err {hold_err:e} m; Closest lag {cl_lag} s err {cl_err:e} m");
    assert!(hold_no_root > 200, "{hold_no_root}");
    assert!(hold_lag > 0.25, "Hold lag {hold_lag}");
    assert!(cl_lag <= 1e-9 && nom_lag <= 1e-9);
    assert!(hold_err > 5.0 * cl_err);
    // A master lagging 15 ms and overshooting 0.5%: Nominal runs the index
    // ahead of it, Closest waits for it.
    let (_, nom_err, _) = track(FallbackPolicy::Nominal, 0.015, 1.005);
    let (cl_lag, cl_err, _) = track(FallbackPolicy::Closest, 0.015, 1.005);
    println!("lagging master: Nominal err {nom_err:e} m, Closest err {cl_err:e} m, Closest lag {cl_lag} s");
    assert!(cl_err < 0.7 * nom_err);
    assert!(cl_lag < 0.05);
}

#[test]
fn each_fallback_is_produced_and_handled() {
    // Peak of 0.05 m at 1.04 s on a linear-interpolated plan.
    let t0 = 1.0;
    let y = [0.02, 0.04, 0.045, 0.05, 0.045, 0.04];
    let p = PiecewiseLinearProfile::new(t0, T, &y).unwrap();
    // NoRoot: the master overshoots to 0.06 m while still rising.
    let q = query(0.06, 0.3, t0 + 2.5 * T, t0 + 4.5 * T);
    let nominal = p.time_index(&q, &options(FallbackPolicy::Nominal)).unwrap();
    assert_eq!(
        nominal.outcome,
        SolveOutcome::NoRoot {
            wrong_sign_roots: 0,
            master_ahead: false,
            applied: FallbackPolicy::Nominal
        }
    );
    assert!((nominal.t_s - (t0 + 3.5 * T)).abs() < 1e-15);
    let hold = p.time_index(&q, &options(FallbackPolicy::Hold)).unwrap();
    assert_eq!(hold.t_s, q.t_lo_s);
    let closest = p.time_index(&q, &options(FallbackPolicy::Closest)).unwrap();
    assert_eq!(closest.outcome.fallback(), Some(FallbackPolicy::Closest));
    assert!((closest.t_s - (t0 + 3.0 * T)).abs() < 1e-15, "the peak");
    // NoRoot with wrong-sign roots only: in the region 0.0425 m is crossed
    // only falling (at 4.5T), while the master claims to rise.
    let q = query(0.0425, 0.3, t0 + 3.2 * T, t0 + 4.8 * T);
    let r = p.time_index(&q, &options(FallbackPolicy::Nominal)).unwrap();
    assert_eq!(
        r.outcome,
        SolveOutcome::NoRoot {
            wrong_sign_roots: 1,
            master_ahead: false,
            applied: FallbackPolicy::Nominal
        }
    );
    // Flat: |v_hat| below the threshold, solved without roots.
    let q = query(0.0475, 2e-4, t0 + 2.2 * T, t0 + 3.2 * T);
    let r = p.time_index(&q, &options(FallbackPolicy::Closest)).unwrap();
    assert_eq!(
        r.outcome,
        SolveOutcome::Flat {
            applied: FallbackPolicy::Closest
        }
    );
    assert!((p.eval(r.t_s) - 0.0475).abs() < 1e-15);
    let r = p.time_index(&q, &options(FallbackPolicy::Nominal)).unwrap();
    assert!((r.t_s - (t0 + 3.2 * T)).abs() < 1e-15);
    // Several valid roots: a plan with two rises through 0.03 m in the region.
    let z = [0.02, 0.04, 0.02, 0.04];
    let pz = PiecewiseLinearProfile::new(t0, T, &z).unwrap();
    let q = query(0.03, 0.3, t0, t0 + 3.0 * T);
    let r = pz.time_index(&q, &options(FallbackPolicy::Hold)).unwrap();
    assert_eq!(r.outcome, SolveOutcome::Chosen { candidates: 2 });
    assert!((r.t_s - (t0 + 0.5 * T)).abs() < 1e-15, "earliest");
}

#[test]
fn hot_path_is_allocation_free() {
    const AXES: usize = 6;
    let n = 16;
    let plans: Vec<Vec<f64>> = (0..AXES)
        .map(|i| {
            (0..400)
                .map(|k| plan_m(k as f64 * T + 0.1 * i as f64))
                .collect()
        })
        .collect();
    let w0 = CamWindow::new(0.0, T, &plans[0][..n]).unwrap();
    let mut profiles: Vec<Profile> = (0..AXES)
        .map(|_| Profile::new(CamMethod::PiecewiseLinear, &w0).unwrap())
        .collect();
    let o = options(FallbackPolicy::Nominal);
    let mut slaves = [0.0; AXES];
    let mut t_k: f64 = 0.0;
    let before = ALLOCS.with(|c| c.get());
    for k in 0..300 {
        let t0 = k as f64 * T;
        let method = if k % 50 < 25 {
            CamMethod::PiecewiseLinear
        } else {
            CamMethod::Polynomial
        };
        for (p, plan) in profiles.iter_mut().zip(&plans) {
            let w = CamWindow::new(t0, T, &plan[k..k + n]).unwrap();
            p.rebuild(method, &w).unwrap();
        }
        let x_hat = plan_m(t0 + 0.5 * T);
        let q = query(x_hat, 0.1 * PI * (PI * t0).cos(), t_k.max(t0 - T), t0 + T);
        let r = profiles[0].time_index(&q, &o).unwrap();
        for (s, p) in slaves.iter_mut().zip(&profiles) {
            *s = p.eval(r.t_s);
        }
        t_k = r.t_s;
    }
    let after = ALLOCS.with(|c| c.get());
    assert_eq!(after - before, 0, "allocations in the hot loop");
    // The counter does see this thread's allocations.
    drop(std::hint::black_box(vec![0u8; 64]));
    assert_eq!(ALLOCS.with(|c| c.get()), after + 1);
    assert!(slaves.iter().all(|s| s.is_finite()));
}

#[test]
fn method_choice_from_a_computed_spectrum() {
    // One-sided periodogram of 4 s of motion by a direct DFT.
    let spectrum = |f_hz: f64| -> (Vec<f64>, Vec<f64>) {
        let m = 400;
        let x: Vec<f64> = (0..m)
            .map(|k| 0.3 + 0.1 * (2.0 * PI * f_hz * k as f64 * T).sin())
            .collect();
        let freqs: Vec<f64> = (0..=m / 2).map(|j| j as f64 / (m as f64 * T)).collect();
        let power = (0..=m / 2)
            .map(|j| {
                let (re, im) = x.iter().enumerate().fold((0.0, 0.0), |(re, im), (k, v)| {
                    let ph = -2.0 * PI * (j * k) as f64 / m as f64;
                    (re + v * ph.cos(), im + v * ph.sin())
                });
                re * re + im * im
            })
            .collect();
        (freqs, power)
    };
    let (f, p) = spectrum(0.5);
    let d = select_method(CamMethodSetting::Auto, &f, &p, T, 0.99).unwrap();
    assert_eq!(d.method, CamMethod::Polynomial);
    assert!((d.occupied_bandwidth_hz - 0.5).abs() < 1e-9);
    assert!((d.threshold_hz - 5.0).abs() < 1e-12);
    let (f, p) = spectrum(8.0);
    let d = select_method(CamMethodSetting::Auto, &f, &p, T, 0.99).unwrap();
    assert_eq!(d.method, CamMethod::PiecewiseLinear);
    assert!((d.occupied_bandwidth_hz - 8.0).abs() < 1e-9);
    let d = select_method(CamMethodSetting::Polynomial, &f, &p, T, 0.99).unwrap();
    assert_eq!(d.method, CamMethod::Polynomial);
    assert!(d.forced);
}

#[test]
fn recommended_config_parses() {
    let o: SolveOptions = toml::from_str(
        r#"
flat_velocity_m_s = 1e-3
no_root_fallback = "nominal"
flat_fallback = "nominal"
"#,
    )
    .unwrap();
    assert_eq!(o, options(FallbackPolicy::Nominal));
    assert!(toml::from_str::<SolveOptions>("flat_velocity_m_s = 1e-3").is_err());
    #[derive(serde::Deserialize)]
    struct Cam {
        method: CamMethodSetting,
    }
    let s = toml::from_str::<Cam>("method = \"auto\"").unwrap().method;
    assert_eq!(s, CamMethodSetting::Auto);
}
