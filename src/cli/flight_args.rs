//! The arguments of the commands that fly one run, in the window or headless (`play`,
//! `replay`, `simulate`) and the choices they share; [`super::args`] has the others.
use crate::error::{Error, Result};

use super::{load_scene, set_rule};
use crate::app::RunSpec;
use crate::condition::library::ModelLibrary;
use crate::config::AllocationRule;
use crate::config::Condition;
use crate::config::Named;
use crate::config::SceneConfig;
use crate::config::Variant;
use crate::input::roster::PilotChoice;
use crate::session::options::{GameOptions, StartScreen};
use clap::Args;
use std::path::PathBuf;

/// The shared-control choices both `play` and `simulate` take.
#[derive(Args, Debug, Clone)]
pub(crate) struct SharedArgs {
    /// Experimental condition.
    #[arg(long, value_enum, default_value_t = Condition::UserOnly)]
    pub(crate) condition: Condition,
    /// Variant: nonlinear (25 functions + SAC) or linear (9 functions + LQR).
    #[arg(long, value_enum, default_value_t = Variant::Nonlinear)]
    pub(crate) variant: Variant,
    /// Model file for the condition (default: assets/models/expert.ron for expert,
    /// assets/models/general.ron for general; individual needs one).
    #[arg(long)]
    pub(crate) model: Option<PathBuf>,
    /// Allocation rule (default: the scene's, which is SPEC 7's per-axis MDA rule of the
    /// authors' code; `inner-product` is the paper's printed Algorithm 1; the others are not MDA,
    /// for comparison: see `mbsc compare`).
    #[arg(long, value_enum)]
    pub(crate) rule: Option<AllocationRule>,
}

impl Default for SharedArgs {
    fn default() -> Self {
        Self {
            condition: Condition::UserOnly,
            variant: Variant::Nonlinear,
            model: None,
            rule: None,
        }
    }
}

impl SharedArgs {
    /// A run spec for `scene` with these choices; refuses a missing or unusable model.
    pub(crate) fn spec(
        &self,
        mut scene: SceneConfig,
        seed: u64,
        trials: Option<u32>,
    ) -> Result<RunSpec> {
        set_rule(&mut scene, self.rule);
        let (condition, variant) = (self.condition, self.variant);
        let mut spec = RunSpec::new(scene, seed, trials);
        spec.condition = condition;
        spec.variant = variant;
        spec.models = models_for(condition, variant, self.model.as_ref(), &spec.scene)?;
        Ok(spec)
    }
}

#[derive(Args, Debug, Default, Clone)]
pub(crate) struct PlayArgs {
    /// Scene file (RON); the study's values when omitted.
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// Let a scripted pilot (or `participant-K`) fly instead of the gamepad and keyboard.
    #[arg(long)]
    pub(crate) pilot: Option<PilotChoice>,
    /// Render a few frames, save a screenshot to this PNG file and exit.
    #[arg(long, value_parser = parse_png)]
    pub(crate) screenshot: Option<PathBuf>,
    /// Frames to run before the screenshot.
    #[arg(long, allow_negative_numbers = true, default_value_t = 90)]
    pub(crate) frames: u32,
    /// Which screen to open (and screenshot): menu (the default without --pilot and
    /// --screenshot; with --pilot, the pilot flies the sessions the menu starts), play,
    /// overlay (play with the experimenter overlay and the trail on), or pause (play, then the
    /// pause menu before the screenshot).
    #[arg(long, value_enum)]
    pub(crate) screen: Option<StartScreen>,
    /// Window size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_window)]
    pub(crate) window: (u32, u32),
    /// From the menu: the folder participants are recorded in (default: sessions/, the
    /// layout `mbsc report --in` reads). With --pilot: the run's folder (default: a new
    /// folder under runs/).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Seed of the session's trials.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Print the frame times (mean, median, 99th percentile) when the game ends.
    #[arg(long)]
    pub(crate) frame_stats: bool,
    #[command(flatten)]
    pub(crate) shared: SharedArgs,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct ReplayArgs {
    /// A run folder holding steps.csv and trials.csv (a game session, a participant's
    /// intro/, nonlinear/ or linear/, or `mbsc simulate --out`).
    #[arg(long)]
    pub(crate) run: PathBuf,
    /// The trial to show first, by its number in trials.csv (default: the first).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) trial: Option<u32>,
    /// Playback speed, 0.125 to 16 (1: the pace of the scene's timing).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0, value_parser = parse_speed)]
    pub(crate) speed: f64,
    /// Start this many seconds into the trial.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0, value_parser = parse_non_negative)]
    pub(crate) at: f64,
    /// Scene file (RON) the run was flown with; the study's values when omitted.
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// Render a few frames, save a screenshot to this PNG file and exit.
    #[arg(long, value_parser = parse_png)]
    pub(crate) screenshot: Option<PathBuf>,
    /// Frames to run before the screenshot.
    #[arg(long, allow_negative_numbers = true, default_value_t = 90)]
    pub(crate) frames: u32,
    /// Window size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_window)]
    pub(crate) window: (u32, u32),
}

fn parse_speed(s: &str) -> Result<f64> {
    let v: f64 = s
        .parse()
        .map_err(|_| Error::config(format!("`{s}` is not a number")))?;
    let (lo, hi) = crate::session::playhead::SPEEDS;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(Error::config(format!(
            "the speed must be between {lo} and {hi}"
        )))
    }
}

