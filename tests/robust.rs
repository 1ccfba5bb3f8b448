//! Integration tests of `sp120::robust` (Section 4.2 of Chang et al. 2006): the paper's Tables 1-2,
//! the damping-ratio example, independent references, and the Figs. 10-11 plots.

use nalgebra::DMatrix;
use sp120::report::plot::{write_png, LinePlot, Scale, Series};
use sp120::robust::model::C64;
use sp120::robust::*;

fn paper_model(ka: f64) -> SliderModel {
    SliderModel::new(&RobustParams::paper(), ka).unwrap()
}

#[test]
fn table1_bandwidth_is_the_nominal_natural_frequency() {
    let p = RobustParams::paper();
    for (i, &ka) in paper::GAINS_KA.iter().enumerate() {
        let bw = bandwidth_rad_s(&p, ka).unwrap();
        // Three significant digits, as printed.
        let printed = format!("{:.2e}", bw);
        let expected = format!("{:.2e}", paper::BANDWIDTH_RAD_S[i]);
        assert_eq!(printed, expected, "K_a = {ka}: {bw}");
    }
}

#[test]
fn damping_ratio_example_reproduces_0707_at_63() {
    let p = RobustParams::paper();
    let zeta = damping_ratio(&p, paper::EXAMPLE_KA).unwrap();
    assert_eq!(format!("{zeta:.3}"), "0.707", "{zeta}");
    let ka = gain_for_damping_ratio(&p, paper::EXAMPLE_DAMPING_RATIO).unwrap();
    assert_eq!(format!("{ka:.1}"), "6.3", "{ka}");
    assert!((damping_ratio(&p, ka).unwrap() - 0.707).abs() < 1e-12);
}

#[test]
fn table1_norm_row_is_the_mass_tracking_channel_on_the_paper_grid() {
    let omegas = FrequencyGrid::paper_table1().omegas().unwrap();
    for (i, &ka) in paper::GAINS_KA.iter().enumerate() {
        let sys = paper_model(ka).channel(Channel::MassTracking).unwrap();
        let peak = sigma_peak_on_grid(&sys, &omegas, false).unwrap();
        assert_eq!(
            format!("{:.6}", peak.value),
            format!("{:.6}", paper::HINF_NORM[i]),
            "K_a = {ka}"
        );
    }
}

#[test]
fn full_g1_norm_hamiltonian_agrees_with_grid_and_dc_closed_form() {
    let omegas = FrequencyGrid::default().omegas().unwrap();
    for &ka in &[0.1, 1.0, 5.0, 6.3, 10.0, 12.0] {
        let model = paper_model(ka);
        let g1 = model.g1().unwrap();
        let h = hinf_norm_hamiltonian(&g1, 1e-10).unwrap();
        assert!(h.certified);
        let grid = hinf_norm_grid(&g1, &omegas).unwrap();
        assert!((h.norm / grid.value - 1.0).abs() < 1e-6, "K_a = {ka}");
        // G1(0) has the single non-zero row [-1/k, -1/k, 1] (z1 ~ s^2, z2 ~ s).
        let k = model.stiffness_n_per_m;
        let dc = (2.0 / (k * k) + 1.0).sqrt();
        assert!(h.norm >= dc * (1.0 - 1e-12));
        if ka <= 5.0 {
            assert!((h.norm / dc - 1.0).abs() < 1e-9, "K_a = {ka}: DC peak");
        }
    }
}

/// For Eq. 34a the w -> z channel is rank one, `-[Dm s^2, Dc s]' [1, 1] / den(s)`, so for two
/// complex scalars `mu = (Dm w^2 + Dc w) / |den(jw)|` with `den = m_bar s^2 + b s + k`.
fn rank_one_mu(model: &SliderModel, w: f64) -> f64 {
    let s = C64::new(0.0, w);
    let den = s * s * model.m_bar_kg + s * model.damping_kg_per_s + model.stiffness_n_per_m;
    (model.delta_m_kg * w * w + model.delta_c_kg_per_s * w) / den.norm()
}

