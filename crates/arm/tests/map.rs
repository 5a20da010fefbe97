//! The capability map on the shipped Panda: a coarse map (10 cm voxels, 16 directions) never
//! rules out a point the arm reaches, rules out what is far away, survives a save and load bit
//! for bit, and its loader refuses every kind of wrong or damaged file by name.

#![allow(non_snake_case)] // monogram names (p_B, a_T) are the convention

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;

use nalgebra::{Point3, Vector3};
use reachline_arm::ik::{self, Goal, IkOptions};
use reachline_arm::map::{self, CapabilityMap, Corruption, MapAnswer, MapError, MapField, MapSpec};
use reachline_arm::{Chain, Packages, urdf};

fn robots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/example-robot-data")
}

fn panda_urdf() -> PathBuf {
    robots().join("robots/panda_description/urdf/panda.urdf")
}

fn chain(urdf_path: &Path, base: &str, tool: &str) -> Chain {
    let robot = urdf::load(urdf_path, &Packages::new().with("example-robot-data", robots())).unwrap();
    Chain::new(robot, base, tool, &[]).unwrap()
}

fn panda() -> Chain {
    chain(&panda_urdf(), "panda_link0", "panda_hand_tcp")
}

fn panda_hash() -> u64 {
    map::fnv1a(&std::fs::read(panda_urdf()).unwrap())
}

fn coarse_spec() -> MapSpec {
    MapSpec { voxel_m: 0.10, directions: 16, cone_rad: map::cap_radius(16), ..MapSpec::default() }
}

/// The coarse map, built once for every test.
fn coarse() -> &'static CapabilityMap {
    static MAP: OnceLock<CapabilityMap> = OnceLock::new();
    MAP.get_or_init(|| {
        let t = Instant::now();
        let m = CapabilityMap::build(&panda(), &coarse_spec(), &mut |_, _| {});
        eprintln!(
            "coarse map: {:?} voxels, {} reachable, built in {:.1} s",
            m.grid().dims,
            m.reachable_voxels(),
            t.elapsed().as_secs_f64()
        );
        m
    })
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("map").join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_tool_points_of_random_configurations_are_never_ruled_out() {
    let (chain, m) = (panda(), coarse());
    let n = 200;
    let mut ruled_out = Vec::new();
    for i in 0..n {
        let q = ik::random_configuration(&chain, 77_000 + i);
        let p_B = Point3::from(chain.tool_pose(&q).translation.vector);
        if m.lookup(&p_B) == MapAnswer::Unreachable {
            ruled_out.push((i, p_B));
        }
    }
    eprintln!("{} of {n} reachable tool points ruled out: {ruled_out:?}", ruled_out.len());
    assert!(ruled_out.is_empty(), "{} of {n} reachable points ruled out: {ruled_out:?}", ruled_out.len());
}

/// Points at full stretch: along rays from the shoulder, the last of 1 cm steps outward that
/// the solver (position only, from the previous step's solution) still reaches.
fn points_at_full_stretch(chain: &Chain, rays: usize) -> Vec<Point3<f64>> {
    let p_shoulder = Vector3::new(0.0, 0.0, 0.333);
    let anywhere = |position| Goal::Approach { position, axis: Vector3::z_axis(), cone_rad: std::f64::consts::PI };
    map::fibonacci_directions(rays)
        .iter()
        .filter_map(|u| {
            let mut last: Option<ik::Solution> = None;
            for step in 30..120 {
                let p = Point3::from(p_shoulder + u.into_inner() * (step as f64 * 0.01));
                let seeds: Vec<_> = last.iter().map(|s| s.q).collect();
                match ik::solve(chain, &Vector3::z_axis(), &anywhere(p), &seeds, &IkOptions::default()) {
                    Ok(s) => last = Some(s),
                    Err(_) if last.is_some() => break,
                    Err(_) => {}
                }
            }
            last.map(|s| Point3::from(chain.tool_pose(&s.q).translation.vector))
        })
        .collect()
}