fn parse_non_negative(s: &str) -> Result<f64> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(Error::config(format!(
            "`{s}` is not a number of seconds >= 0"
        ))),
    }
}

#[derive(Args, Debug, Clone)]
pub(crate) struct SimulateArgs {
    /// Scripted pilot (expert, idle, flip, drift, hover, climb, human, noisy, laggy), `participant-K`
    /// (simulated participant K of the population drawn with --seed, as `mbsc study` draws it),
    /// or `autonomy` (the condition's planner flying by itself, a baseline).
    #[arg(long)]
    pub(crate) pilot: PilotChoice,
    /// Number of trials, 1 to 100,000 (a larger run is split into several, each with its own
    /// seed: 100,000 trials are about 20 million ticks and 2 GB of steps.csv).
    #[arg(long, allow_negative_numbers = true, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=MAX_TRIALS as i64))]
    pub(crate) trials: u32,
    /// Run seed: the same seed gives byte-identical files.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Output folder; it must not exist yet. Default: a new `runs/simulate-<UTC time>` folder.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Scene file (RON); the study's values when omitted.
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// Give up after this many ticks in all (at least 1).
    #[arg(long, allow_negative_numbers = true, default_value_t = 10_000_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) max_ticks: u64,
    #[command(flatten)]
    pub(crate) shared: SharedArgs,
}

/// The most trials one `mbsc simulate` runs.
pub(crate) const MAX_TRIALS: u32 = 100_000;

/// `1280x720` -> (1280, 720).
/// A screenshot file name: it must end in `.png` (the only format written).
pub(crate) fn parse_png(s: &str) -> Result<PathBuf> {
    let p = PathBuf::from(s);
    match p.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("png") => Ok(p),
        _ => Err(Error::config(format!(
            "`{s}`: a screenshot is saved as PNG, so its name must end in .png"
        ))),
    }
}

fn parse_window(s: &str) -> Result<(u32, u32)> {
    let bad = || {
        Error::config(format!(
            "--window must be WIDTHxHEIGHT, e.g. 1920x1080 (got `{s}`)"
        ))
    };
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if !(320..=7680).contains(&w) || !(240..=4320).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

impl PlayArgs {
    /// The typed options the game starts from.
    #[cfg_attr(
        not(feature = "gui"),
        allow(dead_code, reason = "only the window plays")
    )]
    pub(crate) fn options(&self) -> Result<GameOptions> {
        let scene = load_scene(self.scene.as_ref())?;
        Ok(GameOptions {
            spec: self.shared.spec(scene, self.seed, None)?,
            pilot: self.pilot,
            screenshot: self.screenshot.clone(),
            frames: self.frames,
            screen: self.screen,
            window: self.window,
            out: self.out.clone(),
            frame_stats: self.frame_stats,
        })
    }
}

/// The model library for a run: `model` (if given) for `condition`, else the shipped model
/// for it. Refuses, before anything runs, a condition whose model is missing or unusable.
pub(crate) fn models_for(
    condition: Condition,
    variant: Variant,
    model: Option<&PathBuf>,
    scene: &SceneConfig,
) -> Result<ModelLibrary> {
    let mut lib = ModelLibrary::default();
    match (condition, model) {
        (Condition::UserOnly | Condition::Online, Some(_)) => {
            return Err(Error::config(format!(
                "--model is not used by the {} condition",
                condition.as_str()
            )));
        }
        (Condition::UserOnly | Condition::Online, None) => return Ok(lib),
        (c, Some(p)) => lib.load(c, p, scene)?,
        (Condition::Individual, None) => {
            return Err(Error::config(
                "the individual condition needs --model FILE (fit one with `mbsc fit` from this pilot's user-only trials)",
            ));
        }
        (c, None) => {
            let Some(shipped) = ModelLibrary::shipped_model(c, scene) else {
                return Err(Error::config(format!(
                    "the {} condition needs a model (pass --model FILE)",
                    c.as_str()
                )));
            };
            let s = shipped?;
            lib.insert_file(c, s.model, s.shown, s.source);
        }
    }
    lib.planner_for(condition, variant, scene)?;
    Ok(lib)
}
