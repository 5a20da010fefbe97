//! Runs the real `reachline` binary under a watchdog.
#![allow(dead_code)] // each test binary uses its own share of these

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `reachline ARGS` from the repository root. A hang is killed after
/// two minutes and fails the test: a watchdog, not a timing assertion.
pub fn reachline(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachline"))
        .args(args)
        .current_dir(repo())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn reachline");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("reachline {args:?} hung for two minutes");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A CSV file's rows as string cells, header first.
pub fn csv_cells(text: &str) -> Vec<Vec<String>> {
    text.lines().map(|l| l.split(',').map(str::to_owned).collect()).collect()
}

/// An exit status with both streams, for an assertion message.
pub fn show(o: &Output) -> String {
    format!("{}\nstdout:\n{}\nstderr:\n{}", o.status, stdout(o), stderr(o))
}

/// A venv under `CARGO_TARGET_TMPDIR` named `name`, with `tools/python/<requirements>` installed
/// (created on first use, reused after). The tests of one binary run in parallel threads, so the
/// creation is serialised: two `python3 -m venv` on one directory fail with "File exists".
pub fn venv_python(name: &str, requirements: &str) -> PathBuf {
    static CREATING: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = CREATING.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let python = venv.join("bin/python");
    if !python.exists() {
        let o = Command::new("python3")
            .arg("-m")
            .arg("venv")
            .arg("--clear")
            .arg(&venv)
            .output()
            .expect("run python3 -m venv");
        assert!(o.status.success(), "python3 -m venv {} failed: {}", venv.display(), show(&o));
    }
    let requirements = repo().join("tools/python").join(requirements);
    let o = Command::new(&python)
        .args(["-m", "pip", "install", "--disable-pip-version-check", "-r"])
        .arg(&requirements)
        .output()
        .expect("run pip");
    assert!(o.status.success(), "pip install -r {} failed: {}", requirements.display(), show(&o));
    python
}