#[test]
fn points_at_full_stretch_are_never_ruled_out() {
    let (chain, m) = (panda(), coarse());
    let points = points_at_full_stretch(&chain, 100);
    let ruled_out: Vec<_> = points.iter().filter(|p| m.lookup(p) == MapAnswer::Unreachable).collect();
    eprintln!("{} of {} points at full stretch ruled out: {ruled_out:?}", ruled_out.len(), points.len());
    assert!(
        points.len() >= 90 && ruled_out.is_empty(),
        "{} of {} ruled out: {ruled_out:?}",
        ruled_out.len(),
        points.len()
    );
}

#[test]
fn a_point_two_metres_away_is_ruled_out_and_one_in_front_is_not() {
    let m = coarse();
    assert_eq!(m.lookup(&Point3::new(2.0, 0.0, 0.3)), MapAnswer::Unreachable);
    assert_eq!(m.lookup(&Point3::new(0.0, -2.0, 0.0)), MapAnswer::Unreachable);
    assert_eq!(m.lookup(&Point3::new(f64::NAN, 0.0, 0.0)), MapAnswer::Unreachable);
    // Inside the reach ball (about 1.25 m) but beyond the arm's 0.855 m from its shoulder.
    assert_eq!(m.lookup(&Point3::new(1.15, 0.0, 0.333)), MapAnswer::Unreachable);
    let MapAnswer::Try { seed, fraction } = m.lookup(&Point3::new(0.5, 0.1, 0.3)) else { panic!("ruled out") };
    assert!(fraction > 0.0 && panda().within_limits(&seed, 0.0));
}

#[test]
fn a_seed_from_the_map_solves_a_top_down_target_near_it() {
    let (chain, m) = (panda(), coarse());
    let p_B = Point3::new(0.45, -0.15, 0.25);
    let MapAnswer::Try { seed, .. } = m.lookup(&p_B) else { panic!("ruled out") };
    let goal = Goal::Approach { position: p_B, axis: -Vector3::z_axis(), cone_rad: 15f64.to_radians() };
    let s =
        ik::solve(&chain, &Vector3::z_axis(), &goal, &[seed], &IkOptions { random_seeds: 0, ..IkOptions::default() });
    assert!(s.is_ok(), "{s:?}");
}

#[test]
fn fractions_lie_in_0_1_and_are_high_in_front_of_the_shoulder() {
    let m = coarse();
    for v in 0..m.grid().len() {
        let f = m.fraction(v);
        assert!((0.0..=1.0).contains(&f), "voxel {v}: {f}");
        assert_eq!(f > 0.0, m.seed(v).is_some(), "voxel {v}: a mask and a seed go together");
    }
    // Half a reach in front of the shoulder (z = 0.333), where the Panda is most dexterous.
    let f = m.fraction_at(&Point3::new(0.4, 0.0, 0.4));
    assert!(f >= 0.75, "fraction {f}");
    let slice = m.slice_z(0.35).unwrap();
    assert_eq!(slice.fraction.len(), slice.x_m.len() * slice.y_m.len());
    let (i, j) = (slice.x_m.len() / 3, slice.y_m.len() / 2);
    let at = Point3::new(slice.x_m[i], slice.y_m[j], slice.z_m);
    assert_eq!(slice.fraction[j * slice.x_m.len() + i], m.fraction_at(&at));
    assert!(m.slice_z(5.0).is_none());
}

#[test]
fn a_saved_map_loads_bit_for_bit() {
    let (chain, m) = (panda(), coarse());
    let path = dir("round_trip").join("panda.reachmap");
    m.save(&path, panda_hash()).unwrap();
    let back = CapabilityMap::load(&path, &chain, &coarse_spec(), panda_hash()).unwrap();
    assert_eq!(&back, m);
    assert_eq!(back.to_bytes(panda_hash()), std::fs::read(&path).unwrap());
    for p in [Point3::new(0.5, 0.1, 0.3), Point3::new(-0.3, 0.4, 0.8), Point3::new(1.15, 0.0, 0.333)] {
        assert_eq!(back.lookup(&p), m.lookup(&p));
    }
    eprintln!("coarse map file: {} bytes", std::fs::metadata(&path).unwrap().len());
}

/// Loads `bytes` as the coarse map's file for the Panda and the coarse spec.
fn load(bytes: &[u8], chain: &Chain, spec: &MapSpec, hash: u64) -> Result<CapabilityMap, MapError> {
    CapabilityMap::from_bytes(bytes, Path::new("map.bin"), chain, spec, hash)
}

