//! Argument parsing and the edge where errors become messages and exit codes.

use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use reachline_camera::file as camera_file;
use reachline_camera::{DepthRange, ModelName};
use reachline_frames::tree::file as frame_file;

use crate::commands::{self, Summary};
use crate::run_duration::RunDuration;

/// Pixels to reachable robot targets. Exit codes: 0 success, 1 error (or
/// some input rows skipped), 2 bad command line.
#[derive(Debug, Parser)]
#[command(name = "reachline", version, about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Reproduce the reference chapter's worked examples with typed frames.
    Demo,
    /// Hand-eye calibration from pose pairs, with residuals, outliers, uncertainty and warnings.
    ///
    /// PAIRS.csv header: pair,bg_tx,bg_ty,bg_tz,bg_qx,bg_qy,bg_qz,bg_qw,ct_tx,ct_ty,ct_tz,ct_qx,ct_qy,ct_qz,ct_qw
    /// (bg = X_BG, the gripper in the base; ct = X_CT, the target in the camera; metres; quaternions x,y,z,w).
    /// A .yml/.yaml file is read as handeye_calib_camodocal's TransformPairsOutput.yml.
    Calibrate(CalibrateArgs),
    /// Back-project pixels: CSV `u,v,depth` in, `u,v,depth,x,y,z,rx,ry,rz,status` out.
    ///
    /// Input header `u,v,depth`: depth (z along the optical axis) may be empty for a ray only.
    Unproject {
        #[command(flatten)]
        camera: CameraArgs,
        #[command(flatten)]
        io: RowsArgs,
        /// Raw depth units per metre (e.g. 1000 for millimetres, 5000 for TUM); default: the column is metres.
        #[arg(long, default_value_t = 1.0)]
        depth_scale: f64,
        /// Smallest valid depth, metres.
        #[arg(long, default_value_t = 0.0)]
        min_depth: f64,
        /// Largest valid depth, metres.
        #[arg(long)]
        max_depth: Option<f64>,
    },
    /// Project optical-frame points: CSV `x,y,z` in, `x,y,z,u,v,status` out.
    ///
    /// Input header `x,y,z`: metres, in the camera optical frame.
    Project {
        #[command(flatten)]
        camera: CameraArgs,
        #[command(flatten)]
        io: RowsArgs,
    },
    /// Print X_TARGET_SOURCE from a frame tree file, with the chain of edges used.
    Tf {
        /// Frame tree TOML (see config/frames/).
        #[arg(long)]
        frames: PathBuf,
        /// The frame to express the result in.
        target: String,
        /// The frame whose pose is wanted.
        source: String,
        /// Lookup time, seconds (needed when the chain has a dynamic edge).
        #[arg(long)]
        at: Option<f64>,
    },
    /// Check target points against a workspace: CSV `x,y,z` in, `x,y,z,reachable,reason,margin_m,clearance_m,obstacle` out.
    ///
    /// Input header `x,y,z` (metres, the workspace frame unless --frames/--input-frame are given), optionally
    /// `nx,ny,nz` (a surface normal: approach against it) and `t_s` (capture time, with --frames).
    /// With --plot, draws the workspace and a grid of verdicts to a PNG instead (or as well).
    Reach(ReachArgs),
    /// Build a workspace's capability map: for each voxel of a grid around the arm's base, which
    /// approach directions the tool reaches its centre along, and a joint solution to seed the
    /// reach stage's solver with. Written to the file the workspace's `[arm.map]` names.
    ReachMap {
        /// Workspace TOML with an `[arm]` and an `[arm.map]`.
        #[arg(long)]
        workspace: PathBuf,
        /// Write here instead of `[arm.map] file`.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run a pipeline: start every stage process, run, drain, stop, and write DIR/summary.json.
    ///
    /// Stops after --frames (default: the pipeline's `frames`) or --duration, or on Ctrl-C; exit 1
    /// if a stage failed or shared memory was left behind.
    Run {
        /// Pipeline TOML (see pipelines/).
        pipeline: PathBuf,
        /// Frames to capture.
        #[arg(long, conflicts_with = "duration")]
        frames: Option<u64>,
        /// How long to run instead: 500ms, 12s, 2m, 1h, or plain seconds.
        #[arg(long)]
        duration: Option<RunDuration>,
        /// Run directory (default: runs/<instance>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Instance name instead of the pipeline's (to run two copies side by side).
        #[arg(long)]
        instance: Option<String>,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
        /// Record every stage's spans into DIR/trace.json (Chrome trace events: open it in ui.perfetto.dev).
        #[arg(long)]
        trace: bool,
        /// Run only this host's stages of a split pipeline ([[host]] entries; docs/two_hosts.md),
        /// with a link for the boundaries that cross (needs --features link).
        #[arg(long)]
        host: Option<String>,
    },
    /// Check pipeline files and every stage config they name, without starting anything.
    Validate {
        /// Pipeline TOML files.
        #[arg(required = true)]
        pipelines: Vec<PathBuf>,
    },
    /// The latency-budget report of a recorded run: per-hop percentiles, budget violations, plots.
    ///
    /// RUN is a run directory (its recording.mcap) or an .mcap file; writes report.md, report.json,
    /// latency_cdf.png and e2e_timeline.png next to it (or into --out) and prints the table.
    Report {
        /// A run directory or an MCAP recording.
        run: PathBuf,
        /// Where to write the report (default: the recording's directory).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Feed a recorded run back through the stages, on its recorded clock, and compare the verdicts.
    ///
    /// RUN is a run directory or its recording.mcap. The recorded pipeline and configs (from the
    /// recording's metadata) are written under OUT/inputs and run with ingest reading the
    /// recording; --pipeline replays through another pipeline instead (a changed stage). Writes the
    /// replay's run directory (summary, evidence, its own recording) and replay_diff.json.
    Replay {
        /// A run directory or an MCAP recording.
        run: PathBuf,
        /// Replay through this pipeline instead of the recorded one (its ingest is replaced).
        #[arg(long)]
        pipeline: Option<PathBuf>,
        /// The replay's run directory (default: runs/<instance>-replay).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replay pace: 1 = as recorded, 0.5 = half speed.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Replay at most this many recorded frames (default: all of them).
        #[arg(long)]
        frames: Option<u64>,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
    },
    /// Subscribe to a running pipeline's targets as a controller would, and print each one.
    ///
    /// Joins INSTANCE's targets service (start it after `reachline run` says the stages are
    /// ready), prints `seq detection x y z capture->here publish->here` per target, and when
    /// publish ends the stream (or on Ctrl-C) the count and delivery latency percentiles.
    Targets {
        /// The pipeline instance (the pipeline file's `instance`, or `run --instance`).
        #[arg(long, default_value = "default")]
        instance: String,
        /// Also write the summary as JSON to this file.
        #[arg(long)]
        summary: Option<PathBuf>,
        /// Print only the summary, no line per target.
        #[arg(long)]
        quiet: bool,
    },
    /// Two runs side by side: latency per hop and end to end, accuracy, targets and rejections.
    ///
    /// A and B are run directories or their evidence.json files; says whether the two runs had
    /// the same inputs, then prints a markdown table with B / A.
    Compare {
        /// The first run.
        a: PathBuf,
        /// The second run.
        b: PathBuf,
    },
    /// Render the synthetic world to a TUM RGB-D folder (rgb/, depth/, rgb.txt, depth.txt, groundtruth.txt).
    ///
    /// The folder can be replayed by a pipeline whose ingest has `source = "tum"` (see
    /// pipelines/tum.toml), with the camera's true trajectory as its ground truth.
    ExportTum {
        /// World TOML (see config/worlds/).
        world: PathBuf,
        /// Frames to render.
        #[arg(long, default_value_t = 90)]
        frames: u64,
        /// The folder to create (it must not hold a sequence already).
        #[arg(long)]
        out: PathBuf,
    },
    /// Run one stage process of a pipeline (the launcher does this; useful by hand to debug).
    Stage {
        /// ingest, detect, backproject, refine, reach or publish.
        kind: String,
        /// Pipeline TOML the stage belongs to.
        #[arg(long)]
        pipeline: PathBuf,
        /// The stage's name in the pipeline (default: the first stage of this kind).
        #[arg(long)]
        name: Option<String>,
        /// Instance name instead of the pipeline's.
        #[arg(long)]
        instance: Option<String>,
        /// Frames to capture (ingest); 0: until a signal (default: the pipeline's `frames`).
        #[arg(long)]
        frames: Option<u64>,
        /// Write the stage's counters as JSON here when it stops.
        #[arg(long)]
        report: Option<PathBuf>,
        /// The run directory, for stages that write files (default: the current directory).
        #[arg(long)]
        out_dir: Option<PathBuf>,
        /// Record the stage's tracing spans and write them here as a Chrome trace when it stops.
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Which restart of the stage this is (the launcher passes it; 0 or absent: the first start).
        #[arg(long)]
        incarnation: Option<u32>,
        /// Print ALIVE on stdout from the stage's main loop (the launcher watches for hung stages).
        #[arg(long)]
        heartbeat: bool,
    },
    /// Run the stages a pipeline composes into one process (`process = NAME`), on one thread
    /// (the launcher does this; docs/composition.md).
    Process {
        /// The process's name in the pipeline.
        name: String,
        /// Pipeline TOML the process belongs to.
        #[arg(long)]
        pipeline: PathBuf,
        /// Instance name instead of the pipeline's.
        #[arg(long)]
        instance: Option<String>,
        /// Frames to capture; 0: until a signal (default: the pipeline's `frames`).
        #[arg(long)]
        frames: Option<u64>,
        /// The run directory: each stage's report goes to stages/<stage>.json in it (default:
        /// the current directory).
        #[arg(long)]
        out_dir: Option<PathBuf>,
        /// Record the process's tracing spans and write them here as a Chrome trace when it stops.
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Which restart of the process this is (the launcher passes it; 0 or absent: the first start).
        #[arg(long)]
        incarnation: Option<u32>,
        /// Print ALIVE on stdout from the process's main loop (the launcher watches for hung ones).
        #[arg(long)]
        heartbeat: bool,
    },
}

/// `reachline reach`: points against a workspace file, or its picture.
#[derive(Debug, clap::Args)]
struct ReachArgs {
    /// Workspace TOML (see config/workspaces/).
    #[arg(long)]
    workspace: PathBuf,
    /// Input CSV of target points.
    #[arg(long, required_unless_present = "plot")]
    input: Option<PathBuf>,
    /// Output CSV (default: standard output).
    #[arg(long, requires = "input")]
    output: Option<PathBuf>,
    /// Draw a top and a side view with a grid of verdicts (and the input points) to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Height of the top view's slice, metres (default: the shoulder's).
    #[arg(long, requires = "plot", allow_hyphen_values = true)]
    slice_z: Option<f64>,
    /// y of the side view's slice, metres (default: the shoulder's).
    #[arg(long, requires = "plot", allow_hyphen_values = true)]
    slice_y: Option<f64>,
    /// Frame tree TOML to convert the input points with.
    #[arg(long, requires = "input_frame")]
    frames: Option<PathBuf>,
    /// The frame the input points are in (needs --frames).
    #[arg(long, requires = "frames")]
    input_frame: Option<String>,
    /// Lookup time, seconds, for rows without a t_s column (needed when the chain has a dynamic edge).
    #[arg(long, requires = "frames")]
    at: Option<f64>,
}

/// The input and output of a row-by-row command.
#[derive(Debug, clap::Args)]
struct RowsArgs {
    /// Input CSV.
    #[arg(long)]
    input: PathBuf,
    /// Output CSV (default: standard output).
    #[arg(long)]
    output: Option<PathBuf>,
}

impl RowsArgs {
    fn name(&self) -> String {
        self.input.display().to_string()
    }
}

#[derive(Debug, clap::Args)]
struct CameraArgs {
    /// Camera file: ROS camera_info YAML or OpenCV FileStorage YAML.
    #[arg(long)]
    camera: PathBuf,
    /// Distortion model to assume instead of the file's (plumb_bob, rational_polynomial, equidistant, none).
    #[arg(long)]
    model: Option<ModelName>,
}

impl CameraArgs {
    fn load(&self, diag: &mut impl Write) -> Result<reachline_camera::Camera> {
        let f = camera_file::load(&self.camera, self.model)?;
        for note in &f.notes {
            writeln!(diag, "{}: note: {note}", self.camera.display())?;
        }
        Ok(f.camera)
    }
}

fn open(path: &Path) -> Result<impl Read> {
    Ok(BufReader::new(File::open(path).with_context(|| format!("cannot open {}", path.display()))?))
}

fn create(path: Option<&Path>) -> Result<Box<dyn Write>> {
    Ok(match path {
        Some(p) => Box::new(BufWriter::new(File::create(p).with_context(|| format!("cannot create {}", p.display()))?)),
        None => Box::new(BufWriter::new(io::stdout().lock())),
    })
}

/// Reports a row command's summary; skipped rows make the exit code 1.
fn finish(summary: Summary, input: &Path, diag: &mut impl Write) -> Result<ExitCode> {
    writeln!(
        diag,
        "{}: {} rows written, {} ok, {} skipped",
        input.display(),
        summary.written,
        summary.ok,
        summary.skipped.len()
    )?;
    Ok(if summary.skipped.is_empty() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

fn dispatch(cli: Cli) -> Result<ExitCode> {
    let mut diag = io::stderr().lock();
    match cli.command {
        Command::Demo => {
            crate::worked_examples::print(io::stdout().lock())?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Calibrate(args) => calibrate(args, &mut diag),
        Command::Unproject { camera, io, depth_scale, min_depth, max_depth } => {
            if !(depth_scale.is_finite() && depth_scale > 0.0) {
                bail!("--depth-scale {depth_scale}: must be a positive number of units per metre");
            }
            let range = DepthRange::new(min_depth, max_depth.unwrap_or(f64::MAX))
                .map_err(|e| anyhow::anyhow!("--min-depth/--max-depth: {e}"))?;
            let cam = camera.load(&mut diag)?;
            let depth = commands::unproject::DepthInput { units_per_metre: depth_scale, range };
            let (input, output) = (open(&io.input)?, create(io.output.as_deref())?);
            let summary = commands::unproject::run(&cam, depth, input, &io.name(), output, &mut diag)?;
            finish(summary, &io.input, &mut diag)
        }
        Command::Project { camera, io } => {
            let cam = camera.load(&mut diag)?;
            let (input, output) = (open(&io.input)?, create(io.output.as_deref())?);
            let summary = commands::project::run(&cam, input, &io.name(), output, &mut diag)?;
            finish(summary, &io.input, &mut diag)
        }
        Command::Tf { frames, target, source, at } => {
            let tree = frame_file::load(&frames)?;
            commands::tf::run(&tree, &target, &source, at, io::stdout().lock())
                .with_context(|| format!("{}: lookup of X_{target}_{source}", frames.display()))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Reach(args) => reach(args, &mut diag),
        Command::ReachMap { workspace, out } => {
            use std::io::IsTerminal;
            let bar = io::stderr().is_terminal();
            reach_map(&workspace, out.as_deref(), bar, &mut diag)
        }
        Command::Run { pipeline, frames, duration, out, instance, quiet, trace, host } => {
            let duration = duration.map(|d| d.0);
            let args = commands::pipeline::RunArgs { frames, duration, out, instance, quiet, trace, host };
            commands::pipeline::run(&pipeline, args)
        }
        Command::Replay { run, pipeline, out, speed, frames, quiet } => {
            let args = commands::replay::ReplayArgs { run, pipeline, out, speed, frames, quiet };
            commands::replay::run(args, &mut io::stdout().lock())
        }
        Command::Targets { instance, summary, quiet } => {
            let args = commands::targets::TargetsArgs { instance: &instance, summary: summary.as_deref(), quiet };
            commands::targets::run(&args, &mut io::stdout().lock())
        }
        Command::Compare { a, b } => commands::report::compare(&a, &b, &mut io::stdout().lock()),
        Command::Report { run, out } => commands::report::run(&run, out, &mut io::stdout().lock()),
        Command::ExportTum { world, frames, out } => {
            commands::export_tum::run(&world, frames, &out, &mut io::stdout().lock()).map(|()| ExitCode::SUCCESS)
        }
        Command::Validate { pipelines } => commands::pipeline::validate(&pipelines, &mut io::stdout().lock()),
        Command::Stage { kind, pipeline, name, instance, frames, report, out_dir, trace, incarnation, heartbeat } => {
            let args = commands::pipeline::StageArgs {
                kind,
                pipeline,
                name,
                instance,
                frames,
                report,
                out_dir,
                trace,
                incarnation,
                heartbeat,
            };
            commands::pipeline::stage(args)
        }
        Command::Process { name, pipeline, instance, frames, out_dir, trace, incarnation, heartbeat } => {
            let args = commands::pipeline::ProcessArgs {
                name,
                pipeline,
                instance,
                frames,
                out_dir,
                trace,
                incarnation,
                heartbeat,
            };
            commands::pipeline::process(args)
        }
    }
}

/// `reachline reach`: verdicts for the input rows and/or the plot.
fn reach(args: ReachArgs, diag: &mut impl Write) -> Result<ExitCode> {
    use commands::reach::InputFrame;
    let ws = reachline_workspace::file::load_base(&args.workspace)?;
    let tree = args.frames.as_deref().map(frame_file::load).transpose()?;
    let at = match args.at {
        Some(s) => Some(reachline_frames::Stamp::from_secs_f64(s).with_context(|| format!("--at {s}: not a time"))?),
        None => None,
    };
    let frame = match (&tree, &args.input_frame) {
        (Some(tree), Some(frame)) => InputFrame::Tree { tree, frame, at },
        _ => InputFrame::Workspace,
    };
    let mut code = ExitCode::SUCCESS;
    let mut points = Vec::new();
    if let Some(input) = &args.input {
        let output = create(args.output.as_deref())?;
        let outcome = commands::reach::run(&ws, &frame, open(input)?, &input.display().to_string(), output, diag)?;
        points = outcome.points;
        code = finish(outcome.summary, input, diag)?;
    }
    if let Some(png) = &args.plot {
        let title = args.workspace.display().to_string();
        let options = reachline_workspace::plot::PlotOptions {
            title,
            slice_z_m: args.slice_z,
            slice_y_m: args.slice_y,
            points,
            ..Default::default()
        };
        let bytes = reachline_workspace::plot::render(&ws, &options)?;
        std::fs::write(png, bytes).with_context(|| format!("cannot write {}", png.display()))?;
        writeln!(diag, "{}: plot written", png.display())?;
    }
    Ok(code)
}

/// Builds the workspace's map. `bar`: progress as one line redrawn in place (a terminal);
/// otherwise a line of its own every 10 % (a log).
fn reach_map(workspace: &Path, out: Option<&Path>, bar: bool, diag: &mut impl Write) -> Result<ExitCode> {
    let ws = reachline_workspace::file::load_without_map::<reachline_frames::Base>(workspace)?;
    let arm = ws.arm().with_context(|| format!("{}: no [arm]: a capability map is of an arm", workspace.display()))?;
    let plan = arm.map_plan().with_context(|| {
        format!("{}: [arm] has no [arm.map]: say where the map goes (file = ...)", workspace.display())
    })?;
    let file = out.unwrap_or(&plan.file);
    let started = std::time::Instant::now();
    let mut last = std::time::Instant::now();
    let mut tenths_written = 0;
    let mut progress = |done: usize, total: usize| {
        // With the time left at the rate so far: on a terminal one line, rewritten at most a few
        // times a second; in a log a line at each tenth.
        let tenths = 10 * done / total.max(1);
        if bar && done < total && last.elapsed().as_millis() < 250 || !bar && tenths <= tenths_written {
            return;
        }
        last = std::time::Instant::now();
        tenths_written = tenths;
        let t = started.elapsed().as_secs_f64();
        let left = if done > 0 { t * (total - done) as f64 / done as f64 } else { 0.0 };
        let width = 30;
        let filled = width * done / total.max(1);
        let (start, end) = if bar { ("\r", " ") } else { ("", "\n") };
        let _ = write!(
            diag,
            "{start}reach-map: [{}{}] {done}/{total} voxels, {t:.0} s, about {left:.0} s left{end}",
            "#".repeat(filled),
            " ".repeat(width - filled)
        );
        let _ = diag.flush();
    };
    let map = reachline_arm::map::CapabilityMap::build(arm.chain(), &plan.spec, &mut progress);
    if bar {
        writeln!(diag)?;
    }
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    map.save(file, plan.urdf_hash)?;
    let g = map.grid();
    writeln!(
        diag,
        "{}: {} voxels of {} m ({}x{}x{}), {} with a solution, {} directions; built in {:.1} s",
        file.display(),
        g.len(),
        g.voxel_m,
        g.dims[0],
        g.dims[1],
        g.dims[2],
        map.reachable_voxels(),
        map.directions().len(),
        started.elapsed().as_secs_f64()
    )?;
    Ok(ExitCode::SUCCESS)
}

/// `reachline calibrate` arguments.
#[derive(Debug, clap::Args)]
struct CalibrateArgs {
    /// Pose pairs: CSV, or camodocal YAML (.yml).
    #[arg(long, required_unless_present_any = ["corners", "images"], conflicts_with_all = ["corners", "images"])]
    pairs: Option<PathBuf>,
    /// Detected target points, CSV `pose,point,u,v`: solves from the image points instead of pose pairs
    /// (with --poses, --camera and --target).
    #[arg(long, requires_all = ["poses", "camera", "target"], conflicts_with = "images")]
    corners: Option<PathBuf>,
    /// A folder of images (.png, .pgm), one per robot pose, named by the pose id (`12.png` for pose
    /// 12): finds the AprilGrid's tags in each (needs --features apriltag) and solves from their
    /// points (with --poses, --camera and --target).
    #[arg(long, requires_all = ["poses", "camera", "target"])]
    images: Option<PathBuf>,
    /// The robot's pose per view, CSV `pose,bg_tx,bg_ty,bg_tz,bg_qx,bg_qy,bg_qz,bg_qw` (with --corners or --images).
    #[arg(long)]
    poses: Option<PathBuf>,
    /// The camera that saw the target: ROS camera_info YAML or OpenCV FileStorage YAML (with --corners or --images).
    #[arg(long)]
    camera: Option<PathBuf>,
    /// The target: Kalibr target YAML, aprilgrid or checkerboard (with --corners or --images).
    #[arg(long)]
    target: Option<PathBuf>,
    /// The robot's pose noise per axis: degrees,metres (default: estimated from the data; with --corners or --images).
    #[arg(long, value_delimiter = ',', num_args = 2, conflicts_with = "hold_robot")]
    robot_noise: Option<Vec<f64>>,
    /// Hold the robot poses as measured instead of freeing them with their noise (with --corners or --images).
    #[arg(long)]
    hold_robot: bool,
    /// Write the corners found in the images as CSV `pose,point,u,v` (with --images), for --corners or another tool.
    #[arg(long, requires = "images")]
    write_corners: Option<PathBuf>,
    /// eye-in-hand (camera on the gripper: solves X_GC) or eye-to-hand (camera fixed: solves X_BC).
    #[arg(long)]
    setup: reachline_handeye::Setup,
    /// tsai, park, daniilidis, linear, huber, or reachline (the default: robust, noise-weighted, diagnosed).
    #[arg(long, default_value = "reachline")]
    method: reachline_handeye::Method,
    /// Write the result and diagnostics as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write a report (markdown and plots) into this directory.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Nominal translation of the camera mount, metres: x,y,z (from the mechanical drawing).
    #[arg(long, value_delimiter = ',', num_args = 3, requires = "prior_radius")]
    prior_translation: Option<Vec<f64>>,
    /// The camera sits within this distance of the nominal mount, metres.
    #[arg(long, requires = "prior_translation")]
    prior_radius: Option<f64>,
    /// Seed of the robust sampling.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

fn calibrate(args: CalibrateArgs, diag: &mut impl Write) -> Result<ExitCode> {
    let prior = match (&args.prior_translation, args.prior_radius) {
        (Some(t), Some(r)) => {
            if !(t.iter().all(|v| v.is_finite()) && r.is_finite() && r > 0.0) {
                bail!("--prior-translation {t:?} --prior-radius {r}: need finite numbers and a positive radius");
            }
            Some(reachline_handeye::TranslationPrior { nominal_m: [t[0], t[1], t[2]], radius_m: r })
        }
        _ => None,
    };
    let options = reachline_handeye::Options { method: args.method, prior, seed: args.seed };
    let outputs = commands::calibrate::Outputs { json: args.json.as_deref(), report: args.report.as_deref() };
    let Some(source) = args.corners.as_ref().or(args.images.as_ref()) else {
        let image_only = [
            ("--poses", args.poses.is_some()),
            ("--camera", args.camera.is_some()),
            ("--target", args.target.is_some()),
            ("--robot-noise", args.robot_noise.is_some()),
            ("--hold-robot", args.hold_robot),
        ];
        if let Some((flag, _)) = image_only.iter().find(|(_, given)| *given) {
            bail!("{flag} is for a solve from image points (--corners or --images), not from --pairs");
        }
        let source = args.pairs.as_deref().context("--pairs, --corners or --images is required")?;
        let pairs = reachline_handeye::io::load(source)?;
        commands::calibrate::run(&pairs, source, args.setup, &options, &outputs, io::stdout().lock(), diag)?;
        return Ok(if pairs.skipped.is_empty() { ExitCode::SUCCESS } else { ExitCode::FAILURE });
    };
    let (Some(poses), Some(camera), Some(target)) = (&args.poses, &args.camera, &args.target) else {
        bail!("--corners and --images need --poses, --camera and --target");
    };
    let robot = match (&args.robot_noise, args.hold_robot) {
        (_, true) => reachline_handeye::RobotPoses::AsMeasured,
        (Some(n), false) => {
            if !n.iter().all(|v| v.is_finite() && *v > 0.0) {
                bail!("--robot-noise {n:?}: need two positive numbers, degrees and metres");
            }
            reachline_handeye::RobotPoses::Free(reachline_handeye::RobotNoise {
                rotation_deg: n[0],
                translation_m: n[1],
            })
        }
        (None, false) => reachline_handeye::RobotPoses::FreeEstimated,
    };
    let camera = CameraArgs { camera: camera.clone(), model: None }.load(diag)?;
    let board = reachline_handeye::Board::load(target)?;
    let views = match &args.images {
        None => reachline_handeye::corners::load(source, poses)?,
        Some(dir) => {
            let files = commands::calibrate::detect::image_files(dir)?;
            let mut progress = commands::calibrate::TerminalProgress::default();
            let (seen, skipped) = commands::calibrate::detect::corners_from_images(&files, &board, &mut progress)?;
            let text = std::fs::read_to_string(poses).with_context(|| format!("cannot read {}", poses.display()))?;
            let views = reachline_handeye::corners::with_poses(seen, skipped, &text, poses)?;
            if let Some(path) = &args.write_corners {
                let (corners, _) = reachline_handeye::corners::to_csv(&views.views);
                std::fs::write(path, corners).with_context(|| format!("cannot write {}", path.display()))?;
            }
            views
        }
    };
    let image_options = reachline_handeye::ImageOptions { pairs: options, robot };
    let inputs = commands::calibrate::images::Inputs { views: &views, source, board: &board, camera: &camera };
    let cal =
        commands::calibrate::images::run(&inputs, args.setup, &image_options, &outputs, io::stdout().lock(), diag)?;
    Ok(if views.skipped.is_empty() && cal.skipped.is_empty() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// Runs the command line: one clear message on stderr and a non-zero exit on error.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // Before the first stamp: a stage on one host of a split pipeline reads its reference host's
    // clock (its launcher measured the offset and passed it down).
    if let Err(e) = reachline_wire::clock_offset_from_env() {
        eprintln!("reachline: error: {e}");
        return ExitCode::FAILURE;
    }
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("reachline: error: {}", message(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, each cause only when the message does not already say it (many
/// library errors spell out their source in their own text).
fn message(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text = format!("{text}: {c}");
        }
    }
    text
}
