//! The experimenter overlay, in the panel right of the world (off by default; O or F1 toggles
//! it; hidden in the menus): the human's input, the autonomy's control and the applied control
//! as bars per thruster, whether MDA let the human through on each thruster this tick, the
//! running agreement, Online's samples and one-step error, and in the world the planner's
//! predicted path over its horizon as a faint ghost.

use super::bars::{APPLIED, AUTONOMY, Bar, HUMAN, spawn_bar};
use super::frame::{Panel, PanelFont};
use crate::allocation::AgreementCounters;
use crate::condition::ConditionStatus;
use crate::condition::online::OnlineLearner;
use crate::config::Condition;
use crate::schedule::FrameSet;
use crate::session::Screen;
use crate::session::play::PlayToggles;
use crate::state::ActiveCondition;
use crate::state::AppliedCommand;
use crate::state::AutonomyCommand;
use crate::state::PilotCommand;
use crate::state::PlanPreview;
use crate::state::Scene;
use bevy::prelude::*;

/// Which value a bar of the overlay shows: (source, axis).
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
enum Gauge {
    Human(usize),
    Autonomy(usize),
    Applied(usize),
}

/// The overlay's content (shown when on and not in a menu).
#[derive(Component)]
struct OverlayBody;

/// The hint shown in its place when it is off.
#[derive(Component)]
struct OverlayHint;

#[derive(Component)]
struct Title;

/// MDA's verdict on thruster `0` (main) or `1` (side) this tick.
#[derive(Component)]
struct Verdict(usize);

/// The lines under the bars: agreement, Online, errors.
#[derive(Component)]
struct Notes;

const TEXT: Color = Color::srgb(0.9, 0.92, 0.96);
const DIM: Color = Color::srgb(0.6, 0.63, 0.7);
const PASSED: Color = Color::srgb(0.35, 0.85, 0.45);
const BLOCKED: Color = Color::srgb(1.0, 0.4, 0.3);
/// The ghost of the planned path, and of the lander where it ends.
const GHOST: Color = Color::srgba(0.6, 0.9, 1.0, 0.75);
const GHOST_HULL: Color = Color::srgba(0.6, 0.9, 1.0, 0.35);

pub(crate) struct OverlayPlugin;

impl Plugin for OverlayPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Startup, spawn)
            .add_systems(Update, (show, update, draw_ghost).in_set(FrameSet::View));
    }
}

fn text(s: &str, scale: f32, colour: Color) -> impl Bundle {
    (
        Text::new(s),
        TextFont::default(),
        PanelFont(scale),
        TextColor(colour),
    )
}

fn spawn(mut commands: Commands, panels: Query<(Entity, &Panel)>) {
    let Some((panel, _)) = panels.iter().find(|(_, p)| **p == Panel::Right) else {
        return;
    };
    commands.entity(panel).with_children(|c| {
        c.spawn((
            Name::new("Overlay hint"),
            OverlayHint,
            text("O / F1: experimenter overlay", 0.75, DIM),
        ));
        c.spawn((
            Name::new("Overlay body"),
            OverlayBody,
            Node {
                flex_direction: FlexDirection::Column,
                row_gap: px(4),
                width: percent(100),
                ..default()
            },
            Visibility::Hidden,
        ))
        .with_children(|b| {
            b.spawn((Title, text("EXPERIMENTER", 1.0, TEXT)));
            for (axis, name) in [(0, "main engine"), (1, "side engines")] {
                b.spawn((
                    text(name, 0.85, DIM),
                    Node {
                        margin: UiRect::top(px(6)),
                        ..default()
                    },
                ));
                spawn_bar(b, "human", HUMAN, Gauge::Human(axis));
                spawn_bar(b, "autonomy", AUTONOMY, Gauge::Autonomy(axis));
                spawn_bar(b, "applied", APPLIED, Gauge::Applied(axis));
                b.spawn((Verdict(axis), text("", 0.85, DIM)));
            }
            b.spawn((
                Name::new("Notes"),
                Notes,
                text("", 0.8, TEXT),
                Node {
                    margin: UiRect::top(px(8)),
                    ..default()
                },
            ));
        });
    });
}

/// The overlay shows when toggled on, in play and pause; the ghost is computed only then.
fn show(
    toggles: Res<PlayToggles>,
    screen: Res<State<Screen>>,
    mut preview: Single<&mut PlanPreview>,
    mut body: Query<&mut Visibility, (With<OverlayBody>, Without<OverlayHint>)>,
    mut hint: Query<&mut Visibility, (With<OverlayHint>, Without<OverlayBody>)>,
) {
    // In flight and paused only: the notices (a phase's, the end's) have no flight to show.
    let in_game = matches!(*screen.get(), Screen::Playing | Screen::Paused);
    let on = toggles.overlay && in_game;
    if preview.wanted != on {
        preview.wanted = on;
        preview.path.clear();
    }
    let vis = |b: bool| {
        if b {
            Visibility::Inherited
        } else {
            Visibility::Hidden
        }
    };
    for mut v in &mut body {
        v.set_if_neq(vis(on));
    }
    for mut v in &mut hint {
        v.set_if_neq(vis(!on && in_game));
    }
}

