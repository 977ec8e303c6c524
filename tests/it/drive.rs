//! Driving the game's menu headless: a session App recording under a folder, and injected key
//! and pad events (the menu, lab and close tests share these).

use bevy::input::ButtonState;
use bevy::input::gamepad::RawGamepadButtonChangedEvent;
use bevy::input::gamepad::RawGamepadEvent;
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::prelude::*;
use mbsc::app::{self, RunSpec};
use mbsc::condition::library::ModelLibrary;
use mbsc::config::SceneConfig;
use mbsc::session::main_menu::Menu;
use mbsc::session::menu_model::Item;
use mbsc::session::{Screen, SessionPlugin, SessionRoot};

pub fn menu_app(root: &std::path::Path) -> App {
    menu_app_with(root, SceneConfig::default())
}

/// A headless game in its menu, with the shipped models, recording under `root`.
pub fn menu_app_with(root: &std::path::Path, scene: SceneConfig) -> App {
    menu_app_with_plugins(root, scene, |_| {})
}

/// As [`menu_app_with`], with more plugins (a window, in the close test).
pub fn menu_app_with_plugins(
    root: &std::path::Path,
    scene: SceneConfig,
    extra: impl FnOnce(&mut App),
) -> App {
    let mut spec = RunSpec::new(scene.clone(), 1, None);
    spec.models = ModelLibrary::shipped(&mbsc::state::Scene(scene)).unwrap();
    let root = root.to_path_buf();
    let mut a = app::headless_app_with(&spec, move |a| {
        a.add_plugins(SessionPlugin {
            start: Screen::Menu,
            root: SessionRoot { root, record: true },
        });
        extra(a);
    });
    a.update();
    a
}

pub fn key(a: &mut App, code: KeyCode, logical: Key) {
    for state in [ButtonState::Pressed, ButtonState::Released] {
        a.world_mut().write_message(KeyboardInput {
            key_code: code,
            logical_key: logical.clone(),
            state,
            text: None,
            repeat: false,
            window: Entity::PLACEHOLDER,
        });
        a.update();
    }
}

fn key_event(a: &mut App, code: KeyCode, logical: Key, state: ButtonState, repeat: bool) {
    a.world_mut().write_message(KeyboardInput {
        key_code: code,
        logical_key: logical,
        state,
        text: None,
        repeat,
        window: Entity::PLACEHOLDER,
    });
    a.update();
}

/// Presses `code` and keeps it held.
pub fn hold(a: &mut App, code: KeyCode, logical: Key) {
    key_event(a, code, logical, ButtonState::Pressed, false);
}

/// The key repeat of a held key.
pub fn repeat(a: &mut App, code: KeyCode, logical: Key) {
    for _ in 0..3 {
        key_event(a, code, logical.clone(), ButtonState::Pressed, true);
    }
}

/// Releases a held key.
pub fn release(a: &mut App, code: KeyCode, logical: Key) {
    key_event(a, code, logical, ButtonState::Released, false);
}

pub fn press(a: &mut App, code: KeyCode, n: usize) {
    let logical = match code {
        KeyCode::ArrowUp => Key::ArrowUp,
        KeyCode::ArrowDown => Key::ArrowDown,
        KeyCode::ArrowLeft => Key::ArrowLeft,
        KeyCode::ArrowRight => Key::ArrowRight,
        KeyCode::Enter => Key::Enter,
        KeyCode::Escape => Key::Escape,
        KeyCode::Backspace => Key::Backspace,
        _ => Key::Unidentified(bevy::input::keyboard::NativeKey::Unidentified),
    };
    for _ in 0..n {
        key(a, code, logical.clone());
    }
}

pub fn type_text(a: &mut App, s: &str) {
    for c in s.chars() {
        key(
            a,
            KeyCode::KeyA,
            Key::Character(std::iter::once(c).collect()),
        );
    }
}

pub fn screen(a: &App) -> Screen {
    *a.world().resource::<State<Screen>>().get()
}

/// The menu's last message ("" when there is none).
pub fn menu_message(a: &App) -> String {
    a.world()
        .resource::<Menu>()
        .0
        .message
        .clone()
        .unwrap_or_default()
}

pub fn pad_button(a: &mut App, pad: Entity, b: GamepadButton) {
    for v in [1.0, 0.0] {
        a.world_mut()
            .write_message(RawGamepadEvent::Button(RawGamepadButtonChangedEvent::new(
                pad, b, v,
            )));
        a.update();
    }
}

pub fn connect(a: &mut App, pad: Entity) {
    crate::common::connect_pad(a, pad);
    a.update();
}

/// Moves the menu's cursor down to `item` with the arrow key.
pub fn go_to(a: &mut App, item: Item) {
    for _ in 0..mbsc::session::menu_model::ITEMS.len() {
        if a.world().resource::<Menu>().0.item() == item {
            return;
        }
        press(a, KeyCode::ArrowDown, 1);
    }
    panic!("no menu item {item:?}");
}

/// Types participant ID `id` over the menu's current one.
pub fn set_participant(a: &mut App, id: &str) {
    go_to(a, Item::Participant);
    press(a, KeyCode::Backspace, mbsc::session::menu_model::MAX_ID_LEN);
    type_text(a, id);
}

/// Goes on from the notices a protocol shows on the way (a phase's, a break, a session's
/// start), as a participant presses Enter; stops at the end-of-protocol screen.
pub fn past_phase_notices(a: &mut App) {
    // The end's notice leads to the menu (on a participant's page, nowhere): it stays.
    while screen(a) == Screen::Notice
        && a.world().resource::<mbsc::session::notice::Notice>().then != Screen::Menu
    {
        press(a, KeyCode::Enter, 1);
    }
}
