//! The HUD, in the panel left of the world: phase, trial, time, the last outcome in plain
//! words and the tally of successes, the player's own stick as two bars, the success limits as
//! bars, and the controls; the last outcome, large, over the world's sky for a moment after a
//! trial ends (until the next trial begins). In the protocol the condition is named only where
//! the scene asks for it (`display.show_condition`): participants are blind to it by default;
//! free play names the condition the player chose.

use super::bars::{Bar, HUMAN, Limit, spawn_bar, spawn_limit};
use super::frame::{Panel, PanelFont};
use crate::config::AllocationRule;
use crate::config::Condition;
use crate::config::online::SampleInput;
use crate::schedule::FrameSet;
use crate::session::Screen;
use crate::state::ActiveCondition;
use crate::state::Outcome;
use crate::state::PilotCommand;
use crate::state::Scene;
use crate::state::TrialState;
use crate::study::follower::ProtocolRun;
use crate::study::protocol::Phase;
use bevy::prelude::*;

/// The status lines' text.
#[derive(Component)]
struct StatusText;

/// The last outcome, large, for a moment after a trial ends.
#[derive(Component)]
struct OutcomeBanner;

#[derive(Resource, Default)]
struct BannerState {
    trials_seen: u32,
}

/// The flight controls at the panel's foot (shown in flight only: the menus have their own).
#[derive(Component)]
struct ControlsHint;

/// The player's stick, per axis (0 main, 1 side).
#[derive(Component)]
struct StickBar(usize);

/// One of SPEC 3's success limits, as a gauge (see [`LIMITS`]).
#[derive(Component)]
struct LimitGauge(usize);

/// The success limits as a participant reads them, with how to measure each against its bound.
pub(crate) const LIMITS: [&str; 5] = ["distance", "sideways", "up/down", "turning", "tilt"];

/// Each limit's value over its bound, for goal-relative state `x` (1 or more: not met).
pub(crate) fn limit_ratios(x: &[f64; 6], s: &crate::config::SuccessConfig) -> [f64; 5] {
    [
        x[0].hypot(x[1]) / s.max_distance,
        x[3].abs() / s.max_vx,
        x[4].abs() / s.max_vy,
        x[5].abs() / s.max_angular_velocity,
        x[2].abs() / s.max_tilt,
    ]
}

/// An outcome in the words a participant reads: the HUD's line, and the banner's.
pub(crate) fn outcome_words(o: Outcome) -> (&'static str, &'static str) {
    match o {
        Outcome::Success => ("a success", "Success!"),
        Outcome::Crash => ("the body touched the ground", "The body touched the ground"),
        Outcome::LegContact => ("the legs touched the ground", "The legs touched the ground"),
        Outcome::OutOfBounds => (
            "the lander left the screen at the side",
            "Off the screen at the side",
        ),
        Outcome::Timeout => ("the time ran out", "Time ran out"),
        Outcome::Aborted => ("the trial was stopped", "Stopped"),
    }
}

/// What the HUD hides outside play.
#[derive(Component)]
struct PlayOnly;

fn show_in_play(screen: Res<State<Screen>>, mut q: Query<&mut Visibility, With<PlayOnly>>) {
    let v = if matches!(*screen.get(), Screen::Menu | Screen::Notice) {
        Visibility::Hidden
    } else {
        Visibility::Inherited
    };
    for mut h in &mut q {
        h.set_if_neq(v);
    }
}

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

/// The status panel, the outcome banner, and the controls.
pub(crate) struct HudPlugin;

impl Plugin for HudPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<BannerState>()
            .add_systems(Startup, spawn_hud)
            .add_systems(
                Update,
                (
                    update_status,
                    update_banner,
                    show_controls_hint,
                    show_in_play,
                )
                    .in_set(FrameSet::View),
            );
    }
}

/// The flight controls, one per line.
pub(crate) const CONTROLS: &str = "Esc / Start   pause\nO / F1   experimenter\nT   trail\n\nPad: dominant stick up\n  = main engine;\nother stick sideways\n  = side engines\nKeys: Up/W, Left/A, Right/D";
/// A participant's page: the flight controls without the experimenter's keys.
pub(crate) const PARTICIPANT_CONTROLS: &str = "Esc / Start   pause\n\nPad: dominant stick up\n  = main engine;\nother stick sideways\n  = side engines\nKeys: Up/W, Left/A, Right/D";

/// A dim caption over a group of bars.
fn caption(text: &str) -> impl Bundle {
    (
        Text::new(text),
        TextFont::default(),
        PanelFont(0.8),
        TextColor(Color::srgb(0.6, 0.63, 0.7)),
        Node {
            margin: UiRect::top(px(8)),
            ..default()
        },
    )
}

