//! `mbsc compare`: every allocation rule flown by the same pilots.
//!
//! The simulated participants go through the study's introduction (training and data
//! collection, User Only), which depends only on the seed and the participant's index, exactly
//! as `mbsc study` runs it. Then each rule flies `trials` trials of one condition, each from the
//! same post-introduction participant (the same practice, the same trial seeds), so the rules
//! are compared within participants. The peers' pilots (`noisy`, `laggy`) fly the same trials
//! under every rule too.
//!
//! Layout of DIR: `compare.ron` (the parameters), `participant-XX/<rule>/` and
//! `peer-<pilot>/<rule>/`, each with `steps.csv` and `trials.csv`; then the report,
//! `compare.md`, `compare.json` and the figures ([`summary`]).
use crate::error::{Error, Result};

pub(crate) mod summary;

use crate::app::RunSpec;
use crate::bookkeeping::log::{TrialRow, read_rows};
use crate::bookkeeping::writer::RunWriter;
use crate::condition::library::ModelLibrary;
use crate::config::Condition;
use crate::config::Named;
use crate::config::Variant;
use crate::config::{AllocationRule, SceneConfig};
use crate::experiment::RunFolder;
use crate::experiment::command_folder::RunKind;
use crate::experiment::participant_folder::simulated_name;
use crate::input::pilot::Pilot;
use crate::input::roster::{ScriptedPilot, scripted_pilot};
use crate::learning::model_file::ModelSource;
use crate::seed;
use crate::study::batch::{self, Session, Until, Waiting};
use crate::study::intro::{Intro, run_intros};
use crate::study::runner::{fit_models, general_sources};
use crate::study::spec::StudySpec;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `mbsc compare`: `compare.ron`, `participant-XX/<rule>/`, `peer-<pilot>/<rule>/`, the report.
pub(crate) const COMPARE_RUN: RunKind = RunKind {
    command: "compare",
    noun: "comparison",
    parameters: "compare.ron",
    entries: &[
        "participant-*",
        "peer-*",
        "compare.md",
        "compare.json",
        "*.png",
    ],
};

/// The peers' pilots (the published shared-autonomy work's), flown beside the participants.
pub const PEERS: [ScriptedPilot; 2] = [ScriptedPilot::Noisy, ScriptedPilot::Laggy];

/// Everything a comparison needs.
#[derive(Debug, Clone)]
pub struct CompareSpec {
    /// The study the participants come from (scene, population, size, seed, the Expert model,
    /// the variant: the first of the setup's) and the comparison's run folder.
    pub study: StudySpec,
    pub rules: Vec<AllocationRule>,
    /// The condition every rule flies (its model and planner).
    pub condition: Condition,
    /// Trials per rule and pilot.
    pub trials: u32,
    /// The peers flown beside the participants.
    pub peers: Vec<ScriptedPilot>,
}

/// One pilot's runs: participant `q`, or a peer.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Unit {
    Participant(usize),
    Peer(ScriptedPilot),
}

impl Unit {
    /// The unit's folder name.
    pub fn folder(&self) -> String {
        match self {
            Unit::Participant(q) => simulated_name(*q),
            Unit::Peer(p) => format!("peer-{p}"),
        }
    }
}

/// Every unit of the comparison, in order: the participants, then the peers.
pub fn units(spec: &CompareSpec) -> Vec<Unit> {
    (0..spec.study.participants)
        .map(Unit::Participant)
        .chain(spec.peers.iter().copied().map(Unit::Peer))
        .collect()
}

fn variant(spec: &CompareSpec) -> Variant {
    spec.study
        .setup
        .variants
        .first()
        .copied()
        .unwrap_or(Variant::Nonlinear)
}

/// The scene a rule's trials fly: the study's (with its trial cap) under `rule`.
fn rule_scene(spec: &CompareSpec, rule: AllocationRule) -> SceneConfig {
    let mut s = spec.study.setup.trial_scene();
    s.allocation.rule = rule;
    s
}

