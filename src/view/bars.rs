//! Gauges drawn as bars: a label, a dark track with a centre mark, and a fill from the centre to
//! the value in [-1, 1] (a throttle or a stick). The HUD, the experimenter overlay and replay
//! set [`Bar::value`]; this file draws them.

use super::frame::PanelFont;
use bevy::ecs::hierarchy::ChildSpawnerCommands;
use bevy::prelude::*;

/// A bar's value in [-1, 1] (`None`: nothing to show, an empty track) and its colour.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct Bar {
    pub value: Option<f32>,
    pub colour: Color,
}

#[derive(Component)]
struct Fill;

pub const TRACK: Color = Color::srgb(0.13, 0.14, 0.20);
pub const LABEL: Color = Color::srgb(0.72, 0.74, 0.80);
pub const HUMAN: Color = Color::srgb(0.35, 0.75, 1.0);
pub const AUTONOMY: Color = Color::srgb(0.95, 0.60, 0.25);
pub const APPLIED: Color = Color::srgb(0.45, 0.90, 0.50);

pub struct BarsPlugin;

impl Plugin for BarsPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(PostUpdate, draw_bars.before(bevy::ui::UiSystems::Prepare));
    }
}

/// A row `label [-----|###  ]` under `parent`; `tag` goes on the bar (to find it again).
pub fn spawn_bar(parent: &mut ChildSpawnerCommands, label: &str, colour: Color, tag: impl Bundle) {
    parent
        .spawn(Node {
            flex_direction: FlexDirection::Row,
            align_items: AlignItems::Center,
            column_gap: px(6),
            width: percent(100),
            ..default()
        })
        .with_children(|row| {
            row.spawn((
                Text::new(label),
                TextFont::default(),
                PanelFont(0.85),
                TextColor(LABEL),
                Node {
                    width: percent(34),
                    ..default()
                },
            ));
            row.spawn((
                Name::new("Bar"),
                Bar {
                    value: None,
                    colour,
                },
                tag,
                Node {
                    flex_grow: 1.0,
                    height: px(12),
                    ..default()
                },
                BackgroundColor(TRACK),
            ))
            .with_children(|track| {
                track.spawn((
                    Name::new("Fill"),
                    Fill,
                    Node {
                        position_type: PositionType::Absolute,
                        top: px(0),
                        bottom: px(0),
                        left: percent(50),
                        width: percent(0),
                        ..default()
                    },
                    BackgroundColor(colour),
                ));
                // The centre mark.
                track.spawn((
                    Node {
                        position_type: PositionType::Absolute,
                        top: px(-2),
                        bottom: px(-2),
                        left: percent(50),
                        width: px(1),
                        ..default()
                    },
                    BackgroundColor(LABEL),
                ));
            });
        });
}

/// The fill's left edge and width, in percent of the track, for `v` in [-1, 1].
pub fn fill_span(v: f32) -> (f32, f32) {
    let v = v.clamp(-1.0, 1.0);
    (50.0 + 50.0 * v.min(0.0), 50.0 * v.abs())
}

fn draw_bars(
    bars: Query<(&Bar, &Children), Changed<Bar>>,
    mut fills: Query<(&mut Node, &mut BackgroundColor), With<Fill>>,
) {
    for (bar, children) in &bars {
        for c in children.iter() {
            if let Ok((mut node, mut bg)) = fills.get_mut(c) {
                let (left, width) = fill_span(bar.value.unwrap_or(0.0));
                node.left = percent(left);
                node.width = percent(width);
                bg.0 = bar.colour;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fill_runs_from_the_centre_to_the_value() {
        assert_eq!(fill_span(0.0), (50.0, 0.0));
        assert_eq!(fill_span(1.0), (50.0, 50.0));
        assert_eq!(fill_span(-0.5), (25.0, 25.0));
        assert_eq!(fill_span(-3.0), (0.0, 50.0));
    }
}
