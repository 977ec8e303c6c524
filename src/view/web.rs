//! The game in a browser (feature `web`, wasm32): what the page's script calls. The script
//! (`web/main.js`) runs the device check and the consent, asks the study server what "Run
//! protocol" does for the participant in the page's URL, then calls [`start`] with that answer.
//! The game is the participant's ([`ParticipantPage`]): it runs the protocol at once, as "Run
//! protocol" does, on the Latin-square row the server assigned, and shows nothing of the
//! experimenter's (an interrupted recording is set aside on the server and restarted without
//! the menu's offer). The recording goes to the thread's outbox (`bookkeeping::outbox`); the
//! script takes it with [`take_uploads`] and uploads it, and when the page is closed takes the
//! trial in flight with [`abort_in_flight`]. [`page_hidden`] pauses a trial while the page is
//! hidden.

use crate::app::RunSpec;
use crate::bookkeeping::outbox::{self, Outbox};
use crate::bookkeeping::trial::{Attention, AttentionClock, RunLog};
use crate::condition::library::ModelLibrary;
use crate::config::{Condition, SceneConfig, Variant};
use crate::input::roster::PilotChoice;
use crate::session::main_menu::{Menu, MenuInput};
use crate::session::menu_model::{ITEMS, Item, MenuAction, MenuModel};
use crate::session::pause::{PARTICIPANT_ITEMS, PauseMenu};
use crate::session::recording::RemotePlan;
use crate::session::{ParticipantPage, Screen, SessionRoot};
use crate::state::Phase;
use bevy::prelude::*;
use bevy::window::Window;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use wasm_bindgen::prelude::*;

/// What the page's script passes to [`start`] (the server's answer, and the URL's options).
#[derive(Debug, Deserialize)]
struct StartOptions {
    participant: String,
    variant: Variant,
    /// The scene the server's study flies (RON).
    scene: String,
    plan: RemotePlan,
    /// This page load's name.
    attempt: String,
    /// A scripted pilot (`expert`, `participant-3`): a test option the server allows or not.
    #[serde(default)]
    pilot: Option<String>,
    /// The game's seed (`seed=` in the link); 0 when absent, as `mbsc play --seed`'s default,
    /// so a participant's trials are the same online and in the lab.
    #[serde(default)]
    seed: Option<u64>,
}

/// Where the protocol is, for the page (its end screen, then the completion link).
#[derive(Debug, Clone, Default, Serialize)]
struct Progress {
    screen: String,
    phase: Option<String>,
    finished: bool,
    /// Trials recorded in this page load.
    trials: u32,
    error: Option<String>,
}

thread_local! {
    static PROGRESS: RefCell<Progress> = RefCell::new(Progress::default());
    /// Whether the page was hidden (another tab, a minimised window) since the game last
    /// looked: a hidden page draws no frames, so the game sees it on the first one back.
    static HIDDEN: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    /// The page's attention since it opened, as the script last said ([`attention`]).
    static ATTENTION: std::cell::Cell<Attention> = std::cell::Cell::new(Attention::default());
}

fn fail(e: impl std::fmt::Display) -> JsValue {
    JsValue::from_str(&format!("mbsc: {e}"))
}

/// Opens the game in the page's `<canvas id="mbsc">` (see the module's text).
#[wasm_bindgen]
pub fn start(options: &str) -> Result<(), JsValue> {
    console_error_panic_hook();
    let o: StartOptions = serde_json::from_str(options).map_err(fail)?;
    crate::session::menu_model::check_participant_id(&o.participant).map_err(fail)?;
    let scene = SceneConfig::from_ron_str(&o.scene, "the study's scene").map_err(fail)?;
    outbox::install(Outbox::for_participant(&o.participant, &o.attempt));
    let seed = o.seed.unwrap_or(crate::seed::GAME_SEED);
    let mut spec = RunSpec::new(scene.clone(), seed, None);
    spec.variant = o.variant;
    spec.models = ModelLibrary::default().with_shipped(&scene).map_err(fail)?;
    let pilot = match &o.pilot {
        None => None,
        Some(name) => {
            let choice: PilotChoice = name.parse().map_err(fail)?;
            Some(crate::study::participant::chosen_pilot(choice, &scene, seed).map_err(fail)?)
        }
    };
    let window = Window {
        title: "mbsc: model-based shared control".into(),
        canvas: Some("#mbsc".into()),
        fit_canvas_to_parent: true,
        prevent_default_event_handling: true,
        ..default()
    };
    let root = SessionRoot {
        root: std::path::PathBuf::new(),
        record: true,
    };
    let mut game =
        super::play_app::game_app(super::window::app_in(window), spec, Screen::Menu, root);
    if let Some(w) = &o.plan.web {
        game.insert_resource(crate::session::latin_row::AssignedRow(w.row));
    }
    game.insert_resource(o.plan)
        .insert_resource(Menu(MenuModel {
            participant: o.participant.clone(),
            variant: o.variant,
            condition: Condition::UserOnly,
            rule: scene.allocation.rule,
            cursor: ITEMS.iter().position(|i| *i == Item::Protocol).unwrap_or(0),
            ..MenuModel::default()
        }))
        // The browser's gamepads are read on frames only: no resting between them.
        .insert_resource(super::idle::KeepAwake)
        .insert_resource(ParticipantPage)
        .add_systems(Startup, run_protocol)
        // Before the frame's ticks: a trial that was hidden flies on only once resumed, and
        // the trial's row has the page's attention as of this frame.
        .add_systems(PreUpdate, (pause_while_hidden, note_attention))
        .add_systems(Last, publish_progress);
    {
        let mut log = crate::lander::get_mut::<RunLog>(game.world_mut());
        log.pilot = o.participant.clone();
        log.attention = Some(AttentionClock::default());
    }
    if let Some(p) = pilot {
        // It flies the sessions the menu starts, as `mbsc play --pilot NAME --screen menu`.
        crate::app::set_pilot(&mut game, p);
    }
    game.run();
    Ok(())
}

