//! Typed access to YAML nodes with errors that name the file and key.

use std::path::Path;

use yaml_rust2::Yaml;

use super::CameraFileError;

/// A YAML mapping being read, with the file it came from.
pub(super) struct Doc<'a> {
    pub path: &'a Path,
    pub root: &'a Yaml,
}

fn describe(y: &Yaml) -> String {
    match y {
        Yaml::Real(s) | Yaml::String(s) => format!("'{s}'"),
        Yaml::Integer(i) => i.to_string(),
        Yaml::Boolean(b) => b.to_string(),
        Yaml::Array(a) => format!("a list of {}", a.len()),
        Yaml::Hash(_) => "a mapping".into(),
        Yaml::Null => "null".into(),
        Yaml::Alias(_) | Yaml::BadValue => "nothing usable".into(),
    }
}

/// A YAML number as f64 (integers included).
pub(super) fn number(y: &Yaml) -> Option<f64> {
    match y {
        Yaml::Integer(i) => Some(*i as f64),
        other => other.as_f64(),
    }
}

impl<'a> Doc<'a> {
    pub fn parse(text: &str, path: &'a Path) -> Result<Vec<Yaml>, CameraFileError> {
        yaml_rust2::YamlLoader::load_from_str(text)
            .map_err(|e| CameraFileError::Yaml { path: path.to_owned(), message: e.to_string() })
    }

    pub fn wrong(&self, key: &str, expected: &'static str, found: &Yaml) -> CameraFileError {
        CameraFileError::WrongType { path: self.path.to_owned(), key: key.to_owned(), expected, found: describe(found) }
    }

    pub fn invalid(&self, key: &str, value: impl ToString, reason: impl Into<String>) -> CameraFileError {
        CameraFileError::InvalidValue {
            path: self.path.to_owned(),
            key: key.to_owned(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// The node at a top-level key, if present.
    pub fn get(&self, key: &str) -> Option<&'a Yaml> {
        let node = &self.root[key];
        (!node.is_badvalue()).then_some(node)
    }

    pub fn require(&self, key: &str) -> Result<&'a Yaml, CameraFileError> {
        self.get(key).ok_or_else(|| CameraFileError::MissingKey { path: self.path.to_owned(), key: key.to_owned() })
    }

    /// A positive image dimension.
    pub fn dimension(&self, key: &str) -> Result<u32, CameraFileError> {
        let node = self.require(key)?;
        let Yaml::Integer(i) = node else { return Err(self.wrong(key, "a positive integer", node)) };
        u32::try_from(*i)
            .ok()
            .filter(|v| *v > 0)
            .ok_or_else(|| self.invalid(key, i, "must be a positive number of pixels"))
    }

    pub fn string(&self, key: &str) -> Result<Option<&'a str>, CameraFileError> {
        match self.get(key) {
            None => Ok(None),
            Some(Yaml::String(s)) => Ok(Some(s)),
            Some(other) => Err(self.wrong(key, "a string", other)),
        }
    }

    /// A `{rows, cols, data}` matrix (ROS and OpenCV share this shape),
    /// checked to hold `rows * cols` finite numbers.
    pub fn matrix(&self, key: &str) -> Result<(usize, usize, Vec<f64>), CameraFileError> {
        let node = self.require(key)?;
        if !node.is_hash() {
            return Err(self.wrong(key, "a mapping with rows, cols and data", node));
        }
        let dim = |name: &str| -> Result<usize, CameraFileError> {
            let k = format!("{key}.{name}");
            match &node[name] {
                Yaml::Integer(i) if *i >= 0 => Ok(*i as usize),
                Yaml::BadValue => Err(CameraFileError::MissingKey { path: self.path.to_owned(), key: k }),
                other => Err(self.wrong(&k, "a non-negative integer", other)),
            }
        };
        let (rows, cols) = (dim("rows")?, dim("cols")?);
        let data_key = format!("{key}.data");
        let data = match &node["data"] {
            Yaml::Array(a) => a,
            Yaml::BadValue => return Err(CameraFileError::MissingKey { path: self.path.to_owned(), key: data_key }),
            other => return Err(self.wrong(&data_key, "a list of numbers", other)),
        };
        let mut values = Vec::with_capacity(data.len());
        for (i, y) in data.iter().enumerate() {
            let k = format!("{data_key}[{i}]");
            let v = number(y).ok_or_else(|| self.wrong(&k, "a number", y))?;
            if !v.is_finite() {
                return Err(self.invalid(&k, v, "must be finite"));
            }
            values.push(v);
        }
        if values.len() != rows * cols {
            return Err(self.invalid(
                &data_key,
                format!("{} values", values.len()),
                format!("rows x cols = {rows} x {cols} needs {} values", rows * cols),
            ));
        }
        Ok((rows, cols, values))
    }
}
