//! Feedback a player notices: the goal ring turns gold after a success, a short burst where the
//! lander crashed, and the trail of the last seconds of flight (toggle with T).

use super::scene::GoalRing;
use crate::schedule::FrameSet;
use crate::session::play::PlayToggles;
use crate::state::Observation;
use crate::state::Outcome;
use crate::state::Scene;
use crate::state::TrialState;
use bevy::prelude::*;
use std::collections::VecDeque;

/// Seconds an outcome's effect lasts.
pub(crate) const EFFECT_SECONDS: f32 = 1.5;
/// Trail length, in positions (one per frame).
pub(crate) const TRAIL_POINTS: usize = 300;

const GOLD: Color = Color::srgb(1.0, 0.78, 0.2);

#[derive(Resource, Default)]
struct Effects {
    trials_seen: u32,
    /// The last outcome, where, and when.
    last: Option<(Outcome, Vec2, f32)>,
    trail: VecDeque<Vec2>,
    last_pos: Vec2,
}

pub(crate) struct EffectsPlugin;

impl Plugin for EffectsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Effects>()
            .add_systems(Update, (track, goal_colour, draw).in_set(FrameSet::View));
    }
}

fn track(
    time: Res<Time>,
    scene: Res<Scene>,
    trial: Single<&TrialState>,
    obs: Single<&Observation>,
    mut fx: ResMut<Effects>,
) {
    let g = Vec2::new(scene.goal.position.0 as f32, scene.goal.position.1 as f32);
    let pos = g + Vec2::new(obs.x[0] as f32, obs.x[1] as f32);
    if trial.trials_done != fx.trials_seen {
        fx.trials_seen = trial.trials_done;
        if let Some(o) = trial.last_outcome {
            let at = fx.last_pos;
            fx.last = Some((o, at, time.elapsed_secs()));
        }
        fx.trail.clear();
    }
    if trial.phase != crate::state::TrialPhase::Flying {
        fx.trail.clear();
    } else if fx.trail.back() != Some(&pos) {
        fx.trail.push_back(pos);
        while fx.trail.len() > TRAIL_POINTS {
            fx.trail.pop_front();
        }
    }
    fx.last_pos = pos;
}

fn goal_colour(
    time: Res<Time>,
    fx: Res<Effects>,
    ring: Query<&MeshMaterial2d<ColorMaterial>, With<GoalRing>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    let gold = fx
        .last
        .is_some_and(|(o, _, t)| o == Outcome::Success && time.elapsed_secs() - t < EFFECT_SECONDS);
    for m in &ring {
        if let Some(mut mat) = materials.get_mut(&m.0) {
            let want = if gold { GOLD } else { super::scene::GOAL };
            if mat.color != want {
                mat.color = want;
            }
        }
    }
}

fn draw(time: Res<Time>, fx: Res<Effects>, toggles: Res<PlayToggles>, mut gizmos: Gizmos) {
    if toggles.trail && fx.trail.len() > 1 {
        gizmos.linestrip_2d(fx.trail.iter().copied(), Color::srgba(0.55, 0.75, 1.0, 0.7));
    }
    if let Some((o, at, t)) = fx.last {
        let age = time.elapsed_secs() - t;
        if age < EFFECT_SECONDS
            && matches!(
                o,
                Outcome::Crash | Outcome::LegContact | Outcome::OutOfBounds
            )
        {
            let k = age / EFFECT_SECONDS;
            let c = Color::srgba(1.0, 0.35 + 0.4 * k, 0.15, 1.0 - k);
            for r in [0.4, 0.8, 1.2] {
                gizmos.circle_2d(Isometry2d::from_translation(at), r * (0.3 + 1.7 * k), c);
            }
        }
    }
}
