//! `sp120 tune`: a cueing preset's parameters searched by CMA-ES on training flights.

use std::path::PathBuf;

use clap::Args;
use sp120::tune::{OutMode, Progress, TuneOptions, TuneSummary, Tuning};

/// Arguments of `sp120 tune`.
#[derive(Debug, Args)]
pub struct TuneArgs {
    /// The tuning spec (TOML; see assets/tune/classical.toml).
    #[arg(value_name = "SPEC.toml")]
    spec: PathBuf,
    /// The output directory: tune.json, evaluations.csv, best.toml, scores.md, scores.csv,
    /// convergence.png.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Parallel runs (default: the number of cores); the numbers do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Continue the tuning in DIR: refused if DIR holds another; the generations already in
    /// evaluations.csv are replayed into the optimiser, not rerun.
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Replace the tuning DIR holds (only the files sp120 tune writes).
    #[arg(long)]
    force: bool,
}

/// `sp120 tune`.
pub fn run(args: &TuneArgs) -> anyhow::Result<()> {
    let stop = crate::signal::stop_flag()?;
    let tuning = Tuning::read(&args.spec)?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    anyhow::ensure!(jobs >= 1, "--jobs must be at least 1");
    let bar = crate::common::progress_bar(tuning.total_runs(), "tune", " runs");
    let say = |line: String| match &bar {
        Some(b) => b.println(line),
        None => eprintln!("{line}"),
    };
    let started = std::time::Instant::now();
    let mode = if args.resume {
        OutMode::Resume
    } else if args.force {
        OutMode::Force
    } else {
        OutMode::Fresh
    };
    let on = |p: Progress| match p {
        Progress::Run => {
            if let Some(b) = &bar {
                b.inc(1);
            }
        }
        Progress::Generation {
            generation,
            best,
            best_so_far,
            infeasible,
            replayed,
        } => {
            if let (Some(b), true) = (&bar, replayed) {
                b.inc(
                    (tuning.training.len()
                        * if generation == 0 {
                            1
                        } else {
                            tuning.spec.population
                        }) as u64,
                );
            }
            let f = |v: Option<f64>| v.map_or_else(|| "-".into(), |v| format!("{v:.4}"));
            say(format!(
                "generation {generation}{}: best {}, best so far {}, {infeasible} infeasible",
                if replayed { " (replayed)" } else { "" },
                f(best),
                f(best_so_far)
            ));
        }
    };
    let summary = tuning.run(
        &TuneOptions {
            out: args.out.clone(),
            jobs,
            mode,
        },
        stop,
        &on,
    )?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    report(args, &summary, jobs, started.elapsed().as_secs_f64())
}

/// Prints what the tuning did; an error when it ended with nothing feasible.
fn report(args: &TuneArgs, summary: &TuneSummary, jobs: usize, wall_s: f64) -> anyhow::Result<()> {
    if summary.dropped > 0 {
        eprintln!(
            "dropped {} rows of an unfinished generation of {} to evaluate again",
            summary.dropped,
            args.out.join("evaluations.csv").display()
        );
    }
    if let Some(e) = &summary.degenerate {
        eprintln!("{e}");
    }
    println!(
        "{} generations in {}: {} candidates evaluated now, {} replayed, {} infeasible ({:.1} s, {jobs} jobs)",
        summary.generations,
        args.out.join("evaluations.csv").display(),
        summary.evaluated,
        summary.replayed,
        summary.infeasible,
        wall_s
    );
    if summary.stopped {
        eprintln!(
            "stopped after generation {}; `sp120 tune {} --out {} --resume` continues",
            summary.generations,
            args.spec.display(),
            args.out.display()
        );
        if let Some(code) = crate::signal::exit_status() {
            return Err(crate::common::StoppedBySignal(code).into());
        }
        return Ok(());
    }
    let f = |v: Option<f64>| v.map_or_else(|| "infeasible".into(), |v| format!("{v:.4}"));
    for s in &summary.scores {
        println!(
            "{:<5} training {:>10}  held out {:>10}",
            s.preset,
            f(s.training),
            f(s.held_out)
        );
    }
    match &summary.best {
        Some(b) => println!(
            "best: generation {} candidate {}, written to {} (scores in {})",
            b.generation,
            b.index,
            args.out.join("best.toml").display(),
            args.out.join("scores.md").display()
        ),
        None => anyhow::bail!(
            "no candidate was feasible, not even the base (see {})",
            args.out.join("evaluations.csv").display()
        ),
    }
    Ok(())
}
