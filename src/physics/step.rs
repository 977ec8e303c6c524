//! The physics step of every lander's world, and what the observer needs of each world read
//! right after its own step, while that world is still in the caches.
//!
//! bevy_rapier's step system steps the worlds one after another; [`step_worlds`] does the same
//! with the same calls, and after each world's step reads its hull's pose and velocity and its
//! parts' contacts into [`AfterStep`]. At 64 landers a batch's worlds do not fit in the caches
//! together, and the observer, which read them after the whole step, paid a trip to memory for
//! each. Nothing touches a world between its step and the observer, so the readings are the ones
//! the observer would make.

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

/// Which of a lander's parts the observer reads, given to the part when it is handed to Rapier
/// (by its hand-over rank: `rapier::hand_over`).
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ObservedPart {
    Hull,
    Leg,
}

/// Notes the handles of a trial's parts in their world's [`ObservedParts`] on the tick they are
/// handed over (a new hull replaces the last trial's parts, then its legs join it).
pub(crate) fn note_parts(
    parts: Query<HandedOver, Added<RapierColliderHandle>>,
    mut worlds: Query<&mut ObservedParts>,
) {
    for (part, link, body, collider) in &parts {
        if *part == ObservedPart::Hull
            && let Ok(mut noted) = worlds.get_mut(link.0)
        {
            *noted = ObservedParts {
                hull_body: body.map(|b| b.0),
                hull_collider: Some(collider.0),
                legs: Vec::new(),
            };
        }
    }
    for (part, link, _, collider) in &parts {
        if *part == ObservedPart::Leg
            && let Ok(mut noted) = worlds.get_mut(link.0)
        {
            noted.legs.push(collider.0);
        }
    }
}

/// A part just handed over: which it is, its world, its body if it has one, its collider.
type HandedOver<'a> = (
    &'a ObservedPart,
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
