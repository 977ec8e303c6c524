//! Reading a study folder: `<participant>/{intro, nonlinear, linear}/{trials.csv, steps.csv}`,
//! from `mbsc study` or from the game's "Run protocol".
use crate::error::{Error, Result};

use crate::analysis::ergodic::{Ergodic, ErgodicMetric};
use crate::bookkeeping::log::AbortCause;
use crate::bookkeeping::run_folder::{RecordedTrial, read_run_folder};
use crate::config::Named;
use crate::config::online::SampleInput;
use crate::config::{AllocationRule, Basis, Condition, Variant};
use crate::experiment::ParticipantFolder;
use crate::experiment::participant_folder::INTRO;
use crate::learning::data::Trajectory;
use crate::state::{Outcome, Phase};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{LazyLock, OnceLock};
use strum::VariantArray;

/// One recorded trial: its row of `trials.csv` and its rows of `steps.csv`.
#[derive(Debug, Clone)]
pub(crate) struct Trial {
    pub(crate) index: u32,
    pub(crate) condition: Condition,
    pub(crate) phase: Option<Phase>,
    pub(crate) outcome: Outcome,
    /// The MDA rule the trial was flown under (`None` in logs older than the column).
    pub(crate) mda_rule: Option<AllocationRule>,
    /// Why an `aborted` trial was, where recorded (or recovered after a crash).
    pub(crate) aborted_by: Option<AbortCause>,
    pub(crate) x: Vec<[f64; 6]>,
    pub(crate) u: Vec<[f64; 2]>,
    pub(crate) admitted: [u64; 2],
    /// Ticks on which the person held the main engine on (`u1 > 0`) and MDA cut it.
    pub(crate) main_cut: u64,
    /// What the Online learner learned in the trial (Online trials of logs that record it).
    pub(crate) online: Option<OnlineCounts>,
    /// Ticks whose `steps.csv` row holds an autonomy control (`ua1` not empty).
    pub(crate) autonomy_ticks: u64,
    /// The report's ergodic metric of the trial's path, once computed ([`Trial::ergodic`]).
    pub(crate) ergodic: OnceLock<f64>,
}

/// An Online trial's `online_*` columns: the learner, the samples it learned, and how many of
/// them pair the transition with a human input MDA cut on the main and on the side axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OnlineCounts {
    pub(crate) learner: Option<SampleInput>,
    pub(crate) samples: u32,
    pub(crate) cut: [u32; 2],
}

impl Trial {
    pub(crate) fn success(&self) -> bool {
        self.outcome == Outcome::Success
    }

    /// Whether the trial belongs to one of the counterbalanced blocks.
    pub(crate) fn in_block(&self) -> bool {
        matches!(self.phase, Some(Phase::Block(_)))
    }

    /// The trial as learning data.
    pub(crate) fn trajectory(&self) -> Trajectory {
        Trajectory {
            trial: i64::from(self.index),
            x: self.x.clone(),
            u: self.u.clone(),
        }
    }

    /// The goal-relative (x, y) path.
    pub(crate) fn xy(&self) -> Vec<[f64; 2]> {
        self.x.iter().map(|s| [s[0], s[1]]).collect()
    }
}

/// One participant: the introduction and a session per variant (the trials the protocol
/// counts), and what the analysis leaves out.
#[derive(Debug, Clone, Default)]
pub(crate) struct Participant {
    pub(crate) name: String,
    pub(crate) intro: Vec<Trial>,
    pub(crate) sessions: BTreeMap<Variant, Vec<Trial>>,
    /// Restarted attempts and trials recovered after a crash, with the run folder they are in
    /// (`intro`, `nonlinear`, `linear`): listed on their own, in no count or table.
    pub(crate) left_out: Vec<(String, Trial)>,
    /// What reading the folders noted (a cut line left out, a trial recovered).
    pub(crate) notes: Vec<String>,
    /// The participant's H-step errors per basis, once computed (`models::hstep`).
    pub(crate) hstep: OnceLock<Vec<(Basis, Option<Vec<f64>>)>>,
}