fn spawn_hud(
    mut commands: Commands,
    panels: Query<(Entity, &Panel)>,
    page: Option<Res<crate::session::ParticipantPage>>,
) {
    let controls = if page.is_some() {
        PARTICIPANT_CONTROLS
    } else {
        CONTROLS
    };
    for (e, p) in &panels {
        match p {
            Panel::Left => {
                commands.entity(e).with_children(|c| {
                    c.spawn((
                        Text::new("mbsc"),
                        TextFont::default(),
                        PanelFont(0.8),
                        TextColor(Color::srgb(0.5, 0.53, 0.62)),
                    ));
                    c.spawn((
                        Name::new("Flight readout"),
                        PlayOnly,
                        Node {
                            flex_direction: FlexDirection::Column,
                            row_gap: px(4),
                            ..default()
                        },
                    ))
                    .with_children(|c| {
                        c.spawn((
                            Name::new("Status text"),
                            StatusText,
                            Text::new(""),
                            TextFont::default(),
                            PanelFont(1.0),
                            TextColor(Color::srgb(0.92, 0.93, 0.96)),
                        ));
                        c.spawn(caption("your stick"));
                        spawn_bar(c, "main", HUMAN, StickBar(0));
                        spawn_bar(c, "side", HUMAN, StickBar(1));
                        c.spawn(caption("to succeed, keep every\nbar left of its line"));
                        for (k, name) in LIMITS.iter().enumerate() {
                            spawn_limit(c, name, LimitGauge(k));
                        }
                    });
                    c.spawn(Node {
                        flex_grow: 1.0,
                        ..default()
                    });
                    c.spawn((
                        Name::new("Controls hint"),
                        ControlsHint,
                        Text::new(controls),
                        TextFont::default(),
                        PanelFont(0.72),
                        TextColor(Color::srgb(0.6, 0.63, 0.7)),
                    ));
                });
            }
            Panel::World => {
                commands.entity(e).with_children(|c| {
                    c.spawn(Node {
                        height: percent(22),
                        ..default()
                    });
                    c.spawn(Node {
                        width: percent(100),
                        justify_content: JustifyContent::Center,
                        ..default()
                    })
                    .with_child((
                        OutcomeBanner,
                        Text::new(""),
                        TextFont::default(),
                        PanelFont(3.6),
                        TextColor(Color::srgb(1.0, 0.8, 0.25)),
                        Visibility::Hidden,
                    ));
                });
            }
            Panel::Right => {}
        }
    }
}

/// `free play` and `Trial 3` (or, in the protocol, the phase and `trial k of n` on two lines, and
/// no run-wide counter beside it), the condition when it is shown (`None`: the participant is
/// blind to it), `4.2 s`, `last: the legs touched the ground`, `2 successes in 3 trials`, a line
/// each. `phase` is [`phase_text`]'s. The time is the trial's simulated time, with the wall
/// time at the game's pace (`ticks_per_second`) in brackets, as replay shows both.
pub(crate) fn status_line(
    trial: &TrialState,
    condition: Option<&str>,
    phase: &str,
    dt: f64,
    ticks_per_second: f64,
) -> String {
    let last = trial
        .last_outcome
        .map_or("none yet", |o| outcome_words(o).0);
    let head = if phase == FREE_PLAY {
        format!("{phase}\nTrial {}", trial.index + 1)
    } else {
        phase.to_string()
    };
    let condition = condition.map_or(String::new(), |c| format!("{c}\n"));
    let (won, done) = (trial.successes(), trial.trials_done);
    format!(
        "{head}\n{condition}{:.1} s ({:.1} s wall)\nlast: {last}\n{won} success{} in {done} trial{}",
        f64::from(trial.step) * dt,
        f64::from(trial.step) / ticks_per_second,
        if won == 1 { "" } else { "es" },
        if done == 1 { "" } else { "s" },
    )
}

const FREE_PLAY: &str = "free play";