fn refusal(bytes: &[u8], chain: &Chain, spec: &MapSpec, hash: u64) -> (MapError, String) {
    let e = load(bytes, chain, spec, hash).expect_err("must be refused");
    let s = e.to_string();
    assert!(s.starts_with("map.bin: "), "{s}");
    (e, s)
}

#[test]
fn a_map_for_another_arm_tool_urdf_or_sampling_is_refused_saying_what_differs() {
    let (panda, bytes, hash) = (panda(), coarse().to_bytes(panda_hash()), panda_hash());
    let spec = coarse_spec();
    let field = |e: MapError| match e {
        MapError::Mismatch { field, .. } => field,
        other => panic!("not a mismatch: {other}"),
    };

    let ur5 = chain(&robots().join("robots/ur_description/urdf/ur5_robot.urdf"), "base_link", "tool0");
    let (e, s) = refusal(&bytes, &ur5, &spec, hash);
    assert_eq!(field(e), MapField::BaseLink);
    assert_eq!(
        s,
        "map.bin: built for base link \"panda_link0\", the workspace's arm has \"base_link\": rebuild the map"
    );

    let flange = chain(&panda_urdf(), "panda_link0", "panda_link8");
    let (e, s) = refusal(&bytes, &flange, &spec, hash);
    assert_eq!(field(e), MapField::ToolLink);
    assert_eq!(
        s,
        "map.bin: built for tool link \"panda_hand_tcp\", the workspace's arm has \"panda_link8\": rebuild the map"
    );

    // A joint renamed in the file (same length, so the rest still parses).
    let at = bytes.windows(12).position(|w| w == b"panda_joint4").unwrap();
    let mut renamed = bytes.clone();
    renamed[at + 11] = b'X';
    let (e, s) = refusal(&renamed, &panda, &spec, hash);
    assert_eq!(field(e), MapField::Joints);
    assert!(s.contains("\"panda_jointX\"") && s.contains("\"panda_joint4\""), "{s}");

    // One fewer joint: the arm with its last link as the tool.
    let six = chain(&panda_urdf(), "panda_link0", "panda_link6");
    let (e, _) = refusal(&bytes, &six, &spec, hash);
    assert_eq!(field(e), MapField::ToolLink);
    let mut dof = bytes.clone();
    let dof_at = 8 + 4 + 8 + 4 + "panda_link0".len() + 4 + "panda_hand_tcp".len();
    dof[dof_at] = 6;
    let (e, s) = refusal(&dof, &panda, &spec, hash);
    assert_eq!(field(e), MapField::Dof);
    assert!(s.contains("built for moving joints: 6, the workspace's arm has 7"), "{s}");

    let (e, s) = refusal(&bytes, &panda, &spec, hash ^ 1);
    assert_eq!(field(e), MapField::Urdf);
    assert!(s.contains(&format!("{hash:#018x}")), "{s}");

    let (e, s) = refusal(&bytes, &panda, &MapSpec { voxel_m: 0.05, ..spec }, hash);
    assert_eq!(field(e), MapField::VoxelSize);
    assert!(s.contains("built for voxel size 0.1 m, the workspace asks for 0.05 m"), "{s}");

    let (e, _) = refusal(&bytes, &panda, &MapSpec { directions: 32, ..spec }, hash);
    assert_eq!(field(e), MapField::Directions);
    let (e, _) = refusal(&bytes, &panda, &MapSpec { cone_rad: 0.0, ..spec }, hash);
    assert_eq!(field(e), MapField::Cone);
    let (e, s) = refusal(&bytes, &panda, &MapSpec { a_T: -Vector3::z_axis(), ..spec }, hash);
    assert_eq!(field(e), MapField::ToolAxis);
    assert!(s.contains("built for tool axis [0, 0, 1], the workspace asks for [-0, -0, -1]"), "{s}");
    let (e, s) = refusal(&bytes, &panda, &MapSpec { seed_axis: Vector3::x_axis(), ..spec }, hash);
    assert_eq!(field(e), MapField::SeedAxis);
    assert!(s.contains("built for seeds along [-0, -0, -1], the workspace asks for [1, 0, 0]"), "{s}");

    // The solver's options are not part of what a map means.
    let ik = IkOptions { random_seeds: 7, ..IkOptions::default() };
    assert!(load(&bytes, &panda, &MapSpec { ik, ..spec }, hash).is_ok());
}

