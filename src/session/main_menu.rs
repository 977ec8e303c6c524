//! The main menu screen: keys, pad buttons and the mouse become [`MenuInput`]s; the plain
//! [`MenuModel`] applies them; "Start free play" and "Run protocol" start a session.
use crate::error::{Error, Result};

use super::going_on::Resumed;
use super::held::HeldAcross;
use super::menu_model::{MenuAction, MenuEvent, MenuModel, Mode, Timing};
use super::notice::Notice;
use super::recording::{self, ProtocolStart};
use super::{Screen, Session, SessionRoot};
use crate::bookkeeping::trial::RunLog;
use crate::bookkeeping::writer::RunWriter;
use crate::condition::library::ModelLibrary;
use crate::config::Condition;
use crate::experiment::ParticipantFolder;
use crate::input::gamepad::{ActivePad, InputSettings, pad_pressed};
use crate::lander::PrimaryLander;
use crate::seed;
use crate::state::{ActiveCondition, ActiveVariant, Scene, TrialState};
use crate::study::follower::{IndividualModel, ProtocolRun};
use crate::study::protocol::Stage;
use bevy::ecs::query::QueryData;
use bevy::ecs::system::SystemParam;
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::prelude::*;
use std::path::Path;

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
                (take_notice_word, menu_devices, apply_menu)
                    .chain()
                    .run_if(in_state(Screen::Menu))
                    .in_set(crate::schedule::FrameSet::Screens),
            );
    }
}

/// The menu starts from what the command line and the scene chose.
fn menu_from_settings(
    mut menu: ResMut<Menu>,
    settings: Res<InputSettings>,
    lander: Single<(&ActiveCondition, &ActiveVariant)>,
    time: Res<Time<Fixed>>,
    scene: Res<Scene>,
) {
    let (condition, variant) = *lander;
    let m = &mut menu.0;
    m.rule = scene.allocation.rule;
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

/// What a notice left by Esc said becomes the menu's message.
fn take_notice_word(mut left: ResMut<super::notice::LeftNotice>, mut menu: ResMut<Menu>) {
    if let Some(said) = left.0.take() {
        menu.0.message = Some(said);
    }
}

/// Keys and pad buttons become menu actions.
fn menu_devices(
    keys: Res<ButtonInput<KeyCode>>,
    held: Res<HeldAcross>,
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
        if held.fresh(&keys, k) {
            out.write(MenuInput(a));
        }
    }
    for ev in typed.read() {
        if ev.state.is_pressed()
            && !ev.repeat
            && !held.0.contains(&ev.key_code)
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
        Condition::Individual => ParticipantFolder::of(root, participant)
            .individual_model()
            .exists(),
        c => lib.get(c).is_some(),
    }
}

/// What starting a session changes of the lander the game flies.
#[derive(QueryData)]
#[query_data(mutable)]
struct Flown {
    library: &'static mut ModelLibrary,
    condition: &'static mut ActiveCondition,
    variant: &'static mut ActiveVariant,
    log: &'static mut RunLog,
    trial: &'static mut TrialState,
}

/// What starting a session changes.
#[derive(SystemParam)]
struct Start<'w, 's> {
    primary: Res<'w, PrimaryLander>,
    landers: Query<'w, 's, Flown>,
    root: Res<'w, SessionRoot>,
    session: ResMut<'w, Session>,
    scene: ResMut<'w, Scene>,
    settings: ResMut<'w, InputSettings>,
    time: ResMut<'w, Time<Fixed>>,
    /// In a browser: the study server's answer for the participant (no folder to read here).
    remote: Option<Res<'w, recording::RemotePlan>>,
    /// A participant's page: an interrupted recording restarts without the offer.
    page: Option<Res<'w, super::ParticipantPage>>,
    /// The Latin-square row, when it is not the ID's (the study server's, `rehearse --row`).
    assigned: Option<Res<'w, super::latin_row::AssignedRow>>,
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
        let Ok(flown) = start.landers.get(start.primary.0) else {
            return;
        };
        let check = |id: &str, c: Condition| has_model(flown.library, &start.root.root, id, c);
        let event = menu.0.apply(a.clone(), &check);
        // An offer to restart holds only while its message is shown (a start clears the
        // message itself, and is what the offer is for).
        if *a != MenuAction::Activate && menu.0.message.is_none() {
            start.session.restart_offered = None;
        }
        match event {
            None => {}
            Some(MenuEvent::Quit) => {
                exit.write(AppExit::Success);
            }
            Some(MenuEvent::Start(mode)) => match start_session(&menu.0, mode, &mut start) {
                Ok(screen) => {
                    menu.0.message = None;
                    next.set(screen)
                }
                Err(e) => menu.0.message = Some(e.to_string()),
            },
        }
    }
}

