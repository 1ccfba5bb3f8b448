//! The one parameter file and the overlays that change it.
//!
//! Every parameter of the testbed has its documented default in `assets/sp120.toml`, which is
//! compiled into the binary. A platform config (`--config`) or a scenario file (`--scenario`) is
//! an *overlay*: a TOML file holding only the keys it changes. Overlays are checked key by key
//! against the shipped defaults, so a misspelt key is an error that names the file and the key
//! rather than a silently ignored setting.

use std::path::{Path, PathBuf};

use serde::Deserialize;

/// The shipped defaults, `assets/sp120.toml`.
pub const DEFAULT_CONFIG_TOML: &str = include_str!("../assets/sp120.toml");

/// Where a configuration value came from, for error messages.
const SHIPPED: &str = "assets/sp120.toml (built in)";

/// Errors from reading and checking configuration files.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not valid TOML.
    #[error("config file {path} is not valid TOML: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What the TOML parser said.
        message: String,
    },
    /// The file has a key the testbed does not know.
    #[error(
        "unknown key `{key}` in {path} (every key and its default is listed in assets/sp120.toml)"
    )]
    UnknownKey {
        /// The file.
        path: String,
        /// The dotted key.
        key: String,
    },
    /// A key holds a value of the wrong type or shape.
    #[error("invalid configuration (after applying {sources}): {message}")]
    Schema {
        /// The files applied.
        sources: String,
        /// What serde said.
        message: String,
    },
    /// A value is outside its allowed range.
    #[error("invalid value for `{key}`: {reason}")]
    Invalid {
        /// The dotted key.
        key: String,
        /// Why it is rejected.
        reason: String,
    },
}

/// Platform-level settings that the URDF cannot hold.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlatformSettings {
    /// Gravity in the base frame (m/s^2).
    pub gravity_base_m_s2: [f64; 3],
    /// Smallest allowed distance between the two sliders of one guideway (m).
    pub min_slider_gap_m: f64,
    /// The length of each link next to each of its joints that interference checks leave out (m).
    pub link_joint_margin_m: f64,
}

/// Numerical settings of the kinematics.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct KinematicsSettings {
    /// Forward kinematics stops when every slider residual is below this (m).
    pub fk_tolerance_m: f64,
    /// Forward kinematics gives up after this many Newton-Raphson iterations.
    pub fk_max_iterations: usize,
    /// A pose whose inverse Jacobian has a larger 2-norm condition number is reported as
    /// near-singular instead of being inverted.
    pub max_condition_number: f64,
}

/// The `[run]` section: what a closed-loop run does.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// A name for reports and recordings.
    pub name: String,
    /// Control period T (s).
    pub control_period_s: f64,
    /// Run length (s); 0 runs the whole motion.
    pub duration_s: f64,
}

/// The whole parameter tree. Each section is documented in `assets/sp120.toml`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Platform settings beyond the URDF.
    pub platform: PlatformSettings,
    /// Kinematics tolerances.
    pub kinematics: KinematicsSettings,
    /// The run.
    pub run: RunSettings,
    /// The planned motion.
    pub motion: crate::motion::MotionSettings,
    /// The controller.
    pub controller: crate::controller::ControllerSettings,
    /// The slider servo of every axis.
    pub servo: crate::servo::ServoParams,
    /// The simulated plant.
    pub plant: crate::plant::PlantSettings,
    /// Robustness analysis of one slider (Section 4.2).
    pub robust: crate::robust::RobustSettings,
    /// The safety supervisor every backend runs behind.
    pub supervisor: crate::supervisor::SupervisorSettings,
}

impl Config {
    /// The shipped defaults.
    pub fn shipped() -> Result<Self, ConfigError> {
        Self::with_overlays::<&Path>(&[])
    }

