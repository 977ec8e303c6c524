//! Building the App: the core plugins shared by the game and the headless runner.
use crate::error::{Error, Result};

use crate::allocation::AllocationPlugin;
use crate::autonomy::planning::AutonomyPlugin;
use crate::bookkeeping::trial::{RunLog, TrialPlugin};
use crate::bookkeeping::writer::RunWriter;
use crate::condition::ConditionPlugins;
use crate::condition::library::ModelLibrary;
use crate::config::Condition;
use crate::config::SceneConfig;
use crate::config::Variant;
use crate::input::gamepad::{GamepadPilotPlugin, InputSettings};
use crate::input::keyboard::KeyboardPilotPlugin;
use crate::input::pilot::Pilot;
use crate::input::scripted::{ScriptedPilot, ScriptedPilotPlugin};
use crate::lander::{self, Lander, OfLander, PrimaryLander};
use crate::physics::engines::EnginesPlugin;
use crate::physics::observe::ObservePlugin;
use crate::physics::rapier::{RapierSetupPlugin, spawn_lander_physics};
use crate::physics::world::WorldPlugin;
use crate::schedule::TickSchedulePlugin;
use crate::state::ActiveCondition;
use crate::state::ActiveVariant;
use crate::state::Outcome;
use crate::state::Scene;
use crate::state::{TrialPhase, TrialState};
use bevy::app::{FixedMainScheduleOrder, MainScheduleOrder, ScheduleRunnerPlugin};
use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::ecs::schedule::{Schedules, SingleThreadedExecutor};
use bevy::platform::time::Instant;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use std::collections::BTreeMap;
use std::time::Duration;
use strum::VariantArray;

/// What a run is: the scene, the seed, how many trials, under which condition and variant,
/// with which models.
#[derive(Debug, Clone)]
pub struct RunSpec {
    pub scene: SceneConfig,
    pub seed: u64,
    /// `None`: trials until the program stops (the game).
    pub trials: Option<u32>,
    pub condition: Condition,
    pub variant: Variant,
    /// The offline conditions' models.
    pub models: ModelLibrary,
    /// The first trial's number: 0, or on from an introduction flown before.
    pub first_trial: u32,
}

impl RunSpec {
    pub fn new(scene: SceneConfig, seed: u64, trials: Option<u32>) -> Self {
        Self {
            scene,
            seed,
            trials,
            condition: Condition::UserOnly,
            variant: Variant::Nonlinear,
            models: ModelLibrary::default(),
            first_trial: 0,
        }
    }
}

/// The game's own plugins: the tick schedule, physics, pilots' slots, allocation, bookkeeping;
/// and the App's first lander, for `lander` (none for a batch, whose landers come later).
pub struct CorePlugin {
    pub scene: SceneConfig,
    pub lander: Option<RunSpec>,
}

impl Plugin for CorePlugin {
    fn build(&self, app: &mut App) {
        let scene = Scene(self.scene.clone());
        app.add_plugins(TickSchedulePlugin)
            .add_plugins(RapierSetupPlugin::from_scene(&scene))
            .insert_resource(InputSettings(scene.input.clone()))
            .insert_resource(scene)
            .add_plugins((
                WorldPlugin,
                ObservePlugin,
                EnginesPlugin,
                AutonomyPlugin,
                AllocationPlugin,
                ConditionPlugins,
                ScriptedPilotPlugin,
                TrialPlugin,
            ));
        if let Some(spec) = &self.lander {
            // The devices drive the App's first lander; a batch's landers are all flown by
            // scripted or simulated pilots, so a batch reads no device.
            app.add_plugins((GamepadPilotPlugin, KeyboardPilotPlugin));
            let lander = spawn_lander(app.world_mut(), spec);
            app.insert_resource(PrimaryLander(lander));
        }
    }
}

/// Spawns a lander for `spec`, with its whole tick state (see [`crate::state`]): its trial
/// counter from the spec's seed and first trial, its condition, variant and models, and an
/// empty log. A pilot ([`set_pilot`]) and a writer ([`set_writer`]) are given to it after.
pub fn spawn_lander(world: &mut World, spec: &RunSpec) -> Entity {
    let lander = world
        .spawn((
            Lander,
            TrialState::starting_at(spec.seed, spec.first_trial, spec.trials),
            ActiveCondition(spec.condition),
            ActiveVariant(spec.variant),
            spec.models.clone(),
        ))
        .id();
    spawn_lander_physics(world, &spec.scene, lander);
    lander
}

