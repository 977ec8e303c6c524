//! The main menu and the pause menu, drawn with Bevy UI. The menu itself lives in
//! `session::menu_model` (plain Rust) and `session::main_menu` (keys and pad); here the lines are drawn,
//! the selected one highlighted, and the mouse can hover and click them.

use crate::condition::library::ModelLibrary;
use crate::config::Condition;
use crate::schedule::FrameSet;
use crate::session::main_menu::{Menu, MenuInput, has_model};
use crate::session::menu_model::{ITEMS, MenuAction};
use crate::session::pause::PauseMenu;
use crate::session::{Screen, SessionRoot};
use bevy::prelude::*;

pub(super) const PANEL: Color = Color::srgba(0.04, 0.05, 0.09, 1.0);
pub(super) const TEXT: Color = Color::srgb(0.85, 0.87, 0.92);
pub(super) const SELECTED: Color = Color::srgb(1.0, 0.8, 0.25);
const NOTE: Color = Color::srgb(1.0, 0.55, 0.45);
pub(super) const DIM: Color = Color::srgb(0.6, 0.63, 0.7);

#[derive(Component)]
struct MenuLine(usize);

#[derive(Component)]
struct MenuMessage;

#[derive(Component)]
struct ModelsLine;

#[derive(Component)]
struct PauseLine(usize);

#[derive(Component)]
struct PauseReason;

pub(crate) struct MenuViewPlugin;

impl Plugin for MenuViewPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(OnEnter(Screen::Menu), spawn_menu)
            .add_systems(OnEnter(Screen::Paused), spawn_pause)
            .add_systems(
                Update,
                (
                    mouse.in_set(FrameSet::Pointer),
                    update_menu.in_set(FrameSet::View),
                )
                    .run_if(in_state(Screen::Menu)),
            )
            .add_systems(
                Update,
                update_pause
                    .run_if(in_state(Screen::Paused))
                    .in_set(FrameSet::View),
            );
    }
}

pub(super) fn font(vh: f32) -> TextFont {
    TextFont {
        font_size: FontSize::Vh(vh),
        ..default()
    }
}

/// The dimmed full-window backdrop a screen's panel sits on, gone when `state` ends.
pub(super) fn panel(state: Screen) -> impl Bundle {
    (
        Name::new(format!("{state:?} screen")),
        DespawnOnExit(state),
        Node {
            position_type: PositionType::Absolute,
            width: percent(100),
            height: percent(100),
            justify_content: JustifyContent::Center,
            align_items: AlignItems::Center,
            ..default()
        },
        BackgroundColor(Color::srgba(0.0, 0.0, 0.0, 0.35)),
        GlobalZIndex(10),
    )
}

fn column() -> impl Bundle {
    (
        Node {
            flex_direction: FlexDirection::Column,
            padding: UiRect::all(vh(2.5)),
            row_gap: vh(0.5),
            // A fixed width: a long message wraps inside the panel (and is measured at that width)
            // instead of widening it over the side panels.
            width: vh(96),
            border_radius: BorderRadius::all(vh(1.5)),
            ..default()
        },
        BackgroundColor(PANEL),
    )
}

fn spawn_menu(mut commands: Commands) {
    commands.spawn(panel(Screen::Menu)).with_children(|p| {
        p.spawn(column()).with_children(|c| {
            c.spawn((
                Text::new("mbsc: model-based shared control"),
                font(4.2),
                TextColor(TEXT),
            ));
            c.spawn((
                Text::new("Up/Down: choose   Left/Right: change   Enter or A: select"),
                font(2.0),
                TextColor(DIM),
            ));
            for i in 0..ITEMS.len() {
                c.spawn((
                    Name::new("Menu line"),
                    MenuLine(i),
                    Button,
                    Node {
                        padding: UiRect::axes(vh(1), vh(0.3)),
                        ..default()
                    },
                    BackgroundColor(Color::NONE),
                ))
                .with_child((Text::new(""), font(2.8), TextColor(TEXT)));
            }
            c.spawn((ModelsLine, Text::new(""), font(2.2), TextColor(DIM)));
            c.spawn((MenuMessage, Text::new(""), font(2.4), TextColor(NOTE)));
        });
    });
}

