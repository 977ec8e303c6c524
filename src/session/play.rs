//! The play screen: its keys (pause, overlay, trail), and the end of a protocol run.

use super::Screen;
use super::main_menu::Menu;
use super::pause::PauseMenu;
use crate::input::gamepad::{ActivePad, pad_pressed};
use crate::study::follower::ProtocolRun;
use bevy::prelude::*;

/// Toggles of the play screen.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct PlayToggles {
    /// The experimenter overlay (key O or F1).
    pub(crate) overlay: bool,
    /// The trail of the last seconds of flight (key T).
    pub(crate) trail: bool,
}

pub(crate) struct PlayPlugin;

impl Plugin for PlayPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<PlayToggles>()
            .add_systems(
                Update,
                play_keys
                    .run_if(in_state(Screen::Playing))
                    .in_set(crate::schedule::FrameSet::Screens),
            )
            .add_systems(
                FixedUpdate,
                end_of_protocol.in_set(crate::schedule::SessionSet::Play),
            );
    }
}

fn play_keys(
    keys: Res<ButtonInput<KeyCode>>,
    pads: Query<(Entity, &Gamepad)>,
    active: Res<ActivePad>,
    mut toggles: ResMut<PlayToggles>,
    mut pause: ResMut<PauseMenu>,
    mut next: ResMut<NextState<Screen>>,
    page: Option<Res<super::ParticipantPage>>,
) {
    if keys.just_pressed(KeyCode::Escape) || pad_pressed(&pads, &active, GamepadButton::Start) {
        *pause = PauseMenu::for_page(page.is_some());
        next.set(Screen::Paused);
    }
    // The experimenter's overlay is not the participant's.
    if page.is_none() && (keys.just_pressed(KeyCode::KeyO) || keys.just_pressed(KeyCode::F1)) {
        toggles.overlay = !toggles.overlay;
    }
    if keys.just_pressed(KeyCode::KeyT) {
        toggles.trail = !toggles.trail;
    }
}

/// A save error of the protocol's model is shown in the menu; a change of the protocol's phase
/// gets a notice of what comes next (a break between blocks), and a finished protocol its own
/// screen, which returns to the menu.
#[allow(clippy::too_many_arguments)]
fn end_of_protocol(
    run: Option<Single<(Entity, &mut ProtocolRun)>>,
    page: Option<Res<super::ParticipantPage>>,
    mut session: ResMut<super::Session>,
    mut menu: ResMut<Menu>,
    mut next: ResMut<NextState<Screen>>,
    mut commands: Commands,
) {
    let Some(run) = run else {
        return;
    };
    let (lander, mut run) = run.into_inner();
    if let Some(e) = run.error.take() {
        warn!("{e}");
        menu.0.message = Some(e);
    }
    if run.finished() {
        let dir = session
            .dir
            .as_ref()
            .and_then(|d| d.parent())
            .filter(|_| page.is_none());
        let who = if page.is_some() {
            ""
        } else {
            session.participant.as_str()
        };
        commands.insert_resource(super::notice::Notice::finished(who, dir));
        commands.entity(lander).remove::<ProtocolRun>();
        next.set(Screen::Notice);
        return;
    }
    let now = run.protocol.phase;
    if let Some(was) = session.announced.filter(|p| *p != now) {
        session.announced = Some(now);
        if let Some(n) = super::notice::Notice::phase_change(was, &run.protocol) {
            commands.insert_resource(n);
            next.set(Screen::Notice);
        }
    }
}
