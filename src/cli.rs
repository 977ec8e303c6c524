//! The command line: `mbsc [play]` opens the game, `mbsc simulate` runs headless.

use crate::allocation::mda::MdaRule;
use crate::app::{self, RunSpec};
use crate::autonomy::alone::AutonomyPilot;
use crate::autonomy::planner::Variant;
use crate::bookkeeping::log::{RunWriter, write_new_file};
use crate::condition::Condition;
use crate::condition::library::ModelLibrary;
use crate::config::SceneConfig;
use crate::input::roster::SCRIPTED_PILOTS;
use crate::learning::basis::Basis;
use crate::learning::data::{Trajectory, read_trajectories};
use crate::learning::koopman::horizon_errors;
use crate::learning::model_file::LearnedModel;
use crate::session::options::{GameOptions, StartScreen};
use crate::state::Scene;
use crate::study::participant::named_pilot;
use crate::study::participant::{PARTICIPANT_PILOT_PREFIX, participant_index};
use crate::terminal::say;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "mbsc",
    version,
    about = "Model-based shared control of a simulated lunar lander"
)]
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
    /// Fit a Koopman model to trajectory CSV files (SPEC section 10 format).
    Fit(FitArgs),
    /// Print a model's H-step (x, y) prediction error on trajectory data as CSV.
    Predict(PredictArgs),
    /// Time the hot paths; prints one JSON object per line.
    Bench(BenchArgs),
    /// Run the study protocol headless with simulated participants.
    Study(StudyArgs),
    /// Analyse study logs (from people or simulation): report.md, stats.json, figures.
    Report(ReportArgs),
}

#[derive(Args, Debug, Clone)]
pub struct StudyArgs {
    #[arg(long, default_value_t = 16)]
    pub participants: usize,
    #[arg(long, value_enum, default_value_t = StudyVariants::Nonlinear)]
    pub variant: StudyVariants,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder (shards may share it; a participant's folder is never overwritten).
    /// Default: a new `runs/study-<UTC time>` folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// `I/M`: run only the participants with index % M == I.
    #[arg(long)]
    pub shard: Option<String>,
    /// Scene file: physics, timing, MDA rule, and the `protocol` numbers.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// The Expert condition's model (default: the shipped assets/models/expert.ron).
    #[arg(long)]
    pub expert_model: Option<PathBuf>,
    /// MDA rule (default: the scene's, which is SPEC 7's per-axis rule of the authors' code;
    /// `inner-product` is the paper's printed Algorithm 1).
    #[arg(long, value_enum)]
    pub rule: Option<MdaRule>,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(Args, Debug, Clone)]
pub struct ReportArgs {
    /// A study folder (`mbsc study --out`), or a folder of people's sessions in the same layout.
    #[arg(long = "in")]
    pub input: PathBuf,
    /// Folder for report.md, stats.json and the figures; it must not exist yet.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug, Clone)]
pub struct FitArgs {
    /// Trajectory CSV file(s): `steps.csv` of a run, or any file in SPEC section 10's format.
    #[arg(long, required = true)]
    pub data: Vec<PathBuf>,
    /// Observables: nonlinear (25) or linear (9). A nonlinear model also carries the linear model
    /// of the same data for the near-goal LQR hand-over.
    #[arg(long, value_enum, default_value_t = Basis::Nonlinear)]
    pub basis: Basis,
    /// Model file to write (RON); it must not exist yet.
    #[arg(long)]
    pub out: PathBuf,
    /// Scene file: its physics step is the tick the model is learned at.
    #[arg(long)]
    pub scene: Option<PathBuf>,
}

#[derive(Args, Debug, Clone)]
pub struct PredictArgs {
    #[arg(long)]
    pub model: PathBuf,
    #[arg(long, required = true)]
    pub data: Vec<PathBuf>,
    /// Largest horizon H (ticks).
    #[arg(long, default_value_t = 30)]
    pub horizon: usize,
    /// Scene file (for the reset filter).
    #[arg(long)]
    pub scene: Option<PathBuf>,
}

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Run only the benchmarks whose name contains this.
    #[arg(long)]
    pub only: Option<String>,
    /// Scale the number of operations (1.0: about a second in all).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
}

/// `mbsc study --variant`: one variant or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StudyVariants {
    Nonlinear,
    Linear,
    Both,
}

