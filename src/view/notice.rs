//! The notice screen (`session::notice`): a title, the lines, and how to go on, in a panel in
//! the middle of the window.

use crate::session::Screen;
use crate::session::notice::Notice;
use bevy::prelude::*;

const PANEL: Color = Color::srgba(0.04, 0.05, 0.09, 1.0);
const TEXT: Color = Color::srgb(0.85, 0.87, 0.92);
const TITLE: Color = Color::srgb(1.0, 0.8, 0.25);
const DIM: Color = Color::srgb(0.6, 0.63, 0.7);

pub struct NoticeViewPlugin;

impl Plugin for NoticeViewPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(OnEnter(Screen::Notice), spawn_notice);
    }
}

fn font(vh: f32) -> TextFont {
    TextFont {
        font_size: FontSize::Vh(vh),
        ..default()
    }
}

fn spawn_notice(mut commands: Commands, notice: Res<Notice>) {
    let go_on = match notice.then {
        Screen::Playing => "Enter, Space or A: begin",
        _ => "Enter, Space or A: back to the menu",
    };
    commands
        .spawn((
            Name::new("Notice"),
            DespawnOnExit(Screen::Notice),
            Node {
                position_type: PositionType::Absolute,
                width: percent(100),
                height: percent(100),
                justify_content: JustifyContent::Center,
                align_items: AlignItems::Center,
                ..default()
            },
            BackgroundColor(Color::srgba(0.0, 0.0, 0.0, 0.5)),
            GlobalZIndex(10),
        ))
        .with_children(|p| {
            p.spawn((
                Node {
                    flex_direction: FlexDirection::Column,
                    padding: UiRect::all(vh(3.5)),
                    row_gap: vh(1.6),
                    width: vh(110),
                    max_width: percent(90),
                    border_radius: BorderRadius::all(vh(1.5)),
                    ..default()
                },
                BackgroundColor(PANEL),
            ))
            .with_children(|c| {
                c.spawn((Text::new(notice.title.clone()), font(4.4), TextColor(TITLE)));
                for line in &notice.lines {
                    c.spawn((Text::new(line.clone()), font(2.7), TextColor(TEXT)));
                }
                c.spawn((Text::new(go_on), font(2.4), TextColor(DIM)));
            });
        });
}