#[test]
fn a_damaged_file_is_refused_by_name_and_never_panics() {
    let (panda, spec, hash) = (panda(), coarse_spec(), panda_hash());
    let m = coarse();
    let bytes = m.to_bytes(hash);
    let header = bytes.len() - 8 * m.grid().len() - 4 * m.dof() * m.reachable_voxels();

    // Every cut inside the header, and some in the masks and seeds.
    for cut in (0..header).chain((header..bytes.len()).step_by(997)) {
        let (e, s) = refusal(&bytes[..cut], &panda, &spec, hash);
        let right = match e {
            MapError::NotAMap { .. } => cut < 8,
            MapError::Truncated { .. } => (8..header).contains(&cut),
            MapError::Corrupt { problem: Corruption::Length { .. }, .. } => cut >= header,
            _ => false,
        };
        assert!(right, "cut at {cut} of {}: {s}", bytes.len());
    }
    let (_, s) = refusal(&bytes[..30], &panda, &spec, hash);
    assert_eq!(s, "map.bin: truncated: the file ends inside the base link name");

    let mut garbled = bytes.clone();
    garbled[0] = b'X';
    let (e, s) = refusal(&garbled, &panda, &spec, hash);
    assert!(matches!(e, MapError::NotAMap { .. }), "{s}");

    let mut version = bytes.clone();
    version[8] = 2;
    let (e, s) = refusal(&version, &panda, &spec, hash);
    assert!(matches!(e, MapError::Version { found: 2, supported: 1, .. }), "{s}");

    // A trailing byte: the grid no longer matches the length.
    let mut long = bytes.clone();
    long.push(0);
    let (e, s) = refusal(&long, &panda, &spec, hash);
    assert!(matches!(e, MapError::Corrupt { problem: Corruption::Length { .. }, .. }), "{s}");

    // The dims: one voxel more along x.
    let dims_at = header - 12;
    let mut dims = bytes.clone();
    dims[dims_at] += 1;
    let (e, s) = refusal(&dims, &panda, &spec, hash);
    assert!(matches!(e, MapError::Corrupt { problem: Corruption::Length { .. }, .. }), "{s}");
    let mut huge = bytes.clone();
    huge[dims_at..dims_at + 12].fill(0xff);
    let (e, s) = refusal(&huge, &panda, &spec, hash);
    assert!(matches!(e, MapError::Corrupt { problem: Corruption::OutOfRange { .. }, .. }), "{s}");

    // The reach ball's radius, then the grid corner, not finite.
    let mut nan = bytes.clone();
    nan[dims_at - 32..dims_at - 24].copy_from_slice(&f64::NAN.to_le_bytes());
    let (e, s) = refusal(&nan, &panda, &spec, hash);
    assert_eq!(s, "map.bin: reach_m is not finite");
    assert!(matches!(e, MapError::Corrupt { problem: Corruption::NonFinite("reach_m"), .. }));
    let mut nan = bytes.clone();
    nan[dims_at - 8..dims_at].copy_from_slice(&f64::INFINITY.to_le_bytes());
    let (_, s) = refusal(&nan, &panda, &spec, hash);
    assert_eq!(s, "map.bin: p_BG is not finite");

    // A mask with a bit for a 17th direction.
    let first = (0..m.grid().len()).find(|&v| m.mask(v) != 0).unwrap();
    let mut bits = bytes.clone();
    bits[header + 8 * first + 2] |= 1;
    let (e, s) = refusal(&bits, &panda, &spec, hash);
    assert!(matches!(e, MapError::Corrupt { problem: Corruption::MaskBits { directions: 16, .. }, .. }), "{s}");

    // A mask moved onto the corner voxel, outside the reach ball (the seed count unchanged).
    let mut outside = bytes.clone();
    let first_mask = header + 8 * first..header + 8 * first + 8;
    outside.copy_within(first_mask.clone(), header);
    outside[first_mask].fill(0);
    let (e, s) = refusal(&outside, &panda, &spec, hash);
    assert!(matches!(e, MapError::Corrupt { problem: Corruption::OutsideBall { voxel: 0 }, .. }), "{s}");

    // Seeds: NaN, then beyond a limit.
    let seeds = header + 8 * m.grid().len();
    for (value, shown) in [(f32::NAN, "NaN"), (3.5, "3.5")] {
        let mut bad = bytes.clone();
        bad[seeds + 4..seeds + 8].copy_from_slice(&value.to_le_bytes());
        let (e, s) = refusal(&bad, &panda, &spec, hash);
        assert!(matches!(e, MapError::Corrupt { problem: Corruption::SeedOutsideLimits { .. }, .. }), "{s}");
        assert!(s.contains(&format!("joint \"panda_joint2\" seed {shown} is outside its limits")), "{s}");
    }

    // Random damage anywhere: refused or (a seed nudged within its limits) accepted, never a panic.
    let mut state = 0x1234_5678_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for _ in 0..2000 {
        let mut bad = bytes.clone();
        for _ in 0..1 + next() % 4 {
            let at = (next() % bad.len() as u64) as usize;
            bad[at] = next() as u8;
        }
        let _ = load(&bad, &panda, &spec, hash);
    }

    let missing = dir("missing").join("none.reachmap");
    let e = CapabilityMap::load(&missing, &panda, &spec, hash).unwrap_err();
    assert!(matches!(e, MapError::Io { .. }) && e.to_string().starts_with(&missing.display().to_string()), "{e}");
}

