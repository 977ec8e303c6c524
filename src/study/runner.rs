//! `mbsc study`: every simulated participant through the protocol, headless.
//!
//! Per participant the session is run in two stages: the introduction (training and data
//! collection, User Only, the same for both variants) and, per variant, the conditions (the
//! Latin-square blocks, then Online). The Individual model is fitted on the participant's own
//! data-collection trials, the General model on the next `general_novices` participants'
//! (wrapping around the population), the Expert model is the shipped expert model. A
//! participant's introduction depends only on the study seed and its index, so a shard
//! recomputes the introductions of the neighbours it needs without writing them.
//!
//! Layout of DIR: `participant-XX/{participant.ron, intro/, models/, nonlinear/, linear/}`; each
//! of `intro/`, `nonlinear/`, `linear/` holds `steps.csv` and `trials.csv`.

use super::follower::{ProtocolFollowerPlugin, ProtocolRun};
use super::participant::{Participant, ParticipantParams, participant_pilot};
use super::protocol::{Phase, Protocol};
use crate::app::{self, RunSpec};
use crate::bookkeeping::log::{RunWriter, claim_parameters, trajectory, write_new_file};
use crate::bookkeeping::trial::RunLog;
use crate::condition::library::ModelLibrary;
use crate::config::Basis;
use crate::config::Condition;
use crate::config::Named;
use crate::config::PopulationConfig;
use crate::config::ProtocolConfig;
use crate::config::SceneConfig;
use crate::config::Variant;
use crate::input::pilot::Pilot;
use crate::learning::data::Trajectory;
use crate::learning::model_file::{LearnedModel, ModelSource};
use crate::seed;
use crate::state::TrialState;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// A study trial has no time limit, as the authors' code ran it (`shared/PEOPLE.md`); this
/// safety cap (2 minutes of simulated time, 10 minutes of the participant's) ends a trial as
/// `timeout` unless the scene sets its own limit, so a simulated pilot that hovers just outside
/// the goal cannot stall a study. The report counts the trials that reach it.
pub const STUDY_TIMEOUT_TICKS: u32 = 6000;

/// Everything a study run needs.
#[derive(Debug, Clone)]
pub struct StudySpec {
    pub scene: SceneConfig,
    pub protocol: ProtocolConfig,
    pub population: PopulationConfig,
    pub participants: usize,
    pub variants: Vec<Variant>,
    pub seed: u64,
    pub out: PathBuf,
    /// `(i, m)`: run only participants with `index % m == i`.
    pub shard: (usize, usize),
    pub expert_model: LearnedModel,
    /// Where the expert model was read, for people (never recorded: paths differ by machine).
    pub expert_origin: String,
    /// The expert model by content, as the records name it.
    pub expert_source: ModelSource,
    pub threads: usize,
    pub progress: bool,
    /// Finish a killed study in `out`: keep whole participants, redo the others.
    pub resume: bool,
}

/// What the introduction left: the participant (with its practice), its data-collection
/// trajectories, and where the trial counter stands.
#[derive(Clone)]
pub struct Intro {
    pub params: ParticipantParams,
    pub pilot: Participant,
    pub data: Vec<Trajectory>,
    pub next_trial: u32,
    pub training_trials: u32,
}

/// A pilot shared with the runner, so its practice carries from one stage to the next.
struct SharedPilot(Arc<Mutex<Participant>>);

impl Pilot for SharedPilot {
    fn name(&self) -> &str {
        "participant"
    }
    fn reset(&mut self, s: u64) {
        self.0.lock().expect("pilot lock").reset(s);
    }
    fn command(&mut self, x: &[f64; 6]) -> [f64; 2] {
        self.0.lock().expect("pilot lock").command(x)
    }
}

/// A participant's session seed: the introduction's and the conditions' trials draw from it.
pub fn session_seed(study_seed: u64, index: usize) -> u64 {
    seed::mix64(seed::trial_seed(study_seed, index as u32) ^ 0x5345_5353)
}

/// The scene a study's trials fly: the given one, with [`STUDY_TIMEOUT_TICKS`] as the cap
/// unless it sets its own.
pub fn study_scene(scene: &SceneConfig) -> SceneConfig {
    let mut s = scene.clone();
    if s.trial.timeout_ticks.is_none() {
        s.trial.timeout_ticks = Some(STUDY_TIMEOUT_TICKS);
    }
    s
}

/// A headless app for a participant's session, with the protocol follower.
fn session_app(spec: &RunSpec) -> bevy::prelude::App {
    app::headless_app_with(spec, |a| {
        a.add_plugins(ProtocolFollowerPlugin);
    })
}

