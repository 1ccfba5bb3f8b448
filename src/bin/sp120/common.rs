//! Options shared by the subcommands: which platform model and which config.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use sp120::config::{Config, ConfigSources};
use sp120::platform::Platform;

/// Which model files and configuration layers to use.
#[derive(Debug, Args, Clone, Default)]
pub struct ModelArgs {
    /// The platform URDF (default: the shipped urdf/sp120.urdf, built in).
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    #[command(flatten)]
    pub layers: LayerArgs,
}

/// The configuration layers a command adds to the shipped defaults.
#[derive(Debug, Args, Clone, Default)]
pub struct LayerArgs {
    /// A config overlay: TOML holding only the keys it changes (see assets/sp120.toml). Applied
    /// after the scenario; repeat it to apply several in order.
    #[arg(long, value_name = "FILE")]
    pub config: Vec<PathBuf>,
    /// Set one configuration key, after every --config: `--set servo.force_limit_n=700`.
    /// Repeatable; the value is TOML (a bare word is a string).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
}

impl ModelArgs {
    /// The configuration layers: `scenario` (if any), then every `--config`, then every `--set`.
    /// A command adds its explicit flags on top.
    pub fn sources(&self, scenario: Scenario<'_>) -> anyhow::Result<ConfigSources> {
        self.layers.sources(scenario)
    }

    /// The configuration without a scenario: shipped defaults, `--config`, `--set`.
    pub fn config(&self) -> anyhow::Result<Config> {
        self.layers.config()
    }

    /// The platform model for `config`.
    pub fn platform(&self, config: &Config) -> anyhow::Result<Platform> {
        match &self.urdf {
            Some(path) => Platform::from_urdf_file(path, &config.platform)
                .with_context(|| format!("loading the platform from {}", path.display())),
            None => Ok(Platform::shipped(&config.platform)?),
        }
    }
}

impl LayerArgs {
    /// The configuration layers: `scenario` (if any), then every `--config`, then every `--set`.
    pub fn sources(&self, scenario: Scenario<'_>) -> anyhow::Result<ConfigSources> {
        let mut sources = ConfigSources::new();
        sources = match scenario {
            Scenario::None => sources,
            Scenario::File(path) => sources.scenario_file(path)?,
            Scenario::Default => sp120::scenario::default_scenario(sources)?,
        };
        for path in &self.config {
            sources = sources.overlay_file(path)?;
        }
        for assignment in &self.set {
            sources = sources.set(assignment)?;
        }
        Ok(sources)
    }

    /// The configuration without a scenario: shipped defaults, `--config`, `--set`.
    pub fn config(&self) -> anyhow::Result<Config> {
        Ok(self.sources(Scenario::None)?.resolve()?)
    }
}

/// Which scenario a command's configuration starts from.
#[derive(Debug, Clone, Copy)]
pub enum Scenario<'a> {
    /// None: the shipped defaults (kin, fk).
    None,
    /// A scenario file.
    File(&'a Path),
    /// The built-in default scenario, the paper's experiment.
    Default,
}

impl<'a> Scenario<'a> {
    /// `--scenario FILE`, or the built-in default without one.
    pub fn or_default(path: Option<&'a Path>) -> Self {
        path.map_or(Scenario::Default, Scenario::File)
    }
}

/// Parses `n` comma-separated finite numbers for the option `name`.
pub fn parse_list<const N: usize>(name: &str, text: &str) -> anyhow::Result<[f64; N]> {
    let values: Vec<f64> = text
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .with_context(|| format!("--{name}: `{s}` is not a number"))
        })
        .collect::<anyhow::Result<_>>()?;
    if values.len() != N {
        anyhow::bail!(
            "--{name} needs {N} comma-separated values, got {}",
            values.len()
        );
    }
    if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
        anyhow::bail!("--{name}: value {} is not finite", bad + 1);
    }
    let mut out = [0.0; N];
    out.copy_from_slice(&values);
    Ok(out)
}

/// Writes `bytes` to `path` atomically (see [`sp120::atomic`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    Ok(sp120::atomic::write(path, bytes)?)
}

/// `--duration` and `--rate` as the config keys they set, checked.
pub fn timing_flags(
    mut sources: ConfigSources,
    duration_s: Option<f64>,
    rate_hz: Option<f64>,
) -> anyhow::Result<ConfigSources> {
    use toml::Value::Float;
    if let Some(d) = duration_s {
        anyhow::ensure!(
            d.is_finite() && d > 0.0,
            "--duration must be a positive number of seconds"
        );
        sources = sources.flag("--duration", "run.duration_s", Float(d));
    }
    if let Some(r) = rate_hz {
        anyhow::ensure!(
            r.is_finite() && r > 0.0,
            "--rate must be a positive number of Hz"
        );
        sources = sources.flag("--rate", "run.control_period_s", Float(1.0 / r));
    }
    Ok(sources)
}

/// A progress bar over `len` steps of `unit` (" cycles", or "" for plain steps) with its ETA,
/// shown only when stderr is a terminal.
pub fn progress_bar(len: usize, label: &str, unit: &str) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(len as u64);
        let template = format!("{{prefix:>12}} [{{bar:30}}] {{pos}}/{{len}}{unit} ({{eta}})");
        if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(label.to_string());
        bar
    })
}

/// A run that a signal stopped cleanly: the process exits with this status (128 + the
/// signal) and prints no error.
#[derive(Debug, thiserror::Error)]
#[error("stopped by a signal (exit status {0})")]
pub struct StoppedBySignal(pub u8);

/// The flags `live` and `omct` share: `--controller`, `--lookahead` (M) and `--cueing` (a
/// preset name, or with `files_ok` a TOML overlay file holding a `[cueing]` table).
pub fn cueing_flags(
    mut sources: ConfigSources,
    controller: &Option<String>,
    lookahead: Option<usize>,
    cueing: &Option<String>,
    files_ok: bool,
) -> anyhow::Result<ConfigSources> {
    use toml::Value::{Integer, String as Text};
    if let Some(c) = controller {
        sources = sources.flag("--controller", "controller.kind", Text(c.clone()));
    }
    if let Some(m) = lookahead {
        sources = sources.flag(
            "--lookahead",
            "live.lookahead_periods",
            Integer(i64::try_from(m)?),
        );
    }
    if let Some(c) = cueing {
        sources = match sp120::cueing::CueingSettings::preset(c) {
            Some(preset) => sources.flag("--cueing", "cueing", toml::Value::try_from(&preset)?),
            None if files_ok && c.ends_with(".toml") => sources.overlay_file(Path::new(c))?,
            None => anyhow::bail!(
                "--cueing {c}: not one of the presets {}{}",
                sp120::cueing::PRESETS.join(", "),
                if files_ok { " or a .toml file" } else { "" }
            ),
        };
    }
    Ok(sources)
}
