//! The figures `sp120 robust --plot DIR` writes.

use super::*;

/// Figs. 10-11 for every gain: sigma_bar of the whole G1 and of the Table 1 channel, mu (upper
/// bound, one curve per gain), and per gain the mu bounds side by side.
pub(super) fn write_plots(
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
