//! `reachline reach`: target points against a workspace file.

use std::collections::BTreeMap;
use std::io::{Read, Write};

use anyhow::{Result, bail};
use nalgebra::{Point3, Vector3};
use reachline_frames::{Base, Frame, FrameTree, LookupError, Point, Stamp, Vector};
use reachline_workspace::{InvalidInput, Reason, ReasonCode, Verdict, Workspace};

use super::Summary;
use crate::csv_rows::{self, Column, num};

/// The output header.
pub const HEADER: &str = "x,y,z,reachable,reason,margin_m,clearance_m,obstacle";
/// The columns added after [`HEADER`] for a workspace with an `[arm]`: what the reason is
/// about (the joint and its limits, the two links, the link that touches), the manipulability
/// at the solution and its joint values, base first, space-separated.
pub const ARM_COLUMNS: &str = "detail,manipulability,joints";

/// Where the input points are expressed.
pub enum InputFrame<'a> {
    /// In the workspace's own frame (`arm_base`).
    Workspace,
    /// In `frame` of `tree`, converted at the row's `t_s` or else at `at`.
    Tree {
        /// The frame tree.
        tree: &'a FrameTree,
        /// The input frame's name.
        frame: &'a str,
        /// The lookup time when a row has no `t_s`.
        at: Option<Stamp>,
    },
}

/// What a run did.
pub struct Outcome {
    /// Rows written and skipped; `ok` counts reachable rows.
    pub summary: Summary,
    /// Every checked point in the workspace frame (when it could be placed) with its reason code.
    pub points: Vec<([f64; 3], Option<ReasonCode>)>,
}

/// Checks every row of `input` (header `x,y,z`, optional surface normal
/// `nx,ny,nz`, optional capture time `t_s` with a frame tree) and writes
/// [`HEADER`] rows to `out`: the input coordinates as given, the verdict,
/// the envelope margin, the clearance to the nearest obstacle and the name
/// of the obstacle or zone the verdict is about. A non-finite coordinate is
/// an `invalid_input` row, not a skipped one.
pub fn run(
    ws: &Workspace<Base>,
    frame: &InputFrame<'_>,
    input: impl Read,
    input_name: &str,
    mut out: impl Write,
    diag: &mut impl Write,
) -> Result<Outcome> {
    if let InputFrame::Tree { tree, frame, .. } = frame
        && !tree.contains(frame)
    {
        let known: Vec<_> = tree.frames().collect();
        bail!("--input-frame '{frame}' is not in the frame tree (it has: {})", known.join(", "));
    }
    let mut columns = vec![
        Column { name: "x", required: true, allow_non_finite: true },
        Column { name: "y", required: true, allow_non_finite: true },
        Column { name: "z", required: true, allow_non_finite: true },
        Column { name: "nx", required: false, allow_non_finite: true },
        Column { name: "ny", required: false, allow_non_finite: true },
        Column { name: "nz", required: false, allow_non_finite: true },
    ];
    if matches!(frame, InputFrame::Tree { .. }) {
        columns.push(Column { name: "t_s", required: false, allow_non_finite: false });
    }
    let rows = csv_rows::read(input, input_name, &columns, diag)?;
    // Without --at, a row with no t_s is converted at t = 0, which is only
    // right for a static chain: refuse to guess for a dynamic one (as `tf` does).
    if let InputFrame::Tree { tree, frame, at: None } = frame
        && rows.rows.iter().any(|r| r.values[6].is_none())
        && let Some(step) = dynamic_step(tree, frame)
    {
        bail!(
            "the chain from '{frame}' to '{}' uses the dynamic edge '{}' -> '{}'; give --at T (seconds) or a t_s column",
            Base::NAME,
            step.0,
            step.1
        );
    }
    let with_arm = ws.arm().is_some();
    if with_arm {
        writeln!(out, "{HEADER},{ARM_COLUMNS}")?;
    } else {
        writeln!(out, "{HEADER}")?;
    }
    let mut summary = Summary { skipped: rows.skipped, ..Summary::default() };
    let mut points = Vec::with_capacity(rows.rows.len());
    let mut by_code: BTreeMap<ReasonCode, usize> = BTreeMap::new();
    let mut by_label: BTreeMap<&'static str, usize> = BTreeMap::new();
    let mut invalid: Vec<(u64, String)> = Vec::new();
    for row in &rows.rows {
        let [x, y, z] = [0, 1, 2].map(|i| row.values[i].expect("required"));
        let normal = match [3, 4, 5].map(|i| row.values[i]) {
            [None, None, None] => Ok(None),
            [Some(a), Some(b), Some(c)] => Ok(Some(Vector3::new(a, b, c))),
            _ => Err(InvalidInput::BadNormal),
        };
        let placed = normal.and_then(|n| place(ws, frame, row.values.get(6).copied().flatten(), [x, y, z], n));
        let verdict: Verdict<'_, Base> = match &placed {
            Ok((p, n)) => ws.query_with_normal(p, n.as_ref()),
            Err(why) => Verdict::invalid(why.clone()),
        };
        let code = verdict.code();
        if let Ok((p, _)) = &placed
            && p.is_finite()
        {
            points.push((p.to_array(), code));
        }
        if let Some(reason) = &verdict.reason {
            *by_code.entry(reason.code()).or_default() += 1;
            *by_label.entry(reason.failure_label().as_str()).or_default() += 1;
            if let Reason::InvalidInput(why) = reason {
                invalid.push((row.line, why.to_string()));
            }
        }
        let opt = |v: Option<f64>| v.map(num).unwrap_or_default();
        write!(
            out,
            "{},{},{},{},{},{},{},{}",
            num(x),
            num(y),
            num(z),
            verdict.is_reachable(),
            code.map_or("", ReasonCode::as_str),
            opt(verdict.margin_m),
            opt(verdict.clearance_m()),
            verdict.obstacle().unwrap_or(""),
        )?;
        if with_arm {
            let (m, q) = match &verdict.arm {
                Some(a) => {
                    (num(a.manipulability), a.q.as_slice().iter().map(|v| num(*v)).collect::<Vec<_>>().join(" "))
                }
                None => (String::new(), String::new()),
            };
            write!(out, ",{},{m},{q}", arm_detail(verdict.reason.as_ref()))?;
        }
        writeln!(out)?;
        summary.written += 1;
        summary.ok += verdict.is_reachable() as usize;
    }
    out.flush()?;
    if !by_code.is_empty() {
        let reasons: Vec<_> = by_code.iter().map(|(c, n)| format!("{n} {c}")).collect();
        let labels: Vec<_> = by_label.iter().map(|(l, n)| format!("{n} {l}")).collect();
        writeln!(diag, "{input_name}: not reachable: {} (failure labels: {})", reasons.join(", "), labels.join(", "))?;
    }
    // Each invalid row by its line, up to a screenful.
    const SHOWN: usize = 20;
    for (line, why) in invalid.iter().take(SHOWN) {
        writeln!(diag, "{input_name}:{line}: invalid_input: {why}")?;
    }
    if invalid.len() > SHOWN {
        writeln!(diag, "{input_name}: ... and {} more invalid_input rows", invalid.len() - SHOWN)?;
    }
    if invalid.len() > 5 {
        writeln!(diag, "{input_name}: ... and {} other invalid_input messages", invalid.len() - 5)?;
    }
    Ok(Outcome { summary, points })
}

