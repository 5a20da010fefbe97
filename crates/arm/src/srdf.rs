//! The `disable_collisions` pairs of an SRDF (MoveIt's semantic robot description): link pairs
//! that cannot or may touch (adjacent, never in contact, in contact by design).

use std::path::Path;

use roxmltree::Document;

use crate::error::{Place, RobotError};

/// Reads the `<disable_collisions link1 link2>` pairs of the SRDF at `path`. Other elements
/// (groups, states, end effectors) are not needed here and are skipped.
pub fn load_disabled(path: &Path) -> Result<Vec<(String, String)>, RobotError> {
    let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io { path: path.to_owned(), source })?;
    parse_disabled(&text, path)
}

/// [`load_disabled`] on text read from `path`.
pub fn parse_disabled(text: &str, path: &Path) -> Result<Vec<(String, String)>, RobotError> {
    let doc = Document::parse(text).map_err(|e| RobotError::Xml { path: path.to_owned(), message: e.to_string() })?;
    let mut pairs = Vec::new();
    for node in doc.root_element().children().filter(|n| n.has_tag_name("disable_collisions")) {
        let get = |attr: &'static str| {
            node.attribute(attr).map(str::to_string).ok_or_else(|| {
                let line = doc.text_pos_at(node.range().start).row;
                RobotError::at(
                    Place {
                        path: path.to_owned(),
                        line,
                        element: "<disable_collisions>".into(),
                        attribute: Some(attr),
                    },
                    "missing",
                )
            })
        };
        pairs.push((get("link1")?, get("link2")?));
    }
    Ok(pairs)
}
