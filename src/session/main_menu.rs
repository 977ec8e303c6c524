//! The main menu screen: keys, pad buttons and the mouse become [`MenuInput`]s; the plain
//! [`MenuModel`] applies them; "Start free play" and "Run protocol" start a session.

use super::menu::{MenuAction, MenuEvent, MenuModel, Mode, Timing};
use super::{Screen, Session, SessionRoot};
use crate::bookkeeping::log::RunWriter;
use crate::bookkeeping::trial::RunLog;
use crate::condition::library::ModelLibrary;
use crate::config::Condition;
use crate::input::gamepad::{ActivePad, InputSettings, pad_pressed};
use crate::state::{ActiveCondition, ActiveVariant, Scene, TrialState};
use crate::study::follower::{IndividualModel, ProtocolRun};
use crate::study::protocol::Protocol;
use bevy::ecs::system::SystemParam;
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::prelude::*;
use std::path::{Path, PathBuf};

/// A menu action from any device (keys, pad, mouse).
#[derive(Message, Debug, Clone, PartialEq)]
pub struct MenuInput(pub MenuAction);

/// The main menu's state.
#[derive(Resource, Debug, Clone, Default)]
pub struct Menu(pub MenuModel);

pub struct MainMenuPlugin;

impl Plugin for MainMenuPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<MenuInput>()
            .init_resource::<Menu>()
            .add_systems(Startup, menu_from_settings)
            .add_systems(
                Update,
                (menu_devices, apply_menu)
                    .chain()
                    .run_if(in_state(Screen::Menu)),
            );
    }
}

/// The menu starts from what the command line and the scene chose.
fn menu_from_settings(
    mut menu: ResMut<Menu>,
    settings: Res<InputSettings>,
    condition: Res<ActiveCondition>,
    variant: Res<ActiveVariant>,
    time: Res<Time<Fixed>>,
) {
    let m = &mut menu.0;
    m.hand = settings.0.dominant_hand;
    m.invert_side_axis = settings.0.invert_side_axis;
    m.dead_zone = settings.0.dead_zone;
    m.condition = condition.0;
    m.variant = variant.0;
    m.timing = if (1.0 / time.timestep().as_secs_f64() - 50.0).abs() < 1.0 {
        Timing::RealTime
    } else {
        Timing::Study
    };
}

/// Keys and pad buttons become menu actions.
fn menu_devices(
    keys: Res<ButtonInput<KeyCode>>,
    mut typed: MessageReader<KeyboardInput>,
    pads: Query<(Entity, &Gamepad)>,
    active: Res<ActivePad>,
    mut out: MessageWriter<MenuInput>,
) {
    for (k, a) in [
        (KeyCode::ArrowUp, MenuAction::Up),
        (KeyCode::ArrowDown, MenuAction::Down),
        (KeyCode::ArrowLeft, MenuAction::Left),
        (KeyCode::ArrowRight, MenuAction::Right),
        (KeyCode::Enter, MenuAction::Activate),
        (KeyCode::NumpadEnter, MenuAction::Activate),
        (KeyCode::Backspace, MenuAction::Backspace),
    ] {
        if keys.just_pressed(k) {
            out.write(MenuInput(a));
        }
    }
    for ev in typed.read() {
        if ev.state.is_pressed()
            && let Key::Character(s) = &ev.logical_key
        {
            for c in s.chars().filter(|c| !c.is_control()) {
                out.write(MenuInput(MenuAction::Type(c)));
            }
        }
    }
    for (b, a) in [
        (GamepadButton::DPadUp, MenuAction::Up),
        (GamepadButton::DPadDown, MenuAction::Down),
        (GamepadButton::DPadLeft, MenuAction::Left),
        (GamepadButton::DPadRight, MenuAction::Right),
        (GamepadButton::South, MenuAction::Activate),
        (GamepadButton::Start, MenuAction::Activate),
    ] {
        if pad_pressed(&pads, &active, b) {
            out.write(MenuInput(a));
        }
    }
}