#[test]
fn mu_bounds_meet_and_match_the_rank_one_closed_form() {
    let omegas = FrequencyGrid::new(1e-4, 1e2, 121)
        .unwrap()
        .omegas()
        .unwrap();
    for &ka in &paper::GAINS_KA {
        let model = paper_model(ka);
        let curve = mu_curve(&model, MuStructure::RobustStability, &omegas).unwrap();
        for p in &curve {
            assert!(p.lower <= p.upper);
            assert!(p.upper - p.lower < 1e-3);
            let exact = rank_one_mu(&model, p.omega_rad_s);
            assert!(
                (p.upper / exact - 1.0).abs() < 1e-7,
                "K_a {ka} w {}",
                p.omega_rad_s
            );
            let sys = model.channel(Channel::Uncertainty).unwrap();
            let power = mu_lower_power_iteration(&sys.response(p.omega_rad_s).unwrap()).unwrap();
            assert!(power <= p.upper * (1.0 + 1e-9) && power >= p.upper * (1.0 - 1e-3));
        }
        let sup = sup_mu(&model, &AnalysisOptions::default()).unwrap();
        let dense = FrequencyGrid::new(1e-4, 1e2, 60_001)
            .unwrap()
            .omegas()
            .unwrap();
        let reference = dense
            .iter()
            .map(|&w| rank_one_mu(&model, w))
            .fold(0.0, f64::max);
        assert!((sup.upper / reference - 1.0).abs() < 1e-6, "K_a {ka}");
        assert!(sup.lower <= sup.upper && sup.upper - sup.lower < 1e-3);
    }
}

#[test]
fn real_mu_is_the_damping_margin_and_mass_at_infinity() {
    // m s^2 + c s + k with m, k > 0 loses stability only at c = 0, i.e. delta_c =
    // -(c_bar + K_c K_n)/Delta_c; at w = infinity the mass vanishes at delta_m = -m_bar/Delta_m.
    let model = paper_model(5.0);
    let finite = AnalysisOptions {
        include_infinity: false,
        ..AnalysisOptions::default()
    };
    let sup = sup_mu(&model, &finite).unwrap();
    let damping_margin = model.delta_c_kg_per_s / model.damping_kg_per_s;
    assert!((sup.real.unwrap() - damping_margin).abs() < 1e-9);
    let with_inf = sup_mu(&model, &AnalysisOptions::default()).unwrap();
    assert!((with_inf.real.unwrap() - model.delta_m_kg / model.m_bar_kg).abs() < 1e-12);
}

#[test]
fn slycot_and_brute_force_fixtures() {
    // Numbers from slycot 0.7.1 (SLICOT AB13MD), run once:
    //   pip install slycot numpy
    //   python3 -c "import numpy as np; from slycot import ab13md; M=np.array(...);
    //               print(ab13md(M, np.ones(n,int), np.full(n,2,int))[0])"
    // and, for the real mu, the exact root of det(I - diag(d1, d2) M) = 0 of least max-norm,
    // confirmed by a 4001 x 4001 grid over [-2, 2]^2 (min |det| at d1 = -0.104, d2 = 1.198).
    let c = C64::new;
    let m2 = DMatrix::from_row_slice(
        2,
        2,
        &[c(0.3, -0.2), c(1.7, 0.4), c(-0.05, 0.6), c(0.8, 0.1)],
    );
    let b2 = mu_complex_scalar(&m2).unwrap();
    assert!((b2.upper - 1.455611625577287).abs() < 1e-8, "{}", b2.upper);
    assert!((b2.lower - 1.455611625577287).abs() < 1e-8, "{}", b2.lower);
    let real = mu_real_two_scalar(&m2).unwrap();
    assert!((real - 0.8347413928757902).abs() < 1e-10, "{real}");
    // AB13MD's real (D,G) upper bound for the same matrix is 1.250946704836169: an upper bound.
    assert!(real <= 1.250946704836169);
    let m3 = DMatrix::from_row_slice(
        3,
        3,
        &[
            c(0.5, 0.1),
            c(-1.2, 0.3),
            c(0.0, 0.2),
            c(0.4, -0.7),
            c(0.1, 0.2),
            c(2.0, -0.5),
            c(-0.3, 0.1),
            c(0.6, 0.6),
            c(-0.4, -0.2),
        ],
    );
    let b3 = mu_complex_scalar(&m3).unwrap();
    assert!((b3.upper - 2.0246220480511936).abs() < 1e-6, "{}", b3.upper);
    assert!(b3.lower <= b3.upper && b3.lower > 2.0246220480511936 * (1.0 - 1e-3));
}

