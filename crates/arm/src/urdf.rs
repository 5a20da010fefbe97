//! Reading a URDF (<http://wiki.ros.org/urdf/XML>) into a [`Robot`].
//!
//! What is read: `<link>` with its `<collision>` elements (`<origin>` and one `<geometry>` of
//! `box`, `cylinder`, `sphere` or `mesh`), and `<joint>` of type `revolute`, `continuous`,
//! `prismatic` or `fixed` with `<origin>`, `<parent>`, `<child>`, `<axis>` and `<limit>`.
//! `<visual>`, `<inertial>`, `<dynamics>`, `<mimic>`, `<safety_controller>`, `<material>`,
//! `<transmission>` and `<gazebo>` are skipped: they do not change where a link is or what it
//! occupies. A `<mimic>` joint is an independent joint here, as in Pinocchio's default model.
//!
//! Refused, with file, line, element and attribute: a `floating` or `planar` joint, any other
//! geometry (a `capsule`, say), a mesh that is not STL or OBJ, missing or open (not being
//! consistently oriented is allowed: a link is checked through its mesh's convex hull), a joint naming a
//! link that does not exist, a link that is the child of two joints, a cycle, more than one
//! root, `lower > upper`, a zero axis and any number that is not finite.
//!
//! Mesh `filename`s may be `package://NAME/rest` (resolved by the [`Packages`] map, as ROS tools
//! do with the package path), `file:///absolute` or a path relative to the URDF's directory.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use reachline_mesh::{Mesh, MeshUnits};
use roxmltree::{Document, Node};

use crate::error::{Place, RobotError};
use crate::robot::{Collision, Geometry, Joint, JointKind, Limits, Link, Robot};

/// Where `package://NAME/...` URIs point: NAME to a directory.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Packages(pub HashMap<String, PathBuf>);

impl Packages {
    /// An empty map (only relative and `file://` mesh paths resolve).
    pub fn new() -> Packages {
        Packages::default()
    }

    /// Adds `name` → `dir`.
    pub fn with(mut self, name: &str, dir: impl Into<PathBuf>) -> Packages {
        self.0.insert(name.to_string(), dir.into());
        self
    }
}

/// Reads and checks the URDF at `path`, loading every collision mesh it names.
pub fn load(path: &Path, packages: &Packages) -> Result<Robot, RobotError> {
    load_accepting_open(path, packages, &[])
}

/// [`load`], except that the collision meshes of the links named in `open_links` may be open
/// (they are used through their convex hulls, which a hole does not change). Real robots' meshes
/// sometimes are open: the shipped UR10's forearm has 20 edges with one triangle each.
pub fn load_accepting_open(path: &Path, packages: &Packages, open_links: &[String]) -> Result<Robot, RobotError> {
    let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io { path: path.to_owned(), source })?;
    parse_accepting_open(&text, path, packages, open_links)
}

/// Parses URDF `text` as if read from `path` (which places relative mesh paths and names the
/// file in errors).
pub fn parse(text: &str, path: &Path, packages: &Packages) -> Result<Robot, RobotError> {
    parse_accepting_open(text, path, packages, &[])
}