/// `free play`, or the protocol phase with `trial k of n`.
pub(crate) fn phase_text(run: Option<&ProtocolRun>) -> String {
    let Some(p) = run.map(|r| &r.protocol) else {
        return FREE_PLAY.into();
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
    // The phase and the trial on lines of their own, so that neither wraps in the panel.
    match n {
        Some(n) => format!("{name}\ntrial {} of {n}", p.in_phase + 1),
        None => format!("{name}\ntrial {}", p.in_phase + 1),
    }
}

#[allow(clippy::too_many_arguments)]
fn update_status(
    scene: Res<Scene>,
    trial: Single<&TrialState>,
    condition: Single<&ActiveCondition>,
    run: Option<Single<&ProtocolRun>>,
    cmd: Single<&PilotCommand>,
    obs: Single<&crate::state::Observation>,
    mut text: Query<&mut Text, With<StatusText>>,
    mut bars: Query<(&StickBar, &mut Bar)>,
    mut limits: Query<(&LimitGauge, &mut Limit)>,
) {
    for (k, mut b) in &mut bars {
        b.set_if_neq(Bar {
            value: Some(cmd.u[k.0] as f32),
            ..*b
        });
    }
    let ratios = limit_ratios(&obs.x, &scene.success);
    for (k, mut l) in &mut limits {
        l.set_if_neq(Limit {
            ratio: Some(ratios[k.0] as f32),
        });
    }
    // The menu says what the next session will be (the status is hidden there).
    if let Ok(mut t) = text.single_mut() {
        // SPEC 7: play under any rule but the default per-axis MDA says which.
        let label = match scene.allocation.rule {
            AllocationRule::PerAxis => condition.0.label().to_string(),
            _ if condition.0 == Condition::UserOnly => condition.0.label().to_string(),
            rule => format!("{} ({})", condition.0.label(), rule.display()),
        };
        // So does Online with a learner other than the authors' raw input.
        let label = match scene.online.sample_input {
            SampleInput::Raw => label,
            _ if condition.0 != Condition::Online => label,
            learner => format!("{label} (learner: {learner})"),
        };
        // Free play names the condition the player chose; the protocol keeps the participant
        // blind to it unless the scene asks.
        let shown = scene.display.show_condition || run.is_none();
        let line = status_line(
            &trial,
            shown.then_some(label.as_str()),
            &phase_text(run.as_deref().copied()),
            scene.physics.dt,
            scene.timing.ticks_per_second,
        );
        if t.0 != line {
            t.0 = line;
        }
    }
}

fn update_banner(
    interlude: Res<crate::session::interlude::Interlude>,
    screen: Res<State<Screen>>,
    trial: Single<&TrialState>,
    mut state: ResMut<BannerState>,
    mut banner: Query<(&mut Text, &mut Visibility, &mut TextColor), With<OutcomeBanner>>,
) {
    let Ok((mut t, mut vis, mut colour)) = banner.single_mut() else {
        return;
    };
    if trial.trials_done != state.trials_seen {
        state.trials_seen = trial.trials_done;
        let o = trial.last_outcome.unwrap_or(Outcome::Aborted);
        t.0 = outcome_words(o).1.to_string();
        colour.0 = if o == Outcome::Success {
            Color::srgb(1.0, 0.8, 0.25)
        } else {
            Color::srgb(1.0, 0.45, 0.35)
        };
    }
    // Only in play, during the interlude between two trials: the pause and notice panels take
    // the middle of the screen, and the next trial starts on a clear sky.
    let on = *screen.get() == Screen::Playing && interlude.showing();
    *vis = if on {
        Visibility::Visible
    } else {
        Visibility::Hidden
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limits_are_measured_against_their_bounds() {
        let s = crate::config::SuccessConfig::default();
        // 0.5 m from the goal, drifting 1.2 m/s sideways, otherwise calm and upright.
        let r = limit_ratios(&[0.3, 0.4, 0.05, 1.2, 0.1, 0.0], &s);
        assert!((r[0] - 0.5 / 0.9).abs() < 1e-12);
        assert!(r[1] > 1.0, "sideways too fast: {r:?}");
        assert!((r[4] - 0.05 / 0.2).abs() < 1e-12);
    }

    #[test]
    fn outcomes_are_told_in_plain_words() {
        let (line, banner) = outcome_words(Outcome::LegContact);
        assert_eq!(line, "the legs touched the ground");
        assert!(!banner.contains("CONTACT"));
    }

    #[test]
    fn a_protocol_trial_has_one_counter_and_free_play_its_own() {
        let t = TrialState::new(1, None);
        let free = status_line(&t, Some("User Only"), FREE_PLAY, 0.02, 10.0);
        assert!(free.contains("0.0 s (0.0 s wall)"), "{free}");
        assert!(free.starts_with("free play\nTrial 1\nUser Only"), "{free}");
        assert!(free.ends_with("0 successes in 0 trials"), "{free}");
        // Blind: the condition is not named.
        let block = status_line(&t, None, "block 2 of 4\ntrial 3 of 10", 0.02, 10.0);
        assert!(
            block.starts_with("block 2 of 4\ntrial 3 of 10\n0.0 s"),
            "{block}"
        );
        assert!(
            !block.contains("Trial 1") && !block.contains("landed"),
            "{block}"
        );
    }
}