/// What an arm's reason is about, for the `detail` column (no commas).
fn arm_detail(reason: Option<&Reason<'_, Base>>) -> String {
    match reason {
        Some(Reason::JointLimit { joint, value, lower, upper }) => {
            format!("{joint} = {} outside [{} {}]", num(*value), num(*lower), num(*upper))
        }
        Some(Reason::SelfCollision { a, b }) => format!("{a} touches {b}"),
        Some(Reason::ArmCollision { link, with }) => format!("{link} touches {with}"),
        Some(Reason::NoIkSolution(miss)) => match miss.decided_by {
            reachline_workspace::DecidedBy::Solver => {
                format!("solver: closest {} m {} rad", num(miss.position_error_m), num(miss.angle_error_rad))
            }
            other => other.as_str().to_string(),
        },
        _ => String::new(),
    }
}

/// The point and normal in the workspace frame.
fn place(
    ws: &Workspace<Base>,
    frame: &InputFrame<'_>,
    t_s: Option<f64>,
    p: [f64; 3],
    n: Option<Vector3<f64>>,
) -> Result<(Point<Base>, Option<Vector<Base>>), InvalidInput> {
    match frame {
        InputFrame::Workspace => Ok((Point::new(p[0], p[1], p[2]), n.map(Vector::from_nalgebra))),
        InputFrame::Tree { tree, frame, at } => {
            let t = match t_s {
                Some(s) => Stamp::from_secs_f64(s).ok_or(InvalidInput::BadTime(s))?,
                None => at.unwrap_or(Stamp(0)),
            };
            ws.locate(tree, frame, t, Point3::from(p), n)
        }
    }
}

/// The first dynamic edge on the chain from `frame` to the workspace frame, if any.
fn dynamic_step(tree: &FrameTree, frame: &str) -> Option<(String, String)> {
    match tree.lookup(Base::NAME, frame, Stamp(0)) {
        Ok(l) => l.chain.iter().find(|s| s.at.is_some()).map(|s| (s.parent.clone(), s.child.clone())),
        Err(LookupError::OutsideBuffer { parent, child, .. } | LookupError::NoSamples { parent, child }) => {
            Some((parent, child))
        }
        Err(_) => None, // unknown or disconnected: every row reports it as invalid_input
    }
}
