//! Rapier in the tick: gravity, solver iterations and exactly one step of `physics.dt` per tick.

use super::step;
use crate::config::{LegModel, SceneConfig};
use crate::lander::OfLander;
use bevy::ecs::schedule::ScheduleConfigs;
use bevy::ecs::system::ScheduleSystem;
use bevy::prelude::*;
use bevy_rapier2d::plugin::{RapierBevyComponentApply, RapierTransformPropagateSet};
use bevy_rapier2d::prelude::*;
use bevy_rapier2d::rapier::dynamics::IntegrationParameters;
use bevy_rapier2d::rapier::geometry::{BvhOptimizationStrategy, DefaultBroadPhase};

/// A part of a trial's world waiting to be handed to Rapier, and the rank it is handed at.
///
/// Rapier numbers bodies and colliders in the order it receives them, and that numbering
/// orders its sums (a body's centre of mass over its colliders) and its contact solver. bevy_rapier's
/// init systems hand over new parts in the order their query meets them: by archetype, and the
/// archetypes' order depends on what else the App holds (the game build's plugins change it).
/// So a part is spawned without its body and collider, and [`rapier_systems`] hands them over one
/// rank at a time (terrain, floor, hull, legs): the same numbering in every build and App.
#[derive(Component, Debug, Clone)]
pub(crate) struct Staged {
    /// The hand-over rank, one of [`rank`]; parts of one rank share an archetype, so they go
    /// in their spawn order.
    pub(crate) rank: u8,
    /// The part's body, or none for a collider fixed in the world (the terrain, the floor) or
    /// one that rides its parent's body (a rigid leg on the hull).
    pub(crate) body: Option<RigidBody>,
    pub(crate) collider: Collider,
}

/// The hand-over ranks of [`Staged`] parts, in order.
pub(crate) mod rank {
    pub(crate) const TERRAIN: u8 = 0;
    pub(crate) const FLOOR: u8 = 1;
    pub(crate) const HULL: u8 = 2;
    pub(crate) const LEGS: u8 = 3;
}

/// The hand-over passes of [`Staged`] parts, inside `PhysicsSet::SyncBackend`; they run only on
/// the ticks that have a staged part (a trial's first), so the other ticks pay one check.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct StagedInit;

/// Every pass of bevy_rapier's init systems: the staged ones, then one for anything not staged.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct PartsInit;

/// Gives the parts of one rank their body and collider, for the init systems that follow.
fn hand_over(rank: u8) -> impl FnMut(Commands, Query<(Entity, &Staged)>) {
    move |mut commands, staged| {
        for (e, part) in &staged {
            if part.rank != rank {
                continue;
            }
            let mut entity = commands.entity(e);
            entity.insert(part.collider.clone()).remove::<Staged>();
            // The parts the observer reads after each step (`step::note_parts`).
            let observed = match rank {
                rank::HULL => Some(step::ObservedPart::Hull),
                rank::LEGS => Some(step::ObservedPart::Leg),
                _ => None,
            };
            if let Some(observed) = observed {
                entity.insert(observed);
            }
            if let Some(body) = part.body {
                entity.insert(body);
            }
        }
    }
}

/// Adds Rapier to `FixedUpdate` (where the tick runs) configured from the scene.
pub(crate) struct RapierSetupPlugin {
    pub(crate) gravity: f32,
    pub(crate) dt: f32,
    pub(crate) solver_iterations: usize,
    pub(crate) pgs_iterations: usize,
    /// The legs on joints (`physics.legs: Jointed`): the joint systems run only then.
    pub(crate) joints: bool,
}

impl RapierSetupPlugin {
    pub(crate) fn from_scene(scene: &SceneConfig) -> Self {
        Self {
            gravity: scene.world.gravity as f32,
            dt: scene.physics.dt as f32,
            solver_iterations: scene.physics.solver_iterations,
            pgs_iterations: scene.physics.pgs_iterations,
            joints: scene.physics.legs == LegModel::Jointed,
        }
    }

    /// A Rapier world as the scene configures it: one step of `physics.dt` with the scene's
    /// solver iterations, under the scene's gravity.
    fn context(&self) -> (RapierContextSimulation, RapierConfiguration) {
        let integration_parameters = IntegrationParameters {
            dt: self.dt,
            num_solver_iterations: self.solver_iterations,
            num_internal_pgs_iterations: self.pgs_iterations,
            ..IntegrationParameters::default()
        };
        let mut rapier_configuration = RapierConfiguration::new(1.0);
        rapier_configuration.gravity = Vec2::new(0.0, self.gravity);
        let mut simulation = RapierContextSimulation::default();
        simulation.integration_parameters = integration_parameters;
        simulation.broad_phase = broad_phase();
        (simulation, rapier_configuration)
    }
}

