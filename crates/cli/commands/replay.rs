//! `reachline replay`: a recorded run fed back through the stages, with the recorded clock.
//!
//! The recording's `reachline.run` metadata holds the pipeline file and every config it loaded;
//! they are written out under `OUT/inputs/` (same relative layout, so their references still
//! resolve) unless `--pipeline` names another pipeline to replay through (a changed stage, a
//! changed workspace). Either way the ingest stage is swapped for the MCAP source
//! (`reachline_stages::ingest::mcap`), every other stage config is named by its absolute path
//! in `OUT/replay_pipeline.toml`, and the run goes through the ordinary launcher, under the
//! instance `<recorded instance>-replay`, so it writes its own summary, evidence and (when the
//! pipeline records) recording. Its verdicts are then compared with the recorded ones, detection
//! by detection, into `OUT/replay_diff.json`.

use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use reachline_stages::record::normalize;

/// What `reachline replay` was given.
pub struct ReplayArgs {
    /// The run directory or its recording.
    pub run: PathBuf,
    /// A pipeline to replay through instead of the recorded one.
    pub pipeline: Option<PathBuf>,
    /// The replay's run directory.
    pub out: Option<PathBuf>,
    /// Replay pace.
    pub speed: f64,
    /// Frames to replay at most.
    pub frames: Option<u64>,
    /// Print nothing but errors.
    pub quiet: bool,
}

/// Positions closer than this count as the same target (floating-point tolerance).
const SAME_PLACE_M: f64 = 1e-9;

/// `path` under `root`, keeping its layout; `None` for a path that climbs out of where it was.
fn under(root: &Path, path: &Path) -> Option<PathBuf> {
    let mut out = root.to_path_buf();
    for c in path.components() {
        match c {
            Component::Normal(p) => out.push(p),
            Component::RootDir | Component::Prefix(_) | Component::CurDir => {}
            Component::ParentDir => return None,
        }
    }
    Some(out)
}

/// What a recording cannot hold as text (an arm's URDF package directory, binary STL meshes, a
/// capability map) is linked into `inputs` from where the recorded configs named it, when it is
/// still there; when it is not, the stage that needs it says which file is missing.
fn link_unstored(inputs: &Path, configs: &std::collections::BTreeMap<String, String>) -> Result<()> {
    fn strings<'a>(v: &'a toml::Value, out: &mut Vec<&'a str>) {
        match v {
            toml::Value::String(s) => out.push(s),
            toml::Value::Array(items) => items.iter().for_each(|i| strings(i, out)),
            toml::Value::Table(t) => t.values().for_each(|i| strings(i, out)),
            _ => {}
        }
    }
    let stored: std::collections::BTreeSet<PathBuf> = configs.keys().map(|k| normalize(Path::new(k))).collect();
    for (path, text) in configs {
        let Ok(table) = text.parse::<toml::Table>() else { continue };
        let dir = Path::new(path).parent().unwrap_or(Path::new("."));
        let value = toml::Value::Table(table);
        let mut named = Vec::new();
        strings(&value, &mut named);
        for s in named {
            let original = normalize(&dir.join(s));
            if stored.contains(&original) || !original.exists() {
                continue;
            }
            let Some(to) = under(inputs, &original) else { continue };
            if to.exists() || std::fs::symlink_metadata(&to).is_ok() {
                continue;
            }
            std::fs::create_dir_all(to.parent().unwrap_or(inputs))?;
            let from = absolute(&original)?;
            std::os::unix::fs::symlink(&from, &to)
                .with_context(|| format!("cannot link {} to {}", to.display(), from.display()))?;
        }
    }
    Ok(())
}

fn absolute(path: &Path) -> Result<PathBuf> {
    std::fs::canonicalize(path).with_context(|| format!("{}: no such file", path.display()))
}

/// The capture-to-delivery latency the recorded ingest used (its source's default if unset).
fn camera_latency_ms(ingest_config: &Path) -> Result<f64> {
    let text = std::fs::read_to_string(ingest_config)
        .with_context(|| format!("cannot read the ingest config {}", ingest_config.display()))?;
    let table: toml::Table = text.parse().with_context(|| format!("{}: not a TOML file", ingest_config.display()))?;
    let set = table.get("camera_latency_ms").and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)));
    Ok(set.unwrap_or(if table.get("source").and_then(|s| s.as_str()) == Some("synthetic") { 8.0 } else { 0.0 }))
}

