//! `sp120 robust`: Tables 1 and 2 of Section 4.2 beside the paper's values, the curves of
//! Figs. 10-11, and the Fig. 17 robustness verification.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use indicatif::ProgressBar;
use serde::Serialize;
use sp120::report::plot::{write_png, LinePlot, Scale, Series};
use sp120::robust::{
    analyze_gain, gain_for_damping_ratio, mu_curve, paper, sigma_curve, sigma_peak_on_grid, sup_mu,
    verify, AnalysisOptions, Channel, Crossing, FrequencyGrid, GainReport, MuStructure,
    RobustParams, SliderModel, Verification, VerifyServo,
};

mod plots;
mod print;

use plots::write_plots;
use print::{print_tables, print_verify};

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
    #[command(flatten)]
    pub layers: crate::common::LayerArgs,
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
    let config = args.layers.config()?;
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
    let bar =
        crate::common::progress_bar(params.gains_ka_v_per_m.len() + 1 + figures, "robust", "");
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

fn run_verify(
    args: &RobustArgs,
    params: &RobustParams,
    gains: &[f64],
    servo: VerifyServo,
    options: &AnalysisOptions,
) -> anyhow::Result<ExitCode> {
    let model = ModelFacts::new(params);
    let bar = crate::common::progress_bar(gains.len(), "verify", "");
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