/// A headless App: `MinimalPlugins`, input devices (so tests can inject pad and key events),
/// the core plugins, one control tick per `App::update` with no wall-clock pacing, and
/// single-threaded executors (the tick is a short chain; threads would only add overhead).
pub fn headless_app(spec: &RunSpec) -> App {
    headless_app_with(spec, |_| {})
}

/// As [`headless_app`], with more plugins added by `extra` before the App is finished (the
/// session plugin, in the menu tests).
pub fn headless_app_with(spec: &RunSpec, extra: impl FnOnce(&mut App)) -> App {
    headless_core(&spec.scene, Some(spec), extra)
}

/// A headless App for a batch of landers of `scene`, with none yet ([`spawn_lander`] adds
/// them): the study runner's ([`crate::study::batch`]).
pub fn headless_batch_app(scene: &SceneConfig, extra: impl FnOnce(&mut App)) -> App {
    headless_core(scene, None, extra)
}

fn headless_core(
    scene: &SceneConfig,
    lander: Option<&RunSpec>,
    extra: impl FnOnce(&mut App),
) -> App {
    let mut app = App::new();
    // The task pools without `TaskPoolPlugin`: its `Last` system ticks the main thread's three
    // local executors 100 times each per update, for tasks a headless run never spawns (its
    // share of a tick: docs/performance.md, "The profile").
    headless_task_pools().create_default_pools();
    app.add_plugins(
        MinimalPlugins
            .build()
            .disable::<ScheduleRunnerPlugin>()
            .disable::<TaskPoolPlugin>(),
    );
    // Bevy's input devices, for an App's first lander (tests inject pad and key events); a
    // batch reads none (its PreUpdate, nine device systems, was a tenth of a one-lander
    // batch's update). What else an App holds does not reach the bits: a trial's parts are
    // handed to Rapier in a fixed order (`physics::rapier::Staged`).
    if lander.is_some() {
        app.add_plugins(bevy::input::InputPlugin);
    }
    // No `TransformPlugin` and no write-back of the bodies' poses to their transforms: the tick
    // reads the bodies from Rapier (`physics::step::AfterStep`), and a trial's new parts
    // get their global transforms in the tick (`physics::rapier::place_staged_parts`). So no
    // transform moves or propagates at all; the window adds the write-back, to draw.
    app.add_plugins(bevy::state::app::StatesPlugin)
        .add_plugins(CorePlugin {
            scene: scene.clone(),
            lander: lander.cloned(),
        })
        .insert_resource(Time::<Fixed>::from_hz(scene.timing.ticks_per_second))
        .insert_resource(TimeUpdateStrategy::FixedTimesteps(1));
    extra(&mut app);
    app.finish();
    app.cleanup();
    for (_, schedule) in app.world_mut().resource_mut::<Schedules>().iter_mut() {
        schedule.set_executor(SingleThreadedExecutor::new());
    }
    skip_empty_schedules(app.world_mut());
    app
}

/// Takes the schedules that hold no system out of the main and fixed-step orders: each still
/// costs a lookup and a move in and out of `Schedules` per update.
fn skip_empty_schedules(world: &mut World) {
    let has_systems = |world: &World, label: &Interned<dyn ScheduleLabel>| {
        world
            .resource::<Schedules>()
            .get(*label)
            .is_some_and(|s| s.systems_len() > 0)
    };
    let main: Vec<_> = world.resource::<MainScheduleOrder>().labels.clone();
    let main = main.into_iter().filter(|l| has_systems(world, l)).collect();
    world.resource_mut::<MainScheduleOrder>().labels = main;
    let fixed: Vec<_> = world.resource::<FixedMainScheduleOrder>().labels.clone();
    let fixed = fixed
        .into_iter()
        .filter(|l| has_systems(world, l))
        .collect();
    world.resource_mut::<FixedMainScheduleOrder>().labels = fixed;
}

