//! The physics step of every lander's world, and what the observer needs of each world read
//! right after its own step, while that world is still in the caches.
//!
//! bevy_rapier's step system steps the worlds one after another; [`step_worlds`] does the same
//! with the same calls, and after each world's step reads its hull's pose and velocity and its
//! parts' contacts into [`AfterStep`]. At 64 landers a batch's worlds do not fit in the caches
//! together, and the observer, which read them after the whole step, paid a trip to memory for
//! each. Nothing touches a world between its step and the observer, so the readings are the ones
//! the observer would make.

use super::world::{Hull, Leg};
use bevy::prelude::*;
use bevy_rapier2d::plugin::TimestepMode;
use bevy_rapier2d::prelude::*;
use bevy_rapier2d::rapier::prelude::{ColliderHandle, RigidBodyHandle};

/// The handles, in its lander's world, of the parts the observer reads: noted by
/// [`note_parts`] when a trial's parts are handed to Rapier.
#[derive(Component, Debug, Clone, Default)]
pub(crate) struct ObservedParts {
    hull_body: Option<RigidBodyHandle>,
    hull_collider: Option<ColliderHandle>,
    legs: Vec<ColliderHandle>,
}

/// A lander's world right after its step: the hull body's pose and velocity (none before its
/// parts are handed over), and whether the hull and any leg touch anything.
#[derive(Component, Debug, Clone, Default)]
pub(crate) struct AfterStep {
    pub(crate) hull: Option<(Transform, Velocity)>,
    pub(crate) hull_contact: bool,
    pub(crate) leg_contact: bool,
}

/// Notes the handles of a trial's parts in their world's [`ObservedParts`] on the tick they are
/// handed over (a new hull replaces the last trial's parts).
pub(crate) fn note_parts(
    hulls: Query<HandedOver, (With<Hull>, Added<RapierColliderHandle>)>,
    legs: Query<HandedOver, (With<Leg>, Added<RapierColliderHandle>)>,
    mut worlds: Query<&mut ObservedParts>,
) {
    for (link, body, collider) in &hulls {
        if let Ok(mut parts) = worlds.get_mut(link.0) {
            *parts = ObservedParts {
                hull_body: body.map(|b| b.0),
                hull_collider: Some(collider.0),
                legs: Vec::new(),
            };
        }
    }
    for (link, _, collider) in &legs {
        if let Ok(mut parts) = worlds.get_mut(link.0) {
            parts.legs.push(collider.0);
        }
    }
}

/// A part just handed over: its world, its body if it has one, its collider.
type HandedOver<'a> = (
    &'a RapierContextEntityLink,
    Option<&'a RapierRigidBodyHandle>,
    &'a RapierColliderHandle,
);

/// One world's parts as the step system takes them.
type World<'a> = (
    &'a mut RapierContextSimulation,
    &'a mut RapierContextColliders,
    &'a mut RapierContextJoints,
    &'a mut RapierRigidBodySet,
    &'a RapierConfiguration,
    &'a mut SimulationToRenderTime,
    &'a ObservedParts,
    &'a mut AfterStep,
);

/// bevy_rapier's step system (`step_simulation` with no user hooks: the same calls, in the same
/// order), and after each world's step: the multibody root's true velocity
/// ([`refresh_multibody_root_velocities`]) and the observer's [`AfterStep`].
pub(crate) fn step_worlds(
    mut worlds: Query<World>,
    timestep_mode: Res<TimestepMode>,
    time: Res<Time>,
    mut collision_events: MessageWriter<CollisionEvent>,
    mut contact_force_events: MessageWriter<ContactForceEvent>,
    mut interpolation: Query<(&RapierRigidBodyHandle, &mut TransformInterpolation)>,
) {
    for (mut sim, mut colliders, mut joints, mut bodies, config, mut to_render, parts, mut after) in
        &mut worlds
    {
        let sim = &mut *sim;
        if config.physics_pipeline_active {
            sim.step_simulation(
                &mut colliders,
                &mut joints,
                &mut bodies,
                config.gravity,
                *timestep_mode,
                Some((&collision_events, &contact_force_events)),
                &(),
                &time,
                &mut to_render,
                Some(&mut interpolation),
            );
        } else {
            bodies.propagate_modified_body_positions_to_colliders(&mut colliders);
        }
        sim.send_bevy_events(&mut collision_events, &mut contact_force_events);
        refresh_multibody_root_velocities(&mut bodies, &joints);
        let touching = |c: ColliderHandle| {
            sim.narrow_phase
                .contact_pairs_with(c)
                .any(|p| p.has_any_active_contact())
        };
        *after = AfterStep {
            hull: parts
                .hull_body
                .and_then(|h| bodies.bodies.get(h))
                .map(|rb| {
                    let velocity = Velocity {
                        linear: rb.linvel(),
                        angular: rb.angvel(),
                    };
                    (
                        bevy_rapier2d::utils::iso_to_transform(rb.position()),
                        velocity,
                    )
                }),
            hull_contact: parts.hull_collider.is_some_and(touching),
            leg_contact: parts.legs.iter().any(|&c| touching(c)),
        };
    }
}

/// Rapier 0.35 skips the last substep's velocity write-back for reduced-coordinate
/// (multibody) bodies, so a multibody root reports the velocity of one solver substep earlier
/// (1/8 of a tick: an engine impulse would show only 7/8 of its effect in the tick it fires).
/// The jointed lander's hull is such a root; copy its true velocity (the free root joint's
/// three generalized velocities: vx, vy, angular) onto the body, before anything reads it.
/// (The rigid lander has no multibody.)
fn refresh_multibody_root_velocities(set: &mut RapierRigidBodySet, joints: &RapierContextJoints) {
    for multibody in joints.multibody_joints.multibodies() {
        let v = multibody.generalized_velocity();
        if v.len() < 3 {
            continue;
        }
        let root = multibody.root().rigid_body_handle();
        if let Some(body) = set.bodies.get_mut(root) {
            body.set_linvel(Vec2::new(v[0], v[1]), false);
            body.set_angvel(v[2], false);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::AfterStep;
    use crate::app::{self, RunSpec};
    use crate::config::SceneConfig;
    use crate::input::roster::{ScriptedPilot, scripted_pilot};
    use crate::lander::OfLander;
    use crate::physics::rapier::LanderPhysics;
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
            let e = app::spawn_lander(a.world_mut(), &RunSpec::new(scene.clone(), seed, None));
            let pilot = scripted_pilot(pilot, &scene);
            app::set_pilot_of(a.world_mut(), e, pilot);
        }
        let (mut read, mut legs_down) = (0, 0);
        for _ in 0..700 {
            a.update();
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
