//! The HUD: phase, trial, condition, time, the last outcome (and, large, for a moment after a
//! trial ends), and the controls.

use crate::allocation::mda::MdaRule;
use crate::condition::Condition;
use crate::session::Screen;
use crate::state::ActiveCondition;
use crate::state::Outcome;
use crate::state::PilotCommand;
use crate::state::Scene;
use crate::state::TrialState;
use crate::study::follower::ProtocolRun;
use crate::study::protocol::Phase;
use bevy::prelude::*;

/// The status line's text.
#[derive(Component)]
struct StatusText;

/// The last outcome, large, for a moment after a trial ends.
#[derive(Component)]
struct OutcomeBanner;

#[derive(Resource, Default)]
struct BannerState {
    trials_seen: u32,
    shown_at: Option<f32>,
}

/// The flight controls line at the bottom (shown in flight only: the menus have their own).
#[derive(Component)]
struct ControlsHint;

fn show_controls_hint(
    screen: Res<State<Screen>>,
    mut hint: Query<&mut Visibility, With<ControlsHint>>,
) {
    let v = if *screen.get() == Screen::Playing {
        Visibility::Inherited
    } else {
        Visibility::Hidden
    };
    for mut h in &mut hint {
        h.set_if_neq(v);
    }
}

/// A status panel at the top left, the outcome banner, and the controls at the bottom.
pub struct HudPlugin;

impl Plugin for HudPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<BannerState>()
            .add_systems(Startup, spawn_hud)
            .add_systems(Update, (update_status, update_banner, show_controls_hint));
    }
}

fn spawn_hud(mut commands: Commands) {
    commands.spawn((
        StatusText,
        Text::new(""),
        TextFont {
            font_size: FontSize::Vh(2.7),
            ..default()
        },
        TextColor(Color::srgb(0.92, 0.93, 0.96)),
        Node {
            position_type: PositionType::Absolute,
            top: px(12),
            left: px(14),
            ..default()
        },
    ));
    commands
        .spawn((
            Node {
                position_type: PositionType::Absolute,
                top: vh(30),
                width: percent(100),
                justify_content: JustifyContent::Center,
                ..default()
            },
            GlobalZIndex(4),
        ))
        .with_child((
            OutcomeBanner,
            Text::new(""),
            TextFont {
                font_size: FontSize::Vh(9.0),
                ..default()
            },
            TextColor(Color::srgb(1.0, 0.8, 0.25)),
            Visibility::Hidden,
        ));
    commands.spawn((
        ControlsHint,
        Text::new("Esc/Start: pause   O: experimenter overlay   T: trail   Pad: dominant stick up = main, other stick sideways = side   Keys: Up/W, Left/A, Right/D"),
        TextFont { font_size: FontSize::Vh(1.9), ..default() },
        TextColor(Color::srgb(0.65, 0.67, 0.72)),
        Node { position_type: PositionType::Absolute, bottom: px(10), left: px(14), ..default() },
    ));
}

/// `free play | Trial 3 | User Only | 4.2 s | last: success | 2 of 3 succeeded`, then the
/// stick values. `phase` names the protocol phase and the trial within it when there is one.
pub fn status_line(
    trial: &TrialState,
    condition: &str,
    phase: &str,
    dt: f64,
    command: [f64; 2],
) -> String {
    let last = trial
        .last_outcome
        .map_or("none yet".to_string(), |o| o.as_str().replace('_', " "));
    format!(
        "{phase}  |  Trial {}  |  {}  |  {:.1} s  |  last: {}  |  {} of {} landed\nmain {:+.2}   side {:+.2}",
        trial.index + 1,
        condition,
        f64::from(trial.step) * dt,
        last,
        trial.successes(),
        trial.trials_done,
        command[0],
        command[1],
    )
}

/// `free play`, or the protocol phase with `trial k of n`.
pub fn phase_text(run: Option<&ProtocolRun>) -> String {
    let Some(p) = run.map(|r| &r.protocol) else {
        return "free play".into();
    };
    let (name, n) = match p.phase {
        Phase::Training => ("training".to_string(), None),
        Phase::DataCollection => (
            "data collection".to_string(),
            Some(p.cfg.data_collection_trials),
        ),
        Phase::Block(k) => (
            format!("block {} of {}", k + 1, p.order.len()),
            Some(p.cfg.trials_per_condition),
        ),
        Phase::Online => ("online".to_string(), Some(p.cfg.online_trials)),
        Phase::Finished => ("finished".to_string(), None),
    };
    match n {
        Some(n) => format!("{name}: trial {} of {n}", p.in_phase + 1),
        None => format!("{name}: trial {}", p.in_phase + 1),
    }
}

#[allow(clippy::too_many_arguments)]
fn update_status(
    scene: Res<Scene>,
    trial: Res<TrialState>,
    condition: Res<ActiveCondition>,
    run: Option<Res<ProtocolRun>>,
    cmd: Res<PilotCommand>,
    screen: Res<State<Screen>>,
    mut text: Query<(&mut Text, &mut Visibility), With<StatusText>>,
) {
    if let Ok((mut t, mut vis)) = text.single_mut() {
        // The menu says what the next session will be; the status line would contradict it.
        *vis = if *screen.get() == Screen::Menu {
            Visibility::Hidden
        } else {
            Visibility::Visible
        };
        // SPEC 7: play under the paper's printed rule says so.
        let label = match scene.allocation.rule {
            MdaRule::InnerProduct if condition.0 != Condition::UserOnly => {
                format!("{} (MDA: inner product)", condition.0.label())
            }
            _ => condition.0.label().to_string(),
        };
        t.0 = status_line(
            &trial,
            &label,
            &phase_text(run.as_deref()),
            scene.physics.dt,
            cmd.u,
        );
    }
}

fn update_banner(
    time: Res<Time>,
    trial: Res<TrialState>,
    mut state: ResMut<BannerState>,
    mut banner: Query<(&mut Text, &mut Visibility, &mut TextColor), With<OutcomeBanner>>,
) {
    let Ok((mut t, mut vis, mut colour)) = banner.single_mut() else {
        return;
    };
    if trial.trials_done != state.trials_seen {
        state.trials_seen = trial.trials_done;
        state.shown_at = Some(time.elapsed_secs());
        let o = trial.last_outcome.unwrap_or(Outcome::Aborted);
        t.0 = o.as_str().replace('_', " ").to_uppercase();
        colour.0 = if o == Outcome::Success {
            Color::srgb(1.0, 0.8, 0.25)
        } else {
            Color::srgb(1.0, 0.45, 0.35)
        };
    }
    let on = state
        .shown_at
        .is_some_and(|s| time.elapsed_secs() - s < super::effects::EFFECT_SECONDS);
    *vis = if on {
        Visibility::Visible
    } else {
        Visibility::Hidden
    };
}
