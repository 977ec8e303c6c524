//! Observation: the goal-relative state (SPEC 2) and the terrain contacts after each step.

use super::rapier::LanderPhysics;
use super::step::AfterStep;
use super::world::{Hull, HullFrame, HullPose};
use crate::lander::{Lander, OfLander};
use crate::schedule::TickSet;
use crate::state::Contacts;
use crate::state::Observation;
use crate::state::Scene;
use bevy::prelude::*;
use bevy_rapier2d::prelude::*;
use std::f64::consts::{PI, TAU};

/// Reads the hull and the contacts into [`Observation`] after the physics step.
pub(crate) struct ObservePlugin;

impl Plugin for ObservePlugin {
    fn build(&self, app: &mut App) {
        // What a lander needs from the observer: its state and contacts.
        app.register_required_components::<Lander, Observation>()
            .add_systems(FixedUpdate, observe.in_set(TickSet::Observe));
    }
}

/// What the observer reads of a hull: its lander, spawned pose and velocity, frame, whether it
/// has been handed to Rapier (a body and a collider); and the pose it leaves for the engines.
type HullState<'a> = (
    &'a OfLander,
    &'a Transform,
    &'a Velocity,
    &'a HullFrame,
    &'a mut HullPose,
    Has<RapierRigidBodyHandle>,
    Has<RapierColliderHandle>,
);

/// Wrap an angle difference into (-pi, pi].
pub(crate) fn wrap_pi(a: f64) -> f64 {
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r == -PI { PI } else { r }
}

/// The observation of each lander from its world as the step left it ([`AfterStep`]): the
/// hull's pose and velocity, and the contacts of its hull and legs. A hull not yet handed to
/// Rapier keeps its spawned pose and velocity (a trial's parts are handed over in the tick they
/// spawn, before the step, so the observer never meets one).
fn observe(
    scene: Res<Scene>,
    mut hulls: Query<HullState, With<Hull>>,
    worlds: Query<&AfterStep>,
    mut landers: Query<(&mut Observation, &LanderPhysics)>,
) {
    for (of, spawned, spawned_vel, frame, mut pose, has_body, has_collider) in &mut hulls {
        let Ok((mut obs, physics)) = landers.get_mut(of.0) else {
            continue;
        };
        let after = worlds.get(physics.0).ok();
        let moved = after.and_then(|a| a.hull.as_ref()).filter(|_| has_body);
        let (t, vel) = moved.map_or((spawned, spawned_vel), |(t, v)| (t, v));
        *pose = HullPose::of(t);
        let raw = pose.angle;
        let angle = obs.x[2] + wrap_pi(raw - obs.x[2]);
        let g = scene.goal.position;
        let w = f64::from(vel.angular);
        // Box2D reports the hull's own centre-of-mass velocity; the rigid lander's body turns
        // about the whole lander's centre, a little below it.
        let v = frame.0.hull_centroid_velocity(
            [f64::from(vel.linear.x), f64::from(vel.linear.y)],
            w,
            raw,
        );
        obs.prev = obs.x;
        obs.x = [
            pose.position[0] - g.0,
            pose.position[1] - g.1,
            angle,
            v[0],
            v[1],
            w,
        ];
        // The contacts in the lander's own Rapier world, by the handles its parts were given.
        if let Some(after) = after {
            obs.contacts = Contacts {
                hull: has_collider && after.hull_contact,
                leg: after.leg_contact,
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::wrap_pi;

    #[test]
    fn wrap() {
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-0.5) + 0.5).abs() < 1e-12);
        assert!((wrap_pi(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}

#[cfg(test)]
mod after_step_tests {
    use crate::app::{self, RunSpec};
    use crate::config::SceneConfig;
    use crate::input::roster::ScriptedPilot;
    use crate::lander::OfLander;
    use crate::physics::rapier::LanderPhysics;
    use crate::physics::step::AfterStep;
    use crate::physics::world::{Hull, Leg};
    use bevy::prelude::*;
    use bevy_rapier2d::prelude::*;
    use bevy_rapier2d::rapier::prelude::ColliderHandle;

    /// Three landers (an expert, a pilot who does nothing, a noisy one) over several trials
    /// each: after every tick, each world's readings are what the world itself shows when looked
    /// up by the parts' own handles (the hull's pose and velocity as the write-back converts
    /// them, its contacts and its legs'), and the landers' observations see their legs touch
    /// down.
    #[test]
    fn the_readings_after_the_step_are_the_worlds_own() {
        let scene = SceneConfig::default();
        let mut a = app::headless_batch_app(&scene, |_| {});
        let pilots = [
            ScriptedPilot::Expert,
            ScriptedPilot::Idle,
            ScriptedPilot::Noisy,
        ];
        for (seed, pilot) in (1..).zip(pilots) {
            let spec = RunSpec::new(scene.clone(), seed, None);
            app::spawn_scripted_lander(a.world_mut(), &spec, pilot);
        }
        let (mut read, mut legs_down) = (0, 0);
        for _ in 0..700 {
            app::tick_batch(&mut a);
            let w = a.world_mut();
            let legs: Vec<(Entity, ColliderHandle)> = w
                .query_filtered::<(&OfLander, &RapierColliderHandle), With<Leg>>()
                .iter(w)
                .map(|(of, c)| (of.0, c.0))
                .collect();
            let hulls: Vec<_> = w
                .query_filtered::<(&OfLander, &RapierRigidBodyHandle, &RapierColliderHandle), With<Hull>>()
                .iter(w)
                .map(|(of, b, c)| (of.0, b.0, c.0))
                .collect();
            for (lander, body, collider) in hulls {
                let world = w.get::<LanderPhysics>(lander).unwrap().0;
                let sim = w.get::<RapierContextSimulation>(world).unwrap();
                let touching = |c: ColliderHandle| {
                    sim.narrow_phase
                        .contact_pairs_with(c)
                        .any(|p| p.has_any_active_contact())
                };
                let rb = &w.get::<RapierRigidBodySet>(world).unwrap().bodies[body];
                let want = AfterStep {
                    hull: Some((
                        bevy_rapier2d::utils::iso_to_transform(rb.position()),
                        Velocity {
                            linear: rb.linvel(),
                            angular: rb.angvel(),
                        },
                    )),
                    hull_contact: touching(collider),
                    leg_contact: legs.iter().any(|&(l, c)| l == lander && touching(c)),
                };
                let got = w.get::<AfterStep>(world).unwrap();
                assert_eq!(got.hull, want.hull);
                assert_eq!(got.hull_contact, want.hull_contact);
                assert_eq!(got.leg_contact, want.leg_contact);
                read += 1;
            }
            // A touch-down may end the trial in the same tick (its parts are gone by the tick's
            // end), so the observations count them.
            for o in w.query::<&crate::state::Observation>().iter(w) {
                legs_down += usize::from(o.contacts.leg);
            }
        }
        assert!(read > 1_500, "{read} readings");
        assert!(legs_down > 0, "the landers' legs touch down");
    }
}
