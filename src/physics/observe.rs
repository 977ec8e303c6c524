//! Observation: the goal-relative state (SPEC 2) and the terrain contacts after each step.

use super::rapier::{LanderPhysics, body_motion};
use super::world::{Hull, HullFrame, HullPose, Leg};
use crate::lander::OfLander;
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
        app.add_systems(FixedUpdate, observe.in_set(TickSet::Observe));
    }
}

/// What the observer reads of a hull: its lander, spawned pose and velocity, frame, body and
/// collider; and the pose it leaves for the engines.
type HullState<'a> = (
    &'a OfLander,
    &'a Transform,
    &'a Velocity,
    &'a HullFrame,
    &'a mut HullPose,
    Option<&'a RapierRigidBodyHandle>,
    Option<&'a RapierColliderHandle>,
);

/// Wrap an angle difference into (-pi, pi].
pub(crate) fn wrap_pi(a: f64) -> f64 {
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r == -PI { PI } else { r }
}

fn observe(
    scene: Res<Scene>,
    mut hulls: Query<HullState, With<Hull>>,
    legs: Query<(&OfLander, Option<&RapierColliderHandle>), With<Leg>>,
    worlds: Query<&RapierContextSimulation>,
    bodies: Query<&RapierRigidBodySet>,
    mut landers: Query<(&mut Observation, &LanderPhysics)>,
) {
    for (of, spawned, spawned_vel, frame, mut pose, hull_body, hull_collider) in &mut hulls {
        let Ok((mut obs, physics)) = landers.get_mut(of.0) else {
            continue;
        };
        let moved = body_motion(&bodies, physics, hull_body);
        let (t, vel) = moved
            .as_ref()
            .map_or((spawned, spawned_vel), |(t, v)| (t, v));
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
        // The contacts in the lander's own Rapier world; its legs' below.
        if let Ok(world) = worlds.get(physics.0) {
            obs.contacts = Contacts {
                hull: touching(world, hull_collider),
                leg: false,
            };
        }
    }
    for (of, leg_collider) in &legs {
        let Ok((mut obs, physics)) = landers.get_mut(of.0) else {
            continue;
        };
        if let Ok(world) = worlds.get(physics.0)
            && touching(world, leg_collider)
        {
            obs.contacts.leg = true;
        }
    }
}

/// Whether `collider` touches anything in `world`: its contact pairs in Rapier's narrow phase,
/// looked up by the handle bevy_rapier gave the part (not yet handed over: no contact).
fn touching(world: &RapierContextSimulation, collider: Option<&RapierColliderHandle>) -> bool {
    collider.is_some_and(|h| {
        world
            .narrow_phase
            .contact_pairs_with(h.0)
            .any(|p| p.has_any_active_contact())
    })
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