/// Replays `args.run`; prints the run's table and what changed.
pub fn run(args: ReplayArgs, stdout: &mut impl Write) -> Result<ExitCode> {
    if !(args.speed.is_finite() && (0.01..=100.0).contains(&args.speed)) {
        bail!("--speed {}: expected 0.01 to 100 (1 = as recorded)", args.speed);
    }
    let file = if args.run.is_dir() { args.run.join("recording.mcap") } else { args.run.clone() };
    if !file.is_file() {
        bail!("{}: no such recording (expected a run directory with recording.mcap, or an .mcap file)", file.display());
    }
    let file = absolute(&file)?;
    let recorded = reachline_record::read(&file)?;
    let meta = recorded.run()?.with_context(|| {
        format!("{}: no `reachline.run` metadata, so its pipeline is unknown: pass --pipeline", file.display())
    })?;
    let instance = recorded
        .channels
        .values()
        .find_map(|c| c.topic.strip_prefix("reachline/")?.split('/').next().map(str::to_string))
        .with_context(|| format!("{}: no `reachline/<instance>/…` channel", file.display()))?;
    let replay_instance = format!("{}-replay", instance.chars().take(24).collect::<String>());
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&replay_instance));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let out = absolute(&out)?;
    if file.parent() == Some(out.as_path()) {
        bail!("--out {}: that is the recording's own run directory; the replay would write over it", out.display());
    }

    // The pipeline to replay through: the recorded one, written out, or the one given.
    let pipeline_file = match &args.pipeline {
        Some(p) => absolute(p)?,
        None => {
            let inputs = out.join("inputs");
            let place = |path: &str| {
                under(&inputs, Path::new(path)).with_context(|| {
                    format!("the recorded file {path} lies outside the directory the run started in: pass --pipeline")
                })
            };
            for (path, text) in meta.configs.iter().chain([(&meta.pipeline_path, &meta.pipeline)]) {
                let to = place(path)?;
                std::fs::create_dir_all(to.parent().unwrap_or(&inputs))?;
                std::fs::write(&to, text).with_context(|| format!("cannot write {}", to.display()))?;
            }
            link_unstored(&inputs, &meta.configs)?;
            place(&meta.pipeline_path)?
        }
    };
    let dir = pipeline_file.parent().unwrap_or(Path::new("/")).to_path_buf();
    let text = std::fs::read_to_string(&pipeline_file)?;
    let mut table: toml::Table =
        text.parse().with_context(|| format!("{}: not a TOML file", pipeline_file.display()))?;
    // A replay runs to the recording's end unless --frames says otherwise: the pipeline's own
    // `frames` is the length of a live run, and would cut a longer recording short.
    table.remove("frames");
    let stages = table
        .get_mut("stage")
        .and_then(|s| s.as_array_mut())
        .with_context(|| format!("{}: no [[stage]] entries", pipeline_file.display()))?;
    let replay_ingest = out.join("replay_ingest.toml");
    let mut ingest_latency = None;
    for stage in stages.iter_mut().filter_map(|s| s.as_table_mut()) {
        let Some(config) = stage.get("config").and_then(|c| c.as_str()) else { continue };
        let config = absolute(&dir.join(config))?;
        let is_ingest = stage.get("kind").and_then(|k| k.as_str()) == Some("ingest");
        let named = if is_ingest {
            ingest_latency = Some(camera_latency_ms(&config)?);
            replay_ingest.clone()
        } else {
            config
        };
        stage.insert("config".into(), toml::Value::String(named.display().to_string()));
    }
    let Some(latency_ms) = ingest_latency else { bail!("{}: no ingest stage to replay into", pipeline_file.display()) };
    let mut ingest = toml::Table::new();
    ingest.insert("source".into(), "mcap".into());
    ingest.insert("file".into(), file.display().to_string().into());
    ingest.insert("speed".into(), args.speed.into());
    ingest.insert("camera_latency_ms".into(), latency_ms.into());
    std::fs::write(&replay_ingest, toml::to_string(&ingest)?)?;
    let replay_pipeline = out.join("replay_pipeline.toml");
    let header = format!(
        "# `reachline replay` of {} through {}: ingest reads the recording.\n",
        file.display(),
        pipeline_file.display()
    );
    std::fs::write(&replay_pipeline, header + &toml::to_string(&table)?)?;

    let run_args = super::pipeline::RunArgs {
        frames: args.frames,
        out: Some(out.clone()),
        instance: Some(replay_instance),
        quiet: args.quiet,
        ..Default::default()
    };
    let code = super::pipeline::run(&replay_pipeline, run_args)?;

    let replayed_file = out.join("recording.mcap");
    if !replayed_file.is_file() {
        writeln!(stdout, "the replay pipeline records nothing, so its verdicts are not compared with the recording's")?;
        return Ok(code);
    }
    let replayed = reachline_record::read(&replayed_file)?;
    let diff = reachline_report::verdict_diff(&recorded, &replayed, SAME_PLACE_M)?;
    let diff_path = out.join("replay_diff.json");
    std::fs::write(&diff_path, serde_json::to_string_pretty(&diff)? + "\n")?;
    if !args.quiet {
        writeln!(
            stdout,
            "replay against the recording: {} frames, {} detections in both, {} with the same verdict, largest move {:.6} mm; {} only recorded, {} only replayed; {} differ",
            diff.frames,
            diff.compared,
            diff.same_verdict,
            diff.max_moved_m * 1e3,
            diff.only_recorded,
            diff.only_replayed,
            diff.differences.len()
        )?;
        for d in diff.differences.iter().take(10) {
            writeln!(
                stdout,
                "  frame {} detection {}: {} -> {} (moved {:.3} mm)",
                d.seq,
                d.detection_index,
                d.recorded,
                d.replayed,
                d.moved_m * 1e3
            )?;
        }
        writeln!(stdout, "diff: {}", diff_path.display())?;
    }
    Ok(code)
}
