//! Reading the decision-making system's configuration from TOML.

use std::path::Path;
use thiserror::Error;
use vfrcas_core::dms::{DmsConfig, DmsError};

/// A configuration file that cannot be used.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: {error}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// Not TOML, or a key that does not exist, or a value of the wrong type.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A value out of range.
    #[error("{path}: {error}")]
    Invalid {
        /// The file.
        path: String,
        /// Which value and why.
        error: DmsError,
    },
}

/// Parses a DMS configuration from TOML text; `origin` names it in errors.
pub fn parse_dms_config(text: &str, origin: &str) -> Result<DmsConfig, ConfigError> {
    let cfg: DmsConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
        path: origin.into(),
        message: e.to_string().trim_end().to_string(),
    })?;
    cfg.validate().map_err(|error| ConfigError::Invalid {
        path: origin.into(),
        error,
    })?;
    Ok(cfg)
}

/// Reads and parses a DMS configuration file.
pub fn load_dms_config(path: &Path) -> Result<DmsConfig, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|error| ConfigError::Read {
        path: path.display().to_string(),
        error,
    })?;
    parse_dms_config(&text, &path.display().to_string())
}

/// Writes a configuration as TOML (for `vfrcas show config`).
pub fn to_toml(cfg: &DmsConfig) -> Result<String, String> {
    toml::to_string_pretty(cfg).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_and_errors() {
        let c = parse_dms_config("[manoeuvre]\nmanoeuvre_time_s = 40\nheading_rate_fraction = 0.8\n[detection]\npreset = \"pcas-6nm\"\n", "t.toml").unwrap();
        assert_eq!(c.manoeuvre.manoeuvre_time_s, 40.0);
        assert_eq!(c.detection.af1_volume().range_m, 6.0 * 1852.0);
        let e = parse_dms_config("[manoeuvre]\nmanoeuver_time_s = 40\n", "t.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t.toml") && e.contains("manoeuver_time_s") && e.contains("line 2"),
            "{e}"
        );
        let e = parse_dms_config("[manoeuvre]\nclearance_m = -5\n", "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("manoeuvre.clearance_m"), "{e}");
        let e = parse_dms_config("[detection]\npreset = \"pcas-9nm\"\n", "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("pcas-9nm"), "{e}");
    }
}