/// `DIR/compare.ron`: the comparison's parameters; every shard and resume must match them.
#[derive(Serialize)]
struct CompareFile<'a> {
    participants: usize,
    seed: u64,
    variant: &'static str,
    condition: &'static str,
    trials: u32,
    rules: Vec<&'static str>,
    peers: Vec<&'static str>,
    expert_model: &'a ModelSource,
    scene_blake3: String,
    scene: &'a SceneConfig,
}

/// Whether a rule's folder holds all its trials (trials.csv has `trials` rows).
pub fn rule_done(dir: &Path, trials: u32) -> bool {
    read_rows::<TrialRow<f64>>(&dir.join("trials.csv")).is_ok_and(|r| r.len() == trials as usize)
}

/// Whether every rule of `unit` is whole.
pub fn unit_done(spec: &CompareSpec, unit: &Unit) -> bool {
    let dir = spec.study.target.out.join(unit.folder());
    spec.rules
        .iter()
        .all(|r| rule_done(&dir.join(r.as_str()), spec.trials))
}

/// The library a participant's trials fly with: its Individual model (its own data), General
/// (the next novices' data), Expert (shipped), fitted as the study fits them.
fn participant_models(
    spec: &CompareSpec,
    q: usize,
    intros: &BTreeMap<usize, Intro>,
) -> ModelLibrary {
    let (individual, general, _) = fit_models(&spec.study, q, intros);
    let mut lib = spec.study.setup.expert_library();
    lib.insert(Condition::Individual, individual, "individual");
    if let Some(g) = general {
        lib.insert(Condition::General, g, "general");
    }
    lib
}

/// `trials` trials of `condition` under `rule` with `pilot`, from trial `first` of the run
/// seeded `run_seed`, logged to `dir`, as a session.
#[allow(clippy::too_many_arguments)]
fn session<'a>(
    spec: &CompareSpec,
    rule: AllocationRule,
    condition: Condition,
    models: &ModelLibrary,
    pilot: Box<dyn Pilot>,
    name: &str,
    run_seed: u64,
    first: u32,
    dir: &Path,
    done: impl FnOnce() + Send + 'a,
) -> Result<Session<'a>> {
    let mut rs = RunSpec::new(rule_scene(spec, rule), run_seed, Some(spec.trials));
    rs.condition = condition;
    rs.variant = variant(spec);
    rs.models = models.clone();
    rs.first_trial = first;
    Ok(Session {
        spec: rs,
        pilot,
        pilot_name: name.to_string(),
        writer: Some(RunWriter::create(dir)?),
        archive: false,
        protocol: None,
        until: Until::LastTrial,
        tick_limit: u64::from(spec.trials) * 7000,
        done: Box::new(move |_| {
            done();
            Ok(())
        }),
    })
}

/// The peers' condition: the participants' when it needs no participant's data, else Expert.
pub fn peer_condition(condition: Condition) -> Condition {
    match condition {
        Condition::Individual | Condition::General => Condition::Expert,
        c => c,
    }
}

/// Opens the comparison's folder, refusing one of other parameters.
fn open_folder(spec: &CompareSpec) -> crate::error::Result<RunFolder<'_>> {
    let s = &spec.study;
    let file = CompareFile {
        participants: s.participants,
        seed: s.seed,
        variant: variant(spec).as_str(),
        condition: spec.condition.as_str(),
        trials: spec.trials,
        rules: spec.rules.iter().map(|r| r.as_str()).collect(),
        peers: spec.peers.iter().map(|p| p.as_str()).collect(),
        expert_model: &s.setup.expert.source,
        scene_blake3: s.scene().content_hash(),
        scene: s.scene(),
    };
    RunFolder::open(
        &COMPARE_RUN,
        &s.target,
        &file,
        "a comparison with other parameters (participants, seed, rules, condition, trials, peers, model or scene)",
        s.setup.expert_check(),
    )
}

