//! `sp120 robust`: Tables 1 and 2 of Section 4.2 beside the paper's values, the curves of
//! Figs. 10-11, and the Fig. 17 robustness verification.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use sp120::config::Config;
use sp120::report::plot::{write_png, LinePlot, Scale, Series};
use sp120::robust::{
    analyze_gain, gain_for_damping_ratio, mu_curve, paper, sigma_curve, sigma_peak_on_grid, sup_mu,
    verify, AnalysisOptions, Channel, Crossing, FrequencyGrid, GainReport, MuStructure,
    RobustParams, SliderModel, Verification, VerifyServo,
};

/// Exit status of `--verify` when robust performance does not hold for a checked gain.
pub const EXIT_NOT_ROBUST: u8 = 2;

/// Arguments of `sp120 robust`.
#[derive(Debug, Args)]
pub struct RobustArgs {
    /// Proportional gains K_a in V/m, comma-separated (default: [robust.model]
    /// gains_ka_v_per_m; with --verify: the gain of the verified servo).
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub ka: Option<String>,
    /// Upper mass bound m_H in kg for Table 1 and --verify (default: [robust.model] m_high_kg).
    #[arg(long, value_name = "KG", allow_negative_numbers = true)]
    pub m_high: Option<f64>,
    /// Print JSON instead of tables: {"model", "gains": [one object per gain], "damping_example"}
    /// (with --verify: {"model", "verifications": [...]}). Frequencies at infinity print as null.
    #[arg(long)]
    pub json: bool,
    /// Write the PNGs of Figs. 10-11 (sigma_bar and mu of G1(jw) for every gain) into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Run the Fig. 17 procedure for the configured servo ([robust.verify]): does sup mu < 1
    /// hold, and which is the largest gain that keeps it. Exits with status 2 if it does not hold.
    #[arg(long)]
    pub verify: bool,
    /// A config overlay: TOML holding only the keys it changes (see assets/sp120.toml).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// The model constants a run used.
#[derive(Debug, Serialize)]
struct ModelFacts {
    #[serde(flatten)]
    params: RobustParams,
    m_bar_kg: f64,
    delta_m_kg: f64,
    c_bar_kg_per_s: f64,
    delta_c_kg_per_s: f64,
    /// Whether Table 1 / Table 2 of the paper apply to these constants.
    paper_table1_applies: bool,
    paper_table2_applies: bool,
}

impl ModelFacts {
    fn new(params: &RobustParams) -> Self {
        let paper = RobustParams::paper();
        let same_plant = params.k_c_n_per_v == paper.k_c_n_per_v
            && params.k_n_v_s_per_m == paper.k_n_v_s_per_m
            && params.m_low_kg == paper.m_low_kg
            && params.c_low_kg_per_s == paper.c_low_kg_per_s
            && params.c_high_kg_per_s == paper.c_high_kg_per_s;
        Self {
            params: params.clone(),
            m_bar_kg: params.m_bar_kg(),
            delta_m_kg: params.delta_m_kg(),
            c_bar_kg_per_s: params.c_bar_kg_per_s(),
            delta_c_kg_per_s: params.delta_c_kg_per_s(),
            paper_table1_applies: same_plant && params.m_high_kg == paper.m_high_kg,
            paper_table2_applies: same_plant,
        }
    }
}

/// The paper's published values for one gain (null where they do not apply).
#[derive(Debug, Serialize)]
struct PaperRow {
    hinf_norm: Option<f64>,
    sup_mu: Option<f64>,
    bandwidth_rad_s: Option<f64>,
    critical_m_high_kg: Option<f64>,
}

/// One gain's row: the library's report, the Table 1 re-sampling and the paper's values.
#[derive(Debug, Serialize)]
struct GainRow {
    #[serde(flatten)]
    report: GainReport,
    /// Peak sigma_bar of [w1, y_r] -> [z1, y] on [robust.table1_grid], unrefined: the quantity
    /// Table 1 prints as ||G1||_inf.
    hinf_norm_table1_grid: f64,
    paper: Option<PaperRow>,
}

/// The damping-ratio example after Table 2.
#[derive(Debug, Serialize)]
struct DampingExample {
    target_damping_ratio: f64,
    ka: f64,
    sup_mu_upper: f64,
    sup_mu_lower: f64,
    sup_mu_real_upper: Option<f64>,
    omega_at_peak_rad_s: f64,
    paper_ka: Option<f64>,
    paper_sup_mu: Option<f64>,
}

#[derive(Debug, Serialize)]
struct TablesReport {
    model: ModelFacts,
    structure: MuStructure,
    gains: Vec<GainRow>,
    damping_example: DampingExample,
}

#[derive(Debug, Serialize)]
struct VerifyRow {
    #[serde(flatten)]
    verification: Verification,
    /// The paper's sup mu for this gain, when it publishes one for these constants.
    paper_sup_mu: Option<f64>,
}

#[derive(Debug, Serialize)]
struct VerifyReport {
    servo: VerifyServo,
    model: ModelFacts,
    structure: MuStructure,
    verifications: Vec<VerifyRow>,
}

/// Runs `sp120 robust`.
pub fn run(args: &RobustArgs) -> anyhow::Result<ExitCode> {
    let overlays: Vec<PathBuf> = args.config.iter().cloned().collect();
    let config = Config::with_overlays(&overlays)?;
    let settings = &config.robust;
    let gains = args.ka.as_deref().map(parse_gains).transpose()?;
    if let Some(m) = args.m_high {
        if !m.is_finite() {
            anyhow::bail!("--m-high: {m} is not finite");
        }
        if m <= 0.0 {
            anyhow::bail!("--m-high: the mass bound must be positive, got {m} kg");
        }
    }
    let with_m_high = |p: RobustParams| -> anyhow::Result<RobustParams> {
        let p = match args.m_high {
            Some(m) => p.with_m_high_kg(m),
            None => p,
        };
        p.validate_plant().with_context(|| match args.m_high {
            Some(m) => format!("--m-high {m}"),
            None => "[robust.model]".to_string(),
        })?;
        Ok(p)
    };
    if args.verify {
        let (params, ka) = settings
            .verify_target(&config.servo)
            .context("the servo of [robust.verify]")?;
        let params = with_m_high(params)?;
        let gains = gains.unwrap_or_else(|| vec![ka]);
        return run_verify(
            args,
            &params,
            &gains,
            settings.verify.servo,
            &settings.analysis,
        );
    }
    let mut params = with_m_high(settings.model.clone())?;
    if let Some(g) = gains {
        params.gains_ka_v_per_m = g;
    }
    // One step per gain, one for the damping example, one per figure: three with every gain
    // and one per gain.
    let figures = if args.plot.is_some() {
        params.gains_ka_v_per_m.len() + 3
    } else {
        0
    };
    let bar = progress(params.gains_ka_v_per_m.len() + 1 + figures, "robust");
    let report = tables(
        &params,
        &settings.analysis,
        &settings.table1_grid,
        settings.target_damping_ratio,
        bar.as_ref(),
    )?;
    if let Some(dir) = &args.plot {
        write_plots(dir, &params, &settings.analysis, bar.as_ref())?;
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_tables(&report, &settings.table1_grid, args.plot.as_deref());
    }
    Ok(ExitCode::SUCCESS)
}

/// Parses `--ka`: comma-separated, finite, positive.
fn parse_gains(text: &str) -> anyhow::Result<Vec<f64>> {
    let values = text
        .split(',')
        .map(|s| {
            let v: f64 = s
                .trim()
                .parse()
                .with_context(|| format!("--ka: `{}` is not a number", s.trim()))?;
            if !v.is_finite() {
                anyhow::bail!("--ka: gain `{}` is not finite", s.trim());
            }
            if v <= 0.0 {
                anyhow::bail!("--ka: gain {v} V/m must be positive");
            }
            Ok(v)
        })
        .collect::<anyhow::Result<Vec<f64>>>()?;
    Ok(values)
}

/// A progress bar on a terminal, nothing otherwise.
fn progress(len: usize, what: &str) -> Option<ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let bar = ProgressBar::new(len as u64);
        bar.set_style(
            ProgressStyle::with_template("{prefix:>12} [{bar:30}] {pos}/{len} ({eta})")
                .expect("static template")
                .progress_chars("=> "),
        );
        bar.set_prefix(what.to_string());
        bar
    })
}

