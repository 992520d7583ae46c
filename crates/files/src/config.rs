//! TOML configs: read and parsed once here for every config of groupnav (the simulator's,
//! the environment's, the trainers'), with errors that name the file; each config's own
//! check then names the field.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

/// Why a config file could not be read or parsed.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The text is not valid TOML for this config (toml's message names line, column and
    /// key).
    #[error("invalid config {path}: {message}")]
    Parse {
        /// The file, or where the text came from.
        path: PathBuf,
        /// toml's message.
        message: String,
    },
}

impl ConfigError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. } | Self::Parse { path, .. } => path,
        }
    }
}

/// A config read from TOML and checked by its own [`TomlConfig::check`], which names the
/// field: the trainers' configs (`ppo::TrainConfig`, `baselines::SarlConfig`,
/// `baselines::SnceConfig`) read through these provided methods.
pub trait TomlConfig: DeserializeOwned {
    /// The config's error, which a file error converts into.
    type Error: From<ConfigError>;

    /// Checks every value; `origin` names the file in errors.
    fn check(&self, origin: &Path) -> Result<(), Self::Error>;

    /// Parses and checks a TOML document; `origin` names it in errors.
    fn from_toml_str(text: &str, origin: &Path) -> Result<Self, Self::Error> {
        parse_config(text, origin, Self::check)
    }

    /// Reads and checks a TOML file.
    fn from_toml_file(path: &Path) -> Result<Self, Self::Error> {
        load_config(path, Self::check)
    }
}

/// Parses `text` (from `origin`) into `T`, then checks it with `check`.
pub fn parse_config<T, E>(
    text: &str,
    origin: &Path,
    check: impl FnOnce(&T, &Path) -> Result<(), E>,
) -> Result<T, E>
where
    T: DeserializeOwned,
    E: From<ConfigError>,
{
    let cfg: T = toml::from_str(text).map_err(|e| ConfigError::Parse {
        path: origin.to_path_buf(),
        message: e.to_string().trim_end().to_owned(),
    })?;
    check(&cfg, origin)?;
    Ok(cfg)
}

/// Reads the file at `path` and [`parse_config`]s it.
pub fn load_config<T, E>(
    path: &Path,
    check: impl FnOnce(&T, &Path) -> Result<(), E>,
) -> Result<T, E>
where
    T: DeserializeOwned,
    E: From<ConfigError>,
{
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_config(&text, path, check)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Small {
        n: u32,
    }

    fn positive(s: &Small, origin: &Path) -> Result<(), String> {
        if s.n == 0 {
            return Err(format!("{}: `n` = 0, must be at least 1", origin.display()));
        }
        Ok(())
    }

    impl From<ConfigError> for String {
        fn from(e: ConfigError) -> Self {
            e.to_string()
        }
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let origin = Path::new("configs/x.toml");
        assert_eq!(
            parse_config::<Small, String>("n = 3", origin, positive)
                .unwrap()
                .n,
            3
        );
        let err = parse_config::<Small, String>("n = 0", origin, positive).unwrap_err();
        assert!(
            err.contains("configs/x.toml") && err.contains("`n`"),
            "{err}"
        );
        let err = parse_config::<Small, String>("m = 1", origin, positive).unwrap_err();
        assert!(err.contains("configs/x.toml") && err.contains('m'), "{err}");
        let err =
            load_config::<Small, String>(Path::new("/nonexistent/y.toml"), positive).unwrap_err();
        assert!(err.contains("/nonexistent/y.toml"), "{err}");
    }
}
