//! `mbsc rehearse`: a participant's whole protocol flown headless by a scripted pilot, started
//! as the game's menu starts it ("Run protocol") and recorded in the sessions layout under
//! `--out`. It is a lab's dry run of its scene, and the native side of the browser test, which
//! flies the same pilot, ID and seed in the page and compares the numbers (docs/online.md).
use crate::error::{Error, Result};

use crate::app::{self, RunSpec};
use crate::bookkeeping::trial::RunLog;
use crate::condition::library::ModelLibrary;
use crate::config::{Condition, Variant};
use crate::input::roster::PilotChoice;
use crate::session::main_menu::{Menu, MenuInput};
use crate::session::menu_model::{ITEMS, Item, MenuAction, MenuModel, check_participant_id};
use crate::session::{Screen, SessionPlugin, SessionRoot};
use crate::state::Phase;
use crate::study::follower::ProtocolRun;
use crate::study::participant::chosen_pilot;
use crate::terminal::say;
use bevy::input::ButtonState;
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::prelude::*;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub(crate) struct RehearseArgs {
    /// The participant ID the protocol is recorded under (the menu's rule).
    #[arg(long)]
    pub(crate) participant: String,
    /// Scripted pilot (expert, idle, flip, drift, hover, climb, human, noisy, laggy) or
    /// `participant-K`; it flies every trial, and each notice is passed with Enter.
    #[arg(long, default_value = "expert")]
    pub(crate) pilot: PilotChoice,
    /// Scene file (RON); the study's values when omitted.
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// Variant: nonlinear (25 functions + SAC) or linear (9 functions + LQR).
    #[arg(long, value_enum, default_value_t = Variant::Nonlinear)]
    pub(crate) variant: Variant,
    /// The game's seed (as `mbsc play --seed` and the page's `seed=`).
    #[arg(long, allow_negative_numbers = true, default_value_t = crate::seed::GAME_SEED)]
    pub(crate) seed: u64,
    /// The Latin-square row, as the study server assigned it to the participant's page (its
    /// `participant.ron` and the status page name it); default: the ID's number, the menu's
    /// rule.
    #[arg(long)]
    pub(crate) row: Option<usize>,
    /// The sessions folder to record in. Required, and never a folder of people's data: a
    /// scripted pilot's protocol is kept apart from participants'.
    #[arg(long)]
    pub(crate) out: PathBuf,
}

/// Updates allowed for the whole protocol: far more than any scene's protocol takes (each
/// trial ends at its time limit), so only a pilot that never finishes one meets it.
const MAX_UPDATES: u64 = 20_000_000;

/// `mbsc rehearse`.
pub(crate) fn rehearse(a: &RehearseArgs) -> Result<()> {
    let scene = super::load_scene(a.scene.as_ref())?;
    check_participant_id(&a.participant).map_err(|e| e.context("--participant"))?;
    let folder = a.out.join(&a.participant);
    if folder.exists() {
        return Err(Error::config(format!(
            "{} already holds {}'s recording: a rehearsal records a fresh protocol (choose another --out or --participant)",
            folder.display(),
            a.participant
        )));
    }
    let mut spec = RunSpec::new(scene.clone(), a.seed, None);
    spec.variant = a.variant;
    spec.models = ModelLibrary::default().with_shipped(&scene)?;
    let pilot = chosen_pilot(a.pilot, &scene, a.seed)?;
    let root = SessionRoot {
        root: a.out.clone(),
        record: true,
    };
    let started = std::time::Instant::now();
    let mut game = app::headless_app_with(&spec, |app| {
        app.add_plugins(SessionPlugin {
            start: Screen::Menu,
            root,
        });
    });
    // The menu as the page opens it: this participant and variant, the cursor on Run protocol.
    game.insert_resource(Menu(MenuModel {
        participant: a.participant.clone(),
        variant: a.variant,
        condition: Condition::UserOnly,
        rule: scene.allocation.rule,
        cursor: ITEMS.iter().position(|i| *i == Item::Protocol).unwrap_or(0),
        ..MenuModel::default()
    }));
    if let Some(r) = a.row {
        let rows = crate::session::latin_row::latin_square_rows(&scene.protocol);
        if r >= rows {
            return Err(Error::config(format!(
                "--row {r}: the scene's Latin square has rows 0 to {}",
                rows.saturating_sub(1)
            )));
        }
        game.insert_resource(crate::session::latin_row::AssignedRow(r));
    }
    app::set_pilot(&mut game, pilot);
    game.update();
    game.world_mut()
        .write_message(MenuInput(MenuAction::Activate));
    let mut updates = 0u64;
    loop {
        game.update();
        updates += 1;
        let screen = *game.world().resource::<State<Screen>>().get();
        let log = crate::lander::get::<RunLog>(game.world());
        let failed = crate::lander::try_get::<ProtocolRun>(game.world())
            .and_then(|r| r.error.clone())
            .or_else(|| log.error.lock().ok().and_then(|e| e.clone()));
        if let Some(e) = failed {
            return Err(Error::config(format!(
                "recording {}: {e}",
                folder.display()
            )));
        }
        if log.phase == Some(Phase::Finished) && screen == Screen::Notice {
            break;
        }
        match screen {
            Screen::Notice => press_enter(&mut game),
            // The menu takes an update to start the protocol; back in it means it stopped.
            Screen::Menu if updates > 2 => {
                let said = game.world().resource::<Menu>().0.message.clone();
                return Err(Error::config(format!(
                    "the protocol stopped in the menu: {}",
                    said.unwrap_or_else(|| "no reason given".into())
                )));
            }
            _ => {}
        }
        if updates > MAX_UPDATES {
            return Err(Error::config(format!(
                "the protocol had not finished after {MAX_UPDATES} updates: does --pilot {} end its trials?",
                a.pilot
            )));
        }
    }
    let log = crate::lander::get::<RunLog>(game.world());
    let trials = log.archive.as_ref().map_or(0, |a| a.len());
    say(&format!(
        "rehearse: {}'s protocol: {trials} trials in {} ({updates} updates, {:.1} s)\n",
        a.participant,
        folder.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

/// Enter pressed and released, one update each (a notice goes on at a fresh press).
fn press_enter(game: &mut App) {
    for state in [ButtonState::Pressed, ButtonState::Released] {
        game.world_mut().write_message(KeyboardInput {
            key_code: KeyCode::Enter,
            logical_key: Key::Enter,
            state,
            text: None,
            repeat: false,
            window: Entity::PLACEHOLDER,
        });
        game.update();
    }
}