/// The paper's value at `ka` from a table indexed like [`paper::GAINS_KA`].
fn paper_at(ka: f64, table: &[f64; 5]) -> Option<f64> {
    paper::GAINS_KA
        .iter()
        .position(|&g| (g - ka).abs() <= 1e-12 * g)
        .map(|i| table[i])
}

fn tables(
    params: &RobustParams,
    options: &AnalysisOptions,
    table1_grid: &FrequencyGrid,
    target_damping_ratio: f64,
    bar: Option<&ProgressBar>,
) -> anyhow::Result<TablesReport> {
    let model = ModelFacts::new(params);
    let table1_omegas = table1_grid.omegas()?;
    let mut gains = Vec::new();
    for &ka in &params.gains_ka_v_per_m {
        let report = analyze_gain(params, ka, options).with_context(|| format!("K_a = {ka}"))?;
        let mass_tracking = SliderModel::new(params, ka)?.channel(Channel::MassTracking)?;
        let table1 = sigma_peak_on_grid(&mass_tracking, &table1_omegas, false)?;
        let t1 = model.paper_table1_applies;
        let t2 = model.paper_table2_applies;
        let paper = (t1 || t2)
            .then(|| PaperRow {
                hinf_norm: paper_at(ka, &paper::HINF_NORM).filter(|_| t1),
                sup_mu: paper_at(ka, &paper::SUP_MU).filter(|_| t1),
                bandwidth_rad_s: paper_at(ka, &paper::BANDWIDTH_RAD_S).filter(|_| t1),
                critical_m_high_kg: paper_at(ka, &paper::CRITICAL_M_HIGH_KG).filter(|_| t2),
            })
            .filter(|p| p.hinf_norm.is_some() || p.critical_m_high_kg.is_some());
        gains.push(GainRow {
            report,
            hinf_norm_table1_grid: table1.value,
            paper,
        });
        if let Some(b) = bar {
            b.inc(1);
        }
    }
    let ka = gain_for_damping_ratio(params, target_damping_ratio)?;
    let mu = sup_mu(&SliderModel::new(params, ka)?, options)?;
    let example_applies =
        model.paper_table1_applies && target_damping_ratio == paper::EXAMPLE_DAMPING_RATIO;
    let damping_example = DampingExample {
        target_damping_ratio,
        ka,
        sup_mu_upper: mu.upper,
        sup_mu_lower: mu.lower,
        sup_mu_real_upper: mu.real,
        omega_at_peak_rad_s: mu.omega_at_peak_rad_s,
        paper_ka: example_applies.then_some(paper::EXAMPLE_KA),
        paper_sup_mu: example_applies.then_some(paper::EXAMPLE_SUP_MU),
    };
    if let Some(b) = bar {
        b.inc(1);
    }
    Ok(TablesReport {
        model,
        structure: options.structure,
        gains,
        damping_example,
    })
}

