//! The command line's arguments (clap) for the studies, sweeps, analysis, server and bench;
//! [`super::flight_args`] has those of the commands that fly one run.
use crate::error::Result;

pub(crate) use super::values::PeerChoice;
use crate::config::AllocationRule;
use crate::config::Basis;
use crate::config::Condition;
use crate::config::Variant;
use crate::experiment::Shard;
use crate::study::batch::Packing;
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
    #[command(flatten)]
    pub(crate) batching: BatchChoices,
    /// The protocol to fly instead of the scene's (`mbsc calibrate --pilots`: the pilots').
    #[arg(skip)]
    pub(crate) protocol: Option<crate::config::ProtocolConfig>,
}

/// How sessions are packed into Apps: what every command that flies a study takes.
#[derive(Args, Debug, Clone, Default)]
pub(crate) struct BatchChoices {
    /// Sessions flown at once in one App, each a lander of its own, 1 to 1024 (default 16,
    /// docs/performance.md); no byte of the output depends on it.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub(crate) batch: Option<u16>,
    /// What the slot of a finished session does: `refill` (the next session takes it at once)
    /// or `idle` (it waits for the App's other sessions to end).
    #[arg(long, value_enum, default_value_t)]
    pub(crate) packing: Packing,
}

/// Where a run of `study`, `compare`, `power` or `calibrate` goes, one definition for all four
/// ([`TargetArgs::target`] gives the experiment layer's `RunTarget`).
#[derive(Args, Debug, Clone)]
pub(crate) struct TargetArgs {
    /// Output folder, which shards share (a participant's folder is never overwritten).
    /// Default: a new `runs/<command>-<UTC time>` folder.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// `I/M`: this process's share of the run: the items with index % M == I (a study's
    /// participants, a comparison's pilots, the participants then the peers, a power run's
    /// replicates, each generation's candidates of a calibration, whose optimiser state is
    /// replayed from the folder's evaluations).
    #[arg(long)]
    pub(crate) shard: Option<Shard>,
    /// Finish a stopped run in --out: keep its whole items, redo the others (the same files as
    /// an uninterrupted run).
    #[arg(long, requires = "out")]
    pub(crate) resume: bool,
}

impl TargetArgs {
    /// The run's target for `command` (`--out`, or a new folder under `runs/`).
    pub(crate) fn target(&self, command: &str) -> Result<crate::experiment::RunTarget> {
        Ok(crate::experiment::RunTarget {
            out: super::out_or_fresh(self.out.as_ref(), command)?,
            shard: self.shard.unwrap_or_default(),
            resume: self.resume,
        })
    }
}

#[derive(Args, Debug, Clone)]
pub(crate) struct StudyArgs {
    #[arg(long, allow_negative_numbers = true, default_value_t = 16)]
    pub(crate) participants: usize,
    #[command(flatten)]
    pub(crate) choices: StudyChoices,
    #[command(flatten)]
    pub(crate) target: TargetArgs,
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
    /// A fitted population (`population.ron` of `mbsc calibrate --pilots`): the studies'
    /// participants are drawn from it, replicate r from its draw r mod the draws (from its
    /// point estimate when it has none), and the table gives the sample size for 80% power
    /// over the population's uncertainty.
    #[arg(long)]
    pub(crate) population: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) choices: StudyChoices,
    #[command(flatten)]
    pub(crate) target: TargetArgs,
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
    #[command(flatten)]
    pub(crate) target: TargetArgs,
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
    /// The numbers to fit: a targets file (see `assets/targets/paper.ron`, the default: the
    /// paper's success over the blocks, mean Online trial and success eta squared).
    #[arg(long, conflicts_with = "pilots")]
    pub(crate) targets: Option<PathBuf>,
    /// A folder of a lab's pilots (the game's `sessions/`, or the folder `mbsc serve` records
    /// in): the targets are computed from their sessions, each within its standard error, and
    /// the calibration flies the protocol they flew (docs/participants.md).
    #[arg(long)]
    pub(crate) pilots: Option<PathBuf>,
    /// Parameter recovery instead of a fit: for each of these sizes (comma-separated, at least
    /// 4), --replicates studies of simulated pilots drawn from the scene's known population,
    /// flown and fitted as a lab's pilots are, against their true traits.
    #[arg(long, value_delimiter = ',', conflicts_with_all = ["pilots", "targets"])]
    pub(crate) recover: Vec<usize>,
    /// Operator traits held at the scene population's values rather than fitted from each
    /// pilot's sticks (comma-separated trait names; `none` fits every one the fit can). The
    /// default holds the ones a recovery found a lab cannot fit from its pilots.
    #[arg(long, value_delimiter = ',')]
    pub(crate) hold: Option<Vec<String>>,
    /// Bootstrap resamples of each pilot's User Only trials, for the traits' intervals.
    #[arg(long, allow_negative_numbers = true, default_value_t = 100, value_parser = clap::value_parser!(u32).range(2..=10_000))]
    pub(crate) bootstrap: u32,
    /// Populations drawn by the bootstrap over the pilots (`population.ron`'s draws, which
    /// `mbsc power --population` flies).
    #[arg(long, allow_negative_numbers = true, default_value_t = crate::calibrate::hierarchy::DEFAULT_DRAWS as u32, value_parser = clap::value_parser!(u32).range(0..=10_000))]
    pub(crate) draws: u32,
    /// The Expert condition's model (default: the shipped assets/models/expert.ron).
    #[arg(long)]
    pub(crate) expert_model: Option<PathBuf>,
    /// Worker threads, at least 1 (default: the machine's cores); a generation's studies fly on
    /// all of them.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..))]
    pub(crate) threads: Option<u16>,
    #[command(flatten)]
    pub(crate) batching: BatchChoices,
    #[command(flatten)]
    pub(crate) target: TargetArgs,
    /// With --shard: wait for the other shards' candidates of each generation and go on to the
    /// end, instead of stopping after this shard's part of one generation.
    #[arg(long, requires = "shard")]
    pub(crate) wait: bool,
    /// With --wait: give up after this many seconds in which no shard finished a candidate,
    /// naming the missing ones (a stopped shard's work is then finished with --resume).
    #[arg(long, requires = "wait", default_value_t = crate::experiment::wait::DEFAULT_WAIT_SECONDS, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) wait_timeout: u64,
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
