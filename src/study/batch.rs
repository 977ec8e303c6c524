//! Many sessions in one App: each session flies as a lander of its own, and every
//! tick system runs over the App's landers in one pass, so the schedule's fixed cost is shared
//! by the batch.
//!
//! [`fly`] packs the sessions into Apps of up to `batch` landers, one App per worker thread
//! (rayon), and flies them until each session's protocol stops. A lander's bits do not depend
//! on its neighbours (each has its own Rapier world, pilot, models, trial counter and log: see
//! [`crate::lander`]), so the files are the same for any batch size, thread count or shard.
//!
//! When a session ends, its lander leaves the App before the next tick and the next waiting
//! session takes its place ([`Packing::Refill`], the default), or its slot idles until every
//! lander of the App is done ([`Packing::Idle`]); `docs/performance.md` has the measurement
//! that chose the default.
use crate::error::{Error, Result};

use super::follower::{ProtocolFollowerPlugin, ProtocolRun};
use super::protocol::{Phase, Protocol};
use crate::app::{self, RunSpec};
use crate::bookkeeping::log::{StepRow, TrialRow};
use crate::bookkeeping::trial::RunLog;
use crate::bookkeeping::writer::RunWriter;
use crate::config::SceneConfig;
use crate::input::pilot::Pilot;
use crate::state::{TrialPhase, TrialState};
use bevy::prelude::*;
use std::collections::VecDeque;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// Landers per App when a command is not told (`--batch`): see `docs/performance.md`.
pub const DEFAULT_BATCH: usize = 16;

/// What a freed slot of a batch does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Packing {
    /// The next waiting session takes it at once.
    #[default]
    Refill,
    /// It waits until every lander of its App is done; then the App fills again.
    Idle,
}

/// When a session is over.
#[derive(Debug, Clone, Copy)]
pub enum Until {
    /// The protocol (which the follower feeds) reaches a phase this accepts.
    Phase(fn(Phase) -> bool),
    /// The run's last trial has ended (`RunSpec::trials`).
    LastTrial,
}

/// What a session left: its trials (when it kept them) and its trial counter.
pub struct Flown {
    pub archive: Vec<(TrialRow, Vec<StepRow>)>,
    pub trial: TrialState,
}

/// One session to fly: the run (its scene must be the batch's), the pilot, the log's settings,
/// the protocol to follow, when it is over, and what to do with what it left.
pub struct Session<'a> {
    pub spec: RunSpec,
    pub pilot: Box<dyn Pilot>,
    /// `trials.csv`'s pilot column.
    pub pilot_name: String,
    pub writer: Option<RunWriter>,
    /// Keep the trials in memory for [`Flown::archive`].
    pub archive: bool,
    pub protocol: Option<Protocol>,
    pub until: Until,
    /// Updates after which the session has failed (a pilot that never ends its trials).
    pub tick_limit: u64,
    pub done: Box<dyn FnOnce(Flown) -> Result<()> + Send + 'a>,
}

/// A session waiting to fly: made when a slot is free for it (so its folder is created then);
/// `None` when there is nothing to fly after all.
pub type Waiting<'a> = Box<dyn FnOnce() -> Result<Option<Session<'a>>> + Send + 'a>;

/// How sessions are packed: landers per App, worker threads, and what a freed slot does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Batching {
    pub batch: usize,
    pub threads: usize,
    pub packing: Packing,
}

/// A lander in flight and what it will leave.
struct Slot<'a> {
    lander: Entity,
    until: Until,
    tick_limit: u64,
    updates: u64,
    done: Box<dyn FnOnce(Flown) -> Result<()> + Send + 'a>,
}

/// A headless App with no lander yet, for sessions of `scene`, with the protocol follower.
fn batch_app(scene: &SceneConfig) -> App {
    app::headless_batch_app(scene, |a| {
        a.add_plugins(ProtocolFollowerPlugin);
    })
}

/// Puts `s` into `app` as a new lander.
fn board<'a>(app: &mut App, s: Session<'a>) -> Slot<'a> {
    let world = app.world_mut();
    let lander = app::spawn_lander(world, &s.spec);
    app::set_pilot_of(world, lander, s.pilot);
    if let Some(mut log) = world.get_mut::<RunLog>(lander) {
        log.pilot = s.pilot_name;
        log.archive = s.archive.then(Vec::new);
        log.writer = s.writer;
    }
    if let Some(p) = s.protocol {
        ProtocolRun::begin_in(world, lander, p);
    }
    Slot {
        lander,
        until: s.until,
        tick_limit: s.tick_limit,
        updates: 0,
        done: s.done,
    }
}