/// What MDA did to the human's input `input` on one thruster this tick. With no input on the
/// axis there was nothing to pass or block. Under a rule that is not MDA's (`mda` false) nothing
/// is passed or blocked: the line says whether the two controls agree in sign, which is what the
/// logs record for those rules.
pub(crate) fn verdict(name: &str, autonomy: bool, admitted: bool, input: f64, mda: bool) -> String {
    match (verdict_kind(autonomy, admitted, input), mda) {
        (MdaVerdict::NoAutonomy, true) => format!("MDA {name}: - (no autonomy)"),
        (MdaVerdict::NoAutonomy, false) => format!("sign {name}: - (no autonomy)"),
        (MdaVerdict::NoInput, true) => format!("MDA {name}: - (no input)"),
        (MdaVerdict::NoInput, false) => format!("sign {name}: - (no input)"),
        (MdaVerdict::Passed, true) => format!("MDA {name}: PASSED"),
        (MdaVerdict::Passed, false) => format!("sign {name}: agrees"),
        (MdaVerdict::Blocked, true) => format!("MDA {name}: BLOCKED"),
        (MdaVerdict::Blocked, false) => format!("sign {name}: differs"),
    }
}

/// The four things the overlay can say about one thruster.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MdaVerdict {
    NoAutonomy,
    NoInput,
    Passed,
    Blocked,
}

pub(crate) fn verdict_kind(autonomy: bool, admitted: bool, input: f64) -> MdaVerdict {
    match (autonomy, admitted) {
        (false, _) => MdaVerdict::NoAutonomy,
        (true, _) if input == 0.0 => MdaVerdict::NoInput,
        (true, true) => MdaVerdict::Passed,
        (true, false) => MdaVerdict::Blocked,
    }
}

#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn update(
    toggles: Res<PlayToggles>,
    human: Single<&PilotCommand>,
    autonomy: Single<&AutonomyCommand>,
    applied: Single<&AppliedCommand>,
    agreement: Single<&AgreementCounters>,
    condition: Single<&ActiveCondition>,
    status: Single<&ConditionStatus>,
    online: Option<Single<&OnlineLearner>>,
    scene: Res<Scene>,
    mut bars: Query<(&Gauge, &mut Bar)>,
    mut title: Query<&mut Text, (With<Title>, Without<Verdict>, Without<Notes>)>,
    mut verdicts: Query<(&Verdict, &mut Text, &mut TextColor), (Without<Title>, Without<Notes>)>,
    mut notes: Query<&mut Text, (With<Notes>, Without<Title>, Without<Verdict>)>,
) {
    if !toggles.overlay {
        return;
    }
    let ua = autonomy.0;
    for (g, mut b) in &mut bars {
        let value = match *g {
            Gauge::Human(k) => Some(human.u[k]),
            Gauge::Autonomy(k) => ua.map(|u| u[k]),
            Gauge::Applied(k) => Some(applied.u[k]),
        };
        b.set_if_neq(Bar {
            value: value.map(|v| v as f32),
            ..*b
        });
    }
    if let Ok(mut t) = title.single_mut() {
        let s = format!("EXPERIMENTER\n{}", condition.0.label());
        if t.0 != s {
            t.0 = s;
        }
    }
    for (v, mut t, mut c) in &mut verdicts {
        let name = if v.0 == 0 { "main" } else { "side" };
        let (admitted, input) = (applied.admitted[v.0], human.u[v.0]);
        let s = verdict(
            name,
            ua.is_some(),
            admitted,
            input,
            scene.allocation.rule.is_mda(),
        );
        c.0 = match verdict_kind(ua.is_some(), admitted, input) {
            MdaVerdict::NoAutonomy | MdaVerdict::NoInput => DIM,
            MdaVerdict::Passed => PASSED,
            MdaVerdict::Blocked => BLOCKED,
        };
        if t.0 != s {
            t.0 = s;
        }
    }
    let mut s = String::new();
    let a = agreement.trial;
    if a.ticks > 0 {
        let sh = a.share();
        s += &format!(
            "agreement, this trial:\n  main {:.0}%   side {:.0}%\n",
            100.0 * sh[0],
            100.0 * sh[1]
        );
    }
    if ua.is_some() {
        s += "ghost: the planner's\n  predicted path\n";
    }
    if let Some(e) = &status.error {
        s += &format!("{e}\n");
    }
    if condition.0 == Condition::Online
        && let Some(l) = online
    {
        s += &format!(
            "online: {} samples\none-step error {}",
            l.updates,
            l.last_one_step_error
                .map_or("-".into(), |e| format!("{e:.2e} m"))
        );
    }
    if let Ok(mut t) = notes.single_mut()
        && t.0 != s
    {
        t.0 = s;
    }
}