    /// The shipped defaults with the given overlay files applied in order.
    pub fn with_overlays<P: AsRef<Path>>(overlays: &[P]) -> Result<Self, ConfigError> {
        let texts = overlays
            .iter()
            .map(|p| {
                let path = p.as_ref();
                std::fs::read_to_string(path)
                    .map(|t| (path.display().to_string(), t))
                    .map_err(|source| ConfigError::Io {
                        path: path.to_path_buf(),
                        source,
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let named: Vec<(&str, &str)> = texts
            .iter()
            .map(|(n, t)| (n.as_str(), t.as_str()))
            .collect();
        Self::from_overlay_texts(&named)
    }

    /// The shipped defaults with overlays given as `(name, TOML text)` pairs; the name is used
    /// in error messages.
    pub fn from_overlay_texts(overlays: &[(&str, &str)]) -> Result<Self, ConfigError> {
        let mut merged = parse_table(SHIPPED, DEFAULT_CONFIG_TOML)?;
        for (name, text) in overlays {
            let overlay = parse_table(name, text)?;
            merge_checked(&mut merged, overlay, name, "")?;
        }
        let mut sources = vec![SHIPPED.to_string()];
        sources.extend(overlays.iter().map(|(n, _)| n.to_string()));
        let config: Config =
            toml::Value::Table(merged)
                .try_into()
                .map_err(|e: toml::de::Error| ConfigError::Schema {
                    sources: sources.join(", "),
                    message: e.message().to_string(),
                })?;
        config.validate()?;
        Ok(config)
    }

    /// Range checks that serde cannot express.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let p = &self.platform;
        if p.gravity_base_m_s2.iter().any(|g| !g.is_finite()) {
            return Err(invalid("platform.gravity_base_m_s2", "must be finite"));
        }
        positive("platform.min_slider_gap_m", p.min_slider_gap_m, true)?;
        positive("platform.link_joint_margin_m", p.link_joint_margin_m, true)?;
        let k = &self.kinematics;
        positive("kinematics.fk_tolerance_m", k.fk_tolerance_m, false)?;
        positive(
            "kinematics.max_condition_number",
            k.max_condition_number,
            false,
        )?;
        if k.fk_max_iterations == 0 {
            return Err(invalid(
                "kinematics.fk_max_iterations",
                "must be at least 1",
            ));
        }
        positive("run.control_period_s", self.run.control_period_s, false)?;
        positive("run.duration_s", self.run.duration_s, true)?;
        self.controller.validate()?;
        self.servo.validate()?;
        self.plant.model.validate()?;
        self.robust.validate()?;
        self.plant.rapier.validate()?;
        self.supervisor.validate()?;
        Ok(())
    }
}

/// An [`ConfigError::Invalid`] for `key`.
pub fn invalid(key: &str, reason: &str) -> ConfigError {
    ConfigError::Invalid {
        key: key.to_string(),
        reason: reason.to_string(),
    }
}

/// Checks that `value` is finite and positive (or non-negative when `allow_zero`).
pub fn positive(key: &str, value: f64, allow_zero: bool) -> Result<(), ConfigError> {
    let ok = value.is_finite() && (value > 0.0 || (allow_zero && value == 0.0));
    if ok {
        Ok(())
    } else if allow_zero {
        Err(invalid(
            key,
            &format!("must be finite and >= 0, got {value}"),
        ))
    } else {
        Err(invalid(
            key,
            &format!("must be finite and > 0, got {value}"),
        ))
    }
}

fn parse_table(name: &str, text: &str) -> Result<toml::Table, ConfigError> {
    text.parse::<toml::Table>().map_err(|e| ConfigError::Parse {
        path: name.to_string(),
        message: e.to_string(),
    })
}

/// Merges `overlay` into `base`; every key of `overlay` must already exist in `base`, since the
/// shipped file lists every key.
fn merge_checked(
    base: &mut toml::Table,
    overlay: toml::Table,
    name: &str,
    prefix: &str,
) -> Result<(), ConfigError> {
    for (key, value) in overlay {
        let dotted = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match (base.get_mut(&key), value) {
            (None, _) => {
                return Err(ConfigError::UnknownKey {
                    path: name.to_string(),
                    key: dotted,
                })
            }
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => {
                merge_checked(b, o, name, &dotted)?;
            }
            (Some(slot), v) => *slot = v,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_defaults_parse_and_validate() {
        let c = Config::shipped().unwrap();
        assert_eq!(c.platform.gravity_base_m_s2, [0.0, 0.0, -9.81]);
        assert_eq!(c.platform.min_slider_gap_m, 0.1);
    }

    #[test]
    fn overlay_changes_only_its_keys() {
        let c = Config::from_overlay_texts(&[("t.toml", "[platform]\nmin_slider_gap_m = 0.2\n")])
            .unwrap();
        assert_eq!(c.platform.min_slider_gap_m, 0.2);
        assert_eq!(c.platform.gravity_base_m_s2, [0.0, 0.0, -9.81]);
    }

    #[test]
    fn unknown_key_names_file_and_key() {
        let e = Config::from_overlay_texts(&[("mine.toml", "[platform]\nmin_gap = 0.2\n")])
            .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("mine.toml") && msg.contains("platform.min_gap"),
            "{msg}"
        );
    }

    #[test]
    fn out_of_range_value_names_key() {
        let e = Config::from_overlay_texts(&[("t.toml", "[kinematics]\nfk_tolerance_m = -1.0\n")])
            .unwrap_err();
        assert!(e.to_string().contains("kinematics.fk_tolerance_m"));
    }
}
