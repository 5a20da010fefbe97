//! `reachline tf`: one lookup in a frame tree file, printed every way people read rotations.

use std::io::Write;

use anyhow::{Result, bail};
use reachline_frames::rotation;
use reachline_frames::tree::{AngleUnit, LengthUnit, Lookup};
use reachline_frames::{FrameTree, LookupError, Stamp};

use crate::csv_rows::num;

/// Looks up `X_target_source` and prints it with the chain of edges used.
///
/// Without `at`, only static chains resolve: a chain through a dynamic edge
/// asks for a time instead of silently picking one.
pub fn run(tree: &FrameTree, target: &str, source: &str, at: Option<f64>, mut out: impl Write) -> Result<()> {
    let t = match at {
        Some(s) => match Stamp::from_secs_f64(s) {
            Some(t) => t,
            None => bail!("--at {s}: not a representable time in seconds"),
        },
        None => Stamp(0),
    };
    let lookup = match tree.lookup(target, source, t) {
        Ok(l) => l,
        Err(e @ (LookupError::OutsideBuffer { .. } | LookupError::NoSamples { .. })) if at.is_none() => {
            bail!("the chain from '{source}' to '{target}' uses a dynamic edge; give --at T (seconds): {e}")
        }
        Err(e) => return Err(e.into()),
    };
    if at.is_none()
        && let Some(step) = lookup.chain.iter().find(|s| s.at.is_some())
    {
        bail!(
            "the chain from '{source}' to '{target}' uses the dynamic edge '{}' -> '{}'; give --at T (seconds)",
            step.parent,
            step.child
        );
    }
    print(&lookup, target, source, at, &mut out)
}

fn print(l: &Lookup, target: &str, source: &str, at: Option<f64>, out: &mut impl Write) -> Result<()> {
    let q = l.pose.rotation;
    let t = l.pose.translation.vector;
    let when = at.map_or("(static chain)".to_owned(), |s| format!("at t = {s} s"));
    writeln!(
        out,
        "X_{target}_{source} {when}: maps {source} coordinates into {target} (p_{target} = R p_{source} + t)"
    )?;
    writeln!(out, "translation (m):          [{}, {}, {}]", num(t.x), num(t.y), num(t.z))?;
    let [qx, qy, qz, qw] = rotation::to_quaternion_xyzw(&q);
    writeln!(out, "quaternion (x, y, z, w):  [{}, {}, {}, {}]", num(qx), num(qy), num(qz), num(qw))?;
    let m = rotation::to_matrix(&q);
    writeln!(out, "rotation matrix:")?;
    for r in 0..3 {
        writeln!(out, "  [{}, {}, {}]", num(m[(r, 0)]), num(m[(r, 1)]), num(m[(r, 2)]))?;
    }
    let [roll, pitch, yaw] = rotation::to_rpy(&q);
    writeln!(out, "roll, pitch, yaw (rad):   [{}, {}, {}]", num(roll), num(pitch), num(yaw))?;
    writeln!(
        out,
        "roll, pitch, yaw (deg):   [{}, {}, {}]  (R = Rz(yaw) Ry(pitch) Rx(roll))",
        num(roll.to_degrees()),
        num(pitch.to_degrees()),
        num(yaw.to_degrees())
    )?;
    writeln!(
        out,
        "chain ({} edge{}), from {source} to {target}:",
        l.chain.len(),
        if l.chain.len() == 1 { "" } else { "s" }
    )?;
    for s in &l.chain {
        let dir = if s.upward { "used as stored" } else { "inverted" };
        let kind = match (s.at, s.held) {
            (None, _) => "static".to_owned(),
            (Some(t), false) => format!("dynamic, interpolated at {t}"),
            (Some(t), true) => format!("dynamic, {t} is outside its samples: nearest sample held (within tolerance)"),
        };
        let length = match s.provenance.length {
            LengthUnit::Metre => "m",
            LengthUnit::Millimetre => "mm",
        };
        let angle = match s.provenance.angle {
            AngleUnit::Radian => "rad",
            AngleUnit::Degree => "deg",
            AngleUnit::Unitless => "quaternion/matrix",
        };
        writeln!(
            out,
            "  X_{}_{} ({dir}): {kind}; source: {}; given in {length}, {angle}",
            s.parent, s.child, s.provenance.source
        )?;
    }
    Ok(())
}