/// [`parse`] with [`load_accepting_open`]'s exception.
pub fn parse_accepting_open(
    text: &str,
    path: &Path,
    packages: &Packages,
    open_links: &[String],
) -> Result<Robot, RobotError> {
    let doc = Document::parse(text).map_err(|e| RobotError::Xml { path: path.to_owned(), message: e.to_string() })?;
    let cx = Cx { doc: &doc, path, packages };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(RobotError::at(cx.place(robot, "the root element".into(), None), "expected <robot>"));
    }
    let name = robot.attribute("name").unwrap_or("").to_string();

    let mut links = Vec::new();
    let mut names: HashMap<&str, usize> = HashMap::new();
    for node in robot.children().filter(|n| n.has_tag_name("link")) {
        let link_name = cx.required(node, "link".into(), "name")?;
        let what = format!("link \"{link_name}\"");
        if names.insert(link_name, links.len()).is_some() {
            return Err(RobotError::at(cx.place(node, what, Some("name")), "a second link with this name"));
        }
        let mut collisions = Vec::new();
        let open_ok = open_links.iter().any(|l| l == link_name);
        for c in node.children().filter(|n| n.has_tag_name("collision")) {
            collisions.push(cx.collision(c, &what, open_ok)?);
        }
        links.push(Link { name: link_name.to_string(), collisions, parent_joint: None });
    }
    if links.is_empty() {
        return Err(RobotError::at(cx.place(robot, format!("robot \"{name}\""), None), "no <link>"));
    }

    let mut joints: Vec<Joint> = Vec::new();
    let mut joint_lines = Vec::new();
    let mut joint_names: HashMap<&str, usize> = HashMap::new();
    for node in robot.children().filter(|n| n.has_tag_name("joint")) {
        let joint_name = cx.required(node, "joint".into(), "name")?;
        let what = format!("joint \"{joint_name}\"");
        if joint_names.insert(joint_name, joints.len()).is_some() {
            return Err(RobotError::at(cx.place(node, what, Some("name")), "a second joint with this name"));
        }
        let kind = match cx.required(node, what.clone(), "type")? {
            "fixed" => JointKind::Fixed,
            "revolute" => JointKind::Revolute,
            "continuous" => JointKind::Continuous,
            "prismatic" => JointKind::Prismatic,
            other => {
                return Err(RobotError::at(
                    cx.place(node, what, Some("type")),
                    format!("\"{other}\" joints are not supported (revolute, continuous, prismatic or fixed)"),
                ));
            }
        };
        let end = |tag: &str| -> Result<usize, RobotError> {
            let el = cx
                .child(node, tag)
                .ok_or_else(|| RobotError::at(cx.place(node, what.clone(), None), format!("no <{tag}> element")))?;
            let link = cx.required(el, format!("{what} <{tag}>"), "link")?;
            names.get(link).copied().ok_or_else(|| {
                RobotError::at(
                    cx.place(el, format!("{what} <{tag}>"), Some("link")),
                    format!("no link named \"{link}\""),
                )
            })
        };
        let parent = end("parent")?;
        let child = end("child")?;
        let X_PJ = match cx.child(node, "origin") {
            Some(o) => cx.origin(o, &format!("{what} <origin>"))?,
            None => Isometry3::identity(),
        };
        let axis = match cx.child(node, "axis") {
            Some(a) if kind != JointKind::Fixed => {
                let v = cx.vec3(a, &format!("{what} <axis>"), "xyz")?.unwrap_or_else(Vector3::x);
                Unit::try_new(v, 1e-12).ok_or_else(|| {
                    RobotError::at(cx.place(a, format!("{what} <axis>"), Some("xyz")), "the axis has zero length")
                })?
            }
            _ => Vector3::x_axis(),
        };
        let limits = match kind {
            JointKind::Revolute | JointKind::Prismatic => {
                let el = cx.child(node, "limit").ok_or_else(|| {
                    RobotError::at(
                        cx.place(node, what.clone(), None),
                        format!("a {} joint needs <limit>", kind.as_str()),
                    )
                })?;
                let at = format!("{what} <limit>");
                let lower = cx.number(el, &at, "lower")?.unwrap_or(0.0);
                let upper = cx.number(el, &at, "upper")?.unwrap_or(0.0);
                if lower > upper {
                    return Err(RobotError::at(
                        cx.place(el, at, Some("lower")),
                        format!("lower {lower} is above upper {upper}"),
                    ));
                }
                Some(Limits { lower, upper })
            }
            _ => None,
        };
        joint_lines.push(node);
        joints.push(Joint { name: joint_name.to_string(), kind, parent, child, X_PJ, axis, limits, index: None });
    }

    // A tree: every link the child of at most one joint, exactly one root, every link reached from it.
    for (j, joint) in joints.iter().enumerate() {
        let child = &mut links[joint.child];
        if let Some(other) = child.parent_joint {
            let place = cx.place(
                cx.child(joint_lines[j], "child").unwrap_or(joint_lines[j]),
                format!("joint \"{}\" <child>", joint.name),
                Some("link"),
            );
            return Err(RobotError::at(
                place,
                format!(
                    "link \"{}\" is already the child of joint \"{}\" (a URDF is a tree)",
                    child.name, joints[other].name
                ),
            ));
        }
        child.parent_joint = Some(j);
    }
    let roots: Vec<usize> = (0..links.len()).filter(|&l| links[l].parent_joint.is_none()).collect();
    let robot_place = || cx.place(robot, format!("robot \"{name}\""), None);
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(RobotError::at(robot_place(), "every link is a joint's child: the joints form a cycle")),
        many => {
            let list: Vec<&str> = many.iter().map(|&l| links[l].name.as_str()).collect();
            return Err(RobotError::at(
                robot_place(),
                format!("more than one root link (no joint connects them): {}", list.join(", ")),
            ));
        }
    };
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (j, joint) in joints.iter().enumerate() {
        children[joint.parent].push(j);
    }
    let mut order = Vec::with_capacity(joints.len());
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        for &j in children[l].iter().rev() {
            order.push(j);
            stack.push(joints[j].child);
        }
    }
    if order.len() != joints.len() {
        let lost = joints.iter().enumerate().find(|(j, _)| !order.contains(j)).map(|(j, _)| j).unwrap_or(0);
        return Err(RobotError::at(
            cx.place(joint_lines[lost], format!("joint \"{}\"", joints[lost].name), None),
            format!("the joints form a cycle through link \"{}\"", links[joints[lost].child].name),
        ));
    }
    let mut movable = Vec::new();
    for (j, joint) in joints.iter_mut().enumerate() {
        if joint.kind != JointKind::Fixed {
            joint.index = Some(movable.len());
            movable.push(j);
        }
    }
    Ok(Robot { name, links, joints, root, order, movable })
}

