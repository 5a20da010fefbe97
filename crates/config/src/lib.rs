//! What every TOML config loader in reachline shares.
//!
//! Frame trees, workspaces and worlds are read the same way: the file is
//! read, parsed with serde (`deny_unknown_fields`, so a misspelled key is an
//! error naming it and its line), and then checked value by value. Each
//! loader's own error enum wraps [`ConfigError`] for those three failures
//! and adds what is particular to it (a tree that does not close, a mesh
//! that is open, a camera file that is refused).

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use thiserror::Error;

/// Why a config file could not be used.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML did not parse, or had unknown, missing or mistyped keys.
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message, with the line and the key.
        message: String,
    },
    /// A value is invalid.
    #[error("{path}: {entry} key `{key}`: {message}")]
    Value {
        /// The file.
        path: PathBuf,
        /// Which entry, e.g. `static[1] (base_link -> camera_link)` or `obstacle[0] "table"`.
        entry: String,
        /// The offending key.
        key: &'static str,
        /// The value, what is wrong with it, and what would be accepted.
        message: String,
    },
}

impl ConfigError {
    /// A [`ConfigError::Value`].
    pub fn value(path: &Path, entry: impl Into<String>, key: &'static str, message: impl Into<String>) -> Self {
        Self::Value { path: path.to_owned(), entry: entry.into(), key, message: message.into() }
    }
}

/// Reads a config file as text.
pub fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io { path: path.to_owned(), source })
}

/// Parses TOML into `T`; `path` names the file in errors.
pub fn from_toml<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::Syntax { path: path.to_owned(), message: e.to_string() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        a: f64,
    }

    #[test]
    fn errors_name_the_file_and_key() {
        let p = Path::new("x.toml");
        let e = from_toml::<Doc>("a = 1.0\nb = 2\n", p).unwrap_err().to_string();
        assert!(e.starts_with("x.toml: ") && e.contains('b'), "{e}");
        let e = ConfigError::value(p, "object[0]", "radius_m", "-1 must be positive").to_string();
        assert_eq!(e, "x.toml: object[0] key `radius_m`: -1 must be positive");
        assert!(read(Path::new("/no/such/file.toml")).unwrap_err().to_string().starts_with("/no/such/file.toml: "));
    }
}
