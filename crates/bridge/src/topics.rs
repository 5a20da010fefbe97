//! The topics the bridge publishes, under one namespace (default `/reachline`), as ROS 2 names
//! them (the DDS topic is `rt` + the name).

/// The bridge's topic names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
    /// Every published target, one `geometry_msgs/msg/PoseStamped` each: `<ns>/target`.
    pub target: String,
    /// Each frame's targets as one `geometry_msgs/msg/PoseArray`: `<ns>/targets`.
    pub targets: String,
    /// Every verdict as markers, `visualization_msgs/msg/MarkerArray`: `<ns>/markers`.
    pub markers: String,
    /// The camera model, `sensor_msgs/msg/CameraInfo`: `<ns>/camera_info`.
    pub camera_info: String,
    /// The body's pose: `/tf` (global, as tf2 expects).
    pub tf: String,
    /// The camera extrinsic: `/tf_static`.
    pub tf_static: String,
}

/// Why a namespace is not a ROS 2 name.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("namespace {ns:?}: {why} (e.g. \"/reachline\" or \"/robot1/reachline\")")]
pub struct BadNamespace {
    /// The namespace as given.
    pub ns: String,
    /// What is wrong.
    pub why: &'static str,
}

/// Why a topic is not an absolute ROS 2 name.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("topic {topic:?}: {why} (e.g. \"/camera/color/image_raw\")")]
pub struct BadTopic {
    /// The topic as given.
    pub topic: String,
    /// What is wrong.
    pub why: &'static str,
}

/// Checks that `topic` is an absolute ROS 2 name: `/` then tokens of letters, digits and
/// underscores, none empty or starting with a digit.
pub fn check_topic(topic: &str) -> Result<(), BadTopic> {
    let bad = |why| BadTopic { topic: topic.to_owned(), why };
    let Some(rest) = topic.strip_prefix('/') else { return Err(bad("it must be absolute (start with /)")) };
    for token in rest.split('/') {
        if token.is_empty() {
            return Err(bad("it has an empty token"));
        }
        if token.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(bad("a token starts with a digit"));
        }
        if !token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(bad("only letters, digits, _ and / are allowed"));
        }
    }
    Ok(())
}

impl Topics {
    /// The topics under `ns`: absolute, tokens of letters, digits and underscores, none
    /// starting with a digit, no empty token (ROS 2's name rules).
    pub fn new(ns: &str) -> Result<Topics, BadNamespace> {
        let bad = |why| BadNamespace { ns: ns.to_owned(), why };
        let Some(rest) = ns.strip_prefix('/') else { return Err(bad("it must start with /")) };
        let rest = rest.strip_suffix('/').unwrap_or(rest);
        if !rest.is_empty() {
            for token in rest.split('/') {
                if token.is_empty() {
                    return Err(bad("it has an empty token (//)"));
                }
                if token.starts_with(|c: char| c.is_ascii_digit()) {
                    return Err(bad("a token starts with a digit"));
                }
                if !token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                    return Err(bad("only letters, digits, _ and / are allowed"));
                }
            }
        }
        let under = |name: &str| if rest.is_empty() { format!("/{name}") } else { format!("/{rest}/{name}") };
        Ok(Topics {
            target: under("target"),
            targets: under("targets"),
            markers: under("markers"),
            camera_info: under("camera_info"),
            tf: "/tf".into(),
            tf_static: "/tf_static".into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_ros_rules() {
        let t = Topics::new("/robot1/reachline").unwrap();
        assert_eq!(
            (t.target.as_str(), t.markers.as_str(), t.tf.as_str()),
            ("/robot1/reachline/target", "/robot1/reachline/markers", "/tf")
        );
        assert_eq!(Topics::new("/").unwrap().targets, "/targets");
        for bad in ["reachline", "/a//b", "/1robot", "/re-achline"] {
            assert!(Topics::new(bad).is_err(), "{bad}");
        }
        assert_eq!(check_topic("/camera/aligned_depth_to_color/image_raw"), Ok(()));
        for bad in ["camera/image", "/", "/a//b", "/a/", "/a/1b", "/a-b"] {
            assert!(check_topic(bad).is_err(), "{bad}");
        }
    }
}
