//! The command line: `mbsc [play]` opens the game, `mbsc simulate` runs headless.

use crate::app::{self, RunSpec};
use crate::bookkeeping::log::RunWriter;
use crate::config::SceneConfig;
use crate::input::pilot::{SCRIPTED_PILOTS, scripted_pilot};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(name = "mbsc", version, about = "Model-based shared control of a simulated lunar lander")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the game (the default when no command is given).
    Play(PlayArgs),
    /// Fly trials headless with a scripted pilot and write steps.csv and trials.csv.
    Simulate(SimulateArgs),
}

#[derive(Args, Debug, Default, Clone)]
pub struct PlayArgs {
    /// Scene file (RON); the study's values when omitted.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Let a scripted pilot fly instead of the gamepad and keyboard.
    #[arg(long)]
    pub pilot: Option<String>,
    /// Render a few frames, save a screenshot to this PNG file and exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Frames to run before the screenshot.
    #[arg(long, default_value_t = 90)]
    pub frames: u32,
    /// Folder for this session's logs (default: a new folder under runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of the session's trials.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    /// Scripted pilot.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(SCRIPTED_PILOTS))]
    pub pilot: String,
    /// Number of trials.
    #[arg(long, default_value_t = 10)]
    pub trials: u32,
    /// Run seed: the same seed gives byte-identical files.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder; it must not exist yet.
    #[arg(long)]
    pub out: PathBuf,
    /// Scene file (RON); the study's values when omitted.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Give up after this many ticks in all.
    #[arg(long, default_value_t = 10_000_000)]
    pub max_ticks: u64,
}

/// Load the scene named on the command line, or the study's defaults.
pub fn load_scene(path: Option<&PathBuf>) -> Result<SceneConfig, String> {
    match path {
        Some(p) => SceneConfig::load(p).map_err(|e| e.to_string()),
        None => Ok(SceneConfig::default()),
    }
}

/// Parse the arguments and run; errors print one line and give exit code 2.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => play(PlayArgs { frames: 90, ..Default::default() }),
        Some(Command::Play(a)) => play(a),
        Some(Command::Simulate(a)) => simulate(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mbsc: error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `mbsc simulate`.
pub fn simulate(a: &SimulateArgs) -> Result<(), String> {
    let scene = load_scene(a.scene.as_ref())?;
    let pilot = scripted_pilot(&a.pilot, &scene)?;
    if a.trials == 0 {
        return Err("--trials must be at least 1".into());
    }
    let writer = RunWriter::create(&a.out)?;
    let mut app = app::headless_app(&RunSpec::new(scene, a.seed, Some(a.trials)));
    app::set_pilot(&mut app, pilot);
    app::set_writer(&mut app, writer);
    let report = app::run_to_end(&mut app, a.max_ticks)?;
    println!("{}; wrote {}", report.summary(), a.out.display());
    Ok(())
}

/// `mbsc play`.
#[cfg(feature = "gui")]
pub fn play(a: PlayArgs) -> Result<(), String> {
    crate::view::game::run(a)
}

#[cfg(not(feature = "gui"))]
pub fn play(_a: PlayArgs) -> Result<(), String> {
    Err("this mbsc was built without the `gui` feature; rebuild with default features to play".into())
}
