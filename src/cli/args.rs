//! The command line's arguments (clap), and the typed options they become.

use super::{load_scene, set_rule};
use crate::app::RunSpec;
use crate::condition::library::ModelLibrary;
use crate::config::AllocationRule;
use crate::config::Basis;
use crate::config::Condition;
use crate::config::Named;
use crate::config::SceneConfig;
use crate::config::Variant;
use crate::experiment::Shard;
use crate::input::roster::PilotChoice;
pub(crate) use super::values::PeerChoice;
use crate::session::options::{GameOptions, StartScreen};
use clap::Args;
use std::path::PathBuf;

/// What `mbsc study` and `mbsc power` both take: the study's variants, seed, scene, models,
/// MDA rule and threads.
#[derive(Args, Debug, Clone)]
pub(crate) struct StudyChoices {
    /// Which of the paper's two studies to fly (default: `both` for `mbsc power`, which
    /// estimates the power of every finding, the linear study's included; `nonlinear` for
    /// `mbsc study` and `mbsc compare`).
    #[arg(long, value_enum)]
    pub(crate) variant: Option<StudyVariants>,
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    pub(crate) seed: u64,
    /// Scene file: physics, timing, MDA rule, and the `protocol` numbers.
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// The Expert condition's model (default: the shipped assets/models/expert.ron).
    #[arg(long)]
    pub(crate) expert_model: Option<PathBuf>,
    /// Allocation rule (default: the scene's, which is SPEC 7's per-axis MDA rule of the
    /// authors' code; `inner-product` is the paper's printed Algorithm 1; the others are not MDA,
    /// for comparison: see `mbsc compare`).
    #[arg(long, value_enum)]
    pub(crate) rule: Option<AllocationRule>,
    /// Worker threads, at least 1 (default: the machine's cores); `mbsc power` runs one study
    /// at a time on them.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..))]
    pub(crate) threads: Option<u16>,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct StudyArgs {
    #[arg(long, allow_negative_numbers = true, default_value_t = 16)]
    pub(crate) participants: usize,
    #[command(flatten)]
    pub(crate) choices: StudyChoices,
    /// Output folder (shards may share it; a participant's folder is never overwritten).
    /// Default: a new `runs/study-<UTC time>` folder.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// `I/M`: run only the participants with index % M == I.
    #[arg(long)]
    pub(crate) shard: Option<Shard>,
    /// Finish a killed study in --out: keep its whole participants, redo the others (the same
    /// files as an uninterrupted run).
    #[arg(long, requires = "out")]
    pub(crate) resume: bool,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct PowerArgs {
    /// Study sizes, comma-separated (nested within a replicate).
    #[arg(
        long,
        allow_negative_numbers = true,
        value_delimiter = ',',
        required = true
    )]
    pub(crate) participants: Vec<usize>,
    /// Independent simulated studies per size, 1 to 10,000.
    #[arg(long, allow_negative_numbers = true, default_value_t = 100, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub(crate) replicates: u32,
    #[command(flatten)]
    pub(crate) choices: StudyChoices,
    /// Output folder (shards may share it). Default: a new `runs/power-<UTC time>` folder.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// `I/M`: run only the replicates with index % M == I.
    #[arg(long)]
    pub(crate) shard: Option<Shard>,
    /// Finish a stopped run in --out (the replicate in flight is run again).
    #[arg(long, requires = "out")]
    pub(crate) resume: bool,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct CompareArgs {
    /// Allocation rules to compare, comma-separated (default: every rule).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub(crate) rules: Vec<AllocationRule>,
    /// Simulated participants, at least 2 (each General model is fitted on others' data).
    #[arg(long, allow_negative_numbers = true, default_value_t = 16)]
    pub(crate) participants: usize,
    /// The condition every rule flies: its model and planner (not user-only, which has no
    /// autonomy to share with).
    #[arg(long, value_enum, default_value_t = Condition::Individual)]
    pub(crate) condition: Condition,
    /// Trials per rule and pilot, 1 to 1000.
    #[arg(long, allow_negative_numbers = true, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub(crate) trials: u32,
    /// The peers' pilots flown beside the participants, comma-separated scripted pilots
    /// (default: noisy, laggy); `--peers none` for none.
    #[arg(long, value_delimiter = ',')]
    pub(crate) peers: Vec<PeerChoice>,
    #[command(flatten)]
    pub(crate) choices: StudyChoices,
    /// Output folder (shards may share it). Default: a new `runs/compare-<UTC time>` folder.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// `I/M`: fly only the pilots with index % M == I (the participants, then the peers).
    #[arg(long)]
    pub(crate) shard: Option<Shard>,
    /// Finish a stopped comparison in --out: keep its whole pilots, redo the others.
    #[arg(long, requires = "out")]
    pub(crate) resume: bool,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct CalibrateArgs {
    /// Participants in each simulated study, at least 4.
    #[arg(long, allow_negative_numbers = true, default_value_t = 16)]
    pub(crate) participants: usize,
    /// Replicate studies each candidate is flown on (the same seeds for every candidate).
    #[arg(long, allow_negative_numbers = true, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub(crate) replicates: u32,
    /// CMA-ES generations (the budget is generations x candidates).
    #[arg(long, allow_negative_numbers = true, default_value_t = 8, value_parser = clap::value_parser!(u16).range(1..))]
    pub(crate) generations: u16,
    /// Candidates per generation, at least 4.
    #[arg(long, allow_negative_numbers = true, default_value_t = 8)]
    pub(crate) candidates: usize,
    /// CMA-ES's first step, in the unit box of the fitted parameters.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.15)]
    pub(crate) sigma: f64,
    /// The seed of the optimiser and of the calibration's replicate studies (a stream apart
    /// from the seeds of `mbsc study` and `mbsc power`).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1000)]
    pub(crate) seed: u64,
    /// Scene file: its `population` (Operators) is the starting point.
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// The Expert condition's model (default: the shipped assets/models/expert.ron).
    #[arg(long)]
    pub(crate) expert_model: Option<PathBuf>,
    /// Worker threads, at least 1 (default: the machine's cores): candidates flown at once.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..))]
    pub(crate) threads: Option<u16>,
    /// Output folder (shards share it). Default: a new `runs/calibrate-<UTC time>` folder.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// `I/M`: fly only the candidates with index % M == I of each generation (a job array's
    /// task); the optimiser's state is replayed from the folder's evaluations.
    #[arg(long)]
    pub(crate) shard: Option<Shard>,
    /// With --shard: wait for the other shards' candidates of each generation and go on to the
    /// end, instead of stopping after this shard's part of one generation.
    #[arg(long, requires = "shard")]
    pub(crate) wait: bool,
    /// With --wait: give up after this many seconds in which no shard finished a candidate,
    /// naming the missing ones (a stopped shard's work is then finished with --resume).
    #[arg(long, requires = "wait", default_value_t = crate::experiment::wait::DEFAULT_WAIT_SECONDS, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) wait_timeout: u64,
    /// Finish a stopped calibration in --out (the candidates in flight are flown again).
    #[arg(long, requires = "out")]
    pub(crate) resume: bool,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct ReportArgs {
    /// A study folder (`mbsc study --out`), or a folder of people's sessions in the same layout.
    #[arg(long = "in")]
    pub(crate) input: PathBuf,
    /// Folder for report.md, stats.json and the figures; it must not exist yet.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Report a study that is not whole: its whole participants, with a completeness table.
    #[arg(long)]
    pub(crate) allow_incomplete: bool,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct ServeArgs {
    /// The study (RON): its two keys, the completion link, the scene, the variant.
    #[arg(long)]
    pub(crate) study: PathBuf,
    /// Where it records: `DATA/sessions/` (the sessions layout) and `DATA/server/`.
    #[arg(long)]
    pub(crate) data: PathBuf,
    /// The page's folder (what `web/build` wrote).
    #[arg(long, default_value = "web/dist")]
    pub(crate) page: PathBuf,
    /// Address and port to listen on (port 0: a free one, printed).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub(crate) listen: String,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct FitArgs {
    /// What to learn from, one `--data` each: a participant's folder (its intro/, nonlinear/
    /// and linear/ runs), a run folder or its `steps.csv` (with trials.csv beside it), or any
    /// trajectory CSV in SPEC section 10's format.
    #[arg(long, required = true)]
    pub(crate) data: Vec<PathBuf>,
    /// Only the trials of this protocol phase (repeat for more): training, data-collection,
    /// block1 .. block4, online, or free. The paper's Individual and General models learn
    /// from the data-collection trials. Needs run or participant folders.
    #[arg(long, value_parser = super::values::parse_phase)]
    pub(crate) phase: Vec<super::values::PhaseChoice>,
    /// Also learn from aborted trials (left out by default: a restarted attempt, a trial cut
    /// short).
    #[arg(long)]
    pub(crate) include_aborted: bool,
    /// Observables: nonlinear (25) or linear (9). A nonlinear model also carries the linear model
    /// of the same data for the near-goal LQR hand-over.
    #[arg(long, value_enum, default_value_t = Basis::Nonlinear)]
    pub(crate) basis: Basis,
    /// Model file to write (RON); it must not exist yet.
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Scene file: its physics step is the tick the model is learned at.
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct PredictArgs {
    #[arg(long)]
    pub(crate) model: PathBuf,
    #[arg(long, required = true)]
    pub(crate) data: Vec<PathBuf>,
    /// Largest horizon H (ticks).
    #[arg(long, allow_negative_numbers = true, default_value_t = 30)]
    pub(crate) horizon: usize,
    /// Scene file (for the reset filter).
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
}

#[derive(Args, Debug, Clone)]
pub(crate) struct BenchArgs {
    /// Run only the benchmarks whose name contains this.
    #[arg(long)]
    pub(crate) only: Option<String>,
    /// Scale the number of operations (1.0: about a second in all).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1.0)]
    pub(crate) scale: f64,
}

/// `mbsc study --variant`: one variant or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum StudyVariants {
    Nonlinear,
    Linear,
    Both,
}

impl StudyVariants {
    pub(crate) fn variants(self) -> Vec<Variant> {
        match self {
            StudyVariants::Nonlinear => vec![Variant::Nonlinear],
            StudyVariants::Linear => vec![Variant::Linear],
            StudyVariants::Both => vec![Variant::Nonlinear, Variant::Linear],
        }
    }
}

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
    ) -> Result<RunSpec, String> {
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
    /// Which screen to open (and screenshot): menu (the default without --pilot; with
    /// --pilot, the pilot flies the sessions the menu starts), play,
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

fn parse_speed(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    let (lo, hi) = crate::session::playhead::SPEEDS;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(format!("the speed must be between {lo} and {hi}"))
    }
}

fn parse_non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a number of seconds >= 0")),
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
pub(crate) fn parse_png(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    match p.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("png") => Ok(p),
        _ => Err(format!(
            "`{s}`: a screenshot is saved as PNG, so its name must end in .png"
        )),
    }
}

fn parse_window(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--window must be WIDTHxHEIGHT, e.g. 1920x1080 (got `{s}`)");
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
    pub(crate) fn options(&self) -> Result<GameOptions, String> {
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
) -> Result<ModelLibrary, String> {
    let mut lib = ModelLibrary::default();
    match (condition, model) {
        (Condition::UserOnly | Condition::Online, Some(_)) => {
            return Err(format!(
                "--model is not used by the {} condition",
                condition.as_str()
            ));
        }
        (Condition::UserOnly | Condition::Online, None) => return Ok(lib),
        (c, Some(p)) => lib.load(c, p, scene)?,
        (Condition::Individual, None) => {
            return Err("the individual condition needs --model FILE (fit one with `mbsc fit` from this pilot's user-only trials)".into());
        }
        (c, None) => {
            let Some(shipped) = ModelLibrary::shipped_model(c, scene) else {
                return Err(format!(
                    "the {} condition needs a model (pass --model FILE)",
                    c.as_str()
                ));
            };
            let s = shipped?;
            lib.insert_file(c, s.model, s.shown, s.source);
        }
    }
    lib.planner_for(condition, variant, scene)?;
    Ok(lib)
}