/// The participant's Individual model, when saved: the study server's copy for a page, else
/// the file at `ind`.
fn load_individual(
    library: &mut ModelLibrary,
    ind: &Path,
    remote: Option<&str>,
    scene: &crate::config::SceneConfig,
) -> Result<()> {
    if let Some(text) = remote {
        let origin = ind.display().to_string();
        let m = crate::learning::model_file::LearnedModel::from_ron_str(text, &origin)?;
        m.check_tick(scene.physics.dt, &origin)?;
        let source = crate::learning::model_file::ModelSource::of(ind, text.as_bytes());
        library.insert_file(Condition::Individual, m, origin, source);
    } else if ind.exists() {
        library.load(Condition::Individual, ind, scene)?;
        info!("models: individual from {}", ind.display());
    }
    Ok(())
}

/// What "Run protocol" does for the menu's participant and variant: a participant's page goes
/// on with an interrupted part where the protocol stands on the server (`going_on`, for
/// Latin-square row, ticks per second and run seed `at`); otherwise the folder's plan, an
/// interrupted part restarted when asked a second time (at once on a page), or the offer to.
fn protocol_start(
    m: &MenuModel,
    s: &mut Start,
    root: &Path,
    (row, ticks_per_second, run_seed): (usize, f64, u64),
) -> Result<(ProtocolStart, Option<Resumed>)> {
    let id = m.participant.as_str();
    let resumed = match (&s.page, &s.remote) {
        (Some(_), Some(r)) if matches!(r.now, Ok(ProtocolStart::Interrupted { .. })) => r
            .going_on
            .as_ref()
            .and_then(|g| g.resume(&s.scene, m.variant, row, ticks_per_second, run_seed)),
        _ => None,
    };
    if let Some(r) = resumed {
        let start = if r.in_intro {
            ProtocolStart::Full
        } else {
            ProtocolStart::ConditionsOnly {
                next_trial: r.next_trial,
            }
        };
        return Ok((start, Some(r)));
    }
    // A second "Run protocol" for the same ID and variant, right after being told the
    // recording was interrupted, restarts it.
    let asked = (id.to_string(), m.variant);
    let restart = s.session.restart_offered.take() == Some(asked.clone()) || s.page.is_some();
    let plan = match &s.remote {
        Some(r) => r.plan(id, restart)?,
        None => recording::plan_protocol(root, id, m.variant, &s.scene.protocol, restart)?,
    };
    match plan {
        ProtocolStart::Interrupted { message } => {
            s.session.restart_offered = Some(asked);
            Err(Error::refused(message))
        }
        start => Ok((start, None)),
    }
}