/// A click picks a line; hovering moves the cursor only when the mouse moved (a pointer resting
/// over the menu as it opens leaves the cursor on the participant ID).
fn mouse(
    lines: Query<(&MenuLine, &Interaction), Changed<Interaction>>,
    mut moved: MessageReader<bevy::window::CursorMoved>,
    mut out: MessageWriter<MenuInput>,
) {
    let moved = moved.read().count() > 0;
    for (l, i) in &lines {
        match i {
            Interaction::Hovered if moved => {
                out.write(MenuInput(MenuAction::Select(l.0)));
            }
            Interaction::Pressed => {
                out.write(MenuInput(MenuAction::Select(l.0)));
                out.write(MenuInput(MenuAction::Activate));
            }
            Interaction::Hovered | Interaction::None => {}
        }
    }
}

#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn update_menu(
    menu: Res<Menu>,
    library: Single<&ModelLibrary>,
    root: Res<SessionRoot>,
    scene: Res<crate::state::Scene>,
    lines: Query<(&MenuLine, &Children, &mut BackgroundColor)>,
    mut texts: Query<(&mut Text, &mut TextColor), (Without<MenuMessage>, Without<ModelsLine>)>,
    mut message: Query<&mut Text, (With<MenuMessage>, Without<ModelsLine>, Without<MenuLine>)>,
    mut models: Query<&mut Text, (With<ModelsLine>, Without<MenuMessage>, Without<MenuLine>)>,
) {
    let m = &menu.0;
    let labels = m.lines();
    for (l, children, mut bg) in lines {
        let selected = l.0 == m.cursor;
        *bg = BackgroundColor(if selected {
            Color::srgba(1.0, 0.8, 0.25, 0.12)
        } else {
            Color::NONE
        });
        for c in children.iter() {
            if let Ok((mut t, mut col)) = texts.get_mut(c) {
                let s = format!("{} {}", if selected { ">" } else { " " }, labels[l.0]);
                if t.0 != s {
                    t.0 = s;
                }
                col.0 = if selected { SELECTED } else { TEXT };
            }
        }
    }
    if let Ok(mut t) = message.single_mut() {
        t.0 = m.message.clone().unwrap_or_default();
    }
    if let Ok(mut t) = models.single_mut() {
        let have = |c: Condition| {
            if has_model(&library, &root.root, &m.participant, c) {
                "yes"
            } else {
                "no"
            }
        };
        let mut s = format!(
            "Models for {}: Individual {}, General {}, Expert {}",
            if m.participant.is_empty() {
                "-"
            } else {
                &m.participant
            },
            have(Condition::Individual),
            have(Condition::General),
            have(Condition::Expert)
        );
        if crate::session::menu_model::check_participant_id(&m.participant).is_ok() {
            s += "\n";
            s += &crate::session::latin_row::protocol_summary(&scene, &m.participant);
        }
        if t.0 != s {
            t.0 = s;
        }
    }
}

fn spawn_pause(mut commands: Commands, pause: Res<PauseMenu>) {
    commands.spawn(panel(Screen::Paused)).with_children(|p| {
        p.spawn(column()).with_children(|c| {
            c.spawn((Text::new("Paused"), font(4.5), TextColor(TEXT)));
            c.spawn((PauseReason, Text::new(""), font(2.6), TextColor(NOTE)));
            for (i, _) in pause.items.iter().enumerate() {
                c.spawn((PauseLine(i), Text::new(""), font(3.2), TextColor(TEXT)));
            }
            c.spawn((
                Text::new(if pause.items.len() == 1 {
                    "Enter or A: go on"
                } else {
                    "Up/Down, Enter or A to choose; Esc or Start resumes"
                }),
                font(2.0),
                TextColor(DIM),
            ));
        });
    });
}

fn update_pause(
    pause: Res<PauseMenu>,
    mut lines: Query<(&PauseLine, &mut Text, &mut TextColor), Without<PauseReason>>,
    mut reason: Query<&mut Text, With<PauseReason>>,
) {
    for (l, mut t, mut c) in &mut lines {
        let selected = l.0 == pause.cursor;
        let Some(item) = pause.items.get(l.0) else {
            continue;
        };
        let label = item.label();
        t.0 = format!("{} {label}", if selected { ">" } else { " " });
        c.0 = if selected { SELECTED } else { TEXT };
    }
    if let Ok(mut t) = reason.single_mut() {
        t.0 = pause.reason.clone().unwrap_or_default();
    }
}
