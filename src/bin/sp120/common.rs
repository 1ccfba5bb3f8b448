//! Options shared by the subcommands: which platform model and which config.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use sp120::config::Config;
use sp120::platform::Platform;

/// Which model files to use.
#[derive(Debug, Args, Clone, Default)]
pub struct ModelArgs {
    /// The platform URDF (default: the shipped urdf/sp120.urdf, built in).
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// A config overlay: TOML holding only the keys it changes (see assets/sp120.toml).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

impl ModelArgs {
    /// The config with the overlay applied (plus any extra overlays, applied after it).
    pub fn config(&self, extra: &[PathBuf]) -> anyhow::Result<Config> {
        let mut overlays: Vec<PathBuf> = self.config.iter().cloned().collect();
        overlays.extend(extra.iter().cloned());
        Ok(Config::with_overlays(&overlays)?)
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

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so a
/// reader never sees a half-written file and a failed write leaves nothing behind.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = std::fs::write(&tmp, bytes).and_then(|_| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}