/// Figs. 10-11 for every gain: sigma_bar of the whole G1 and of the Table 1 channel, mu (upper
/// bound, one curve per gain), and per gain the mu bounds side by side.
fn write_plots(
    dir: &Path,
    params: &RobustParams,
    options: &AnalysisOptions,
    bar: Option<&ProgressBar>,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let omegas = options.grid.omegas()?;
    let freq = "frequency w [rad/s]";
    let mut fig10 = LinePlot::new(
        "Fig. 10: sigma_bar(G1(jw)), whole 3x3 G1 of Eq. 34b",
        freq,
        "largest singular value [-]",
    )
    .x_scale(Scale::Log10)
    .y_scale(Scale::Log10);
    let mut fig10_channel = LinePlot::new(
        "Fig. 10: sigma_bar(G1(jw)), channel [w1, y_r] -> [z1, y]",
        freq,
        "largest singular value [-]",
    )
    .x_scale(Scale::Log10)
    .y_scale(Scale::Log10);
    let structure_name = match options.structure {
        MuStructure::RobustStability => "Delta = diag(delta_m, delta_c)",
        MuStructure::RobustPerformance => "Delta = diag(delta_m, delta_c, delta_p)",
    };
    let mut fig11 = LinePlot::new(
        format!("Fig. 11: mu(G1(jw)) upper bound, {structure_name}"),
        freq,
        "mu upper bound [-]",
    )
    .x_scale(Scale::Log10);
    let mut per_gain = Vec::new();
    for &ka in &params.gains_ka_v_per_m {
        let model = SliderModel::new(params, ka)?;
        let label = format!("K_a = {ka} V/m");
        let sigma = sigma_curve(&model.g1()?, &omegas)?;
        fig10 = fig10.series(Series::line(
            &label,
            sigma.iter().map(|p| (p.omega_rad_s, p.sigma_max)).collect(),
        ));
        let sigma = sigma_curve(&model.channel(Channel::MassTracking)?, &omegas)?;
        fig10_channel = fig10_channel.series(Series::line(
            &label,
            sigma.iter().map(|p| (p.omega_rad_s, p.sigma_max)).collect(),
        ));
        let mu = mu_curve(&model, options.structure, &omegas)?;
        fig11 = fig11.series(Series::line(
            &label,
            mu.iter().map(|p| (p.omega_rad_s, p.upper)).collect(),
        ));
        let mut detail = LinePlot::new(
            format!("mu(G1(jw)) at K_a = {ka} V/m, {structure_name}"),
            freq,
            "mu [-]",
        )
        .x_scale(Scale::Log10)
        .series(Series::line(
            "upper bound (D-scaling)",
            mu.iter().map(|p| (p.omega_rad_s, p.upper)).collect(),
        ))
        .series(Series::points(
            "lower bound (power iteration)",
            mu.iter()
                .step_by(10)
                .map(|p| (p.omega_rad_s, p.lower))
                .collect(),
        ));
        let real: Vec<(f64, f64)> = mu
            .iter()
            .filter_map(|p| p.real.map(|r| (p.omega_rad_s, r)))
            .collect();
        if !real.is_empty() {
            detail = detail.series(Series::line("real delta_m, delta_c (exact)", real));
        }
        per_gain.push((format!("fig11_mu_ka_{ka}.png"), detail));
    }
    let mut files = vec![
        ("fig10_sigma_g1.png".to_string(), fig10),
        ("fig10_sigma_w1yr_z1y.png".to_string(), fig10_channel),
        ("fig11_mu.png".to_string(), fig11),
    ];
    files.extend(per_gain);
    for (name, plot) in &files {
        let path = dir.join(name);
        write_png(plot, &path).with_context(|| format!("writing {}", path.display()))?;
        if let Some(b) = bar {
            b.inc(1);
        }
    }
    Ok(())
}