/// A lander's world's broad phase: Rapier's tree of bounding boxes, without its incremental
/// optimizer. The optimizer runs whenever a sixteenth of the tree's leaves moved; a lander's
/// world has five colliders (the terrain, the floor, the hull and two legs), three of which move
/// every step, so it rebuilt the tree on every step: 2,700 of a batched tick's 35,000
/// instructions, and more of its time, as the tree and its workspace are cold by the next step.
/// A tree of five leaves needs no balancing. The tree only guides the search for overlapping
/// boxes; the flights, and every file of the checks in docs/reproducibility.md, are the same
/// bit for bit with and without it. `bench::floor` steps its world with the same broad phase.
pub(crate) fn broad_phase() -> DefaultBroadPhase {
    DefaultBroadPhase::with_optimization_strategy(BvhOptimizationStrategy::None)
}

/// A lander's own Rapier world (the entity that holds its Rapier context): its trial's parts
/// are bodies of that world only, so their numbering, solver order and contacts are the
/// lander's alone, whatever else the App flies.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct LanderPhysics(pub Entity);

/// Spawns lander `lander`'s Rapier world, configured from the scene, and ties it to the lander.
pub(crate) fn spawn_lander_physics(world: &mut World, scene: &SceneConfig, lander: Entity) {
    let context = world
        .spawn((
            Name::new("Rapier context"),
            RapierSetupPlugin::from_scene(scene).context(),
            step::ObservedParts::default(),
            step::AfterStep::default(),
            OfLander(lander),
        ))
        .id();
    world.entity_mut(lander).insert(LanderPhysics(context));
}

impl Plugin for RapierSetupPlugin {
    fn build(&self, app: &mut App) {
        // No context of the App's own: each lander has its world ([`spawn_lander_physics`]).
        app.add_plugins(
            RapierPhysicsPlugin::<NoUserData>::default()
                .with_custom_initialization(RapierContextInitialization::NoAutomaticRapierContext)
                .with_default_system_setup(false)
                .in_fixed_schedule(),
        );
        app.add_systems(FixedUpdate, rapier_systems())
            .configure_sets(FixedUpdate, StagedInit.run_if(any_with_component::<Staged>));
        if self.joints {
            use bevy_rapier2d::plugin::systems;
            app.add_systems(
                FixedUpdate,
                (
                    systems::init_joints
                        .after(PartsInit)
                        .before(RapierBevyComponentApply),
                    systems::apply_joint_user_changes
                        .after(systems::apply_collider_user_changes)
                        .before(systems::apply_initial_rigid_body_impulses),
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

/// bevy_rapier's systems in the order its default setup gives them (the init systems once per
/// [`Staged`] rank, then once more for anything not staged; in its transform set, mbsc's
/// [`place_staged_parts`] instead of Bevy's propagation), without the ones for what
/// mbsc never uses: character controllers, moving parts between Rapier contexts (a part is
/// spawned linked to its lander's world and stays there), scaled colliders and
/// `CollidingEntities` (each a system run per tick), and without the joint systems, which the
/// plugin adds for jointed legs only, and the bodies' write-back, which only the window adds
/// ([`BodyWritebackPlugin`]). Its step system is [`step::step_worlds`], the same steps, which
/// also reads each world for the observer right after the world's step; [`step::note_parts`]
/// notes which handles to read when a trial's parts are handed over.
fn rapier_systems() -> ScheduleConfigs<ScheduleSystem> {
    use bevy_rapier2d::plugin::systems;
    (
        (
            place_staged_parts
                .in_set(RapierTransformPropagateSet)
                .run_if(any_with_component::<Staged>),
            (
                systems::sync_removals,
                (
                    (
                        staged_pass(rank::TERRAIN),
                        staged_pass(rank::FLOOR),
                        staged_pass(rank::HULL),
                        staged_pass(rank::LEGS),
                    )
                        .chain()
                        .in_set(StagedInit),
                    (systems::init_rigid_bodies, systems::init_colliders).chain(),
                )
                    .chain()
                    .in_set(PartsInit),
                step::note_parts.run_if(parts_handed_over),
            )
                .chain(),
            (
                // mbsc changes no collider after its part is handed over, but a rigid leg's
                // moving transform makes this system take the leg's collider mutably every
                // tick, which marks it modified in Rapier. So it runs on a hand-over's tick
                // only, when it applies the new parts' components as before.
                systems::apply_collider_user_changes.run_if(parts_handed_over),
                systems::apply_initial_rigid_body_impulses,
                // Likewise for the bodies: the engines set the hull's force in Rapier
                // themselves (`physics::engines`), and nothing else changes a body's
                // components after its hand-over.
                systems::apply_rigid_body_user_changes.run_if(parts_handed_over),
            )
                .chain()
                .in_set(RapierBevyComponentApply),
        )
            .chain()
            .in_set(PhysicsSet::SyncBackend),
        step::step_worlds.in_set(PhysicsSet::StepSimulation),
        systems::writeback_mass_properties.in_set(PhysicsSet::Writeback),
    )
        .into_configs()
}

/// Whether this tick handed a trial's parts to Rapier (each part gets its collider handle
/// then): the only ticks on which the systems that note the parts or apply their components'
/// changes have anything to do.
fn parts_handed_over(parts: Query<(), Added<RapierColliderHandle>>) -> bool {
    !parts.is_empty()
}

/// bevy_rapier's write-back of the bodies' poses and velocities to their `Transform` and
/// `Velocity`, after each step: for the window and the page, which draw the bodies from their
/// transforms. The headless tick has no use for it (the observer reads the hull right after the
/// step: [`step::AfterStep`]),
/// and it cost a hash-map insert and two change checks per body per tick.
#[cfg(any(feature = "window", test))]
pub struct BodyWritebackPlugin;

#[cfg(any(feature = "window", test))]
impl Plugin for BodyWritebackPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            FixedUpdate,
            bevy_rapier2d::plugin::systems::writeback_rigid_bodies
                .before(bevy_rapier2d::plugin::systems::writeback_mass_properties)
                .in_set(PhysicsSet::Writeback),
        );
    }
}

/// The global transforms of a trial's new parts, computed as Bevy's transform propagation
/// computes them (a root's from its transform, a child's from its parent's global transform
/// and its own), for the init systems that hand the parts to Rapier: a rigid leg's pose on its
/// hull comes from them.
///
/// Only the new parts: the only transforms that move between hand-overs are the bodies' own,
/// which bevy_rapier writes back where the bodies are drawn ([`BodyWritebackPlugin`]), and
/// nothing in the tick reads a propagated one. Bevy's
/// propagation ran over every lander of a batch on each tick one of them started a trial, and
/// that marked every leg's collider changed for bevy_rapier. The window's `TransformPlugin`
/// still propagates every frame, to draw.
fn place_staged_parts(
    mut roots: Query<StagedRoot, (With<Staged>, Without<ChildOf>)>,
    mut children: Query<(&Transform, &mut GlobalTransform), With<ChildOf>>,
) {
    for (transform, mut global, kids) in &mut roots {
        *global = GlobalTransform::from(*transform);
        for &kid in kids.into_iter().flatten() {
            if let Ok((t, mut g)) = children.get_mut(kid) {
                *g = global.mul_transform(*t);
            }
        }
    }
}

/// A new part at the root of its hierarchy: its transforms and its children (a hull's legs).
type StagedRoot<'a> = (&'a Transform, &'a mut GlobalTransform, Option<&'a Children>);

/// One rank's hand-over: its parts get their body and collider, then bevy_rapier's init
/// systems give them to Rapier (commands applied between, by the chain).
fn staged_pass(rank: u8) -> ScheduleConfigs<ScheduleSystem> {
    (
        hand_over(rank),
        systems::init_rigid_bodies,
        systems::init_colliders,
    )
        .chain()
        .into_configs()
}

#[cfg(test)]
mod tests {
    use super::BodyWritebackPlugin;
    use crate::app::{self, RunSpec};
    use crate::config::SceneConfig;
    use crate::input::roster::ScriptedPilot;
    use crate::physics::world::{Hull, HullPose};
    use crate::state::Observation;
    use bevy::prelude::*;
    use bevy_rapier2d::prelude::RapierRigidBodyHandle;