/// Runs `protocol` in `app` (the follower feeds it and sets each trial's condition and phase)
/// until `stop(phase)`.
fn drive(
    app: &mut bevy::prelude::App,
    protocol: Protocol,
    stop: impl Fn(Phase) -> bool,
    tick_limit: u64,
) -> Result<(), String> {
    ProtocolRun::begin_in(app.world_mut(), protocol);
    for _ in 0..tick_limit {
        if stop(app.world().resource::<ProtocolRun>().protocol.phase) {
            return Ok(());
        }
        app.update();
        if let Some(e) = app.world().resource::<RunLog>().first_error() {
            return Err(e);
        }
    }
    Err(format!(
        "the session did not finish within {tick_limit} ticks"
    ))
}

/// The introduction of participant `q`: training and data collection, logged to `writer`.
pub fn run_intro(spec: &StudySpec, q: usize, writer: Option<RunWriter>) -> Result<Intro, String> {
    let scene = study_scene(&spec.scene);
    let params = spec.population.participant(spec.seed, q);
    let pilot = Arc::new(Mutex::new(participant_pilot(&scene, params, q)));
    let protocol = Protocol::new(spec.protocol.clone(), q, scene.timing.ticks_per_second);
    let mut app = session_app(&RunSpec::new(scene, session_seed(spec.seed, q), None));
    app::set_pilot(&mut app, Box::new(SharedPilot(pilot.clone())));
    {
        let mut log = app.world_mut().resource_mut::<RunLog>();
        log.pilot = format!("participant-{q:02}");
        log.archive = Some(Vec::new());
        log.writer = writer;
    }
    drive(
        &mut app,
        protocol,
        |p| matches!(p, Phase::Block(_) | Phase::Online | Phase::Finished),
        50_000_000,
    )?;
    let archive = app
        .world_mut()
        .resource_mut::<RunLog>()
        .archive
        .take()
        .unwrap_or_default();
    let data: Vec<Trajectory> = archive
        .iter()
        .filter(|(t, _)| t.phase == Some(Phase::DataCollection))
        .map(|(_, rows)| trajectory(rows))
        .collect();
    let training_trials = archive
        .iter()
        .filter(|(t, _)| t.phase == Some(Phase::Training))
        .count() as u32;
    let next_trial = app.world().resource::<TrialState>().index;
    let pilot = pilot.lock().expect("pilot lock").clone();
    Ok(Intro {
        params,
        pilot,
        data,
        next_trial,
        training_trials,
    })
}

/// The participants whose data make participant `q`'s General model.
pub fn general_sources(q: usize, participants: usize, novices: usize) -> Vec<usize> {
    (1..participants)
        .map(|k| (q + k) % participants)
        .take(novices)
        .collect()
}

/// Runs the conditions of participant `q` under `variant`, logged to `writer`.
pub fn run_conditions(
    spec: &StudySpec,
    q: usize,
    intro: &Intro,
    models: &ModelLibrary,
    variant: Variant,
    writer: RunWriter,
) -> Result<(), String> {
    let scene = study_scene(&spec.scene);
    let mut protocol = Protocol::new(spec.protocol.clone(), q, scene.timing.ticks_per_second);
    // Fast-forward the protocol through the introduction.
    protocol.phase = Phase::Block(0);
    protocol.in_phase = 0;
    let Some(first) = protocol.condition() else {
        return Ok(());
    };
    let mut rs = RunSpec::new(scene, session_seed(spec.seed, q), None);
    rs.condition = first;
    rs.variant = variant;
    rs.models = models.clone();
    let mut app = session_app(&rs);
    {
        let mut t = app.world_mut().resource_mut::<TrialState>();
        t.index = intro.next_trial;
        t.seed = seed::trial_seed(t.run_seed, t.index);
    }
    let pilot = Arc::new(Mutex::new(intro.pilot.clone()));
    app::set_pilot(&mut app, Box::new(SharedPilot(pilot)));
    {
        let mut log = app.world_mut().resource_mut::<RunLog>();
        log.pilot = format!("participant-{q:02}");
        log.writer = Some(writer);
    }
    drive(&mut app, protocol, |p| p == Phase::Finished, 200_000_000)?;
    Ok(())
}

/// `participant.ron`: who the participant is and what the session used.
#[derive(Serialize)]
struct ParticipantFile<'a> {
    index: usize,
    params: ParticipantParams,
    block_order: Vec<Condition>,
    training_trials: u32,
    general_sources: Vec<usize>,
    expert_model: &'a ModelSource,
    /// SPEC 7's allocation rule of the study (`per-axis` by default).
    mda_rule: &'static str,
    /// The protocol's numbers: what a whole participant folder holds (see `completeness`).
    protocol: &'a ProtocolConfig,
}

