//! A simulated participant's introduction (training and data collection, User Only) as a
//! session of the batch runner, and many of them flown from one queue: what every study,
//! comparison and calibration does first for each participant (`study::runner` takes it on to
//! the conditions).

use super::batch::{self, Flown, Session, Until, Waiting};
use super::participant::{Participant, participant_pilot};
use super::protocol::{Phase, Protocol};
use super::spec::StudySpec;
use crate::app::RunSpec;
use crate::bookkeeping::log::trajectory;
use crate::bookkeeping::writer::RunWriter;
use crate::config::population::ParticipantParams;
use crate::error::{Error, Result};
use crate::experiment::participant_folder::simulated_name;
use crate::input::pilot::Pilot;
use crate::learning::data::Trajectory;
use crate::seed;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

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
pub(crate) struct SharedPilot(pub(crate) Arc<Mutex<Participant>>);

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

/// The introduction ends when the first block (or Online, or the end) comes.
fn intro_over(p: Phase) -> bool {
    matches!(p, Phase::Block(_) | Phase::Online | Phase::Finished)
}

/// The introduction of participant `q` as a session: training and data collection, logged to
/// `writer`; `done` gets what it left.
fn intro_session<'a>(
    spec: &StudySpec,
    q: usize,
    writer: Option<RunWriter>,
    done: impl FnOnce(Intro) -> Result<()> + Send + 'a,
) -> Session<'a> {
    let scene = spec.setup.trial_scene();
    let params = scene.population.participant(spec.seed, q);
    let pilot = Arc::new(Mutex::new(participant_pilot(&scene, params, q)));
    let protocol = Protocol::new(spec.protocol().clone(), q, scene.timing.ticks_per_second);
    let seed = seed::session_seed(spec.seed, seed::Session::Simulated(q));
    Session {
        spec: RunSpec::new(scene, seed, None),
        pilot: Box::new(SharedPilot(pilot.clone())),
        pilot_name: simulated_name(q),
        writer,
        archive: true,
        protocol: Some(protocol),
        until: Until::Phase(intro_over),
        tick_limit: 50_000_000,
        done: Box::new(move |flown: Flown| {
            let of = |phase: Phase| {
                flown
                    .archive
                    .iter()
                    .filter(move |(t, _)| t.phase == Some(phase))
            };
            let data: Vec<Trajectory> = of(Phase::DataCollection)
                .map(|(_, rows)| trajectory(rows))
                .collect();
            let training_trials = of(Phase::Training).count() as u32;
            let pilot = pilot.lock().expect("pilot lock").clone();
            done(Intro {
                params,
                pilot,
                data,
                next_trial: flown.trial.index,
                training_trials,
            })
        }),
    }
}

/// The introductions of participants `qs`, batched on the spec's threads, each logged to what
/// `writer(q)` gives (nothing for `None`).
pub fn run_intros(
    spec: &StudySpec,
    qs: Vec<usize>,
    writer: impl Fn(usize) -> Result<Option<RunWriter>> + Sync,
    bar: &indicatif::ProgressBar,
) -> Result<BTreeMap<usize, Intro>> {
    let who: Vec<(&StudySpec, usize)> = qs.iter().map(|&q| (spec, q)).collect();
    let intros = fly_intros(&who, |i| writer(qs[i]), bar)?;
    Ok(qs.into_iter().zip(intros).collect())
}

/// The introductions of `who` (each a study and one of its participants), flown from one queue
/// of batches on the first study's setup (the studies' trial scenes may differ in the population
/// only: see [`super::runner::run_together`]), the `i`-th logged to what `writer(i)` gives; returned in the
/// order of `who`.
pub(crate) fn fly_intros(
    who: &[(&StudySpec, usize)],
    writer: impl Fn(usize) -> Result<Option<RunWriter>> + Sync,
    bar: &indicatif::ProgressBar,
) -> Result<Vec<Intro>> {
    let Some(&(first, _)) = who.first() else {
        return Ok(Vec::new());
    };
    let slots: Vec<Mutex<Option<Intro>>> = who.iter().map(|_| Mutex::new(None)).collect();
    let (slots_ref, writer) = (&slots, &writer);
    let sessions: Vec<Waiting> = who
        .iter()
        .enumerate()
        .map(|(i, &(spec, q))| -> Waiting {
            Box::new(move || {
                let done = move |intro: Intro| {
                    *slots_ref[i].lock().expect("an introduction's slot") = Some(intro);
                    bar.inc(1);
                    Ok(())
                };
                Ok(Some(intro_session(spec, q, writer(i)?, done)))
            })
        })
        .collect();
    batch::fly(&first.setup.trial_scene(), sessions, first.setup.batching())?;
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .expect("an introduction's slot")
                .ok_or_else(|| Error::stopped("an introduction did not finish"))
        })
        .collect()
}
