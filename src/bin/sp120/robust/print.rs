//! The tables `sp120 robust` prints.

use super::*;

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

pub(super) fn print_tables(r: &TablesReport, table1_grid: &FrequencyGrid, plot_dir: Option<&Path>) {
    print_model(r);
    print_table1(r, table1_grid);
    print_table2(r);
    println!(
        "\nSee README.md, \"Robustness (Section 4)\", for why the sup mu row, Table 2 and the \
         example differ from the paper."
    );
    if let Some(dir) = plot_dir {
        println!("Figures 10-11 written to {}", dir.display());
    }
}

/// The slider model of Section 4.2 the tables are of.
fn print_model(r: &TablesReport) {
    let p = &r.model.params;
    println!(
        "One slider of Section 4.2 (Eq. 34a): K_c = {} N/V, K_n = {} V s/m, m in [{}, {}] kg \
         (m_bar = {}, Delta_m = {}), c in [{}, {}] kg/s (c_bar = {}, Delta_c = {})",
        sig(p.k_c_n_per_v),
        sig(p.k_n_v_s_per_m),
        sig(p.m_low_kg),
        sig(p.m_high_kg),
        sig(r.model.m_bar_kg),
        sig(r.model.delta_m_kg),
        sig(p.c_low_kg_per_s),
        sig(p.c_high_kg_per_s),
        sig(r.model.c_bar_kg_per_s),
        sig(r.model.delta_c_kg_per_s)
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
}

fn paper(row: &GainRow, f: fn(&PaperRow) -> Option<f64>) -> Option<f64> {
    row.paper.as_ref().and_then(f)
}

/// Table 1: the H-infinity norm, sup mu, and the bandwidth and damping, per gain.
fn print_table1(r: &TablesReport, table1_grid: &FrequencyGrid) {
    let p = &r.model.params;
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
}

/// Table 2 (the critical m_H per gain) and the damping example.
fn print_table2(r: &TablesReport) {
    let p = &r.model.params;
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
}

pub(super) fn print_verify(r: &VerifyReport, options: &AnalysisOptions) {
    let p = &r.model.params;
    let source = match r.servo {
        VerifyServo::Servo => "the [servo] section written as Eq. 34a",
        VerifyServo::Model => "[robust.model]",
    };
    println!("Robustness verification (Fig. 17) of {source}:");
    println!(
        "  1. plant: K_c = {} N/V, K_n = {} V s/m, m in [{}, {}] kg, c in [{}, {}] kg/s",
        sig(p.k_c_n_per_v),
        sig(p.k_n_v_s_per_m),
        sig(p.m_low_kg),
        sig(p.m_high_kg),
        sig(p.c_low_kg_per_s),
        sig(p.c_high_kg_per_s)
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
        let property = match options.structure {
            sp120::robust::MuStructure::RobustStability => "robust stability",
            sp120::robust::MuStructure::RobustPerformance => "robust performance",
        };
        println!(
            "  4. {property} {} (sup mu {} 1; the intervals could be scaled by {:.4})",
            if v.robust { "holds" } else { "does not hold" },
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

/// Six significant digits, trailing zeros dropped: 301.59289474462014 prints as 301.593.
fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (5 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}