impl StudyVariants {
    fn variants(self) -> Vec<Variant> {
        match self {
            StudyVariants::Nonlinear => vec![Variant::Nonlinear],
            StudyVariants::Linear => vec![Variant::Linear],
            StudyVariants::Both => vec![Variant::Nonlinear, Variant::Linear],
        }
    }
}

/// The shared-control choices both `play` and `simulate` take.
#[derive(Args, Debug, Clone)]
pub struct SharedArgs {
    /// Experimental condition.
    #[arg(long, value_enum, default_value_t = Condition::UserOnly)]
    pub condition: Condition,
    /// Variant: nonlinear (25 functions + SAC) or linear (9 functions + LQR).
    #[arg(long, value_enum, default_value_t = Variant::Nonlinear)]
    pub variant: Variant,
    /// Model file for the condition (default: assets/models/expert.ron for expert,
    /// assets/models/general.ron for general; individual needs one).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// MDA rule (default: the scene's, which is SPEC 7's per-axis rule of the authors' code;
    /// `inner-product` is the paper's printed Algorithm 1).
    #[arg(long, value_enum)]
    pub rule: Option<MdaRule>,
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
    pub fn spec(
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
    /// Which screen to open (and screenshot): menu (the default without --pilot), play,
    /// overlay (play with the experimenter overlay and the trail on), or pause (play, then the
    /// pause menu before the screenshot).
    #[arg(long, value_enum)]
    pub screen: Option<StartScreen>,
    /// Window size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_window)]
    pub window: (u32, u32),
    /// Folder for this session's logs (default: a new folder under runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of the session's trials.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub shared: SharedArgs,
}

#[derive(Args, Debug, Clone)]
pub struct SimulateArgs {
    /// Scripted pilot (expert, idle, flip, drift, hover, human, noisy, laggy), `participant-K`
    /// (simulated participant K of the population drawn with --seed, as `mbsc study` draws it),
    /// or `autonomy` (the condition's planner flying by itself, a baseline).
    #[arg(long, value_parser = parse_simulate_pilot)]
    pub pilot: String,
    /// Number of trials.
    #[arg(long, default_value_t = 10)]
    pub trials: u32,
    /// Run seed: the same seed gives byte-identical files.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder; it must not exist yet. Default: a new `runs/simulate-<UTC time>` folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Scene file (RON); the study's values when omitted.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Give up after this many ticks in all.
    #[arg(long, default_value_t = 10_000_000)]
    pub max_ticks: u64,
    #[command(flatten)]
    pub shared: SharedArgs,
}

/// `mbsc simulate --pilot autonomy`: the planner of `--condition` flies alone.
pub const AUTONOMY_PILOT: &str = "autonomy";

/// `1280x720` -> (1280, 720).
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
    pub fn options(&self) -> Result<GameOptions, String> {
        let scene = load_scene(self.scene.as_ref())?;
        Ok(GameOptions {
            spec: self.shared.spec(scene, self.seed, None)?,
            pilot: self.pilot.clone(),
            screenshot: self.screenshot.clone(),
            frames: self.frames,
            screen: self.screen,
            window: self.window,
            out: self.out.clone(),
        })
    }
}

/// A pilot name `simulate` knows, or a message listing them.
fn parse_simulate_pilot(name: &str) -> Result<String, String> {
    let known = SCRIPTED_PILOTS.contains(&name)
        || name == AUTONOMY_PILOT
        || participant_index(name).is_some();
    if known {
        Ok(name.to_string())
    } else {
        Err(format!(
            "unknown pilot `{name}`; choose one of: {}, {AUTONOMY_PILOT}, {PARTICIPANT_PILOT_PREFIX}K (K = 0, 1, ...)",
            SCRIPTED_PILOTS.join(", ")
        ))
    }
}

/// A line saying that the run used the paper's printed MDA rule, or nothing for the default.
fn rule_notice(scene: &SceneConfig) -> String {
    scene
        .allocation
        .rule
        .notice()
        .map_or_else(String::new, |n| format!("note: {n}\n"))
}

/// `--rule`, when given, overrides the scene's MDA rule.
fn set_rule(scene: &mut SceneConfig, rule: Option<MdaRule>) {
    if let Some(r) = rule {
        scene.allocation.rule = r;
    }
}

