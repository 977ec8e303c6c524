//! `mbsc replay --run DIR [--trial N] [--speed X]`: a recorded trial played back in the window
//! from `steps.csv` (states, the human's input, the autonomy's control, the applied control and
//! MDA's verdicts), for an experimenter reviewing a participant. The terrain is rebuilt from the
//! trial's seed; the legs are drawn where their joints hold them (the state does not record
//! them); the flames follow the applied control.
//!
//! Keys: Space pause / play, Left / Right one tick back / on (pauses), Down / Up five seconds
//! back / on, Home the start, P / N (or Page Up / Page Down) the previous / next trial,
//! - / + slower / faster, Esc or Q quit.
use crate::error::{Error, Result};

use super::bars::{APPLIED, AUTONOMY, Bar, HUMAN, spawn_bar};
use super::frame::{Panel, PanelFont};
use super::idle::KeepAwake;
use crate::config::Named;
use crate::config::SceneConfig;
use crate::physics::engines::EngineFiring;
use crate::physics::lander_body::{self, Dispersion};
use crate::physics::world::{Hull, Leg, Terrain};
use crate::schedule::{FrameSet, TickGate};
use crate::seed;
use crate::session::playhead::{Playhead, RecordedTrial};
use crate::state::Scene;
use bevy::prelude::*;
use bevy::winit::{UpdateMode, WinitSettings};
use std::path::PathBuf;

/// What `mbsc replay` was asked for.
pub(crate) struct ReplayOptions {
    pub(crate) scene: SceneConfig,
    pub(crate) run: PathBuf,
    pub(crate) trials: Vec<RecordedTrial>,
    /// Index into `trials` of the first trial shown.
    pub(crate) first: usize,
    pub(crate) speed: f64,
    /// Start this many seconds into the trial.
    pub(crate) at: f64,
    pub(crate) window: (u32, u32),
    pub(crate) screenshot: Option<PathBuf>,
    pub(crate) frames: u32,
}

#[derive(Resource)]
struct Replay {
    run: String,
    trials: Vec<RecordedTrial>,
    current: usize,
    head: Playhead,
    ticks_per_second: f64,
    /// Simulated seconds per tick (the physics step).
    dt: f64,
    /// The trial whose terrain is drawn.
    shown: Option<usize>,
}

impl Replay {
    fn trial(&self) -> &RecordedTrial {
        &self.trials[self.current]
    }

    fn go_to(&mut self, index: usize) {
        self.current = index.min(self.trials.len() - 1);
        self.head = Playhead::new(self.trial().steps.len(), self.head.speed);
    }
}

/// Open the window and replay until it closes.
pub(crate) fn run(o: ReplayOptions) -> Result<()> {
    super::screenshot::refuse_existing(o.screenshot.as_ref())?;
    super::window::ready()?;
    let tps = o.scene.timing.ticks_per_second;
    let mut head = Playhead::new(o.trials[o.first].steps.len(), o.speed);
    head.seek(o.at * tps);
    // The folder's last two parts (`P07/nonlinear`): a long path would not fit the panel.
    let parts: Vec<String> = o
        .run
        .components()
        .rev()
        .take(2)
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let replay = Replay {
        run: parts.into_iter().rev().collect::<Vec<_>>().join("/"),
        trials: o.trials,
        current: o.first,
        head,
        ticks_per_second: tps,
        dt: o.scene.physics.dt,
        shown: None,
    };
    let mut app = super::window::window_app("mbsc replay", o.window);
    app.insert_resource(Scene(o.scene))
        .insert_resource(replay)
        .insert_resource(TickGate { running: false })
        .add_plugins(super::window::WorldViewPlugin)
        .add_systems(Startup, (spawn_replayed_hull, spawn_panels))
        .add_systems(
            Update,
            (
                keys.in_set(FrameSet::Screens),
                (play, show_terrain, pose, panels)
                    .chain()
                    .in_set(FrameSet::View),
            ),
        );
    super::screenshot::shoot(&mut app, o.screenshot.as_ref(), o.frames);
    match app.run() {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => Err(Error::config(format!("replay stopped with code {code}"))),
    }
}

fn spawn_replayed_hull(mut commands: Commands) {
    // The hull carries the engines' state (the game's lander entity does), for the flames.
    commands.spawn((
        Name::new("Hull"),
        Hull,
        EngineFiring::default(),
        Transform::default(),
    ));
    for i in [-1.0, 1.0] {
        commands.spawn((Name::new("Leg"), Leg { i }, Transform::default()));
    }
}

#[derive(Component)]
struct Status;

#[derive(Component, Clone, Copy)]
enum Gauge {
    Human(usize),
    Autonomy(usize),
    Applied(usize),
}

#[derive(Component)]
struct Verdicts;

/// The keys, for the panel.
pub(crate) const KEYS: &str = "Space   pause / play\nLeft/Right   one tick\nDown/Up   5 s\nHome   start\nP / N   trial\n- / +   speed\nEsc / Q   quit";

