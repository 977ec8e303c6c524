//! Rapier in the tick: gravity, solver iterations and exactly one step of `physics.dt` per tick.

use crate::config::{LegModel, SceneConfig};
use bevy::ecs::schedule::ScheduleConfigs;
use bevy::ecs::system::ScheduleSystem;
use bevy::prelude::*;
use bevy_rapier2d::plugin::{RapierBevyComponentApply, RapierTransformPropagateSet};
use bevy_rapier2d::prelude::*;
use bevy_rapier2d::rapier::dynamics::IntegrationParameters;

/// Adds Rapier to `FixedUpdate` (where the tick runs) configured from the scene.
pub struct RapierSetupPlugin {
    pub gravity: f32,
    pub dt: f32,
    pub solver_iterations: usize,
    pub pgs_iterations: usize,
    /// The legs on joints (`physics.legs: Jointed`): the joint systems run only then.
    pub joints: bool,
}

impl RapierSetupPlugin {
    pub fn from_scene(scene: &SceneConfig) -> Self {
        Self {
            gravity: scene.world.gravity as f32,
            dt: scene.physics.dt as f32,
            solver_iterations: scene.physics.solver_iterations,
            pgs_iterations: scene.physics.pgs_iterations,
            joints: scene.physics.legs == LegModel::Jointed,
        }
    }
}

impl Plugin for RapierSetupPlugin {
    fn build(&self, app: &mut App) {
        let integration_parameters = IntegrationParameters {
            dt: self.dt,
            num_solver_iterations: self.solver_iterations,
            num_internal_pgs_iterations: self.pgs_iterations,
            ..IntegrationParameters::default()
        };
        let mut rapier_configuration = RapierConfiguration::new(1.0);
        rapier_configuration.gravity = Vec2::new(0.0, self.gravity);
        app.add_plugins(
            RapierPhysicsPlugin::<NoUserData>::default()
                .with_custom_initialization(
                    RapierContextInitialization::InitializeDefaultRapierContext {
                        integration_parameters,
                        rapier_configuration,
                    },
                )
                .with_default_system_setup(false)
                .in_fixed_schedule(),
        );
        app.add_systems(FixedUpdate, rapier_systems());
        if self.joints {
            use bevy_rapier2d::plugin::systems;
            app.add_systems(
                FixedUpdate,
                (
                    systems::init_joints
                        .after(systems::init_colliders)
                        .before(RapierBevyComponentApply),
                    systems::apply_joint_user_changes
                        .after(systems::apply_collider_user_changes)
                        .before(systems::apply_initial_rigid_body_impulses),
                    refresh_multibody_root_velocities
                        .after(PhysicsSet::StepSimulation)
                        .before(PhysicsSet::Writeback),
                ),
            );
        }
        // One step of dt per run of the physics sets, whatever the wall clock does.
        app.insert_resource(TimestepMode::Fixed {
            dt: self.dt,
            substeps: 1,
        });
    }
}

/// bevy_rapier's systems in the order its default setup gives them, without the ones for what
/// mbsc never uses: character controllers, several Rapier contexts, scaled colliders and
/// `CollidingEntities` (each a system run per tick), and without the joint systems, which the
/// plugin adds for jointed legs only. The context's configuration is made once, at startup, by
/// the plugin itself.
fn rapier_systems() -> ScheduleConfigs<ScheduleSystem> {
    use bevy_rapier2d::plugin::systems;
    type Plugin = RapierPhysicsPlugin<NoUserData>;
    (
        (
            (
                bevy::transform::systems::sync_simple_transforms,
                bevy::transform::systems::propagate_parent_transforms,
            )
                .chain()
                .in_set(RapierTransformPropagateSet),
            (
                systems::sync_removals,
                systems::init_rigid_bodies,
                systems::init_colliders,
            )
                .chain(),
            (
                systems::apply_collider_user_changes,
                systems::apply_initial_rigid_body_impulses,
                systems::apply_rigid_body_user_changes,
            )
                .chain()
                .in_set(RapierBevyComponentApply),
        )
            .chain()
            .in_set(PhysicsSet::SyncBackend),
        Plugin::get_systems(PhysicsSet::StepSimulation),
        (
            systems::writeback_rigid_bodies,
            systems::writeback_mass_properties,
        )
            .chain()
            .in_set(PhysicsSet::Writeback),
    )
        .into_configs()
}

/// Rapier 0.35 skips the last substep's velocity write-back for reduced-coordinate
/// (multibody) bodies, so a multibody root reports the velocity of one solver substep earlier
/// (1/8 of a tick: an engine impulse would show only 7/8 of its effect in the tick it fires).
/// The lander's hull is such a root; copy its true velocity (the free root joint's three
/// generalized velocities: vx, vy, angular) onto the body before the write-back to Bevy.
fn refresh_multibody_root_velocities(
    mut sets: Query<(&mut RapierRigidBodySet, &RapierContextJoints)>,
) {
    for (mut set, joints) in &mut sets {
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
}