struct Cx<'a, 'd> {
    doc: &'a Document<'d>,
    path: &'a Path,
    packages: &'a Packages,
}

impl<'a, 'd> Cx<'a, 'd> {
    fn place(&self, node: Node, element: String, attribute: Option<&'static str>) -> Place {
        let line = self.doc.text_pos_at(node.range().start).row;
        Place { path: self.path.to_owned(), line, element, attribute }
    }

    fn child<'n>(&self, node: Node<'n, 'd>, tag: &str) -> Option<Node<'n, 'd>> {
        node.children().find(|n| n.has_tag_name(tag))
    }

    fn required<'n>(&self, node: Node<'n, 'd>, what: String, attr: &'static str) -> Result<&'n str, RobotError> {
        node.attribute(attr).ok_or_else(|| RobotError::at(self.place(node, what, Some(attr)), "missing"))
    }

    fn numbers(&self, node: Node, what: &str, attr: &'static str) -> Result<Option<Vec<f64>>, RobotError> {
        let Some(text) = node.attribute(attr) else { return Ok(None) };
        let mut out = Vec::new();
        for word in text.split_whitespace() {
            match word.parse::<f64>() {
                Ok(v) if v.is_finite() => out.push(v),
                _ => {
                    return Err(RobotError::at(
                        self.place(node, what.to_string(), Some(attr)),
                        format!("\"{word}\" is not a finite number"),
                    ));
                }
            }
        }
        Ok(Some(out))
    }

    fn number(&self, node: Node, what: &str, attr: &'static str) -> Result<Option<f64>, RobotError> {
        match self.numbers(node, what, attr)? {
            None => Ok(None),
            Some(v) if v.len() == 1 => Ok(Some(v[0])),
            Some(v) => Err(RobotError::at(
                self.place(node, what.to_string(), Some(attr)),
                format!("expected one number, found {}", v.len()),
            )),
        }
    }

    fn vec3(&self, node: Node, what: &str, attr: &'static str) -> Result<Option<Vector3<f64>>, RobotError> {
        match self.numbers(node, what, attr)? {
            None => Ok(None),
            Some(v) if v.len() == 3 => Ok(Some(Vector3::new(v[0], v[1], v[2]))),
            Some(v) => Err(RobotError::at(
                self.place(node, what.to_string(), Some(attr)),
                format!("expected three numbers, found {}", v.len()),
            )),
        }
    }

    /// `<origin xyz rpy>`: rpy is roll, pitch, yaw about the fixed x, y, z axes (R = Rz Ry Rx).
    fn origin(&self, node: Node, what: &str) -> Result<Isometry3<f64>, RobotError> {
        let xyz = self.vec3(node, what, "xyz")?.unwrap_or_else(Vector3::zeros);
        let rpy = self.vec3(node, what, "rpy")?.unwrap_or_else(Vector3::zeros);
        Ok(Isometry3::from_parts(Translation3::from(xyz), UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z)))
    }

    fn positive(&self, node: Node, what: &str, attr: &'static str) -> Result<f64, RobotError> {
        let v = self
            .number(node, what, attr)?
            .ok_or_else(|| RobotError::at(self.place(node, what.to_string(), Some(attr)), "missing"))?;
        if v <= 0.0 {
            return Err(RobotError::at(
                self.place(node, what.to_string(), Some(attr)),
                format!("{v}: must be above 0"),
            ));
        }
        Ok(v)
    }

    fn collision(&self, node: Node, link: &str, open_ok: bool) -> Result<Collision, RobotError> {
        let what = format!("{link} <collision>");
        let X_LG = match self.child(node, "origin") {
            Some(o) => self.origin(o, &format!("{what} <origin>"))?,
            None => Isometry3::identity(),
        };
        let geometry_el = self
            .child(node, "geometry")
            .ok_or_else(|| RobotError::at(self.place(node, what.clone(), None), "no <geometry>"))?;
        let mut shapes = geometry_el.children().filter(Node::is_element);
        let (Some(shape), None) = (shapes.next(), shapes.next()) else {
            return Err(RobotError::at(self.place(geometry_el, what, None), "<geometry> must hold exactly one shape"));
        };
        let what = format!("{what} <{}>", shape.tag_name().name());
        let geometry = match shape.tag_name().name() {
            "box" => {
                let size = self
                    .vec3(shape, &what, "size")?
                    .ok_or_else(|| RobotError::at(self.place(shape, what.clone(), Some("size")), "missing"))?;
                if size.iter().any(|&s| s <= 0.0) {
                    return Err(RobotError::at(self.place(shape, what, Some("size")), "every edge must be above 0"));
                }
                Geometry::Box { size_m: size }
            }
            "cylinder" => Geometry::Cylinder {
                radius_m: self.positive(shape, &what, "radius")?,
                length_m: self.positive(shape, &what, "length")?,
            },
            "sphere" => Geometry::Sphere { radius_m: self.positive(shape, &what, "radius")? },
            "mesh" => self.mesh(shape, &what, open_ok)?,
            other => {
                return Err(RobotError::at(
                    self.place(shape, what.clone(), None),
                    format!(
                        "<{other}> is not a URDF collision geometry this loader takes (box, cylinder, sphere, mesh)"
                    ),
                ));
            }
        };
        Ok(Collision { X_LG, geometry })
    }

    fn mesh(&self, node: Node, what: &str, open_ok: bool) -> Result<Geometry, RobotError> {
        let place = |attr| self.place(node, what.to_string(), attr);
        let filename = node.attribute("filename").ok_or_else(|| RobotError::at(place(Some("filename")), "missing"))?;
        let file = self.resolve(filename).map_err(|m| RobotError::at(place(Some("filename")), m))?;
        let ext = file.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("stl" | "obj")) {
            return Err(RobotError::at(
                place(Some("filename")),
                format!("{filename}: only STL and OBJ collision meshes are read (convert this one)"),
            ));
        }
        let scale = self.vec3(node, what, "scale")?.unwrap_or_else(|| Vector3::repeat(1.0));
        if scale.iter().any(|&s| s <= 0.0) {
            return Err(RobotError::at(place(Some("scale")), "every factor must be above 0"));
        }
        // Links are checked through their meshes' convex hulls (body.rs), so a mesh need only be
        // closed; a positive scale keeps it so.
        let loaded = if open_ok {
            Mesh::load_unchecked(&file, MeshUnits::Metre)
        } else {
            Mesh::load_closed(&file, MeshUnits::Metre)
        };
        let mut mesh = loaded.map_err(|e| RobotError::Mesh { place: place(Some("filename")), source: Box::new(e) })?;
        for v in &mut mesh.vertices {
            v.coords.component_mul_assign(&scale);
        }
        Ok(Geometry::Mesh { file, mesh })
    }

    fn resolve(&self, filename: &str) -> Result<PathBuf, String> {
        if let Some(rest) = filename.strip_prefix("package://") {
            let (package, inner) =
                rest.split_once('/').ok_or_else(|| format!("{filename}: no path after the package name"))?;
            let dir = self.packages.0.get(package).ok_or_else(|| {
                let mut known: Vec<&str> = self.packages.0.keys().map(String::as_str).collect();
                known.sort_unstable();
                format!(
                    "{filename}: package \"{package}\" is not in the package map (known: {})",
                    if known.is_empty() { "none".to_string() } else { known.join(", ") }
                )
            })?;
            Ok(dir.join(inner))
        } else if let Some(abs) = filename.strip_prefix("file://") {
            Ok(PathBuf::from(abs))
        } else if filename.contains("://") {
            Err(format!("{filename}: only package://, file:// and relative paths are resolved"))
        } else {
            Ok(self.path.parent().unwrap_or(Path::new(".")).join(filename))
        }
    }
}