/// Whether the slot's session is over (as the one-lander runner asked it before each update).
fn over(world: &World, slot: &Slot) -> bool {
    match slot.until {
        Until::Phase(stop) => world
            .get::<ProtocolRun>(slot.lander)
            .is_some_and(|r| stop(r.protocol.phase)),
        Until::LastTrial => world
            .get::<TrialState>(slot.lander)
            .is_none_or(|t| t.phase == TrialPhase::Done),
    }
}

/// Takes the lander out of the App with everything of its own (its trial's parts and its Rapier
/// world), and hands what it left to its session.
fn alight(app: &mut App, slot: Slot<'_>) -> Result<()> {
    let world = app.world_mut();
    let trial = world
        .get::<TrialState>(slot.lander)
        .cloned()
        .ok_or_else(|| Error::stopped("a lander lost its trial state"))?;
    let archive = world
        .get_mut::<RunLog>(slot.lander)
        .and_then(|mut l| l.archive.take())
        .unwrap_or_default();
    app::despawn_lander(world, slot.lander);
    (slot.done)(Flown { archive, trial })
}

/// The first write error of the slot's log.
fn write_error(world: &World, slot: &Slot) -> Option<String> {
    world.get::<RunLog>(slot.lander)?.first_error()
}

/// One worker: an App of up to `b` landers, fed from `queue` until it is empty.
fn worker<'a>(
    scene: &SceneConfig,
    b: usize,
    packing: Packing,
    queue: &Mutex<VecDeque<Waiting<'a>>>,
    failed: &AtomicBool,
) -> Result<()> {
    let next = || queue.lock().expect("the session queue").pop_front();
    let mut app: Option<App> = None;
    let mut slots: Vec<Slot<'a>> = Vec::new();
    loop {
        if failed.load(Ordering::Relaxed) {
            return Ok(());
        }
        let refill = packing == Packing::Refill || slots.is_empty();
        while refill && slots.len() < b {
            let Some(w) = next() else { break };
            let Some(s) = w()? else { continue };
            let a = app.get_or_insert_with(|| batch_app(scene));
            slots.push(board(a, s));
        }
        let Some(a) = app.as_mut() else {
            return Ok(());
        };
        // Sessions over before the next tick leave (a session can be over before its first).
        let mut i = 0;
        while i < slots.len() {
            if over(a.world(), &slots[i]) {
                alight(a, slots.remove(i))?;
            } else {
                i += 1;
            }
        }
        if slots.is_empty() {
            if queue.lock().expect("the session queue").is_empty() {
                return Ok(());
            }
            continue;
        }
        if packing == Packing::Refill && slots.len() < b {
            let more = !queue.lock().expect("the session queue").is_empty();
            if more {
                continue;
            }
        }
        app::tick_batch(a);
        for s in &mut slots {
            s.updates += 1;
            if let Some(e) = write_error(a.world(), s) {
                return Err(Error::stopped(e));
            }
            if s.updates >= s.tick_limit && !over(a.world(), s) {
                return Err(Error::config(format!(
                    "the session did not finish within {} ticks",
                    s.tick_limit
                )));
            }
        }
    }
}

/// Flies every waiting session of `scene`, packed as `how` says; returns the first error.
pub fn fly(scene: &SceneConfig, sessions: Vec<Waiting<'_>>, how: Batching) -> Result<()> {
    let n = sessions.len();
    if n == 0 {
        return Ok(());
    }
    let workers = how.threads.max(1).min(n);
    // Spread the sessions over the workers: no App takes more than its share at the start.
    let b = how.batch.max(1).min(n.div_ceil(workers));
    let queue = Mutex::new(VecDeque::from(sessions));
    let failed = AtomicBool::new(false);
    let error: Mutex<Option<Error>> = Mutex::new(None);
    crate::experiment::parallel((0..workers).collect(), workers, |_| {
        if let Err(e) = worker(scene, b, how.packing, &queue, &failed) {
            failed.store(true, Ordering::Relaxed);
            error.lock().expect("the first error").get_or_insert(e);
        }
        Ok(())
    })?;
    match error.into_inner().expect("the first error") {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