/// The introductions `mine` need: their participants', and their General sources'.
fn intros_needed(spec: &CompareSpec, mine: &[Unit]) -> Vec<usize> {
    let s = &spec.study;
    let mut needed: Vec<usize> = Vec::new();
    for u in mine {
        if let Unit::Participant(q) = u {
            needed.push(*q);
            needed.extend(general_sources(
                *q,
                s.participants,
                s.protocol().general_novices,
            ));
        }
    }
    needed.sort_unstable();
    needed.dedup();
    needed
}

/// Runs this shard's units not yet whole; returns them.
pub fn run(spec: &CompareSpec) -> crate::error::Result<Vec<Unit>> {
    let s = &spec.study;
    let folder = open_folder(spec)?;
    let mine = folder.pending(
        units(spec),
        |u| s.target.out.join(u.folder()),
        |u| unit_done(spec, u),
    )?;
    let needed = intros_needed(spec, &mine);
    let jobs: Vec<(Unit, AllocationRule)> = mine
        .iter()
        .flat_map(|u| spec.rules.iter().map(move |&r| (u.clone(), r)))
        .collect();
    let bar = crate::terminal::progress_bar(
        s.setup.progress,
        (needed.len() + jobs.len()) as u64,
        "{bar:40} {pos}/{len} sessions {elapsed} {msg}",
    );
    let intros = run_intros(s, needed, |_| Ok(None), &bar)?;
    let libraries: BTreeMap<usize, _> = (mine.iter())
        .filter_map(|u| {
            if let Unit::Participant(q) = u {
                Some(*q)
            } else {
                None
            }
        })
        .map(|q| (q, participant_models(spec, q, &intros)))
        .collect();
    let peer_models = s.setup.expert_library();
    let (intros, libraries, peer_models, bar) = (&intros, &libraries, &peer_models, &bar);
    let waiting = |unit: Unit, rule: AllocationRule| -> Waiting {
        Box::new(move || {
            let dir = rule_dir(&s.target.out, &unit, rule);
            let done = move || bar.inc(1);
            let flight = match &unit {
                Unit::Participant(q) => {
                    let intro = &intros[q];
                    let models = &libraries[q];
                    if models.get(spec.condition).is_none() && spec.condition != Condition::Online {
                        return Err(Error::config(format!(
                            "the {} condition has no model for participant {q} (run at least 2 participants)",
                            spec.condition.as_str()
                        )));
                    }
                    session(
                        spec,
                        rule,
                        spec.condition,
                        models,
                        Box::new(intro.pilot.clone()),
                        &unit.folder(),
                        seed::session_seed(s.seed, seed::Session::Simulated(*q)),
                        intro.next_trial,
                        &dir,
                        done,
                    )?
                }
                Unit::Peer(p) => session(
                    spec,
                    rule,
                    peer_condition(spec.condition),
                    peer_models,
                    scripted_pilot(*p, s.scene()),
                    &unit.folder(),
                    seed::peer_seed(s.seed, p.as_str()),
                    0,
                    &dir,
                    done,
                )?,
            };
            Ok(Some(flight))
        })
    };
    // A rule is the scene's: each rule's sessions fly in Apps of their own.
    for &rule in &spec.rules {
        let sessions: Vec<Waiting> = jobs
            .iter()
            .filter(|(_, r)| *r == rule)
            .map(|(u, r)| waiting(u.clone(), *r))
            .collect();
        batch::fly(&rule_scene(spec, rule), sessions, s.setup.batching())?;
    }
    bar.finish_and_clear();
    Ok(mine)
}

/// The folder a unit's rule was flown into.
pub fn rule_dir(out: &Path, unit: &Unit, rule: AllocationRule) -> PathBuf {
    out.join(unit.folder()).join(rule.as_str())
}
