//! Malformed URDFs are refused with the file, the line, the element and the attribute.

use std::path::{Path, PathBuf};

use reachline_arm::{Packages, RobotError, urdf};

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("malformed").join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn refuse(text: &str) -> String {
    let e = urdf::parse(text, Path::new("robot.urdf"), &Packages::new()).expect_err("must be refused");
    e.to_string()
}

fn two_links(joint: &str) -> String {
    format!(r#"<robot name="r"><link name="a"/><link name="b"/>{joint}</robot>"#)
}

#[test]
fn a_joint_naming_a_missing_link_is_refused_with_the_attribute() {
    let m = refuse(&two_links(
        r#"<joint name="j" type="revolute">
             <parent link="a"/>
             <child link="c"/>
             <limit lower="-1" upper="1"/>
           </joint>"#,
    ));
    assert_eq!(m, "robot.urdf:3: joint \"j\" <child> attribute `link`: no link named \"c\"", "{m}");
}

#[test]
fn a_cycle_is_refused() {
    let m = refuse(
        r#"<robot name="r"><link name="base"/><link name="a"/><link name="b"/>
           <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
           <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>
           </robot>"#,
    );
    assert!(m.contains("robot.urdf:2: joint \"ab\"") && m.contains("cycle"), "{m}");
    let m = refuse(&two_links(
        r#"<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
           <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>"#,
    ));
    assert!(m.contains("robot \"r\"") && m.contains("cycle"), "{m}");
}

#[test]
fn a_link_with_two_parents_and_two_roots_are_refused() {
    let m = refuse(
        r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
           <joint name="ac" type="fixed"><parent link="a"/><child link="c"/></joint>
           <joint name="bc" type="fixed"><parent link="b"/><child link="c"/></joint></robot>"#,
    );
    assert!(
        m.contains("joint \"bc\" <child> attribute `link`") && m.contains("already the child of joint \"ac\""),
        "{m}"
    );
    let m = refuse(r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#);
    assert!(m.contains("more than one root link") && m.contains("a, b"), "{m}");
}

#[test]
fn a_limit_with_lower_above_upper_is_refused() {
    let m = refuse(&two_links(
        r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
             <limit lower="1.5" upper="-1.5" effort="1" velocity="1"/></joint>"#,
    ));
    assert_eq!(m, "robot.urdf:2: joint \"j\" <limit> attribute `lower`: lower 1.5 is above upper -1.5", "{m}");
}

#[test]
fn unsupported_joints_geometry_and_numbers_are_refused_by_name() {
    let m = refuse(&two_links(r#"<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>"#));
    assert!(m.contains("joint \"j\" attribute `type`: \"floating\" joints are not supported"), "{m}");
    let m = refuse(
        r#"<robot name="r"><link name="a"><collision><geometry><capsule radius="1" length="2"/></geometry></collision></link></robot>"#,
    );
    assert!(m.contains("link \"a\" <collision> <capsule>") && m.contains("not a URDF collision geometry"), "{m}");
    let m = refuse(&two_links(
        r#"<joint name="j" type="revolute"><origin xyz="0 nan 0"/><parent link="a"/><child link="b"/><limit lower="0" upper="1"/></joint>"#,
    ));
    assert!(m.contains("joint \"j\" <origin> attribute `xyz`: \"nan\" is not a finite number"), "{m}");
    let m = refuse(&two_links(r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>"#));
    assert!(m.contains("a revolute joint needs <limit>"), "{m}");
    let m = refuse(&two_links(
        r#"<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/></joint>"#,
    ));
    assert!(m.contains("<axis> attribute `xyz`: the axis has zero length"), "{m}");
}

fn with_mesh(d: &Path, filename: &str) -> Result<reachline_arm::Robot, RobotError> {
    let text = format!(
        r#"<robot name="r">
             <link name="a"><collision><geometry><mesh filename="{filename}"/></geometry></collision></link>
           </robot>"#
    );
    let path = d.join("robot.urdf");
    std::fs::write(&path, text).unwrap();
    urdf::load(&path, &Packages::new().with("pkg", d))
}

#[test]
fn a_missing_or_open_mesh_is_refused() {
    let d = dir("meshes");
    let m = with_mesh(&d, "package://pkg/meshes/gone.stl").unwrap_err().to_string();
    assert!(
        m.contains("robot.urdf:2: link \"a\" <collision> <mesh> attribute `filename`") && m.contains("gone.stl"),
        "{m}"
    );
    let m = with_mesh(&d, "package://other/x.stl").unwrap_err().to_string();
    assert!(m.contains("package \"other\" is not in the package map (known: pkg)"), "{m}");
    // A cube with its top missing.
    let open = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
                f 1 4 3 2\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    std::fs::write(d.join("open.obj"), open).unwrap();
    let m = with_mesh(&d, "open.obj").unwrap_err().to_string();
    assert!(m.contains("attribute `filename`") && m.contains("open.obj") && m.contains("the mesh is open"), "{m}");
    let m = with_mesh(&d, "package://pkg/visual.dae").unwrap_err().to_string();
    assert!(m.contains("only STL and OBJ collision meshes are read"), "{m}");
}

#[test]
fn xml_that_is_not_well_formed_is_refused_with_its_position() {
    let m = refuse("<robot name=\"r\"><link name=\"a\"></robot>");
    assert!(m.starts_with("robot.urdf: not well-formed XML:") && m.contains("1:"), "{m}");
}