fn spawn_panels(mut commands: Commands, panels: Query<(Entity, &Panel)>) {
    let text = |s: &str, scale: f32, c: Color| {
        (
            Text::new(s),
            TextFont::default(),
            PanelFont(scale),
            TextColor(c),
        )
    };
    let dim = Color::srgb(0.6, 0.63, 0.7);
    let bright = Color::srgb(0.92, 0.93, 0.96);
    for (e, p) in &panels {
        match p {
            Panel::Left => {
                commands.entity(e).with_children(|c| {
                    c.spawn(text("REPLAY", 1.0, Color::srgb(1.0, 0.8, 0.25)));
                    c.spawn((Status, text("", 0.9, bright)));
                    c.spawn(Node {
                        flex_grow: 1.0,
                        ..default()
                    });
                    c.spawn(text(KEYS, 0.72, dim));
                });
            }
            Panel::Right => {
                commands.entity(e).with_children(|c| {
                    c.spawn(text("RECORDED", 1.0, bright));
                    for (axis, name) in [(0, "main engine"), (1, "side engines")] {
                        c.spawn((
                            text(name, 0.85, dim),
                            Node {
                                margin: UiRect::top(px(6)),
                                ..default()
                            },
                        ));
                        spawn_bar(c, "human", HUMAN, Gauge::Human(axis));
                        spawn_bar(c, "autonomy", AUTONOMY, Gauge::Autonomy(axis));
                        spawn_bar(c, "applied", APPLIED, Gauge::Applied(axis));
                    }
                    c.spawn((
                        Name::new("Verdicts"),
                        Verdicts,
                        text("", 0.85, bright),
                        Node {
                            margin: UiRect::top(px(8)),
                            ..default()
                        },
                    ));
                });
            }
            Panel::World => {}
        }
    }
}

fn keys(
    keys: Res<ButtonInput<KeyCode>>,
    mut replay: ResMut<Replay>,
    mut exit: MessageWriter<AppExit>,
) {
    let r = &mut *replay;
    let tps = r.ticks_per_second;
    let pressed = |k: &[KeyCode]| k.iter().any(|k| keys.just_pressed(*k));
    if pressed(&[KeyCode::Space]) {
        r.head.paused = !r.head.paused;
        if !r.head.paused && r.head.tick >= (r.head.len.saturating_sub(1)) as f64 {
            r.head.tick = 0.0;
        }
    }
    if pressed(&[KeyCode::ArrowRight]) {
        r.head.step(1);
    }
    if pressed(&[KeyCode::ArrowLeft]) {
        r.head.step(-1);
    }
    if pressed(&[KeyCode::ArrowUp]) {
        r.head.seek(5.0 * tps);
    }
    if pressed(&[KeyCode::ArrowDown]) {
        r.head.seek(-5.0 * tps);
    }
    if pressed(&[KeyCode::Home]) {
        r.head.tick = 0.0;
    }
    if pressed(&[KeyCode::Equal, KeyCode::NumpadAdd]) {
        r.head.faster(true);
    }
    if pressed(&[KeyCode::Minus, KeyCode::NumpadSubtract]) {
        r.head.faster(false);
    }
    if pressed(&[KeyCode::KeyN, KeyCode::PageDown]) && r.current + 1 < r.trials.len() {
        let next = r.current + 1;
        r.go_to(next);
    }
    if pressed(&[KeyCode::KeyP, KeyCode::PageUp]) && r.current > 0 {
        let prev = r.current - 1;
        r.go_to(prev);
    }
    if pressed(&[KeyCode::Escape, KeyCode::KeyQ]) {
        exit.write(AppExit::Success);
    }
}

/// Moves the playhead; the window rests while paused.
fn play(
    time: Res<Time>,
    mut replay: ResMut<Replay>,
    mut gate: ResMut<TickGate>,
    awake: Option<Res<KeepAwake>>,
    mut winit: ResMut<WinitSettings>,
) {
    let tps = replay.ticks_per_second;
    replay.head.advance(f64::from(time.delta_secs()), tps);
    let running = !replay.head.paused;
    gate.set_if_neq(TickGate { running });
    let mode = if running || awake.is_some() {
        UpdateMode::Continuous
    } else {
        UpdateMode::reactive(super::idle::MENU_WAIT)
    };
    if winit.focused_mode != mode {
        winit.focused_mode = mode;
        winit.unfocused_mode = mode;
    }
}

/// The trial's terrain, rebuilt from its seed as the trial's start drew it.
fn show_terrain(
    mut commands: Commands,
    scene: Res<Scene>,
    mut replay: ResMut<Replay>,
    old: Query<Entity, With<Terrain>>,
) {
    if replay.shown == Some(replay.current) {
        return;
    }
    replay.shown = Some(replay.current);
    for e in &old {
        commands.entity(e).despawn();
    }
    let mut rng = seed::stream(replay.trial().row.seed, seed::WORLD_STREAM);
    let points = lander_body::terrain_points(&scene, &mut rng);
    commands.spawn((Terrain { points }, Transform::IDENTITY));
}

