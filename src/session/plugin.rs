//! The session's states and the systems that move between them.
//!
//! `Screen::Menu` (ticks stopped) -> Start -> `Screen::Playing` (ticks run) <-> `Screen::Paused`
//! (Esc or the pad's Start; also when the active pad is unplugged, until it is plugged back).
//! The first pad that connects drives the lander. Every start records into the participant's
//! session folder, `<root>/<ID>/session-<UTC stamp>/`, created new (never overwritten); the
//! protocol mode fits the Individual model from the data-collection trials and saves it in
//! `<root>/<ID>/models/`.

use super::menu::{Item, MenuAction, MenuEvent, MenuModel, Mode};
use crate::bookkeeping::log::RunWriter;
use crate::bookkeeping::trial::{RunLog, abort_trial};
use crate::condition::Condition;
use crate::condition::library::ModelLibrary;
use crate::input::gamepad::InputSettings;
use crate::learning::model_file::LearnedModel;
use crate::schedule::{TickGate, TickSet};
use crate::state::ActiveCondition;
use crate::state::ActiveVariant;
use crate::state::Scene;
use crate::state::TrialStart;
use crate::state::TrialState;
use crate::study::protocol::{Fed, Phase, Protocol};
use bevy::input::gamepad::{GamepadConnection, GamepadConnectionEvent};
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::prelude::*;
use std::path::{Path, PathBuf};

/// Which screen the game shows.
#[derive(States, Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Screen {
    #[default]
    Menu,
    Playing,
    Paused,
}

/// A menu action from any device (keys, pad, mouse).
#[derive(Message, Debug, Clone, PartialEq)]
pub struct MenuInput(pub MenuAction);

/// The main menu's state.
#[derive(Resource, Debug, Clone, Default)]
pub struct Menu(pub MenuModel);

/// The pause menu.
#[derive(Resource, Debug, Clone, Default)]
pub struct PauseMenu {
    pub cursor: usize,
    /// Why the game paused by itself (the pad was unplugged), if it did.
    pub reason: Option<String>,
}

pub const PAUSE_ITEMS: [&str; 3] = ["Resume", "Restart trial", "Back to menu"];

/// The pad that drives the lander: the first that connected.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ActivePad(pub Option<Entity>);

/// The running session.
#[derive(Resource, Debug, Clone, Default)]
pub struct Session {
    pub participant: String,
    pub mode: Option<Mode>,
    /// Where this session records (None: not recording).
    pub dir: Option<PathBuf>,
    pub protocol: Option<Protocol>,
    /// What the protocol has been told of the run.
    fed: Fed,
}

/// Toggles of the play screen.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PlayToggles {
    /// The experimenter overlay (key O or F1).
    pub overlay: bool,
    /// The trail of the last seconds of flight (key T).
    pub trail: bool,
}

/// Where sessions are recorded, and whether to record.
#[derive(Resource, Debug, Clone)]
pub struct SessionRoot {
    pub root: PathBuf,
    pub record: bool,
    /// An explicit folder for the first session (`mbsc play --out`).
    pub first_dir: Option<PathBuf>,
}

pub struct SessionPlugin {
    pub start: Screen,
    pub root: SessionRoot,
}