/// Load the scene named on the command line, or the study's defaults.
fn load_scene(path: Option<&PathBuf>) -> Result<SceneConfig, String> {
    SceneConfig::load_or_default(path.map(PathBuf::as_path)).map_err(|e| e.to_string())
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
        Some(Command::Simulate(a)) => simulate(&a),
        Some(Command::Fit(a)) => fit(&a),
        Some(Command::Predict(a)) => predict(&a),
        Some(Command::Bench(a)) => crate::bench::run(a.only.as_deref(), a.scale),
        Some(Command::Study(a)) => study(&a),
        Some(Command::Report(a)) => crate::analysis::report::run(&a.input, &a.out),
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
    if a.trials == 0 {
        return Err("--trials must be at least 1".into());
    }
    let mut spec = a.shared.spec(scene, a.seed, Some(a.trials))?;
    let pilot: Box<dyn crate::input::pilot::Pilot> = if a.pilot == AUTONOMY_PILOT {
        // The condition's planner flies alone, under User Only.
        let c = spec.condition;
        if matches!(c, Condition::UserOnly | Condition::Online) {
            return Err(format!(
                "--pilot {AUTONOMY_PILOT} flies a condition's model by itself: pick --condition individual, general or expert (got {})",
                c.as_str()
            ));
        }
        let planner = spec.models.planner_for(c, spec.variant, &spec.scene)?;
        let source = a
            .shared
            .model
            .as_ref()
            .and_then(|m| m.file_stem())
            .map_or_else(
                || c.as_str().to_string(),
                |s| s.to_string_lossy().into_owned(),
            );
        spec.condition = Condition::UserOnly;
        Box::new(AutonomyPilot::new(planner, &source, spec.variant))
    } else {
        named_pilot(&a.pilot, &spec.scene, a.seed)?
    };
    let out = out_or_fresh(a.out.as_ref(), "simulate")?;
    let writer = RunWriter::create(&out)?;
    let mut app = app::headless_app(&spec);
    app::set_pilot(&mut app, pilot);
    app::set_writer(&mut app, writer);
    let report = app::run_to_end(&mut app, a.max_ticks)?;
    say(&format!(
        "{}; wrote {}\n{}",
        report.summary(),
        out.display(),
        rule_notice(&spec.scene)
    ));
    Ok(())
}

/// `--out` as given, or a new folder `runs/<prefix>-<UTC time>`.
fn out_or_fresh(out: Option<&PathBuf>, prefix: &str) -> Result<PathBuf, String> {
    match out {
        Some(o) => Ok(o.clone()),
        None => crate::bookkeeping::log::fresh_dir(std::path::Path::new("runs"), prefix),
    }
}

/// Parses `I/M`.
fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard must be I/M with 0 <= I < M (got `{s}`)");
    let (i, m) = s.split_once('/').ok_or_else(bad)?;
    let (i, m): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        m.trim().parse().map_err(|_| bad())?,
    );
    if m == 0 || i >= m {
        return Err(bad());
    }
    Ok((i, m))
}

/// `mbsc study`.
pub fn study(a: &StudyArgs) -> Result<(), String> {
    use std::io::IsTerminal;
    let mut scene = load_scene(a.scene.as_ref())?;
    set_rule(&mut scene, a.rule);
    if a.participants == 0 {
        return Err("--participants must be at least 1".into());
    }
    let variants = a.variant.variants();
    let shard = a
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()?
        .unwrap_or((0, 1));
    let out = out_or_fresh(a.out.as_ref(), "study")?;
    let expert_path = a
        .expert_model
        .clone()
        .or_else(|| ModelLibrary::shipped_path(Condition::Expert))
        .unwrap_or_default();
    let expert = LearnedModel::load_for_tick(&expert_path, scene.physics.dt)?;
    let protocol = scene.protocol.clone();
    protocol.validate()?;
    let spec = crate::study::runner::StudySpec {
        population: scene.population,
        protocol,
        scene,
        participants: a.participants,
        variants,
        seed: a.seed,
        out: out.clone(),
        shard,
        expert_model: expert,
        expert_origin: expert_path.display().to_string(),
        threads: a
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        progress: std::io::stderr().is_terminal(),
    };
    let t0 = std::time::Instant::now();
    let ran = crate::study::runner::run(&spec)?;
    say(&format!(
        "ran {} participants ({}) x {} variant(s) in {:.1} s; wrote {}\n",
        ran.len(),
        if shard.1 > 1 {
            format!("shard {}/{}", shard.0, shard.1)
        } else {
            "all".into()
        },
        spec.variants.len(),
        t0.elapsed().as_secs_f64(),
        out.display()
    ));
    say(&rule_notice(&spec.scene));
    Ok(())
}

