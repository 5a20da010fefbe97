//! The same table cell as a hand-made shell (config/workspaces/table_top_arm.toml) and as the
//! Panda's URDF (config/workspaces/table_top_panda.toml), on the same 10,000 points: how often
//! they disagree, each way, and a picture of where. `REACHLINE_BLESS=1` also writes the picture
//! to docs/images/arm_vs_shell.png.

mod support;

use reachline_frames::{Base, Point};
use reachline_workspace::{ReasonCode, file, plot};
use support::{repo, scratch};

const POINTS: usize = 10_000;

#[test]
fn the_shell_and_the_arm_disagree_both_ways_and_the_plot_shows_where() {
    let shell = file::load_base(&repo().join("config/workspaces/table_top_arm.toml")).unwrap();
    let arm = file::load_base(&repo().join("config/workspaces/table_top_panda.toml")).unwrap_or_else(|e| panic!("{e}"));
    // Deterministic points over the cell: the table's near half, from the table top to 1 m up.
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut both, mut neither) = (0usize, 0usize);
    let mut shell_only: Vec<([f64; 3], Option<ReasonCode>)> = Vec::new();
    let mut arm_only: Vec<([f64; 3], Option<ReasonCode>)> = Vec::new();
    let mut why: std::collections::BTreeMap<&str, usize> = Default::default();
    for _ in 0..POINTS {
        let p = [-0.3 + 1.3 * next(), -0.7 + 1.4 * next(), 1.0 * next()];
        let point = Point::<Base>::new(p[0], p[1], p[2]);
        let (s, a) = (shell.query(&point), arm.query(&point));
        match (s.is_reachable(), a.is_reachable()) {
            (true, true) => both += 1,
            (false, false) => neither += 1,
            (true, false) => {
                *why.entry(a.code().unwrap().as_str()).or_default() += 1;
                shell_only.push((p, a.code()));
            }
            (false, true) => arm_only.push((p, None)),
        }
    }
    let disagree = shell_only.len() + arm_only.len();
    eprintln!(
        "{POINTS} points: both reachable {both}, neither {neither}; they disagree on {disagree} ({:.1} %): \
         {} the shell accepts and the arm refuses ({why:?}), {} the arm reaches and the shell refuses",
        100.0 * disagree as f64 / POINTS as f64,
        shell_only.len(),
        arm_only.len()
    );
    // The point: a target inside the shells can be out of reach for the arm, and one
    // outside them reachable.
    assert!(!shell_only.is_empty() && !arm_only.is_empty(), "the models agree everywhere?");
    assert!(both > 0 && neither > 0);

    // Up to 150 of each kind, drawn on the arm's cell: refused by the arm in the arm's reason's
    // colour, reached by the arm (and refused by the shell) in green.
    let mut points: Vec<_> = shell_only.iter().take(150).cloned().collect();
    points.extend(arm_only.iter().take(150).cloned());
    let options = plot::PlotOptions {
        title: format!(
            "Panda vs shell: {disagree} of {POINTS} points disagree; circles: shell yes, arm no (arm's reason) / arm only (green)"
        ),
        slice_z_m: Some(0.1),
        slice_y_m: Some(0.0),
        points,
        ..Default::default()
    };
    let png = plot::render(&arm, &options).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    std::fs::write(scratch("arm_vs_shell").join("arm_vs_shell.png"), &png).unwrap();
    if std::env::var_os("REACHLINE_BLESS").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(repo().join("docs/images")).unwrap();
        std::fs::write(repo().join("docs/images/arm_vs_shell.png"), &png).unwrap();
    }
}
