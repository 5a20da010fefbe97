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
    }
}

/// Runs the command line: one clear message on stderr and a non-zero exit on error.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("reachline: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
