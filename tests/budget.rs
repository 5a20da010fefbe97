//! The latency-budget report can show what missed the budget. While the default pipeline runs,
//! this test stops its reach stage again and again for 60 ms (SIGSTOP, then SIGCONT: a stage with
//! an injected delay, as a page fault storm or a CPU stolen by another process would be), so the
//! verdicts queued behind it reach the gate older than the 20 ms budget and are rejected as
//! stale. The report, from the recording alone, must list every one of them with its trail, as
//! many as the summary counts under `rejected.stale`, and the timeline shows them.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use reachline_wire::service::GATED;
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_verdict_rejected_as_stale_is_in_the_report_with_its_trail() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("budget-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let instance = format!("t-stale-{}", std::process::id());
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(["run", "--duration", "6s", "--instance", &instance, "--out"])
        .arg(&out)
        .arg(root().join("pipelines/default.toml"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut reach = None;
    for line in lines.by_ref() {
        let line = line.unwrap();
        if let Some(rest) = line.strip_prefix("reachline run: started reach (pid ") {
            reach = rest.trim_end_matches(')').parse::<u32>().ok();
        }
        if line.contains("stages ready") {
            break;
        }
    }
    let reach = reach.expect("the launcher names reach's pid").to_string();
    let signal = |s: &str| assert!(Command::new("kill").args([s, &reach]).status().unwrap().success(), "kill {s}");
    std::thread::sleep(Duration::from_millis(500));
    for _ in 0..15 {
        signal("-STOP");
        std::thread::sleep(Duration::from_millis(60));
        signal("-CONT");
        std::thread::sleep(Duration::from_millis(240));
    }
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    let status = child.wait().unwrap();
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    assert!(status.success(), "{status}\n{}\n{text}", rest.join("\n"));
    let s: Value = serde_json::from_str(&text).unwrap();
    // A stopped stage is not a dead one: no restart, nothing lost on the way to the recorder.
    assert_eq!(s["stage_exits"]["reach"]["restarts"], Value::Array(vec![]), "{:#}", s["stage_exits"]);
    assert_eq!(s["recording"]["lost"][GATED.name()], 0, "{:#}", s["recording"]);
    let stale = s["rejected"]["stale"].as_u64().unwrap_or(0);
    assert!(stale > 0, "a 60 ms stop of reach makes verdicts stale: {:#}", s["rejected"]);

    let o = Command::new(env!("CARGO_BIN_EXE_reachline")).arg("report").arg(&out).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "reachline report: {stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains(&format!("({stale} rejected as stale)")), "{stdout}");
    let report: Value = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["stale"], stale);
    assert_eq!(report["targets"], s["targets_published"]);
    let violations = report["violations"].as_array().unwrap();
    let listed: Vec<&Value> = violations.iter().filter(|v| v["verdict"] == "stale").collect();
    assert_eq!(listed.len() as u64, stale, "every stale verdict is a listed violation");
    let budget_us = 20_000.0;
    let mut through_reach = 0;
    for v in &listed {
        assert!(v["e2e_us"].as_f64().unwrap() > budget_us, "{v}");
        // The whole trail, ingest to publish, and its longest part named from it.
        let parts = v["parts"].as_array().unwrap();
        let names: Vec<&str> = parts.iter().map(|p| p[0].as_str().unwrap()).collect();
        for stage in ["ingest", "detect", "backproject", "reach", "publish"] {
            assert!(names.contains(&format!("work {stage}").as_str()), "{stage} in {names:?}");
        }
        let longest = parts.iter().max_by(|a, b| a[1].as_f64().unwrap().total_cmp(&b[1].as_f64().unwrap())).unwrap();
        assert_eq!(v["worst"], longest[0], "{v}");
        through_reach += usize::from(v["worst"] == "into reach" || v["worst"] == "work reach");
    }
    assert!(through_reach > 0, "the stops of reach show as reach's part of the trail: {listed:#?}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains(&format!("{stale} rejected as stale")), "{md}");
    assert!(out.join("e2e_timeline.png").is_file());
    let _ = std::fs::remove_dir_all(&out);
}
