//! The command line: `mbsc [play]` opens the game, `mbsc simulate` runs headless.
//!
//! [`args`] holds the arguments, [`commands`] what each command does; nothing below imports
//! this module.
use crate::error::Result;

pub(crate) mod args;
pub(crate) mod commands;
mod fit_data;
pub(crate) mod flight_args;
mod rehearse;
mod sizing;
mod values;

use crate::config::AllocationRule;
use crate::config::SceneConfig;
use args::*;
use clap::{Parser, Subcommand};
use commands::*;
use flight_args::*;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "mbsc",
    version,
    about = "Model-based shared control of a simulated lunar lander"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// Open the game (the default when no command is given).
    Play(PlayArgs),
    /// Play a recorded trial back in the window (pause, step, seek).
    Replay(ReplayArgs),
    /// Fly trials headless with a scripted pilot and write steps.csv and trials.csv.
    Simulate(SimulateArgs),
    /// Fit a Koopman model to recorded runs or participants (by phase) or to trajectory CSV
    /// files (SPEC section 10 format).
    Fit(FitArgs),
    /// Print a model's H-step (x, y) prediction error on trajectory data as CSV.
    Predict(PredictArgs),
    /// Time the hot paths; prints one JSON object per line.
    Bench(BenchArgs),
    /// Run the study protocol headless with simulated participants.
    Study(StudyArgs),
    /// Fly one participant's whole protocol headless with a scripted pilot, as the menu's Run
    /// protocol starts it, into a sessions folder (a dry run; the browser test's native side).
    Rehearse(rehearse::RehearseArgs),
    /// How many participants a study needs: the findings' power over many simulated studies.
    Power(PowerArgs),
    /// Fit the simulated participants' population to the paper's success, Online trial length
    /// and success effect size (CMA-ES over whole simulated studies).
    Calibrate(CalibrateArgs),
    /// Every allocation rule (MDA's two, blending, arbitration, the bounds) flown by the same
    /// simulated participants and the peers' pilots: compare.md, compare.json, a figure.
    Compare(CompareArgs),
    /// Analyse study logs (from people or simulation): report.md, stats.json, figures.
    Report(ReportArgs),
    /// The study server for the game in a browser: serves the page and records every trial
    /// in the sessions layout (docs/online.md).
    #[cfg(not(target_arch = "wasm32"))]
    Serve(ServeArgs),
}

/// A line saying that the run used the paper's printed MDA rule, or nothing for the default.
fn rule_notice(scene: &SceneConfig) -> String {
    scene
        .notices()
        .iter()
        .map(|n| format!("note: {n}\n"))
        .collect()
}

/// `--rule`, when given, overrides the scene's allocation rule.
fn set_rule(scene: &mut SceneConfig, rule: Option<AllocationRule>) {
    if let Some(r) = rule {
        scene.allocation.rule = r;
    }
}

/// Load the scene named on the command line, or the study's defaults.
fn load_scene(path: Option<&PathBuf>) -> Result<SceneConfig> {
    SceneConfig::load_or_default(path.map(PathBuf::as_path))
}

/// `--out` as given, or a new folder `runs/<prefix>-<UTC time>`.
fn out_or_fresh(out: Option<&PathBuf>, prefix: &str) -> Result<PathBuf> {
    match out {
        Some(o) => Ok(o.clone()),
        None => crate::bookkeeping::files::fresh_dir(std::path::Path::new("runs"), prefix),
    }
}

/// Parse the arguments and run; errors print one line and give exit code 2.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => play(PlayArgs {
            frames: 90,
            window: (1280, 720),
            ..Default::default()
        }),
        Some(Command::Play(a)) => play(a),
        Some(Command::Replay(a)) => replay(&a),
        Some(Command::Simulate(a)) => simulate(&a),
        Some(Command::Fit(a)) => fit_data::fit(&a),
        Some(Command::Predict(a)) => fit_data::predict(&a),
        Some(Command::Bench(a)) => crate::bench::run(a.only.as_deref(), a.scale),
        Some(Command::Study(a)) => study(&a),
        Some(Command::Rehearse(a)) => rehearse::rehearse(&a),
        Some(Command::Power(a)) => sizing::power(&a),
        Some(Command::Calibrate(a)) => sizing::calibrate(&a),
        Some(Command::Compare(a)) => compare(&a),
        Some(Command::Report(a)) => {
            crate::analysis::report::run(&a.input, &a.out, a.allow_incomplete)
        }
        #[cfg(not(target_arch = "wasm32"))]
        Some(Command::Serve(a)) => crate::serve::run(crate::serve::ServeOptions {
            study: a.study,
            data: a.data,
            page: a.page,
            listen: a.listen,
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mbsc: error: {e}");
            ExitCode::from(2)
        }
    }
}