fn fmt_omega(w: f64) -> String {
    if w.is_infinite() {
        "inf".into()
    } else if w == 0.0 {
        "0 (DC)".into()
    } else {
        format!("{w:.4e}")
    }
}

/// `x` with three significant digits, as Table 1 prints its bandwidths.
fn three_significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return x.to_string();
    }
    let decimals = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(v) => format!("{v:.digits$}"),
        None => "-".into(),
    }
}

fn fmt_crossing(c: &Crossing) -> String {
    match c {
        Crossing::At(m) => format!("{m:.1}"),
        Crossing::NotReached(limit) => format!("> {limit:.3e}"),
        Crossing::AtStart(start) => format!("<= {start:.1}"),
    }
}

fn print_tables(r: &TablesReport, table1_grid: &FrequencyGrid, plot_dir: Option<&Path>) {
    let p = &r.model.params;
    println!(
        "One slider of Section 4.2 (Eq. 34a): K_c = {} N/V, K_n = {} V s/m, m in [{}, {}] kg \
         (m_bar = {}, Delta_m = {}), c in [{}, {}] kg/s (c_bar = {}, Delta_c = {})",
        p.k_c_n_per_v,
        p.k_n_v_s_per_m,
        p.m_low_kg,
        p.m_high_kg,
        r.model.m_bar_kg,
        r.model.delta_m_kg,
        p.c_low_kg_per_s,
        p.c_high_kg_per_s,
        r.model.c_bar_kg_per_s,
        r.model.delta_c_kg_per_s
    );
    if !r.model.paper_table1_applies {
        println!(
            "(the paper's Table 1 values are for m_H = 250 kg and its constants: not shown{})",
            if r.model.paper_table2_applies {
                "; Table 2 is"
            } else {
                ""
            }
        );
    }
    let paper = |row: &GainRow, f: fn(&PaperRow) -> Option<f64>| row.paper.as_ref().and_then(f);
    println!(
        "\nTable 1, row 1: ||G1||_inf (m_H = {} kg)\n{:>8} {:>12} {:>12} {:>14} {:>12}",
        p.m_high_kg, "K_a", "whole G1", "at w", "[w1,y_r]->", "paper"
    );
    println!(
        "{:>8} {:>12} {:>12} {:>14} {:>12}",
        "[V/m]", "(Hamilt.)", "[rad/s]", "[z1,y] (grid)", ""
    );
    for row in &r.gains {
        let g = &row.report;
        println!(
            "{:>8} {:>12.6} {:>12} {:>14.6} {:>12}",
            g.ka,
            g.hinf_norm,
            fmt_omega(g.omega_at_hinf_peak_rad_s),
            row.hinf_norm_table1_grid,
            fmt_opt(paper(row, |p| p.hinf_norm), 6)
        );
    }
    println!(
        "  grid: {} points log-spaced over [{:e}, {:e}] rad/s, unrefined",
        table1_grid.points, table1_grid.omega_min_rad_s, table1_grid.omega_max_rad_s
    );
    let structure = match r.structure {
        MuStructure::RobustStability => "Delta = diag(delta_m, delta_c), complex",
        MuStructure::RobustPerformance => "Delta = diag(delta_m, delta_c, delta_p), complex",
    };
    println!(
        "\nTable 1, row 2: sup_w mu(G1(jw)), {structure}\n{:>8} {:>10} {:>10} {:>10} {:>12} {:>10}",
        "K_a", "upper", "lower", "real", "at w", "paper"
    );
    for row in &r.gains {
        let g = &row.report;
        println!(
            "{:>8} {:>10.6} {:>10.6} {:>10} {:>12} {:>10}",
            g.ka,
            g.sup_mu_upper,
            g.sup_mu_lower,
            fmt_opt(g.sup_mu_real_upper, 6),
            fmt_omega(g.omega_at_peak_rad_s),
            fmt_opt(paper(row, |p| p.sup_mu), 6)
        );
    }
    println!(
        "\nTable 1, row 3: bandwidth sqrt(K_c K_a / m_bar) [rad/s], damping ratio\n\
         {:>8} {:>10} {:>10} {:>12} {:>10}",
        "K_a", "bandwidth", "paper", "-3 dB [rad/s]", "zeta"
    );
    for row in &r.gains {
        let g = &row.report;
        println!(
            "{:>8} {:>10.6} {:>10} {:>12.5} {:>10.5}",
            g.ka,
            g.bandwidth_rad_s,
            paper(row, |p| p.bandwidth_rad_s)
                .map(three_significant)
                .unwrap_or_else(|| "-".into()),
            g.bandwidth_3db_rad_s,
            g.damping_ratio
        );
    }
    println!(
        "\nTable 2: critical m_H [kg] at which sup mu reaches 1 (m_L = {} kg)\n{:>8} {:>14} {:>10}",
        p.m_low_kg, "K_a", "computed", "paper"
    );
    for row in &r.gains {
        let g = &row.report;
        println!(
            "{:>8} {:>14} {:>10}",
            g.ka,
            fmt_crossing(&g.critical_m_high_search),
            fmt_opt(paper(row, |p| p.critical_m_high_kg), 1)
        );
    }
    let d = &r.damping_example;
    println!(
        "\nDamping ratio {}: K_a = {:.4} V/m{}; sup mu there = {:.6} (lower {:.6}){}",
        d.target_damping_ratio,
        d.ka,
        d.paper_ka
            .map(|k| format!(" (paper: {k})"))
            .unwrap_or_default(),
        d.sup_mu_upper,
        d.sup_mu_lower,
        d.paper_sup_mu
            .map(|m| format!(" (paper: {m})"))
            .unwrap_or_default()
    );
    println!(
        "\nSee README.md, \"Robustness (Section 4)\", for why the sup mu row, Table 2 and the \
         example differ from the paper."
    );
    if let Some(dir) = plot_dir {
        println!("Figures 10-11 written to {}", dir.display());
    }
}

