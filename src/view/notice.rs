//! The notice screen (`session::notice`): a title, the lines, and how to go on, in a panel in
//! the middle of the window.

use super::screens::{DIM, PANEL, SELECTED, TEXT, font, panel};
use crate::session::Screen;
use crate::session::notice::Notice;
use bevy::prelude::*;

pub(crate) struct NoticeViewPlugin;

impl Plugin for NoticeViewPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(OnEnter(Screen::Notice), spawn_notice);
    }
}

fn spawn_notice(
    mut commands: Commands,
    notice: Res<Notice>,
    page: Option<Res<crate::session::ParticipantPage>>,
) {
    let go_on = match (notice.then, page.is_some()) {
        (Screen::Playing, false) => {
            "Enter, Space or A: go on when you are ready    Esc or B: back to the menu"
        }
        (Screen::Playing, true) => "Enter, Space or A: go on when you are ready",
        (_, false) => "Enter, Space or A: back to the menu",
        // The page's own box below gives the way on (the platform's link).
        (_, true) => "",
    };
    commands.spawn(panel(Screen::Notice)).with_children(|p| {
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
            c.spawn((
                Text::new(notice.title.clone()),
                font(4.4),
                TextColor(SELECTED),
            ));
            for line in &notice.lines {
                c.spawn((Text::new(line.clone()), font(2.7), TextColor(TEXT)));
            }
            if !go_on.is_empty() {
                c.spawn((Text::new(go_on), font(2.4), TextColor(DIM)));
            }
        });
    });
}
