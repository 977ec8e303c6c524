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
use crate::error::{Error, Result};

use super::batch::{self, Session, Until, Waiting};
use super::intro::{Intro, SharedPilot, fly_intros};
use super::protocol::{Phase, Protocol, Stage};
use super::spec::{StudySetup, StudySpec};
use crate::app::RunSpec;
use crate::bookkeeping::files::write_new_file;
use crate::bookkeeping::writer::RunWriter;
use crate::condition::library::ModelLibrary;
use crate::config::{Basis, Condition, Named, SceneConfig, Variant};
use crate::experiment::command_folder::RunKind;
use crate::experiment::participant_folder::simulated_name;
use crate::experiment::participant_record::ExpertUsed;
use crate::experiment::{ParticipantFolder, ParticipantRecord, RunFolder};
use crate::learning::data::Trajectory;
use crate::learning::model_file::LearnedModel;
use crate::seed;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

/// `mbsc study`: `study.ron`, `participant-XX/` (`study::runner`).
pub(crate) const STUDY_RUN: RunKind = RunKind {
    command: "study",
    noun: "study",
    parameters: "study.ron",
    entries: &["participant-*"],
};

/// The participants whose data make participant `q`'s General model.
pub fn general_sources(q: usize, participants: usize, novices: usize) -> Vec<usize> {
    (1..participants)
        .map(|k| (q + k) % participants)
        .take(novices)
        .collect()
}

/// The conditions of participant `q` under `variant`, logged to `writer`, as a session (`None`
/// when the protocol has no condition to fly).
fn conditions_session<'a>(
    spec: &StudySpec,
    q: usize,
    intro: &Intro,
    models: &ModelLibrary,
    variant: Variant,
    writer: RunWriter,
    done: impl FnOnce() + Send + 'a,
) -> Option<Session<'a>> {
    let scene = spec.setup.trial_scene();
    // The introduction is run: the conditions start at the first block, their trials numbered
    // on from the introduction's.
    let protocol = Protocol::at(
        spec.protocol().clone(),
        q,
        scene.timing.ticks_per_second,
        Stage::Conditions,
    );
    let first = protocol.condition()?;
    let mut rs = RunSpec::new(
        scene,
        seed::session_seed(spec.seed, seed::Session::Simulated(q)),
        None,
    );
    rs.condition = first;
    rs.variant = variant;
    rs.models = models.clone();
    rs.first_trial = intro.next_trial;
    let pilot = Arc::new(Mutex::new(intro.pilot.clone()));
    Some(Session {
        spec: rs,
        pilot: Box::new(SharedPilot(pilot)),
        pilot_name: simulated_name(q),
        writer: Some(writer),
        archive: false,
        protocol: Some(protocol),
        until: Until::Phase(|p| p == Phase::Finished),
        tick_limit: 200_000_000,
        done: Box::new(move |_| {
            done();
            Ok(())
        }),
    })
}

/// `DIR/study.ron`: the study's parameters, so that every shard and every resume writes the
/// same study into one folder, and a run with other parameters is refused.
#[derive(Serialize)]
struct StudyFile<'a> {
    participants: usize,
    seed: u64,
    variants: Vec<&'static str>,
    expert_model: &'a crate::learning::model_file::ModelSource,
    scene_blake3: String,
    scene: &'a SceneConfig,
}

/// Participant `q`'s folder in the study.
fn participant_folder(spec: &StudySpec, q: usize) -> ParticipantFolder {
    ParticipantFolder::simulated(&spec.target.out, q)
}

/// Participant `q`'s fitted models: Individual from its data trials, General from the next
/// novices' (its sources, also returned; `None` with no other participant).
pub fn fit_models(
    spec: &StudySpec,
    q: usize,
    intros: &BTreeMap<usize, Intro>,
) -> (LearnedModel, Option<LearnedModel>, Vec<usize>) {
    let scene = spec.scene();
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
        vec![format!("{}/intro data trials", simulated_name(q))],
    );
    let sources = general_sources(q, spec.participants, spec.protocol().general_novices);
    let general = (!sources.is_empty()).then(|| {
        let data: Vec<Trajectory> = sources
            .iter()
            .flat_map(|s| intros[s].data.iter().cloned())
            .collect();
        fit(
            &data,
            sources
                .iter()
                .map(|&s| format!("{}/intro data trials", simulated_name(s)))
                .collect(),
        )
    });
    (individual, general, sources)
}