/// One thread for the task pools: a headless run is one thread (the study runner runs one app
/// per thread), and a parallel query on a one-thread pool runs on the calling thread.
fn headless_task_pools() -> TaskPoolOptions {
    TaskPoolOptions::with_num_threads(1)
}

/// Takes `lander` out of the App with everything of its own: its trial's parts and its Rapier
/// world (every entity [`OfLander`] it), then the lander itself.
pub fn despawn_lander(world: &mut World, lander: Entity) {
    let owned: Vec<Entity> = world
        .query::<(Entity, &OfLander)>()
        .iter(world)
        .filter(|(_, of)| of.0 == lander)
        .map(|(e, _)| e)
        .collect();
    for e in owned {
        // A rigid leg goes with its hull, its parent.
        if let Ok(e) = world.get_entity_mut(e) {
            e.despawn();
        }
    }
    world.despawn(lander);
}

/// Spawns a lander for `spec` ([`spawn_lander`]) with the roster's scripted `pilot` in charge
/// (the benchmarks' and the tests' batches).
pub fn spawn_scripted_lander(
    world: &mut World,
    spec: &RunSpec,
    pilot: crate::input::roster::ScriptedPilot,
) -> Entity {
    let e = spawn_lander(world, spec);
    let pilot = crate::input::roster::scripted_pilot(pilot, &spec.scene);
    set_pilot_of(world, e, pilot);
    e
}

/// Put a scripted pilot in charge of the primary lander.
pub fn set_pilot(app: &mut App, pilot: Box<dyn Pilot>) {
    let e = lander::primary(app.world());
    set_pilot_of(app.world_mut(), e, pilot);
}

/// Put a scripted pilot in charge of lander `e`.
pub fn set_pilot_of(world: &mut World, e: Entity, pilot: Box<dyn Pilot>) {
    let mut l = world.entity_mut(e);
    if let Some(mut log) = l.get_mut::<RunLog>() {
        log.pilot = pilot.name().to_string();
    }
    l.insert(ScriptedPilot(pilot));
}

/// Record the primary lander's trials with `writer`.
pub fn set_writer(app: &mut App, writer: RunWriter) {
    lander::get_mut::<RunLog>(app.world_mut()).writer = Some(writer);
}

/// What a finished headless run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    pub trials: u32,
    pub counts: BTreeMap<Outcome, u32>,
    /// Recorded ticks.
    pub ticks: u64,
    pub elapsed: Duration,
}

impl RunReport {
    pub fn count(&self, o: Outcome) -> u32 {
        self.counts.get(&o).copied().unwrap_or(0)
    }

    /// `50 trials: 41 success, 3 crash, ... (82% success); 9123 ticks in 0.41 s (22000 ticks/s)`
    pub fn summary(&self) -> String {
        let parts: Vec<String> = Outcome::VARIANTS
            .iter()
            .filter(|&&o| o != Outcome::Aborted || self.count(o) > 0)
            .map(|&o| format!("{} {}", self.count(o), o))
            .collect();
        let pct = if self.trials > 0 {
            100.0 * f64::from(self.count(Outcome::Success)) / f64::from(self.trials)
        } else {
            0.0
        };
        let secs = self.elapsed.as_secs_f64();
        format!(
            "{} trials: {} ({pct:.0}% success); {} ticks in {secs:.2} s ({:.0} ticks/s)",
            self.trials,
            parts.join(", "),
            self.ticks,
            self.ticks as f64 / secs.max(1e-9)
        )
    }
}

/// One control tick (one `App::update`).
pub fn tick(app: &mut App) {
    app.update();
}

/// A batch App's first update has run (its startup schedules with it): see [`tick_batch`].
#[derive(Resource)]
struct BatchStarted;

