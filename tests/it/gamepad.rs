//! Gamepad axes injected as Bevy gamepad events reach the pilot command.

use bevy::input::gamepad::{GamepadAxis, RawGamepadAxisChangedEvent, RawGamepadEvent};
use bevy::prelude::*;
use mbsc::app::{self, RunSpec};
use mbsc::config::{Hand, SceneConfig};
use mbsc::input::gamepad::InputSettings;
use mbsc::state::PilotCommand;

fn pad_app(hand: Hand, invert: bool) -> (App, Entity) {
    let mut scene = SceneConfig::default();
    scene.input.dominant_hand = hand;
    scene.input.invert_side_axis = invert;
    scene.input.dead_zone = 0.1;
    let mut app = app::headless_app(&RunSpec::new(scene, 1, Some(1)));
    let pad = app.world_mut().spawn_empty().id();
    crate::common::connect_pad(&mut app, pad);
    (app, pad)
}

fn push(app: &mut App, pad: Entity, axes: &[(GamepadAxis, f32)]) -> [f64; 2] {
    for &(a, v) in axes {
        app.world_mut()
            .write_message(RawGamepadEvent::Axis(RawGamepadAxisChangedEvent::new(
                pad, a, v,
            )));
    }
    app.update();
    mbsc::lander::get::<PilotCommand>(app.world()).u
}

const STICKS: [(GamepadAxis, f32); 4] = [
    (GamepadAxis::LeftStickX, -0.55),
    (GamepadAxis::LeftStickY, 0.28),
    (GamepadAxis::RightStickX, 0.73),
    (GamepadAxis::RightStickY, 0.82),
];

fn close(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6
}

#[test]
fn right_hand_inverted_is_the_study_mapping() {
    let (mut app, pad) = pad_app(Hand::Right, true);
    let u = push(&mut app, pad, &STICKS);
    // main from the right stick's vertical (0.82 through a 0.1 dead zone), side from the left
    // stick's horizontal: left gives u2 < 0.
    assert!(close(u, [(0.82 - 0.1) / 0.9, (-0.55 + 0.1) / 0.9]), "{u:?}");
}

#[test]
fn left_hand_and_no_inversion() {
    let (mut app, pad) = pad_app(Hand::Left, false);
    let u = push(&mut app, pad, &STICKS);
    assert!(close(u, [(0.28 - 0.1) / 0.9, -(0.73 - 0.1) / 0.9]), "{u:?}");
}

#[test]
fn settings_changed_at_run_time_take_effect() {
    let (mut app, pad) = pad_app(Hand::Right, true);
    push(&mut app, pad, &STICKS);
    app.world_mut()
        .resource_mut::<InputSettings>()
        .0
        .dominant_hand = Hand::Left;
    let u = push(&mut app, pad, &[]);
    assert!(close(u, [(0.28 - 0.1) / 0.9, (0.73 - 0.1) / 0.9]), "{u:?}");
    // Inside the dead zone nothing fires.
    let u = push(
        &mut app,
        pad,
        &[
            (GamepadAxis::LeftStickY, 0.05),
            (GamepadAxis::RightStickX, -0.07),
        ],
    );
    assert!(close(u, [0.0, 0.0]), "{u:?}");
}