/// Participant `q`'s models (Individual from its data trials, General from its sources' data,
/// Expert shipped), written to `models/`, and its `participant.ron`; returns its library.
fn prepare_participant(
    spec: &StudySpec,
    q: usize,
    intros: &BTreeMap<usize, Intro>,
) -> Result<ModelLibrary> {
    let scene = spec.setup.trial_scene();
    let dir = participant_folder(spec, q);
    let intro = &intros[&q];
    let (individual, general, sources) = fit_models(spec, q, intros);
    write_new_file(&dir.individual_model(), &individual.to_ron_string())?;
    let mut lib = spec.setup.expert_library();
    lib.insert(Condition::Individual, individual, "individual");
    let Some(g) = general else {
        return Err(Error::config(format!(
            "participant {q}: no other participant's data for its General model (run at least 2 participants)"
        )));
    };
    write_new_file(
        &dir.model(Condition::General).expect("a saved model"),
        &g.to_ron_string(),
    )?;
    lib.insert(Condition::General, g, "general");
    let protocol = Protocol::new(spec.protocol().clone(), q, scene.timing.ticks_per_second);
    ParticipantRecord {
        participant: None,
        index: q,
        pilot: None,
        params: Some(intro.params),
        block_order: protocol.block_conditions(),
        training_trials: intro.training_trials,
        general_sources: Some(sources),
        ticks_per_second: None,
        input: None,
        input_devices: None,
        individual_model: None,
        general_model: None,
        expert_model: Some(ExpertUsed::Content(spec.setup.expert.source.clone())),
        mda_rule: scene.allocation.rule,
        protocol: spec.protocol().clone(),
        online: (!scene.online.is_default()).then(|| scene.online.clone()),
        web: None,
    }
    .write(dir.dir())?;
    Ok(lib)
}

/// One study of a run: the participants this shard runs (those not yet whole) and the ones
/// whose introductions they need (themselves and their General models' sources).
struct Planned<'s> {
    spec: &'s StudySpec,
    mine: Vec<usize>,
    needed: Vec<usize>,
}

/// Opens the study's folder (refusing one of other parameters) and finds what to run in it.
fn plan(spec: &StudySpec) -> crate::error::Result<Planned<'_>> {
    let setup = &spec.setup;
    let file = StudyFile {
        participants: spec.participants,
        seed: spec.seed,
        variants: setup.variants.iter().map(|v| v.as_str()).collect(),
        expert_model: &setup.expert.source,
        scene_blake3: spec.scene().content_hash(),
        scene: spec.scene(),
    };
    let folder = RunFolder::open(
        &STUDY_RUN,
        &spec.target,
        &file,
        "a study with other parameters (participants, seed, variants, model or scene)",
        setup.expert_check(),
    )?;
    let mine = folder.pending(
        (0..spec.participants).collect(),
        |&q| participant_folder(spec, q).dir().to_path_buf(),
        |&q| {
            super::completeness::participant_problems(
                participant_folder(spec, q).dir(),
                &setup.variants,
            )
            .is_empty()
        },
    )?;
    let mut needed: Vec<usize> = mine.clone();
    for &q in &mine {
        needed.extend(general_sources(
            q,
            spec.participants,
            spec.protocol().general_novices,
        ));
    }
    needed.sort_unstable();
    needed.dedup();
    Ok(Planned { spec, mine, needed })
}

/// Runs the study (this shard's participants not yet whole); returns the participants run.
pub fn run(spec: &StudySpec) -> crate::error::Result<Vec<usize>> {
    let mut ran = run_together(std::slice::from_ref(spec))?;
    Ok(ran.pop().unwrap_or_default())
}

/// How often, in each stage of studies flown together, every thread's batch is filled anew
/// ([`studies_at_once`]): a stage's last landers fly on in a batch that empties, at the cost
/// of a fuller one, so a stage should hold several batches per thread.
pub const REFILLS_PER_STAGE: usize = 4;

/// How many studies of `participants` a run of many (a power run's replicates, a calibration's
/// candidates and replicates) flies together ([`run_together`]): enough introductions that
/// each of the setup's threads fills its batch [`REFILLS_PER_STAGE`] times, and at least one.
/// No byte of a study depends on it; it sets how many studies are on disk and in memory at once.
pub fn studies_at_once(setup: &StudySetup, participants: usize) -> usize {
    let b = setup.batching();
    (REFILLS_PER_STAGE * b.threads.max(1) * b.batch)
        .div_ceil(participants.max(1))
        .max(1)
}

/// The part of a study's trial scene its App reads (every tick system's configuration): all of
/// it but the population, which only makes the pilots (each study's own).
fn app_scene(spec: &StudySpec) -> SceneConfig {
    let mut s = spec.setup.trial_scene();
    s.population = Default::default();
    s
}

