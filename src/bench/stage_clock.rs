//! A clock on every stage of a batched tick: how long each of the tick's stages
//! ([`crate::schedule::tick_stages`]) takes, summed over the ticks, so that a batched tick's
//! time can be split into Rapier's own step, bevy_rapier's sync and write-back, mbsc's stages
//! and what `App::update` spends outside the tick. A mark system runs before the first stage,
//! between each two and after the last (the stages are one chain, so the marks are too); each
//! reads the clock and touches nothing the tick reads.

use crate::schedule::tick_stages;
use bevy::prelude::*;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Nanoseconds inside each stage, in [`tick_stages`]' order, summed over the ticks.
pub(super) type StageNanos = Arc<Mutex<Vec<u64>>>;

#[derive(Resource)]
struct StageClock {
    last: Option<Instant>,
    nanos: StageNanos,
}

/// The stages' names, in order.
pub(super) fn names() -> Vec<&'static str> {
    tick_stages().iter().map(|(name, _)| *name).collect()
}

/// Adds the clock to `app`'s tick and returns where it gathers each stage's time.
pub(super) fn add(app: &mut App) -> StageNanos {
    let stages = tick_stages();
    let nanos: StageNanos = Arc::new(Mutex::new(vec![0; stages.len()]));
    app.insert_resource(StageClock {
        last: None,
        nanos: nanos.clone(),
    });
    // Mark k ends stage k - 1 and starts stage k.
    for k in 0..=stages.len() {
        let mark = move |mut clock: ResMut<StageClock>| {
            let now = Instant::now();
            if let (Some(t0), Some(ended)) = (clock.last, k.checked_sub(1)) {
                let ns = u64::try_from((now - t0).as_nanos()).unwrap_or(u64::MAX);
                if let Ok(mut n) = clock.nanos.lock() {
                    n[ended] += ns;
                }
            }
            clock.last = (k < stages.len()).then_some(now);
        };
        let mark = match (k.checked_sub(1), stages.get(k)) {
            (None, Some(first)) => mark.before(first.1),
            (Some(prev), Some(next)) => mark.after(stages[prev].1).before(next.1),
            (Some(prev), None) => mark.after(stages[prev].1),
            (None, None) => continue,
        };
        app.add_systems(FixedUpdate, mark);
    }
    nanos
}

#[cfg(test)]
mod tests {
    use crate::app::{self, RunSpec};
    use crate::config::SceneConfig;
    use crate::input::roster::ScriptedPilot;

    /// Two landers flown with and without the clock: it gathers time in Rapier's step and in
    /// the stages that have systems, and the landers fly the same.
    #[test]
    fn the_clock_times_the_stages_and_changes_no_flight() {
        let scene = SceneConfig::default();
        let fly = |clocked: bool| {
            let mut nanos = None;
            let mut a = app::headless_batch_app(&scene, |a| {
                if clocked {
                    nanos = Some(super::add(a));
                }
            });
            let landers: Vec<_> = (1..=2)
                .map(|seed| {
                    let spec = RunSpec::new(scene.clone(), seed, None);
                    app::spawn_scripted_lander(a.world_mut(), &spec, ScriptedPilot::Expert)
                })
                .collect();
            for _ in 0..120 {
                app::tick_batch(&mut a);
            }
            let states: Vec<_> = landers
                .iter()
                .map(|&e| a.world().get::<crate::state::Observation>(e).unwrap().x)
                .collect();
            (states, nanos.map(|n| n.lock().unwrap().clone()))
        };
        let (timed, nanos) = fly(true);
        let nanos = nanos.unwrap();
        let names = super::names();
        let of = |name: &str| nanos[names.iter().position(|n| *n == name).unwrap()];
        for stage in [
            "physics-step",
            "physics-sync",
            "input",
            "observe",
            "bookkeeping",
        ] {
            assert!(of(stage) > 0, "no time in {stage}: {nanos:?}");
        }
        assert_eq!(timed, fly(false).0);
        assert_ne!(timed[0], [0.0; 6], "the landers fly");
    }
}
