//! ROS 2 names as DDS names, the way every rmw maps them (ROS 2 design "Topic and Service name
//! mapping to DDS").

use super::DdsError;

/// The DDS topic of the ROS topic `topic`: `/reachline/target` is `rt/reachline/target`.
/// Only absolute names: a relative one would need a node's namespace to expand.
pub fn dds_topic(topic: &str) -> Result<String, DdsError> {
    let bad = |why| DdsError::BadTopic { topic: topic.to_owned(), why };
    let Some(rest) = topic.strip_prefix('/') else { return Err(bad("it must be absolute (start with /)")) };
    if rest.is_empty() || rest.ends_with('/') || rest.split('/').any(str::is_empty) {
        return Err(bad("it has an empty token"));
    }
    if !rest.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/') {
        return Err(bad("only letters, digits, _ and / are allowed"));
    }
    Ok(format!("rt/{rest}"))
}

/// The DDS type of the ROS message type `ros_type`: `geometry_msgs/msg/PoseStamped` is
/// `geometry_msgs::msg::dds_::PoseStamped_`.
pub fn dds_type(ros_type: &str) -> Result<String, DdsError> {
    let bad = || DdsError::BadType { ros_type: ros_type.to_owned() };
    let mut parts = ros_type.split('/');
    let (Some(package), Some("msg"), Some(name), None) = (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(bad());
    };
    let ident = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ident(package) || !ident(name) {
        return Err(bad());
    }
    Ok(format!("{package}::msg::dds_::{name}_"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros_names_map_as_rmw_maps_them() {
        assert_eq!(dds_topic("/reachline/target").unwrap(), "rt/reachline/target");
        assert_eq!(dds_topic("/tf_static").unwrap(), "rt/tf_static");
        assert_eq!(dds_type("geometry_msgs/msg/PoseStamped").unwrap(), "geometry_msgs::msg::dds_::PoseStamped_");
        for bad in ["reachline/target", "/", "/a//b", "/a/", "/a-b"] {
            assert!(dds_topic(bad).is_err(), "{bad}");
        }
        for bad in ["geometry_msgs/PoseStamped", "geometry_msgs/srv/PoseStamped", "a/msg/B/C", "a/msg/", "a b/msg/C"] {
            assert!(dds_type(bad).is_err(), "{bad}");
        }
    }
}