#[test]
fn critical_mass_makes_sup_mu_one_and_falls_with_gain() {
    let p = RobustParams::paper();
    let options = AnalysisOptions::default();
    let mut previous = f64::INFINITY;
    for &ka in &paper::GAINS_KA {
        let m_high = critical_m_high_kg(&p, ka, &options)
            .unwrap()
            .value()
            .unwrap();
        let model = SliderModel::new(&p.with_m_high_kg(m_high), ka).unwrap();
        let sup = sup_mu(&model, &options).unwrap();
        assert!((sup.upper - 1.0).abs() < 1e-5, "K_a {ka}: {}", sup.upper);
        assert!(
            m_high < previous,
            "Table 2 trend: larger gain, smaller critical mass"
        );
        previous = m_high;
    }
}

#[test]
fn verify_finds_the_largest_robust_gain() {
    let p = RobustParams::paper();
    let options = AnalysisOptions::default();
    let v = verify(&p, 1.0, &options).unwrap();
    assert!(v.robust);
    let ka_max = v.max_robust_ka.unwrap();
    let at = sup_mu(&SliderModel::new(&p, ka_max).unwrap(), &options).unwrap();
    assert!((at.upper - 1.0).abs() < 1e-5);
    let v = verify(&p, paper::EXAMPLE_KA, &options).unwrap();
    assert_eq!(v.robust, v.sup_mu_upper < 1.0);
    assert!(
        v.ka > ka_max,
        "with Eq. 34a as printed, K_a = 6.3 is past the limit"
    );
}

#[test]
fn report_serialises_with_the_documented_fields() {
    let p = RobustParams::paper();
    let r = analyze_gain(&p, 10.0, &AnalysisOptions::default()).unwrap();
    let json = serde_json::to_value(&r).unwrap();
    for key in [
        "ka",
        "hinf_norm",
        "sup_mu_upper",
        "sup_mu_lower",
        "sup_mu_real_upper",
        "omega_at_peak_rad_s",
        "bandwidth_rad_s",
        "damping_ratio",
        "critical_m_high_kg",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert!((r.hinf_norm / r.hinf_norm_grid - 1.0).abs() < 1e-6);
}

#[test]
fn bad_parameters_are_errors_not_panics() {
    let mut p = RobustParams::paper();
    p.c_high_kg_per_s = f64::INFINITY;
    assert!(analyze_gain(&p, 1.0, &AnalysisOptions::default()).is_err());
    assert!(gain_for_damping_ratio(&RobustParams::paper(), 0.0).is_err());
    let options = AnalysisOptions {
        ka_search_min_v_per_m: 10.0,
        ka_search_max_v_per_m: 1.0,
        ..AnalysisOptions::default()
    };
    assert!(verify(&RobustParams::paper(), 1.0, &options).is_err());
}

#[test]
fn figures_10_and_11_render_to_png() {
    let dir = std::env::temp_dir().join(format!("sp120-robust-figs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let omegas = FrequencyGrid::new(1e-4, 10.0, 301)
        .unwrap()
        .omegas()
        .unwrap();
    let mut fig10 = LinePlot::new(
        "Fig. 10: sigma_bar(G1(jw)), Eq. 34a",
        "frequency w [rad/s]",
        "largest singular value [-]",
    )
    .x_scale(Scale::Log10)
    .y_scale(Scale::Log10);
    let mut fig11 = LinePlot::new(
        "Fig. 11: mu(G1(jw)), Delta = diag(delta_m, delta_c)",
        "frequency w [rad/s]",
        "mu upper bound [-]",
    )
    .x_scale(Scale::Log10);
    for &ka in &paper::GAINS_KA {
        let model = paper_model(ka);
        let sigma = sigma_curve(&model.g1().unwrap(), &omegas).unwrap();
        fig10 = fig10.series(Series::line(
            format!("K_a = {ka}"),
            sigma.iter().map(|p| (p.omega_rad_s, p.sigma_max)).collect(),
        ));
        let mu = mu_curve(&model, MuStructure::RobustStability, &omegas).unwrap();
        fig11 = fig11.series(Series::line(
            format!("K_a = {ka}"),
            mu.iter().map(|p| (p.omega_rad_s, p.upper)).collect(),
        ));
    }
    for (plot, name) in [(fig10, "fig10.png"), (fig11, "fig11.png")] {
        let path = dir.join(name);
        write_png(&plot, &path).unwrap();
        assert_eq!(&std::fs::read(&path).unwrap()[..4], b"\x89PNG");
    }
    if std::env::var_os("SP120_KEEP_FIGURES").is_none() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
