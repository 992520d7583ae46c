//! Reading the trainers' TOML configs: a parse error or an unreadable file names the file.

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::{Error, Result};

/// Parses `text` (from `origin`) into `T`.
pub(crate) fn parse<T: DeserializeOwned>(text: &str, origin: &Path) -> Result<T> {
    toml::from_str(text).map_err(|e| Error::Config {
        path: origin.to_path_buf(),
        message: e.to_string().trim_end().to_owned(),
    })
}

/// Parses `text` (from `origin`) into `T` and checks it with `validate`.
pub(crate) fn parse_valid<T: DeserializeOwned>(
    text: &str,
    origin: &Path,
    validate: impl Fn(&T, &Path) -> Result<()>,
) -> Result<T> {
    let cfg = parse(text, origin)?;
    validate(&cfg, origin)?;
    Ok(cfg)
}

/// Reads the file at `path`.
pub(crate) fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}