fn run_verify(
    args: &RobustArgs,
    params: &RobustParams,
    gains: &[f64],
    servo: VerifyServo,
    options: &AnalysisOptions,
) -> anyhow::Result<ExitCode> {
    let model = ModelFacts::new(params);
    let bar = progress(gains.len(), "verify");
    let mut verifications = Vec::new();
    for &ka in gains {
        let v = verify(params, ka, options).with_context(|| format!("verifying K_a = {ka}"))?;
        let paper_sup_mu = (model.paper_table1_applies)
            .then(|| {
                if (ka - paper::EXAMPLE_KA).abs() <= 1e-12 {
                    Some(paper::EXAMPLE_SUP_MU)
                } else {
                    paper_at(ka, &paper::SUP_MU)
                }
            })
            .flatten();
        verifications.push(VerifyRow {
            verification: v,
            paper_sup_mu,
        });
        if let Some(b) = &bar {
            b.inc(1);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let all_robust = verifications.iter().all(|v| v.verification.robust);
    let report = VerifyReport {
        servo,
        model,
        structure: options.structure,
        verifications,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_verify(&report, options);
    }
    Ok(if all_robust {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_NOT_ROBUST)
    })
}

fn print_verify(r: &VerifyReport, options: &AnalysisOptions) {
    let p = &r.model.params;
    let source = match r.servo {
        VerifyServo::Servo => "the [servo] section written as Eq. 34a",
        VerifyServo::Model => "[robust.model]",
    };
    println!("Robustness verification (Fig. 17) of {source}:");
    println!(
        "  1. plant: K_c = {} N/V, K_n = {} V s/m, m in [{}, {}] kg, c in [{}, {}] kg/s",
        p.k_c_n_per_v,
        p.k_n_v_s_per_m,
        p.m_low_kg,
        p.m_high_kg,
        p.c_low_kg_per_s,
        p.c_high_kg_per_s
    );
    for row in &r.verifications {
        let v = &row.verification;
        println!("  K_a = {} V/m:", v.ka);
        println!(
            "  2. nominal loop stable: zeta = {:.5}, bandwidth sqrt(K_c K_a / m_bar) = {:.5} rad/s",
            v.damping_ratio, v.bandwidth_rad_s
        );
        println!(
            "  3. sup mu = {:.6} (lower bound {:.6}) at w = {} rad/s{}",
            v.sup_mu_upper,
            v.sup_mu_lower,
            fmt_omega(v.omega_at_peak_rad_s),
            row.paper_sup_mu
                .map(|m| format!(" (paper: {m})"))
                .unwrap_or_default()
        );
        println!(
            "  4. robust performance {} (sup mu {} 1; the intervals could be scaled by {:.4})",
            if v.robust { "HOLDS" } else { "DOES NOT HOLD" },
            if v.robust { "<" } else { ">=" },
            v.stability_margin
        );
        let limit = match v.gain_limit {
            Crossing::At(k) => format!("K_a = {k:.6} V/m"),
            Crossing::NotReached(k) => format!(
                "none found: sup mu stays below 1 up to K_a = {k} V/m \
                 ([robust.analysis] ka_search_max_v_per_m)"
            ),
            Crossing::AtStart(k) => format!(
                "none: sup mu >= 1 already at K_a = {k} V/m \
                 ([robust.analysis] ka_search_min_v_per_m)"
            ),
        };
        println!("  5. largest gain keeping sup mu < 1: {limit}");
    }
    if options.structure == MuStructure::RobustStability {
        println!(
            "  (two scalar blocks: the D-scaling bound is mu itself, so sup mu < 1 is necessary \
             and sufficient)"
        );
    }
}