/// The recorded state between the playhead's two ticks: `(x, y, theta)` in the world.
fn state_at(r: &Replay, scene: &SceneConfig) -> ([f64; 2], f64) {
    let steps = &r.trial().steps;
    let (a, b, f) = r.head.between();
    let (sa, sb) = (&steps[a], &steps[b]);
    let lerp = |p: f64, q: f64| p + (q - p) * f;
    let g = scene.goal.position;
    (
        [lerp(sa.x, sb.x) + g.0, lerp(sa.y, sb.y) + g.1],
        lerp(sa.theta, sb.theta),
    )
}

fn pose(
    scene: Res<Scene>,
    replay: Res<Replay>,
    mut firing: Single<&mut EngineFiring>,
    mut hull: Query<&mut Transform, (With<Hull>, Without<Leg>)>,
    mut legs: Query<(&Leg, &mut Transform), Without<Hull>>,
) {
    let (pos, angle) = state_at(&replay, &scene);
    let at = |p: [f64; 2], a: f64| {
        Transform::from_xyz(p[0] as f32, p[1] as f32, 0.0)
            .with_rotation(Quat::from_rotation_z(a as f32))
    };
    if let Ok(mut t) = hull.single_mut() {
        *t = at(pos, angle);
    }
    for (leg, mut t) in &mut legs {
        let l = lander_body::leg_layout(&scene, pos, angle, leg.i);
        *t = at(l.center, l.angle);
    }
    let s = &replay.trial().steps[replay.head.between().0];
    let (u1, u2) = (s.applied1, s.applied2);
    let side = lander_body::side_power(u2, scene.engines.side_threshold);
    **firing = EngineFiring {
        main_power: lander_body::main_power(u1).unwrap_or(0.0),
        side_dir: side.map_or(0.0, |p| p.0),
        side_power: side.map_or(0.0, |p| p.1),
        main: lander_body::main_engine(&scene, pos, angle, u1, Dispersion::default()),
        side: lander_body::side_engine(&scene, pos, angle, u2, Dispersion::default()),
    };
}

/// What the status panel says about the trial and the playhead.
fn status_text(r: &Replay) -> String {
    let t = &r.trial().row;
    let tick = r.head.between().0;
    format!(
        "{}\ntrial {} ({} of {})\n{}\n{}\npilot {}\noutcome: {}\ntick {} of {}\n{:.1} of {:.1} s simulated\n({:.1} of {:.1} s wall)\nspeed x{}{}",
        r.run,
        t.trial,
        r.current + 1,
        r.trials.len(),
        t.condition.label(),
        t.phase.map_or("free play".to_string(), |p| p.label()),
        t.pilot,
        match t.aborted_by {
            Some(c) => format!("{} ({})", t.outcome.as_str(), c.label()),
            None => t.outcome.as_str().replace('_', " "),
        },
        tick + 1,
        r.head.len,
        tick as f64 * r.dt,
        r.head.len as f64 * r.dt,
        tick as f64 / r.ticks_per_second,
        r.head.len as f64 / r.ticks_per_second,
        r.head.speed,
        if r.head.paused { "\nPAUSED" } else { "" }
    )
}

#[allow(clippy::type_complexity)]
fn panels(
    replay: Res<Replay>,
    mut status: Query<&mut Text, (With<Status>, Without<Verdicts>)>,
    mut verdicts: Query<&mut Text, (With<Verdicts>, Without<Status>)>,
    mut bars: Query<(&Gauge, &mut Bar)>,
) {
    let s = &replay.trial().steps[replay.head.between().0];
    let ua = s.ua1.zip(s.ua2).map(|(a, b)| [a, b]);
    for (g, mut b) in &mut bars {
        let v = match *g {
            Gauge::Human(k) => Some([s.u1, s.u2][k]),
            Gauge::Autonomy(k) => ua.map(|u| u[k]),
            Gauge::Applied(k) => Some([s.applied1, s.applied2][k]),
        };
        b.set_if_neq(Bar {
            value: v.map(|v| v as f32),
            ..*b
        });
    }
    let line = status_text(&replay);
    if let Ok(mut t) = status.single_mut()
        && t.0 != line
    {
        t.0 = line;
    }
    // Logs from before the rule column were flown under MDA.
    let mda = replay.trial().row.mda_rule.is_none_or(|r| r.is_mda());
    let v = match ua {
        None => "MDA: - (no autonomy)".to_string(),
        Some(_) => format!(
            "{}\n{}",
            super::overlay::verdict("main", true, s.admitted1 == 1, s.u1, mda),
            super::overlay::verdict("side", true, s.admitted2 == 1, s.u2, mda)
        ),
    };
    if let Ok(mut t) = verdicts.single_mut()
        && t.0 != v
    {
        t.0 = v;
    }
}
