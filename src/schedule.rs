//! The one place where the order of a control tick is declared.
//!
//! Every control tick runs the `FixedUpdate` schedule once: the sets below in this order, with
//! Rapier's three physics sets (one step of `physics.dt`) between the engines and the observer.
//! In the game `Time<Fixed>` paces ticks at `timing.ticks_per_second` of wall time; headless runs
//! step one tick per `App::update` with no pacing.

use bevy::ecs::schedule::InternedSystemSet;
use bevy::prelude::*;
use bevy_rapier2d::plugin::PhysicsSet;

/// The stages of a control tick, in order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum TickSet {
    /// The active condition's plugin installs its autonomy when the condition or variant changed.
    Condition,
    /// Start a new trial when one is due: new seeded terrain, lander and start push.
    Reset,
    /// Pilots (gamepad, keyboard, scripted) write the human's command.
    Input,
    /// The autonomy's control (SAC or LQR on the Koopman model); empty under User Only.
    Autonomy,
    /// How the human's and the autonomy's controls combine into the applied control.
    Allocation,
    /// The applied control becomes engine impulses on the hull.
    Engines,
    /// The goal-relative state and contacts after the physics step.
    Observe,
    /// Model updates from the transition just observed (Online condition).
    Learning,
    /// Outcomes, trial counter, logs.
    Bookkeeping,
    /// The protocol follower: after a trial ends, the protocol picks the next condition and
    /// phase (and, after the data collection, fits the Individual model).
    Protocol,
    /// The game's session: its recording follows the protocol's phases (the introduction's
    /// folder, then the variant's), and a finished protocol returns to the menu.
    Session,
}

/// Inside [`TickSet::Condition`]: each condition's installer. They run under disjoint
/// conditions (only the active condition's runs), and the order is declared all the same, so
/// that Bevy's ambiguity detection (an error in the tests) proves the tick has no unordered
/// pair that could run either way.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum ConditionSet {
    UserOnly,
    Offline,
    Online,
}

/// Inside [`TickSet::Input`]: the devices, then a scripted pilot. Each writes the human's
/// command only when it has something to say (a connected pad, a held key, a pilot in
/// charge); when several do, the later wins: the keyboard over the pad, a scripted pilot
/// over both.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum InputSet {
    Gamepad,
    Keyboard,
    Scripted,
}

/// Inside [`TickSet::Session`]: the recording follows the protocol's phase first (the
/// introduction's folder closes), then a finished protocol returns to the menu.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum SessionSet {
    Recording,
    Play,
}

/// `Update`'s order, once a frame in the game (and in headless tests of the screens): keys held
/// as a screen opened are forgotten once released, then the window's pointer becomes menu
/// input, then the screens read their input, then the window shows the result, then a
/// screenshot of it is taken.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum FrameSet {
    HeldKeys,
    Pointer,
    Screens,
    View,
    Capture,
}

/// The stages of a control tick in the order they run, each with the name a profile gives it
/// (`mbsc bench`): the [`TickSet`]s, with Rapier's three physics sets (hand a trial's new parts
/// to Rapier; one step of `physics.dt`, each world read for the observer after its step; write
/// the bodies back where they are drawn) between the engines and the observer.
/// [`TickSchedulePlugin`] orders them from this list.
pub(crate) fn tick_stages() -> [(&'static str, InternedSystemSet); 14] {
    [
        ("condition", TickSet::Condition.intern()),
        ("reset", TickSet::Reset.intern()),
        ("input", TickSet::Input.intern()),
        ("autonomy", TickSet::Autonomy.intern()),
        ("allocation", TickSet::Allocation.intern()),
        ("engines", TickSet::Engines.intern()),
        ("physics-sync", PhysicsSet::SyncBackend.intern()),
        ("physics-step", PhysicsSet::StepSimulation.intern()),
        ("physics-writeback", PhysicsSet::Writeback.intern()),
        ("observe", TickSet::Observe.intern()),
        ("learning", TickSet::Learning.intern()),
        ("bookkeeping", TickSet::Bookkeeping.intern()),
        ("protocol", TickSet::Protocol.intern()),
        ("session", TickSet::Session.intern()),
    ]
}

/// The whole tick: every [`TickSet`] and Rapier's physics sets.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct Tick;

/// In `Last`, after Bevy's window-exit systems: where the trial in flight is recorded as
/// `aborted` when the program stops (a closed window's `AppExit` is written in `Last` too, and
/// the App stops right after that frame).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct RecordOnExit;

/// Whether control ticks run: the game's menu and pause screens stop them (physics included).
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TickGate {
    pub(crate) running: bool,
}

impl Default for TickGate {
    fn default() -> Self {
        Self { running: true }
    }
}

fn ticks_run(gate: Res<TickGate>) -> bool {
    gate.running
}

/// Declares the order of the tick's sets.
pub(crate) struct TickSchedulePlugin;

impl Plugin for TickSchedulePlugin {
    fn build(&self, app: &mut App) {
        // The stages one after another, all in the whole tick's set.
        let stages = tick_stages();
        for (_, stage) in stages {
            app.configure_sets(FixedUpdate, stage.in_set(Tick));
        }
        for pair in stages.windows(2) {
            app.configure_sets(FixedUpdate, pair[1].1.after(pair[0].1));
        }
        app.configure_sets(
            FixedUpdate,
            (
                ConditionSet::UserOnly,
                ConditionSet::Offline,
                ConditionSet::Online,
            )
                .chain()
                .in_set(TickSet::Condition),
        )
        .configure_sets(
            FixedUpdate,
            (InputSet::Gamepad, InputSet::Keyboard, InputSet::Scripted)
                .chain()
                .in_set(TickSet::Input),
        )
        .configure_sets(
            FixedUpdate,
            (SessionSet::Recording, SessionSet::Play)
                .chain()
                .in_set(TickSet::Session),
        );
        // Every set, physics included, runs only while the gate is open: one condition on the
        // sets' common parent, checked once per tick (not once per set).
        app.configure_sets(FixedUpdate, Tick.run_if(ticks_run));
        app.configure_sets(
            Update,
            (
                FrameSet::HeldKeys,
                FrameSet::Pointer,
                FrameSet::Screens,
                FrameSet::View,
                FrameSet::Capture,
            )
                .chain(),
        );
        app.init_resource::<TickGate>();
        #[cfg(feature = "window")]
        app.configure_sets(Last, RecordOnExit.after(bevy::window::ExitSystems));
    }
}