/// Starts a session of `mode` with the menu's choices: the participant's Individual model if
/// saved, new trials (counted from the first, with this start's seeds), a new recording in the
/// participant's folder ([`recording`]), the input mapping and timing, and free play's
/// condition or the protocol.
fn start_session(m: &MenuModel, mode: Mode, s: &mut Start) -> Result<Screen> {
    let e = s.primary.0;
    let lander_seed = s
        .landers
        .get(e)
        .map_err(|_| Error::stopped("the game has no lander to fly"))?
        .trial
        .run_seed;
    let id = m.participant.as_str();
    let root = s.root.root.clone();
    let ticks_per_second = m.timing.ticks_per_second();
    // The Latin-square row: the study server's for a page, the ID's number in the lab.
    let row = s.assigned.as_ref().map_or_else(
        || {
            super::latin_row::latin_square_row(
                id,
                super::latin_row::latin_square_rows(&s.scene.protocol),
            )
        },
        |r| r.0,
    );
    // The session's seeds: its own for each start of free play, the ID's for the protocol.
    let game_seed = s.session.game_seed.unwrap_or(lander_seed);
    let run_seed = seed::session_seed(
        game_seed,
        seed::Session::Person {
            id,
            free_play_start: (mode == Mode::FreePlay).then_some(s.session.starts + 1),
        },
    );
    let (protocol_start, resumed) = match mode {
        Mode::Protocol => {
            let (start, resumed) = protocol_start(m, s, &root, (row, ticks_per_second, run_seed))?;
            (Some(start), resumed)
        }
        Mode::FreePlay => (None, None),
    };
    let mut l = s
        .landers
        .get_mut(e)
        .map_err(|_| Error::stopped("the game has no lander to fly"))?;
    let folder = ParticipantFolder::of(&root, id);
    let ind = folder.individual_model();
    let remote_individual = s.remote.as_ref().and_then(|r| r.individual.as_deref());
    load_individual(&mut l.library, &ind, remote_individual, &s.scene)?;
    let web = s.remote.as_ref().and_then(|r| r.web.clone());
    let rec = protocol_start
        .as_ref()
        .map(|p| recording::ProtocolRecording {
            participant: id.to_string(),
            dir: folder.dir().to_path_buf(),
            variant: m.variant,
            in_intro: resumed
                .as_ref()
                .map_or(*p == ProtocolStart::Full, |r| r.in_intro),
            row,
            web,
        });
    let writer = match (&rec, s.root.record) {
        (_, false) => None,
        (Some(r), true) => Some(match &resumed {
            Some(_) => RunWriter::go_on_remote(&r.part())?,
            None => r.first_writer()?,
        }),
        (None, true) => Some(RunWriter::create_for_person(&folder.free_play()?)?),
    };
    s.session.dir = writer.as_ref().map(|w| w.dir().to_path_buf());
    l.log.writer = writer;
    // A new session's trials: counted from the first (or on from the introduction), with seeds
    // of their own.
    s.session.starts += 1;
    s.session.game_seed = Some(game_seed);
    let first = match (&resumed, protocol_start) {
        (Some(r), _) => r.next_trial,
        (None, Some(ProtocolStart::ConditionsOnly { next_trial })) => next_trial,
        _ => 0,
    };
    *l.trial = TrialState::starting_at(run_seed, first, None);
    l.log.pilot = m.participant.clone();
    s.settings.0.dominant_hand = m.hand;
    s.settings.0.invert_side_axis = m.invert_side_axis;
    s.settings.0.dead_zone = m.dead_zone;
    l.log.settings = Some(crate::bookkeeping::log::InputRecord::of(&s.settings.0));
    *s.time = Time::<Fixed>::from_hz(ticks_per_second);
    l.variant.0 = m.variant;
    s.scene.0.allocation.rule = m.rule;
    s.session.participant = m.participant.clone();
    s.session.mode = Some(mode);
    s.session.announced = None;
    s.commands.entity(e).remove::<ProtocolRun>();
    s.commands.remove_resource::<recording::ProtocolRecording>();
    let Some(rec) = rec else {
        l.condition.0 = m.condition;
        l.log.phase = None;
        l.log.archive = None;
        return Ok(Screen::Playing);
    };
    // With the introduction recorded, on to the first block.
    let stage = if rec.in_intro {
        Stage::Introduction
    } else {
        Stage::Conditions
    };
    let p = match &resumed {
        Some(r) => r.protocol.clone(),
        None => recording::participant_protocol(&s.scene, rec.row, ticks_per_second, stage),
    };
    l.log.archive = Some(
        resumed
            .as_ref()
            .map_or_else(Vec::new, |r| r.archive.clone()),
    );
    let individual = rec.in_intro.then(|| IndividualModel {
        source: format!("{id}: data-collection trials"),
        save_to: s.root.record.then_some(ind),
    });
    s.session.announced = Some(p.phase);
    // A participant's first training trial comes after the task's instructions and the plan;
    // a session of the conditions after a word of what it holds.
    // A participant's page does not show the ID (the platform's, 24 characters).
    let shown = if s.page.is_some() { "" } else { id };
    let notice = if resumed.is_some() {
        Notice::going_on(&p)
    } else if rec.in_intro {
        Notice::instructions_for(shown, &s.scene.success, &p, Screen::Playing)
    } else {
        Notice::conditions_session(shown, &p)
    };
    let run = ProtocolRun::begin(p, &l.trial, &mut l.log, &mut l.condition, individual);
    s.commands.entity(e).insert(run);
    if let Some(learner) = resumed.and_then(|r| r.learner) {
        s.commands.entity(e).insert(learner);
    }
    if s.root.record {
        s.commands.insert_resource(rec);
    }
    s.commands.insert_resource(notice);
    Ok(Screen::Notice)
}