/// Every study's introductions flown from one queue (logged for each shard's own participants):
/// per study, its participants' introductions by index.
fn every_intro(
    planned: &[Planned<'_>],
    bar: &indicatif::ProgressBar,
) -> crate::error::Result<Vec<BTreeMap<usize, Intro>>> {
    let who: Vec<(usize, &StudySpec, usize)> = planned
        .iter()
        .enumerate()
        .flat_map(|(i, p)| p.needed.iter().map(move |&q| (i, p.spec, q)))
        .collect();
    let pairs: Vec<(&StudySpec, usize)> = who.iter().map(|&(_, s, q)| (s, q)).collect();
    let flown = fly_intros(
        &pairs,
        |i| {
            let (k, spec, q) = who[i];
            if planned[k].mine.contains(&q) {
                RunWriter::create(&participant_folder(spec, q).intro()).map(Some)
            } else {
                Ok(None)
            }
        },
        bar,
    )?;
    let mut intros: Vec<BTreeMap<usize, Intro>> = planned.iter().map(|_| BTreeMap::new()).collect();
    for ((i, _, q), intro) in who.into_iter().zip(flown) {
        intros[i].insert(q, intro);
    }
    Ok(intros)
}

/// Every study's own participants' models and files, fitted on `threads` threads: their
/// libraries by (study, participant).
fn every_library(
    planned: &[Planned<'_>],
    intros: &[BTreeMap<usize, Intro>],
    threads: usize,
) -> crate::error::Result<BTreeMap<(usize, usize), ModelLibrary>> {
    let models: Vec<(usize, usize)> = planned
        .iter()
        .enumerate()
        .flat_map(|(i, p)| p.mine.iter().map(move |&q| (i, q)))
        .collect();
    let libraries: Mutex<BTreeMap<(usize, usize), ModelLibrary>> = Mutex::new(BTreeMap::new());
    crate::experiment::parallel(models, threads, |(i, q)| {
        let lib = prepare_participant(planned[i].spec, q, &intros[i])?;
        libraries.lock().expect("libraries").insert((i, q), lib);
        Ok(())
    })?;
    Ok(libraries.into_inner().expect("libraries"))
}

/// Runs several studies of one setup (a power run's replicates, a calibration's candidates) as
/// one: every study's introductions fly from one queue of batches, then every participant's
/// models are fitted on the first study's threads, then every study's conditions fly from one
/// queue. Their scenes may differ in the population only. Each study's files are the ones it
/// would write alone. Returns, per study, the participants run.
pub fn run_together(specs: &[StudySpec]) -> crate::error::Result<Vec<Vec<usize>>> {
    let Some(first) = specs.first() else {
        return Ok(Vec::new());
    };
    let setup = &first.setup;
    let scene = setup.trial_scene();
    let shared = app_scene(first);
    if let Some(other) = specs.iter().find(|s| app_scene(s) != shared) {
        return Err(Error::config(format!(
            "studies flown together share one scene but for its population; {} has another",
            other.target.out.display()
        )));
    }
    let planned = specs
        .iter()
        .map(plan)
        .collect::<crate::error::Result<Vec<_>>>()?;
    let jobs_total: usize = planned
        .iter()
        .map(|p| p.needed.len() + p.mine.len() * p.spec.setup.variants.len())
        .sum();
    let bar = crate::terminal::progress_bar(
        setup.progress,
        jobs_total as u64,
        "{bar:40} {pos}/{len} sessions {elapsed} {msg}",
    );
    // Stage 1: introductions (logged for this shard's participants), every study's in one queue.
    let intros = every_intro(&planned, &bar)?;
    // Models and the participant files, on the threads.
    let libraries = every_library(&planned, &intros, setup.threads)?;
    // Stage 2: the conditions, per variant, every study's in one queue.
    let (intros, libraries, bar) = (&intros, &libraries, &bar);
    let sessions: Vec<Waiting> = planned
        .iter()
        .enumerate()
        .flat_map(|(i, p)| {
            p.mine.iter().flat_map(move |&q| {
                p.spec
                    .setup
                    .variants
                    .iter()
                    .map(move |&v| (i, p.spec, q, v))
            })
        })
        .map(|(i, spec, q, v)| -> Waiting {
            Box::new(move || {
                let w = RunWriter::create(&participant_folder(spec, q).session(v))?;
                let done = move || bar.inc(1);
                let lib = &libraries[&(i, q)];
                let s = conditions_session(spec, q, &intros[i][&q], lib, v, w, done);
                if s.is_none() {
                    bar.inc(1);
                }
                Ok(s)
            })
        })
        .collect();
    batch::fly(&scene, sessions, setup.batching())?;
    bar.finish_and_clear();
    Ok(planned.into_iter().map(|p| p.mine).collect())
}