/// One control tick of a batch App ([`headless_batch_app`]): every lander's tick.
///
/// The first is a whole `App::update`, which also runs the startup schedules. After it, only
/// what a batch's tick needs of an update: `First` (time, and the messages' update), the tick
/// (`FixedUpdate`), and the clearing of the change trackers that ends an update. The rest of an
/// update holds nothing a batch's flights read: the fixed-step loop's plumbing
/// (`RunFixedMainLoop`, `FixedMain`, and `FixedPostUpdate`'s signal that lets the messages
/// update, which is now always on), bevy_rapier's second pass over removed parts in
/// `PostUpdate` (the tick's own pass, first in its sync set, finds the same removals in the
/// same order before the next step), and `Last`'s frame count, one-shot systems' clean-up and
/// the window's record on exit. Each of those scopes moved a schedule out of `Schedules` and
/// back; at a few landers per App they were a fifth of the tick.
pub fn tick_batch(app: &mut App) {
    if !app.world().contains_resource::<BatchStarted>() {
        app.update();
        let world = app.world_mut();
        world.insert_resource(BatchStarted);
        world
            .resource_mut::<bevy::ecs::message::MessageRegistry>()
            .should_update = bevy::ecs::message::ShouldUpdateMessages::Always;
        return;
    }
    let world = app.world_mut();
    world.run_schedule(First);
    world.run_schedule(FixedUpdate);
    world.clear_trackers();
}

/// Run ticks until the run's last trial ends (or `max_ticks` updates pass).
pub fn run_to_end(app: &mut App, max_ticks: u64) -> Result<RunReport> {
    let t0 = Instant::now();
    for _ in 0..max_ticks {
        if lander::get::<TrialState>(app.world()).phase == TrialPhase::Done {
            break;
        }
        app.update();
    }
    let elapsed = t0.elapsed();
    if let Some(e) = lander::get::<RunLog>(app.world()).first_error() {
        return Err(Error::stopped(e));
    }
    let t = lander::get::<TrialState>(app.world());
    if t.phase != TrialPhase::Done {
        return Err(Error::config(format!(
            "the run did not finish within {max_ticks} ticks ({} trials done)",
            t.trials_done
        )));
    }
    Ok(RunReport {
        trials: t.trials_done,
        counts: t.counts.clone(),
        ticks: t.total_ticks,
        elapsed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::roster::ScriptedPilot;
    use crate::state::Observation;

    /// A batch flown by [`tick_batch`] flies as one flown by `App::update`, tick by tick: three
    /// landers over several trials (each trial's parts are despawned and handed over anew), one
    /// of them taken out halfway with its parts and its world, as a finished session leaves,
    /// and a new one boarded in its place.
    #[test]
    fn a_batch_ticked_without_app_update_flies_the_same() {
        let scene = SceneConfig::default();
        let spec = |seed| RunSpec::new(scene.clone(), seed, None);
        let fly = |fast: bool| {
            let mut a = headless_batch_app(&scene, |_| {});
            let pilots = [
                ScriptedPilot::Expert,
                ScriptedPilot::Idle,
                ScriptedPilot::Noisy,
            ];
            let mut landers: Vec<Entity> = (1..)
                .zip(pilots)
                .map(|(seed, p)| spawn_scripted_lander(a.world_mut(), &spec(seed), p))
                .collect();
            let mut seen = Vec::new();
            for t in 0..900 {
                if t == 450 {
                    let gone = landers.remove(1);
                    let w = a.world_mut();
                    despawn_lander(w, gone);
                    landers.push(spawn_scripted_lander(w, &spec(9), ScriptedPilot::Expert));
                }
                if fast {
                    tick_batch(&mut a);
                } else {
                    a.update();
                }
                let w = a.world();
                for &e in &landers {
                    let trial = w.get::<TrialState>(e).unwrap();
                    seen.push((w.get::<Observation>(e).unwrap().x, trial.trials_done));
                }
            }
            seen
        };
        let (slow, fast) = (fly(false), fly(true));
        assert_eq!(slow.len(), fast.len());
        for (k, (s, f)) in slow.iter().zip(&fast).enumerate() {
            assert_eq!(s.0.map(f64::to_bits), f.0.map(f64::to_bits), "reading {k}");
            assert_eq!(s.1, f.1, "reading {k}");
        }
        let trials: u32 = (0..3).map(|i| slow[slow.len() - 3 + i].1).sum();
        assert!(trials >= 4, "{trials} trials flown");
    }
}