/// The part of `path` inside the world's frame `[0, w] x [0, h]`: up to where it first leaves
/// it, cut at the frame's edge (an early Online model can predict paths far off the world).
/// The flag says whether the whole path was inside.
pub(crate) fn clip_to_world(path: &[Vec2], w: f32, h: f32) -> (Vec<Vec2>, bool) {
    let inside = |p: Vec2| (0.0..=w).contains(&p.x) && (0.0..=h).contains(&p.y);
    let mut out = Vec::with_capacity(path.len());
    for (i, &p) in path.iter().enumerate() {
        if !p.is_finite() {
            return (out, false);
        }
        if inside(p) {
            out.push(p);
            continue;
        }
        // The segment from the last point inside leaves the frame: keep it up to the edge.
        if let Some(&a) = out.last().filter(|_| i > 0) {
            let d = p - a;
            let mut t = 1.0f32;
            for (lo, hi, from, step) in [(0.0, w, a.x, d.x), (0.0, h, a.y, d.y)] {
                if step > 0.0 && from + step > hi {
                    t = t.min((hi - from) / step);
                } else if step < 0.0 && from + step < lo {
                    t = t.min((lo - from) / step);
                }
            }
            out.push(a + d * t.clamp(0.0, 1.0));
        }
        return (out, false);
    }
    (out, true)
}

/// The planned path, from the lander's last state over the horizon, with a dot a tick, and a
/// faint outline of the hull where the plan ends; all of it inside the world's frame.
fn draw_ghost(preview: Single<&PlanPreview>, scene: Res<Scene>, mut gizmos: Gizmos) {
    if !preview.wanted || preview.path.len() < 2 {
        return;
    }
    let g = Vec2::new(scene.goal.position.0 as f32, scene.goal.position.1 as f32);
    let at = |p: &[f64; 3]| g + Vec2::new(p[0] as f32, p[1] as f32);
    let points: Vec<Vec2> = preview.path.iter().map(at).collect();
    let (w, h) = (scene.world.width as f32, scene.world.height as f32);
    let (shown, whole) = clip_to_world(&points, w, h);
    if shown.len() < 2 {
        return;
    }
    gizmos.linestrip_2d(shown.iter().copied(), GHOST);
    for p in shown.iter().skip(1) {
        gizmos
            .circle_2d(Isometry2d::from_translation(*p), 0.04, GHOST)
            .resolution(8);
    }
    // The hull where the plan ends, only when the plan ends inside the world.
    let Some(last) = preview.path.last().filter(|_| whole) else {
        return;
    };
    let rot = Rot2::radians(last[2] as f32);
    let v = crate::physics::lander_body::hull_vertices(&scene);
    let hull: Vec<Vec2> = v
        .iter()
        .chain(v.first())
        .map(|v| at(last) + rot * Vec2::new(v[0] as f32, v[1] as f32))
        .collect();
    gizmos.linestrip_2d(hull, GHOST_HULL);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ghost_is_cut_at_the_worlds_frame() {
        let path = [
            Vec2::new(10.0, 6.0),
            Vec2::new(15.0, 10.0),
            Vec2::new(25.0, 14.0),
            Vec2::new(90.0, -40.0),
        ];
        let (shown, whole) = clip_to_world(&path, 20.0, 13.3);
        assert!(!whole);
        assert_eq!(shown.len(), 3);
        let edge = shown[2];
        assert!((edge.x - 20.0).abs() < 1e-4 && edge.y <= 13.3, "{edge:?}");
        let (all, whole) = clip_to_world(&path[..2], 20.0, 13.3);
        assert!(whole && all.len() == 2);
        let (none, _) = clip_to_world(&[Vec2::new(f32::NAN, 0.0)], 20.0, 13.3);
        assert!(none.is_empty());
    }

    #[test]
    fn an_axis_without_input_is_neither_passed_nor_blocked() {
        assert_eq!(
            verdict("side", true, false, 0.0, true),
            "MDA side: - (no input)"
        );
        assert_eq!(
            verdict("side", true, false, -0.4, true),
            "MDA side: BLOCKED"
        );
        assert_eq!(verdict("main", true, true, 1.0, true), "MDA main: PASSED");
        // Under a blend nothing is blocked: the line says whether the signs agree.
        assert_eq!(
            verdict("side", true, false, -0.4, false),
            "sign side: differs"
        );
        assert_eq!(verdict("main", true, true, 1.0, false), "sign main: agrees");
        assert_eq!(
            verdict("main", false, false, 1.0, true),
            "MDA main: - (no autonomy)"
        );
    }
}