/// Runs `work` on each job on a pool of `threads` threads (rayon's work stealing, one job at a
/// time per thread); stops starting jobs after an error and returns one. Every job writes its
/// own files, so the order they run in changes no byte of the output.
pub fn parallel<T: Send>(
    jobs: Vec<T>,
    threads: usize,
    work: impl Fn(T) -> Result<(), String> + Sync,
) -> Result<(), String> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| format!("cannot start {threads} worker threads: {e}"))?;
    pool.install(|| jobs.into_par_iter().with_max_len(1).try_for_each(&work))
}

fn participant_dir(out: &Path, q: usize) -> PathBuf {
    out.join(format!("participant-{q:02}"))
}

/// `DIR/study.ron`: the study's parameters, so that every shard and every resume writes the
/// same study into one folder, and a run with other parameters is refused.
fn claim_folder(spec: &StudySpec) -> Result<(), String> {
    #[derive(serde::Serialize)]
    struct StudyFile<'a> {
        participants: usize,
        seed: u64,
        variants: Vec<&'static str>,
        expert_model: &'a ModelSource,
        scene_blake3: String,
        scene: &'a SceneConfig,
    }
    let file = StudyFile {
        participants: spec.participants,
        seed: spec.seed,
        variants: spec.variants.iter().map(|v| v.as_str()).collect(),
        expert_model: &spec.expert_source,
        scene_blake3: spec.scene.content_hash(),
        scene: &spec.scene,
    };
    spec.expert_source
        .check_recorded(&spec.out.join("study.ron"), &spec.expert_origin)?;
    claim_parameters(
        &spec.out.join("study.ron"),
        &file,
        "a study with other parameters (participants, seed, variants, model or scene)",
    )
}

/// `--resume` finishes only a study that `mbsc study` began: a folder of participant folders
/// without the study's `study.ron` is refused.
fn refuse_unbegun(out: &Path) -> Result<(), String> {
    let has_entries = std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_some());
    if has_entries && !out.join("study.ron").exists() {
        return Err(format!(
            "{} has no study.ron, so `mbsc study` did not begin it, and --resume will not add simulated participants to it",
            out.display()
        ));
    }
    Ok(())
}

/// The participants of this shard to run: all of them, refusing any folder that exists; with
/// `resume`, those not yet whole (a half-written folder is removed and done again, giving the
/// same files as an uninterrupted run).
fn to_run(spec: &StudySpec, all: &[usize]) -> Result<Vec<usize>, String> {
    let mut out = Vec::new();
    for &q in all {
        let d = participant_dir(&spec.out, q);
        if !d.exists() {
            out.push(q);
        } else if !spec.resume {
            return Err(format!(
                "{} already exists; recorded data is never overwritten (finish a killed study with --resume, or choose a new --out)",
                d.display()
            ));
        } else if !super::completeness::participant_problems(&d, &spec.variants).is_empty() {
            std::fs::remove_dir_all(&d).map_err(|e| format!("cannot redo {}: {e}", d.display()))?;
            out.push(q);
        }
    }
    Ok(out)
}

/// Participant `q`'s fitted models: Individual from its data trials, General from the next
/// novices' (its sources, also returned; `None` with no other participant).
pub fn fit_models(
    spec: &StudySpec,
    q: usize,
    intros: &BTreeMap<usize, Intro>,
) -> (LearnedModel, Option<LearnedModel>, Vec<usize>) {
    let scene = &spec.scene;
    let fit = |data: &[Trajectory], source: Vec<String>| {
        LearnedModel::fit(
            Basis::Nonlinear,
            data,
            scene.learning.reset_jump,
            scene.physics.dt,
            source,
        )
    };
    let individual = fit(
        &intros[&q].data,
        vec![format!("participant-{q:02}/intro data trials")],
    );
    let sources = general_sources(q, spec.participants, spec.protocol.general_novices);
    let general = (!sources.is_empty()).then(|| {
        let data: Vec<Trajectory> = sources
            .iter()
            .flat_map(|s| intros[s].data.iter().cloned())
            .collect();
        fit(
            &data,
            sources
                .iter()
                .map(|s| format!("participant-{s:02}/intro data trials"))
                .collect(),
        )
    });
    (individual, general, sources)
}

impl StudySpec {
    /// A model library holding the study's Expert model (by its file and content hash).
    pub fn expert_library(&self) -> ModelLibrary {
        let mut lib = ModelLibrary::default();
        lib.insert_file(
            Condition::Expert,
            self.expert_model.clone(),
            self.expert_origin.clone(),
            self.expert_source.clone(),
        );
        lib
    }
}

