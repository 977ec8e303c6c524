//! Rapier in the tick: gravity, solver iterations and exactly one step of `physics.dt` per tick.

use crate::config::SceneConfig;
use bevy::prelude::*;
use bevy_rapier2d::prelude::*;
use bevy_rapier2d::rapier::dynamics::IntegrationParameters;

/// Adds Rapier to `FixedUpdate` (where the tick runs) configured from the scene.
pub struct RapierSetupPlugin {
    pub gravity: f32,
    pub dt: f32,
    pub solver_iterations: usize,
    pub pgs_iterations: usize,
}

impl RapierSetupPlugin {
    pub fn from_scene(scene: &SceneConfig) -> Self {
        Self {
            gravity: scene.world.gravity as f32,
            dt: scene.physics.dt as f32,
            solver_iterations: scene.physics.solver_iterations,
            pgs_iterations: scene.physics.pgs_iterations,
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
                .in_fixed_schedule(),
        );
        // One step of dt per run of the physics sets, whatever the wall clock does.
        app.insert_resource(TimestepMode::Fixed {
            dt: self.dt,
            substeps: 1,
        });
        app.add_systems(
            FixedUpdate,
            refresh_multibody_root_velocities
                .after(PhysicsSet::StepSimulation)
                .before(PhysicsSet::Writeback),
        );
    }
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