/// A trial in flight pauses when the page is hidden, and says why when the participant is back.
fn pause_while_hidden(
    screen: Res<State<Screen>>,
    mut next: ResMut<NextState<Screen>>,
    mut pause: ResMut<PauseMenu>,
) {
    if HIDDEN.with(|h| h.replace(false)) && *screen.get() == Screen::Playing {
        *pause = PauseMenu {
            cursor: 0,
            reason: Some(
                "The trial paused while the page was hidden. Press Enter or A to go on.".into(),
            ),
            items: PARTICIPANT_ITEMS,
        };
        next.set(Screen::Paused);
    }
}

/// The page's attention into the flown lander's log (`trials.csv`'s `hidden_seconds`,
/// `unfocused_seconds`, `fullscreen_exits`).
fn note_attention(mut log: Single<&mut RunLog>) {
    let now = ATTENTION.with(std::cell::Cell::get);
    if let Some(a) = log.attention.as_mut()
        && a.now != now
    {
        a.now = now;
    }
}

/// The page's attention since it opened: the seconds it was hidden and out of focus (hidden
/// included), and how often full screen was left.
#[wasm_bindgen]
pub fn attention(hidden_seconds: f64, unfocused_seconds: f64, fullscreen_exits: u32) {
    ATTENTION.with(|a| {
        a.set(Attention {
            hidden_seconds,
            unfocused_seconds,
            fullscreen_exits,
        })
    });
}

/// The page was hidden: see [`pause_while_hidden`].
#[wasm_bindgen]
pub fn page_hidden() {
    HIDDEN.with(|h| h.set(true));
}

/// "Run protocol", chosen as the page opens.
fn run_protocol(mut out: MessageWriter<MenuInput>) {
    out.write(MenuInput(MenuAction::Activate));
}

/// What the page reads between frames.
fn publish_progress(
    screen: Res<State<Screen>>,
    log: Single<&RunLog>,
    menu: Res<Menu>,
    run: Option<Single<&crate::study::follower::ProtocolRun>>,
) {
    let error = run
        .as_ref()
        .and_then(|r| r.error.clone())
        .or_else(|| log.error.lock().ok().and_then(|e| e.clone()));
    PROGRESS.with(|p| {
        *p.borrow_mut() = Progress {
            screen: format!("{:?}", screen.get()).to_lowercase(),
            phase: log.phase.map(Phase::label),
            finished: log.phase == Some(Phase::Finished),
            trials: log.archive.as_ref().map_or(0, |a| a.len() as u32),
            error: error.or_else(|| {
                menu.0
                    .message
                    .clone()
                    .filter(|_| *screen.get() == Screen::Menu)
            }),
        };
    });
}

/// The uploads made since the last call, as a JSON list (see `bookkeeping::outbox::Item`).
#[wasm_bindgen]
pub fn take_uploads() -> String {
    let items = outbox::installed().map(|o| o.take()).unwrap_or_default();
    serde_json::to_string(&items).expect("items serialise")
}

/// The page is closing: the trial in flight, aborted, and everything not taken yet.
#[wasm_bindgen]
pub fn abort_in_flight() -> String {
    let items = outbox::installed()
        .map(|o| o.abort_in_flight())
        .unwrap_or_default();
    serde_json::to_string(&items).expect("items serialise")
}

/// Where the protocol is (JSON: screen, phase, finished, trials, error).
#[wasm_bindgen]
pub fn progress() -> String {
    PROGRESS.with(|p| serde_json::to_string(&*p.borrow()).expect("progress serialises"))
}

/// A panic's message goes to the browser's console.
fn console_error_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        web_sys::console::error_1(&JsValue::from_str(&format!("mbsc panicked: {info}")));
    }));
}