/// The introductions of participants `qs`, on the spec's threads, each logged to what
/// `writer(q)` gives (nothing for `None`).
pub fn run_intros(
    spec: &StudySpec,
    qs: Vec<usize>,
    writer: impl Fn(usize) -> Result<Option<RunWriter>, String> + Sync,
    bar: &indicatif::ProgressBar,
) -> Result<BTreeMap<usize, Intro>, String> {
    let intros: Mutex<BTreeMap<usize, Intro>> = Mutex::new(BTreeMap::new());
    parallel(qs, spec.threads, |q| {
        let intro = run_intro(spec, q, writer(q)?)?;
        intros.lock().expect("intros").insert(q, intro);
        bar.inc(1);
        Ok(())
    })?;
    Ok(intros.into_inner().expect("intros"))
}

/// Participant `q`'s models (Individual from its data trials, General from its sources' data,
/// Expert shipped), written to `models/`, and its `participant.ron`; returns its library.
fn prepare_participant(
    spec: &StudySpec,
    q: usize,
    intros: &BTreeMap<usize, Intro>,
) -> Result<ModelLibrary, String> {
    let scene = study_scene(&spec.scene);
    let dir = participant_dir(&spec.out, q);
    let intro = &intros[&q];
    let (individual, general, sources) = fit_models(spec, q, intros);
    let models = dir.join("models");
    write_new_file(&models.join("individual.ron"), &individual.to_ron_string())?;
    let mut lib = spec.expert_library();
    lib.insert(Condition::Individual, individual, "individual");
    let Some(g) = general else {
        return Err(format!(
            "participant {q}: no other participant's data for its General model (run at least 2 participants)"
        ));
    };
    write_new_file(&models.join("general.ron"), &g.to_ron_string())?;
    lib.insert(Condition::General, g, "general");
    let protocol = Protocol::new(spec.protocol.clone(), q, scene.timing.ticks_per_second);
    let pf = ParticipantFile {
        index: q,
        params: intro.params,
        block_order: protocol.block_conditions(),
        training_trials: intro.training_trials,
        general_sources: sources,
        expert_model: &spec.expert_source,
        mda_rule: scene.allocation.rule.as_str(),
        protocol: &spec.protocol,
    };
    let text =
        ron::ser::to_string_pretty(&pf, ron::ser::PrettyConfig::default().struct_names(false))
            .map_err(|e| e.to_string())?;
    write_new_file(&dir.join("participant.ron"), &text)?;
    Ok(lib)
}

/// Runs the study; returns the participants run.
pub fn run(spec: &StudySpec) -> Result<Vec<usize>, String> {
    let (si, sm) = spec.shard;
    let all: Vec<usize> = (0..spec.participants).filter(|q| q % sm == si).collect();
    // People's folders are closed to simulation, with or without --resume.
    super::own_folder::STUDY_RUN.refuse_foreign(&spec.out)?;
    if spec.resume {
        refuse_unbegun(&spec.out)?;
    }
    std::fs::create_dir_all(&spec.out)
        .map_err(|e| format!("cannot create {}: {e}", spec.out.display()))?;
    claim_folder(spec)?;
    let mine = to_run(spec, &all)?;
    let mut needed: Vec<usize> = mine.clone();
    for &q in &mine {
        needed.extend(general_sources(
            q,
            spec.participants,
            spec.protocol.general_novices,
        ));
    }
    needed.sort_unstable();
    needed.dedup();
    let jobs_total = needed.len() + mine.len() * spec.variants.len();
    let bar = crate::terminal::progress_bar(
        spec.progress,
        jobs_total as u64,
        "{bar:40} {pos}/{len} sessions {elapsed} {msg}",
    );
    // Stage 1: introductions (logged for this shard's participants).
    let intros = run_intros(
        spec,
        needed.clone(),
        |q| {
            if mine.contains(&q) {
                RunWriter::create(&participant_dir(&spec.out, q).join("intro")).map(Some)
            } else {
                Ok(None)
            }
        },
        &bar,
    )?;
    // Models and the participant files.
    let mut libraries = BTreeMap::new();
    for &q in &mine {
        libraries.insert(q, prepare_participant(spec, q, &intros)?);
    }
    // Stage 2: the conditions, per variant.
    let jobs: Vec<(usize, Variant)> = mine
        .iter()
        .flat_map(|&q| spec.variants.iter().map(move |&v| (q, v)))
        .collect();
    parallel(jobs, spec.threads, |(q, v)| {
        let w = RunWriter::create(&participant_dir(&spec.out, q).join(v.as_str()))?;
        run_conditions(spec, q, &intros[&q], &libraries[&q], v, w)?;
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    Ok(mine)
}
