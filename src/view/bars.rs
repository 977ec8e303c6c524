//! Gauges drawn as bars: a label, a dark track with a centre mark, and a fill from the centre to
//! the value in [-1, 1] (a throttle or a stick). The HUD, the experimenter overlay and replay
//! set [`Bar::value`]; this file draws them.

use super::frame::PanelFont;
use bevy::ecs::hierarchy::ChildSpawnerCommands;
use bevy::prelude::*;

/// A bar's value in [-1, 1] (`None`: nothing to show, an empty track) and its colour.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bar {
    pub(crate) value: Option<f32>,
    pub(crate) colour: Color,
}

#[derive(Component)]
struct Fill;

/// A limit gauge: how far a value is towards its bound (`ratio` = value / bound, `None`: no
/// value). The fill runs from the left; the mark in the middle is the bound, so a fill left of
/// it is within the limit (drawn in [`WITHIN`]) and past it is not ([`OUTSIDE`]).
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub(crate) struct Limit {
    pub(crate) ratio: Option<f32>,
}

#[derive(Component)]
struct LimitFill;

pub(crate) const WITHIN: Color = Color::srgb(0.35, 0.85, 0.45);
pub(crate) const OUTSIDE: Color = Color::srgb(1.0, 0.45, 0.35);

pub(crate) const TRACK: Color = Color::srgb(0.13, 0.14, 0.20);
pub(crate) const LABEL: Color = Color::srgb(0.72, 0.74, 0.80);
pub(crate) const HUMAN: Color = Color::srgb(0.35, 0.75, 1.0);
pub(crate) const AUTONOMY: Color = Color::srgb(0.95, 0.60, 0.25);
pub(crate) const APPLIED: Color = Color::srgb(0.45, 0.90, 0.50);

pub(crate) struct BarsPlugin;

impl Plugin for BarsPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            PostUpdate,
            (draw_bars, draw_limits).before(bevy::ui::UiSystems::Prepare),
        );
    }
}

/// A row `label [track]` under `parent`: the label takes `label_width` percent of the row;
/// `track` fills in the track (the gauge itself, with its fill and marks).
fn spawn_row(
    parent: &mut ChildSpawnerCommands,
    label: &str,
    (label_width, scale): (f32, f32),
    track: impl FnOnce(&mut ChildSpawnerCommands),
) {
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
                PanelFont(scale),
                TextColor(LABEL),
                Node {
                    width: percent(label_width),
                    ..default()
                },
            ));
            track(row);
        });
}

/// A mark across a track at `left` percent.
fn mark(track: &mut ChildSpawnerCommands, left: f32, (overhang, width): (f32, f32), colour: Color) {
    track.spawn((
        Node {
            position_type: PositionType::Absolute,
            top: px(-overhang),
            bottom: px(-overhang),
            left: percent(left),
            width: px(width),
            ..default()
        },
        BackgroundColor(colour),
    ));
}

/// A row `label [-----|###  ]` under `parent`; `tag` goes on the bar (to find it again).
pub(crate) fn spawn_bar(
    parent: &mut ChildSpawnerCommands,
    label: &str,
    colour: Color,
    tag: impl Bundle,
) {
    spawn_row(parent, label, (34.0, 0.85), |row| {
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
            mark(track, 50.0, (2.0, 1.0), LABEL);
        });
    });
}

/// A row `label [####  |    ]` under `parent`: a [`Limit`] gauge; `tag` goes on the gauge.
pub(crate) fn spawn_limit(parent: &mut ChildSpawnerCommands, label: &str, tag: impl Bundle) {
    spawn_row(parent, label, (46.0, 0.8), |row| {
        row.spawn((
            Name::new("Limit"),
            Limit { ratio: None },
            tag,
            Node {
                flex_grow: 1.0,
                height: px(10),
                ..default()
            },
            BackgroundColor(TRACK),
        ))
        .with_children(|track| {
            track.spawn((
                Name::new("Limit fill"),
                LimitFill,
                Node {
                    position_type: PositionType::Absolute,
                    top: px(0),
                    bottom: px(0),
                    left: percent(0),
                    width: percent(0),
                    ..default()
                },
                BackgroundColor(WITHIN),
            ));
            // The bound.
            mark(track, 50.0, (3.0, 2.0), Color::srgb(0.95, 0.95, 0.98));
        });
    });
}

/// A limit gauge's fill width (percent of the track: the bound is at 50) and whether it is
/// within the bound.
pub(crate) fn limit_span(ratio: f32) -> (f32, bool) {
    let r = if ratio.is_finite() {
        ratio.max(0.0)
    } else {
        2.0
    };
    ((50.0 * r).min(100.0), r < 1.0)
}

fn draw_limits(
    limits: Query<(&Limit, &Children), Changed<Limit>>,
    mut fills: Query<(&mut Node, &mut BackgroundColor), With<LimitFill>>,
) {
    for (limit, children) in &limits {
        for c in children.iter() {
            if let Ok((mut node, mut bg)) = fills.get_mut(c) {
                let (width, within) = limit_span(limit.ratio.unwrap_or(0.0));
                node.width = percent(width);
                bg.0 = if within { WITHIN } else { OUTSIDE };
            }
        }
    }
}

/// The fill's left edge and width, in percent of the track, for `v` in [-1, 1].
pub(crate) fn fill_span(v: f32) -> (f32, f32) {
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

    #[test]
    fn a_limit_fills_to_its_mark_at_the_bound() {
        assert_eq!(limit_span(0.5), (25.0, true));
        assert_eq!(limit_span(1.0), (50.0, false));
        assert_eq!(limit_span(7.0), (100.0, false));
        assert_eq!(limit_span(f32::NAN), (100.0, false));
    }
}