#[test]
fn the_lattice_spreads_its_directions_over_the_whole_sphere() {
    let d = map::fibonacci_directions(32);
    assert_eq!(d.len(), 32);
    assert!(d[0].z > 0.9 && d[31].z < -0.9);
    // No direction further than twice the cap radius from its nearest neighbour in the lattice.
    for a in &d {
        let nearest = d.iter().filter(|b| *b != a).map(|b| a.angle(b)).fold(f64::INFINITY, f64::min);
        assert!(nearest < 2.0 * map::cap_radius(32), "{nearest}");
    }
    // Every axis lies within 1.5 cap radii of some direction.
    for i in 0..500 {
        let q = ik::random_configuration(&panda(), 5_000 + i);
        let a = panda().tool_pose(&q).rotation * Vector3::z();
        let nearest = d.iter().map(|b| a.angle(b)).fold(f64::INFINITY, f64::min);
        assert!(nearest < 1.5 * map::cap_radius(32), "{nearest}");
    }
}

/// The full map the workspace ships for: 5 cm voxels, 32 directions. Slow (minutes); run it
/// with `cargo test --release -p reachline-arm --test map -- --ignored --nocapture`.
#[test]
#[ignore]
fn panda_5cm_32_directions() {
    let chain = panda();
    let spec = MapSpec::default();
    let t = Instant::now();
    let mut last = Instant::now();
    let m = CapabilityMap::build(&chain, &spec, &mut |done, total| {
        if last.elapsed().as_secs() >= 10 {
            eprintln!("{done}/{total} after {:.0} s", t.elapsed().as_secs_f64());
            last = Instant::now();
        }
    });
    let seconds = t.elapsed().as_secs_f64();
    let path = dir("full").join("panda.reachmap");
    m.save(&path, panda_hash()).unwrap();
    let size = std::fs::metadata(&path).unwrap().len();
    let inside = (0..m.grid().len()).filter(|&v| m.grid().in_ball(&m.grid().centre(m.grid().cell(v)))).count();
    let solved: u32 = (0..m.grid().len()).map(|v| m.mask(v).count_ones()).sum();
    eprintln!(
        "panda 5 cm / 32: {:?} voxels, {inside} in the ball, {} reachable, {solved} (voxel, direction) pairs solved, \
         built in {seconds:.1} s, {size} bytes at {}",
        m.grid().dims,
        m.reachable_voxels(),
        path.display()
    );
    let n = 20_000;
    let ruled_out = (0..n)
        .filter(|&i| {
            let q = ik::random_configuration(&chain, 77_000 + i);
            m.lookup(&Point3::from(chain.tool_pose(&q).translation.vector)) == MapAnswer::Unreachable
        })
        .count();
    let stretched = points_at_full_stretch(&chain, 500);
    let stretched_out = stretched.iter().filter(|p| m.lookup(p) == MapAnswer::Unreachable).count();
    eprintln!(
        "ruled out: {ruled_out} of {n} random configurations' tool points, {stretched_out} of {} at full stretch",
        stretched.len()
    );
}