impl Trial {
    fn of(t: &RecordedTrial) -> Self {
        let mut admitted = [0; 2];
        let mut main_cut = 0;
        let mut autonomy_ticks = 0;
        for s in &t.steps {
            admitted[0] += u64::from(s.admitted1);
            admitted[1] += u64::from(s.admitted2);
            main_cut += u64::from(s.u1 > 0.0 && s.admitted1 == 0);
            autonomy_ticks += u64::from(s.ua1.is_some());
        }
        let Trajectory { x, u, .. } = t.trajectory();
        Trial {
            index: t.row.trial,
            condition: t.row.condition,
            phase: t.row.phase,
            outcome: t.row.outcome,
            mda_rule: t.row.mda_rule,
            aborted_by: t.row.aborted_by,
            x,
            u,
            admitted,
            main_cut,
            online: t.row.online_samples.map(|samples| OnlineCounts {
                learner: t.row.online_learner,
                samples,
                cut: [
                    t.row.online_cut_main.unwrap_or(0),
                    t.row.online_cut_side.unwrap_or(0),
                ],
            }),
            autonomy_ticks,
            ergodic: OnceLock::new(),
        }
    }

    /// The report's ergodic metric ([`Ergodic::default`]) of the trial's path, computed once
    /// however many analyses read it (`mbsc power` analyses the first n participants for each
    /// size n, and the report each trial under its outcome as well as under all trials).
    pub(crate) fn ergodic(&self) -> f64 {
        static METRIC: LazyLock<ErgodicMetric> =
            LazyLock::new(|| ErgodicMetric::new(Ergodic::default()));
        *self.ergodic.get_or_init(|| METRIC.metric(&self.xy()))
    }
}

/// A run folder read for the analysis: the trials the protocol counts, those it does not
/// (restarted, recovered after a crash), and the reader's notes.
pub(crate) struct RunTrials {
    pub(crate) counted: Vec<Trial>,
    pub(crate) left_out: Vec<Trial>,
    pub(crate) notes: Vec<String>,
}

/// Reads a run folder's `trials.csv` and `steps.csv` (see `bookkeeping::run_folder`).
pub(crate) fn read_run(dir: &Path) -> Result<RunTrials> {
    let run = read_run_folder(dir)?;
    Ok(RunTrials {
        counted: run.counted().map(Trial::of).collect(),
        left_out: run.left_out().map(Trial::of).collect(),
        notes: run.notes,
    })
}

/// Every participant folder under `root`, sorted: the `participant-*` folders `mbsc study`
/// writes, and any folder holding `participant.ron` or `intro/` (people recorded by the game's
/// "Run protocol"; a folder with free play alone is not a participant of the study).
pub(crate) fn participant_dirs(root: &Path) -> Result<Vec<PathBuf>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .map_err(Error::io("read", root))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_dir()
                && (p
                    .file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("participant-"))
                    || ParticipantFolder::is_one(p))
        })
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Err(Error::refused(format!(
            "{} holds no participant folders (the layout `mbsc study --out` and the game's \"Run protocol\" write: a folder per participant with participant.ron and intro/)",
            root.display()
        )));
    }
    Ok(dirs)
}

/// Reads the participant folders `dirs`.
pub(crate) fn read_study(dirs: &[PathBuf]) -> Result<Vec<Participant>> {
    let mut out = Vec::new();
    for d in dirs {
        let mut p = Participant {
            name: d.file_name().unwrap_or_default().to_string_lossy().into(),
            ..Participant::default()
        };
        let mut take = |part: &str| -> Result<Option<Vec<Trial>>> {
            if !d.join(part).is_dir() {
                return Ok(None);
            }
            let r = read_run(&d.join(part))?;
            p.left_out
                .extend(r.left_out.into_iter().map(|t| (part.to_string(), t)));
            p.notes.extend(r.notes);
            Ok(Some(r.counted))
        };
        let intro = take(INTRO)?;
        let mut sessions = BTreeMap::new();
        for &v in Variant::VARIANTS {
            if let Some(t) = take(v.as_str())? {
                sessions.insert(v, t);
            }
        }
        p.intro = intro.unwrap_or_default();
        p.sessions = sessions;
        out.push(p);
    }
    Ok(out)
}