    /// The headless tick reads the hull from Rapier and writes no transform back; the window
    /// adds the write-back, to draw. A lander flown both ways, over a trial's end and the next
    /// one's start, flies the same, and the transform written back is the pose the tick read.
    #[test]
    fn the_write_back_changes_no_flight_and_draws_the_pose_the_tick_read() {
        let scene = SceneConfig::default();
        let fly = |writeback: bool| {
            let mut a = app::headless_batch_app(&scene, |a| {
                if writeback {
                    a.add_plugins(BodyWritebackPlugin);
                }
            });
            let spec = RunSpec::new(scene.clone(), 3, None);
            let e = app::spawn_scripted_lander(a.world_mut(), &spec, ScriptedPilot::Expert);
            let (mut states, mut drawn, mut still) = (vec![], 0, 0);
            for _ in 0..400 {
                app::tick_batch(&mut a);
                states.push(a.world().get::<Observation>(e).unwrap().x);
                let mut hulls = a
                    .world_mut()
                    .query_filtered::<(&Transform, &HullPose, &RapierRigidBodyHandle), With<Hull>>(
                    );
                for (t, pose, _) in hulls.iter(a.world()) {
                    if HullPose::of(t) == *pose {
                        drawn += 1;
                    } else {
                        still += 1;
                    }
                }
            }
            (states, drawn, still)
        };
        let (written, drawn, still) = fly(true);
        assert!(
            drawn > 300 && still == 0,
            "{drawn} ticks drawn as read, {still} not"
        );
        let (read, _, still) = fly(false);
        assert!(
            still > 300,
            "headless, the hull's transform stays where it spawned"
        );
        assert_eq!(written, read);
        let trials = written
            .windows(2)
            .filter(|w| w[1][1] > w[0][1] + 1.0)
            .count();
        assert!(
            trials >= 1,
            "the flight spans a trial's end and the next start"
        );
    }
}