impl Plugin for SessionPlugin {
    fn build(&self, app: &mut App) {
        app.insert_state(self.start)
            .add_message::<MenuInput>()
            .init_resource::<Menu>()
            .init_resource::<PauseMenu>()
            .init_resource::<ActivePad>()
            .init_resource::<Session>()
            .init_resource::<PlayToggles>()
            .insert_resource(self.root.clone())
            .add_systems(Startup, menu_from_settings)
            .add_systems(OnEnter(Screen::Menu), |mut g: ResMut<TickGate>| {
                g.running = false
            })
            .add_systems(OnEnter(Screen::Playing), |mut g: ResMut<TickGate>| {
                g.running = true
            })
            .add_systems(OnEnter(Screen::Paused), |mut g: ResMut<TickGate>| {
                g.running = false
            })
            .add_systems(PreUpdate, watch_pads.after(bevy::input::InputSystems))
            .add_systems(
                Update,
                (menu_devices, apply_menu)
                    .chain()
                    .run_if(in_state(Screen::Menu)),
            )
            .add_systems(Update, play_keys.run_if(in_state(Screen::Playing)))
            .add_systems(Update, pause_keys.run_if(in_state(Screen::Paused)))
            .add_systems(
                FixedUpdate,
                follow_protocol
                    .after(TickSet::Bookkeeping)
                    .run_if(in_state(Screen::Playing)),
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
        super::menu::Timing::RealTime
    } else {
        super::menu::Timing::Study
    };
}

fn pad_pressed(pads: &Query<(Entity, &Gamepad)>, active: &ActivePad, b: GamepadButton) -> bool {
    pads.iter()
        .any(|(e, p)| active.0.is_none_or(|a| a == e) && p.just_pressed(b))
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

#[allow(clippy::too_many_arguments)]
fn apply_menu(
    mut input: MessageReader<MenuInput>,
    mut menu: ResMut<Menu>,
    mut library: ResMut<ModelLibrary>,
    root: Res<SessionRoot>,
    mut session: ResMut<Session>,
    scene: Res<Scene>,
    mut settings: ResMut<InputSettings>,
    mut condition: ResMut<ActiveCondition>,
    mut variant: ResMut<ActiveVariant>,
    mut time: ResMut<Time<Fixed>>,
    mut log: ResMut<RunLog>,
    trial: Res<TrialState>,
    mut next: ResMut<NextState<Screen>>,
    mut exit: MessageWriter<AppExit>,
) {
    for MenuInput(a) in input.read() {
        let check = |id: &str, c: Condition| has_model(&library, &root.root, id, c);
        let Some(ev) = menu.0.apply(a.clone(), &check) else {
            continue;
        };
        match ev {
            MenuEvent::Quit => {
                exit.write(AppExit::Success);
            }
            MenuEvent::Start(mode) => {
                let m = menu.0.clone();
                // The participant's Individual model, if saved.
                let ind = individual_model_path(&root.root, &m.participant);
                if ind.exists()
                    && let Err(e) = library.load(Condition::Individual, &ind, &scene)
                {
                    menu.0.message = Some(e);
                    continue;
                }
                // Record into a new session folder.
                if root.record && (session.dir.is_none() || session.participant != m.participant) {
                    let made = match (&root.first_dir, session.dir.is_none()) {
                        (Some(d), true) => RunWriter::create(d),
                        _ => RunWriter::create_timestamped(
                            &root.root.join(&m.participant),
                            "session",
                        ),
                    };
                    match made {
                        Ok(w) => {
                            session.dir = Some(w.dir().to_path_buf());
                            log.writer = Some(w);
                        }
                        Err(e) => {
                            menu.0.message = Some(e);
                            continue;
                        }
                    }
                }
                log.pilot = m.participant.clone();
                settings.0.dominant_hand = m.hand;
                settings.0.invert_side_axis = m.invert_side_axis;
                settings.0.dead_zone = m.dead_zone;
                *time = Time::<Fixed>::from_hz(m.timing.ticks_per_second());
                variant.0 = m.variant;
                session.participant = m.participant.clone();
                session.mode = Some(mode);
                session.fed = Fed {
                    trials: trial.trials_done,
                    ticks: trial.total_ticks,
                };
                match mode {
                    Mode::FreePlay => {
                        session.protocol = None;
                        condition.0 = m.condition;
                        log.phase = "free".into();
                        log.archive = None;
                    }
                    Mode::Protocol => {
                        let digits: String =
                            m.participant.chars().filter(char::is_ascii_digit).collect();
                        let index = digits.parse::<usize>().unwrap_or(0);
                        let p = Protocol::new(
                            scene.protocol.clone(),
                            index,
                            m.timing.ticks_per_second(),
                        );
                        condition.0 = p.condition().unwrap_or(Condition::UserOnly);
                        log.phase = p.phase.label();
                        log.archive = Some(Vec::new());
                        session.protocol = Some(p);
                    }
                }
                next.set(Screen::Playing);
            }
        }
    }
}

fn play_keys(
    keys: Res<ButtonInput<KeyCode>>,
    pads: Query<(Entity, &Gamepad)>,
    active: Res<ActivePad>,
    mut toggles: ResMut<PlayToggles>,
    mut pause: ResMut<PauseMenu>,
    mut next: ResMut<NextState<Screen>>,
) {
    if keys.just_pressed(KeyCode::Escape) || pad_pressed(&pads, &active, GamepadButton::Start) {
        *pause = PauseMenu::default();
        next.set(Screen::Paused);
    }
    if keys.just_pressed(KeyCode::KeyO) || keys.just_pressed(KeyCode::F1) {
        toggles.overlay = !toggles.overlay;
    }
    if keys.just_pressed(KeyCode::KeyT) {
        toggles.trail = !toggles.trail;
    }
}

#[allow(clippy::too_many_arguments)]
fn pause_keys(
    keys: Res<ButtonInput<KeyCode>>,
    pads: Query<(Entity, &Gamepad)>,
    active: Res<ActivePad>,
    mut pause: ResMut<PauseMenu>,
    mut next: ResMut<NextState<Screen>>,
    mut trial: ResMut<TrialState>,
    mut log: ResMut<RunLog>,
    condition: Res<ActiveCondition>,
    start: Option<Res<TrialStart>>,
    mut menu: ResMut<Menu>,
) {
    let n = PAUSE_ITEMS.len();
    let pressed =
        |k: KeyCode, b: GamepadButton| keys.just_pressed(k) || pad_pressed(&pads, &active, b);
    if pressed(KeyCode::ArrowUp, GamepadButton::DPadUp) {
        pause.cursor = (pause.cursor + n - 1) % n;
    }
    if pressed(KeyCode::ArrowDown, GamepadButton::DPadDown) {
        pause.cursor = (pause.cursor + 1) % n;
    }
    let resume = pressed(KeyCode::Escape, GamepadButton::Start);
    let choose = pressed(KeyCode::Enter, GamepadButton::South);
    if resume && pause.reason.is_none() {
        next.set(Screen::Playing);
        return;
    }
    if !choose {
        return;
    }
    match pause.cursor {
        0 => {
            if pause.reason.is_none() || active.0.is_some() || pads.is_empty() {
                pause.reason = None;
                next.set(Screen::Playing);
            }
        }
        1 => {
            abort_trial(&mut trial, &mut log, &condition, start.as_deref());
            pause.reason = None;
            next.set(Screen::Playing);
        }
        _ => {
            abort_trial(&mut trial, &mut log, &condition, start.as_deref());
            menu.0.message = Some("Back in the menu: the trial was recorded as aborted".into());
            menu.0.cursor = menu.0.cursor.min(super::menu::ITEMS.len() - 1);
            if menu.0.item() != Item::FreePlay && menu.0.item() != Item::Protocol {
                menu.0.cursor = super::menu::ITEMS
                    .iter()
                    .position(|i| *i == Item::FreePlay)
                    .unwrap_or(0);
            }
            next.set(Screen::Menu);
        }
    }
}

/// The first pad to connect drives; unplugging it mid-flight pauses, plugging one back resumes.
fn watch_pads(
    mut events: MessageReader<GamepadConnectionEvent>,
    mut active: ResMut<ActivePad>,
    screen: Res<State<Screen>>,
    mut next: ResMut<NextState<Screen>>,
    mut pause: ResMut<PauseMenu>,
) {
    for ev in events.read() {
        match &ev.connection {
            GamepadConnection::Connected { .. } => {
                if active.0.is_none() {
                    active.0 = Some(ev.gamepad);
                }
                if *screen.get() == Screen::Paused && pause.reason.is_some() {
                    active.0 = Some(ev.gamepad);
                    pause.reason = None;
                    next.set(Screen::Playing);
                }
            }
            GamepadConnection::Disconnected => {
                if active.0 == Some(ev.gamepad) {
                    active.0 = None;
                    if *screen.get() == Screen::Playing {
                        *pause = PauseMenu {
                            cursor: 0,
                            reason: Some(
                                "The gamepad was unplugged: plug it back in to resume".into(),
                            ),
                        };
                        next.set(Screen::Paused);
                    }
                }
            }
        }
    }
}

/// Protocol mode: after each trial, the protocol decides the next condition; after the data
/// collection the Individual model is fitted and saved; at the end, back to the menu.
#[allow(clippy::too_many_arguments)]
fn follow_protocol(
    mut session: ResMut<Session>,
    trial: Res<TrialState>,
    mut log: ResMut<RunLog>,
    mut condition: ResMut<ActiveCondition>,
    mut library: ResMut<ModelLibrary>,
    scene: Res<Scene>,
    root: Res<SessionRoot>,
    mut menu: ResMut<Menu>,
    mut next: ResMut<NextState<Screen>>,
) {
    let participant = session.participant.clone();
    let session = &mut *session;
    let Some(p) = session.protocol.as_mut() else {
        return;
    };
    let success = trial.last_outcome == Some(crate::state::Outcome::Success);
    let Some(was) = p.feed(
        &mut session.fed,
        trial.trials_done,
        trial.total_ticks,
        success,
    ) else {
        return;
    };
    log.phase = p.phase.label();
    if was == Phase::DataCollection {
        let data: Vec<_> = log
            .archive
            .as_ref()
            .map(|a| {
                a.iter()
                    .filter(|(t, _)| t.phase == "data")
                    .map(|(_, rows)| crate::bookkeeping::log::trajectory(rows))
                    .collect()
            })
            .unwrap_or_default();
        let source = vec![format!("{participant}: data-collection trials")];
        let model = LearnedModel::fit(
            crate::learning::basis::Basis::Nonlinear,
            &data,
            scene.learning.reset_jump,
            scene.physics.dt,
            source,
        );
        let path = individual_model_path(&root.root, &participant);
        let path = if path.exists() {
            path.with_file_name(format!(
                "individual-{}.ron",
                crate::bookkeeping::log::utc_stamp(std::time::SystemTime::now())
            ))
        } else {
            path
        };
        if root.record
            && let Err(e) = crate::bookkeeping::log::write_new_file(&path, &model.to_ron_string())
        {
            warn!("{e}");
        }
        library.insert(Condition::Individual, model, path.display().to_string());
    }
    match p.condition() {
        Some(c) => condition.0 = c,
        None => {
            menu.0.message = Some(format!("The protocol is finished for {participant}"));
            session.protocol = None;
            next.set(Screen::Menu);
        }
    }
}