/// Whether `condition` can run for `participant`: its model is loaded, or (Individual) saved.
pub fn has_model(lib: &ModelLibrary, root: &Path, participant: &str, condition: Condition) -> bool {
    match condition {
        Condition::UserOnly | Condition::Online => true,
        Condition::Individual => individual_model_path(root, participant).exists(),
        c => lib.get(c).is_some(),
    }
}

/// Where a participant's Individual model is kept.
pub fn individual_model_path(root: &Path, participant: &str) -> PathBuf {
    root.join(participant).join("models").join("individual.ron")
}

/// What starting a session changes.
#[derive(SystemParam)]
struct Start<'w, 's> {
    library: ResMut<'w, ModelLibrary>,
    root: Res<'w, SessionRoot>,
    session: ResMut<'w, Session>,
    scene: Res<'w, Scene>,
    settings: ResMut<'w, InputSettings>,
    condition: ResMut<'w, ActiveCondition>,
    variant: ResMut<'w, ActiveVariant>,
    time: ResMut<'w, Time<Fixed>>,
    log: ResMut<'w, RunLog>,
    trial: Res<'w, TrialState>,
    commands: Commands<'w, 's>,
}

fn apply_menu(
    mut input: MessageReader<MenuInput>,
    mut menu: ResMut<Menu>,
    mut start: Start,
    mut next: ResMut<NextState<Screen>>,
    mut exit: MessageWriter<AppExit>,
) {
    for MenuInput(a) in input.read() {
        let check = |id: &str, c: Condition| has_model(&start.library, &start.root.root, id, c);
        match menu.0.apply(a.clone(), &check) {
            None => {}
            Some(MenuEvent::Quit) => {
                exit.write(AppExit::Success);
            }
            Some(MenuEvent::Start(mode)) => match start_session(&menu.0, mode, &mut start) {
                Ok(()) => next.set(Screen::Playing),
                Err(e) => menu.0.message = Some(e),
            },
        }
    }
}

/// Starts a session of `mode` with the menu's choices: the participant's Individual model if
/// saved, a new session folder when recording, the input mapping and timing, and free play's
/// condition or the protocol.
fn start_session(m: &MenuModel, mode: Mode, s: &mut Start) -> Result<(), String> {
    let ind = individual_model_path(&s.root.root, &m.participant);
    if ind.exists() {
        s.library.load(Condition::Individual, &ind, &s.scene)?;
    }
    if s.root.record && (s.session.dir.is_none() || s.session.participant != m.participant) {
        let w = match (&s.root.first_dir, s.session.dir.is_none()) {
            (Some(d), true) => RunWriter::create(d),
            _ => RunWriter::create_timestamped(&s.root.root.join(&m.participant), "session"),
        }?;
        s.session.dir = Some(w.dir().to_path_buf());
        s.log.writer = Some(w);
    }
    s.log.pilot = m.participant.clone();
    s.settings.0.dominant_hand = m.hand;
    s.settings.0.invert_side_axis = m.invert_side_axis;
    s.settings.0.dead_zone = m.dead_zone;
    *s.time = Time::<Fixed>::from_hz(m.timing.ticks_per_second());
    s.variant.0 = m.variant;
    s.session.participant = m.participant.clone();
    s.session.mode = Some(mode);
    match mode {
        Mode::FreePlay => {
            s.commands.remove_resource::<ProtocolRun>();
            s.condition.0 = m.condition;
            s.log.phase = None;
            s.log.archive = None;
        }
        Mode::Protocol => {
            // The participant's row of the Latin square: the digits of the ID.
            let digits: String = m.participant.chars().filter(char::is_ascii_digit).collect();
            let index = digits.parse::<usize>().unwrap_or(0);
            let p = Protocol::new(s.scene.protocol.clone(), index, m.timing.ticks_per_second());
            s.log.archive = Some(Vec::new());
            let individual = IndividualModel {
                source: format!("{}: data-collection trials", m.participant),
                save_to: s.root.record.then_some(ind),
            };
            let run =
                ProtocolRun::begin(p, &s.trial, &mut s.log, &mut s.condition, Some(individual));
            s.commands.insert_resource(run);
        }
    }
    Ok(())
}
