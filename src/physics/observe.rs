//! Observation: the goal-relative state (SPEC 2) and the terrain contacts after each step.

use super::rapier::LanderPhysics;
use super::world::{Hull, HullFrame, Leg};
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

/// Wrap an angle difference into (-pi, pi].
pub(crate) fn wrap_pi(a: f64) -> f64 {
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r == -PI { PI } else { r }
}

fn observe(
    scene: Res<Scene>,
    hulls: Query<(Entity, &OfLander, &Transform, &Velocity, &HullFrame), With<Hull>>,
    legs: Query<(Entity, &OfLander), With<Leg>>,
    worlds: Query<RapierWorld>,
    mut landers: Query<(&mut Observation, &LanderPhysics)>,
) {
    for (hull_e, of, t, vel, frame) in &hulls {
        let Ok((mut obs, physics)) = landers.get_mut(of.0) else {
            continue;
        };
        let (ax, ay) = {
            let d = t.rotation * Vec3::X;
            (f64::from(d.x), f64::from(d.y))
        };
        let raw = ay.atan2(ax);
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
            f64::from(t.translation.x) - g.0,
            f64::from(t.translation.y) - g.1,
            angle,
            v[0],
            v[1],
            w,
        ];
        // The contacts in the lander's own Rapier world; its legs' below.
        if let Ok(world) = worlds.get(physics.0) {
            obs.contacts = Contacts {
                hull: touching(world, hull_e),
                leg: false,
            };
        }
    }
    for (leg_e, of) in &legs {
        let Ok((mut obs, physics)) = landers.get_mut(of.0) else {
            continue;
        };
        if let Ok(world) = worlds.get(physics.0)
            && touching(world, leg_e)
        {
            obs.contacts.leg = true;
        }
    }
}

/// A Rapier world's simulation, colliders and bodies.
type RapierWorld<'a> = (
    &'a RapierContextSimulation,
    &'a RapierContextColliders,
    &'a RapierRigidBodySet,
);

/// Whether collider `e` touches anything in `world`.
fn touching((simulation, colliders, bodies): RapierWorld<'_>, e: Entity) -> bool {
    simulation
        .contact_pairs_with(colliders, bodies, e)
        .any(|p| p.has_any_active_contact())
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