/// Reads every `--data` file.
fn read_data(paths: &[PathBuf]) -> Result<Vec<Trajectory>, String> {
    let mut all = Vec::new();
    for p in paths {
        all.extend(read_trajectories(p)?);
    }
    Ok(all)
}

/// `mbsc fit`.
pub fn fit(a: &FitArgs) -> Result<(), String> {
    let scene = load_scene(a.scene.as_ref())?;
    let basis = a.basis;
    if a.out.exists() {
        return Err(format!(
            "{} exists; a model file is never overwritten",
            a.out.display()
        ));
    }
    let data = read_data(&a.data)?;
    let jump = scene.learning.reset_jump;
    let source = a.data.iter().map(|p| p.display().to_string()).collect();
    let learned = LearnedModel::fit(basis, &data, jump, scene.physics.dt, source);
    if learned.model.samples == 0 {
        return Err("the data hold no transitions to learn from".into());
    }
    if !learned.model.is_finite() {
        return Err("the fit gave a model with non-finite entries".into());
    }
    let err = horizon_errors(&learned.model, &data, 1, jump);
    write_new_file(&a.out, &learned.to_ron_string())?;
    say(&format!(
        "fitted a {basis} model on {} transitions of {} trials; one-step (x, y) error on the data {:.2e} m; wrote {}\n",
        learned.model.samples,
        data.len(),
        err[0].mean,
        a.out.display()
    ));
    Ok(())
}

/// `mbsc predict`.
pub fn predict(a: &PredictArgs) -> Result<(), String> {
    let scene = load_scene(a.scene.as_ref())?;
    if a.horizon == 0 {
        return Err("--horizon must be at least 1".into());
    }
    let m = LearnedModel::load(&a.model)?;
    let data = read_data(&a.data)?;
    let rows = horizon_errors(&m.model, &data, a.horizon, scene.learning.reset_jump);
    let mut out = String::from("h,mean_error_m,var_error_m2\n");
    for r in rows {
        out.push_str(&format!("{},{:e},{:e}\n", r.h, r.mean, r.var));
    }
    say(&out);
    Ok(())
}

/// The model library for a run: `model` (if given) for `condition`, else the shipped model
/// for it. Refuses, before anything runs, a condition whose model is missing or unusable.
pub fn models_for(
    condition: Condition,
    variant: Variant,
    model: Option<&PathBuf>,
    scene: &SceneConfig,
) -> Result<ModelLibrary, String> {
    let scene = Scene(scene.clone());
    let mut lib = ModelLibrary::default();
    match (condition, model) {
        (Condition::UserOnly | Condition::Online, Some(_)) => {
            return Err(format!(
                "--model is not used by the {} condition",
                condition.as_str()
            ));
        }
        (Condition::UserOnly | Condition::Online, None) => return Ok(lib),
        (c, Some(p)) => lib.load(c, p, &scene)?,
        (Condition::Individual, None) => {
            return Err("the individual condition needs --model FILE (fit one with `mbsc fit` from this pilot's user-only trials)".into());
        }
        (c, None) => {
            let p = ModelLibrary::shipped_path(c).unwrap_or_default();
            if !p.exists() {
                return Err(format!(
                    "the {} condition needs a model: {} does not exist (pass --model FILE)",
                    c.as_str(),
                    p.display()
                ));
            }
            lib.load(c, &p, &scene)?;
        }
    }
    lib.planner_for(condition, variant, &scene)?;
    Ok(lib)
}

/// `mbsc play`.
#[cfg(feature = "gui")]
pub fn play(a: PlayArgs) -> Result<(), String> {
    crate::view::game::run(a.options()?)
}

#[cfg(not(feature = "gui"))]
pub fn play(_a: PlayArgs) -> Result<(), String> {
    Err(
        "this mbsc was built without the `gui` feature; rebuild with default features to play"
            .into(),
    )
}
