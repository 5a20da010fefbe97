//! A controller can tell "no target" from "pipeline dead": publish announces on `alive`, ten
//! times a second, how far the pipeline has got, and ends the stream when the pipeline stops.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};

use reachline_stages::ports::run_until_end;
use reachline_stages::{MonotonicClock, Ports, RuntimeError, Stats};
use reachline_wire::Liveness;
use reachline_wire::service::ALIVE;

#[test]
fn publish_announces_the_pipeline_alive_at_its_rate_until_the_stream_ends() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("liveness-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let instance = format!("t-alive-{}", std::process::id());
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--duration", "3s", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(root.join("pipelines/default.toml"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    // Joined once the stages are up (a node of the instance before the launcher's would stop it).
    assert!(lines.any(|l| l.is_ok_and(|l| l.contains("stages ready"))), "the pipeline never got ready");
    let ports = Ports::new(&instance, "controller").unwrap();
    let alive = ports.input(&ALIVE).unwrap();
    let mut seen: Vec<Liveness> = Vec::new();
    let mut stats = Stats::default();
    run_until_end::<RuntimeError>(&MonotonicClock, &ports, &[&alive], &mut stats, |_, _| {
        while let Some(sample) = alive.receive()? {
            seen.push(*sample.payload());
        }
        Ok(())
    })
    .unwrap();
    drop((alive, ports));
    lines.for_each(drop);
    assert!(child.wait().unwrap().success());

    // About 3 s of announcements at 10 Hz (a loaded machine may stretch a period, never skip a number).
    assert!(seen.len() >= 15, "{} announcements", seen.len());
    for (a, b) in seen.iter().zip(&seen[1..]) {
        b.validate().unwrap();
        assert_eq!(b.header.seq, a.header.seq + 1, "consecutive announcements");
        assert!(b.header.capture_ns > a.header.capture_ns);
        assert_eq!(b.period_ns, 100_000_000);
        assert!(b.last_frame_capture_ns >= a.last_frame_capture_ns && b.verdicts >= a.verdicts);
        assert!(b.targets_published >= a.targets_published);
    }
    let (first, last) = (seen[0], seen[seen.len() - 1]);
    assert!(last.last_frame_seq > first.last_frame_seq + 30, "frames went by: {first:?} .. {last:?}");
    assert!(last.targets_published > 0, "{last:?}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["targets_published"].as_u64(), Some(last.targets_published), "the last announcement has the count");
    let _ = std::fs::remove_dir_all(&out);
}
