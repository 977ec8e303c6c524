//! The pause between two trials of the game: after a trial ends, its outcome shows for
//! `display.outcome_seconds` while the ticks are held; then it is cleared and the next trial
//! starts (the banner never overlaps a new flight).

use super::Screen;
use crate::schedule::SessionSet;
use crate::state::{Scene, TrialState};
use bevy::prelude::*;

/// While `until` is set (virtual time, s), the ticks are held and the last outcome shows.
#[derive(Resource, Debug, Clone, Default)]
pub struct Interlude {
    pub until: Option<f64>,
    trials_seen: u32,
}

impl Interlude {
    pub fn showing(&self) -> bool {
        self.until.is_some()
    }
}

/// The run condition of the game's ticks: no interlude under way.
pub fn over(i: Res<Interlude>) -> bool {
    i.until.is_none()
}

pub struct InterludePlugin;

impl Plugin for InterludePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Interlude>()
            .add_systems(FixedUpdate, begin.in_set(SessionSet::Play))
            .add_systems(
                Update,
                end.run_if(in_state(Screen::Playing))
                    .in_set(crate::schedule::FrameSet::Screens),
            );
    }
}

/// A trial that ended with an outcome (not a restart, not a stop) begins an interlude.
fn begin(
    trial: Single<&TrialState>,
    scene: Res<Scene>,
    time: Res<Time<Virtual>>,
    mut i: ResMut<Interlude>,
) {
    if trial.trials_done == i.trials_seen {
        return;
    }
    i.trials_seen = trial.trials_done;
    let secs = scene.display.outcome_seconds;
    if trial.last_outcome.is_some() && secs > 0.0 {
        i.until = Some(time.elapsed_secs_f64() + secs);
    }
}

fn end(time: Res<Time<Virtual>>, mut i: ResMut<Interlude>) {
    if i.until.is_some_and(|u| time.elapsed_secs_f64() >= u) {
        i.until = None;
    }
}
