//! Why a robot description could not be used: always the file, the line, the element and, where
//! one is to blame, the attribute.

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

/// Where in a URDF or SRDF file a problem is.
#[derive(Debug, Clone, PartialEq)]
pub struct Place {
    /// The file.
    pub path: PathBuf,
    /// 1-based line of the element.
    pub line: u32,
    /// The element, named as a reader would find it: `joint "panda_joint1"`, `link "base" <collision>`.
    pub element: String,
    /// The attribute at fault, if one is.
    pub attribute: Option<&'static str>,
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}: {}", self.path.display(), self.line, self.element)?;
        if let Some(a) = self.attribute {
            write!(f, " attribute `{a}`")?;
        }
        Ok(())
    }
}

/// Why a URDF (or its SRDF, or a mesh it names) was refused.
#[derive(Debug, Error)]
pub enum RobotError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not well-formed XML.
    #[error("{path}: not well-formed XML: {message}")]
    Xml {
        /// The file.
        path: PathBuf,
        /// The XML parser's message (with its line and column).
        message: String,
    },
    /// An element or attribute is missing, malformed or not supported.
    #[error("{place}: {problem}")]
    Element {
        /// Where.
        place: Place,
        /// What is wrong.
        problem: String,
    },
    /// A mesh the URDF names could not be used.
    #[error("{place}: {source}")]
    Mesh {
        /// The `<mesh>` element.
        place: Place,
        /// What is wrong with the mesh file (names it).
        source: Box<reachline_mesh::MeshError>,
    },
}

impl RobotError {
    pub(crate) fn at(place: Place, problem: impl Into<String>) -> RobotError {
        RobotError::Element { place, problem: problem.into() }
    }
}