/// How many participants the study's `study.ron` names, when it has one.
pub(crate) fn expected_participants(root: &Path) -> Option<usize> {
    #[derive(serde::Deserialize)]
    struct Head {
        participants: usize,
    }
    let text = std::fs::read_to_string(root.join("study.ron")).ok()?;
    ron::Options::default()
        .from_str::<Head>(&text)
        .ok()
        .map(|h| h.participants)
}

/// The variants a study should hold: those its `study.ron` names, else every variant some
/// participant has.
pub(crate) fn expected_variants(root: &Path, dirs: &[PathBuf]) -> Vec<Variant> {
    #[derive(serde::Deserialize)]
    struct Head {
        variants: Vec<String>,
    }
    let named = std::fs::read_to_string(root.join("study.ron"))
        .ok()
        .and_then(|t| ron::Options::default().from_str::<Head>(&t).ok());
    Variant::VARIANTS
        .iter()
        .copied()
        .filter(|v| match &named {
            Some(h) => h.variants.iter().any(|n| n == v.as_str()),
            None => dirs.iter().any(|d| d.join(v.as_str()).is_dir()),
        })
        .collect()
}

/// An MDA rule trials were flown with (`None`: logs older than the `mda_rule` column); in
/// `stats.json` by its name, or `unrecorded`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RuleUsed(pub(crate) Option<AllocationRule>);

impl RuleUsed {
    pub(crate) fn name(self) -> &'static str {
        self.0.map_or("unrecorded", AllocationRule::as_str)
    }
}

impl serde::Serialize for RuleUsed {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The MDA rules the study's trials under an autonomy were flown with, each once, by name.
pub(crate) fn rules_used(people: &[Participant]) -> Vec<RuleUsed> {
    let mut rules: Vec<RuleUsed> = people
        .iter()
        .flat_map(|p| p.sessions.values().flatten())
        .filter(|t| t.condition != Condition::UserOnly)
        .map(|t| RuleUsed(t.mda_rule))
        .collect();
    rules.sort_by_key(|r| r.name());
    rules.dedup();
    rules
}

/// The offline conditions in the paper's order.
pub(crate) const OFFLINE: [Condition; 4] = [
    Condition::UserOnly,
    Condition::Individual,
    Condition::General,
    Condition::Expert,
];
/// The model sources whose agreement the paper compares (Online is not among them).
pub(crate) const SOURCES: [Condition; 3] =
    [Condition::Individual, Condition::General, Condition::Expert];
/// Every condition of a session: the offline ones and Online.
pub(super) const ALL_FIVE: [Condition; 5] = [
    Condition::UserOnly,
    Condition::Individual,
    Condition::General,
    Condition::Expert,
    Condition::Online,
];

/// One variant's data: each participant's trials of that variant.
pub(crate) struct VariantData<'a> {
    pub(crate) variant: Variant,
    pub(crate) sessions: Vec<&'a [Trial]>,
    /// The participants' folder names, one per session.
    pub(crate) names: Vec<&'a str>,
}

/// The Online learners the study's Online trials were flown with, each once (`None`: logs
/// older than the `online_learner` column).
pub(crate) fn learners_used(people: &[Participant]) -> Vec<Option<SampleInput>> {
    let mut used: Vec<Option<SampleInput>> = people
        .iter()
        .flat_map(|p| p.sessions.values().flatten())
        .filter(|t| t.condition == Condition::Online)
        .map(|t| t.online.and_then(|o| o.learner))
        .collect();
    used.sort_by_key(|l| l.map(|l| l as u8));
    used.dedup();
    used
}

/// The trials of `condition` in the counterbalanced blocks.
pub(crate) fn block_trials(s: &[Trial], condition: Condition) -> impl Iterator<Item = &Trial> {
    s.iter()
        .filter(move |t| t.condition == condition && t.in_block())
}
