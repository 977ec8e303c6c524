//! Engines: the applied control becomes one impulse on the hull per physics step (SPEC 1).

use super::lander_body::{self, Dispersion, EngineImpulse};
use super::world::{Hull, HullFrame, HullPose, TrialRng};
use crate::lander::{Lander, OfLander};
use crate::schedule::TickSet;
use crate::state::AppliedCommand;
use crate::state::Scene;
use crate::state::{TrialPhase, TrialState};
use bevy::prelude::*;
use bevy_rapier2d::prelude::*;

/// What the engines did this tick (for flames, the HUD and tests).
#[derive(Component, Debug, Clone, Copy, PartialEq, Default)]
pub struct EngineFiring {
    /// Main engine power in [0.5, 1], or 0 when off.
    pub main_power: f64,
    /// Side engine: -1 left, +1 right, 0 off; and its power in [0.5, 1].
    pub side_dir: f64,
    pub side_power: f64,
    pub main: Option<EngineImpulse>,
    pub side: Option<EngineImpulse>,
}

impl EngineFiring {
    /// The sum of this tick's engine impulses, N s.
    pub fn total_impulse(&self) -> [f64; 2] {
        let mut j = [0.0, 0.0];
        for e in [self.main, self.side].into_iter().flatten() {
            j[0] += e.impulse[0];
            j[1] += e.impulse[1];
        }
        j
    }
}

/// Applies the engines in the tick's `Engines` set.
pub struct EnginesPlugin;

impl Plugin for EnginesPlugin {
    fn build(&self, app: &mut App) {
        // What a lander needs from the engines: what they fired this tick.
        app.register_required_components::<Lander, EngineFiring>()
            .add_systems(FixedUpdate, fire.in_set(TickSet::Engines));
    }
}

fn fire(
    scene: Res<Scene>,
    mut landers: Query<(
        &TrialState,
        &AppliedCommand,
        Option<&mut TrialRng>,
        &mut EngineFiring,
    )>,
    mut hulls: Query<HullToFire, With<Hull>>,
    mut worlds: Query<&mut RapierRigidBodySet>,
) {
    for (_, _, _, mut firing) in &mut landers {
        *firing = EngineFiring::default();
    }
    for (of, hull, frame, link, body, mut ext) in &mut hulls {
        let Ok((trial, applied, Some(mut rng), mut firing)) = landers.get_mut(of.0) else {
            continue;
        };
        // Drawn every tick, as the gym code does, so the stream does not depend on the input.
        let d = Dispersion::draw(&scene, &mut rng.0);
        // The first tick of a trial is the start push alone (the gym's reset steps with no
        // action): the hull was spawned with the start force, which stays for that one step.
        if trial.phase != TrialPhase::Flying {
            continue;
        }
        let (pos, angle) = (hull.position, hull.angle);
        let u = applied.u;
        let main = lander_body::main_engine(&scene, pos, angle, u[0], d);
        let side = lander_body::side_engine(&scene, pos, angle, u[1], d);
        let side_power = lander_body::side_power(u[1], scene.engines.side_threshold);
        *firing = EngineFiring {
            main_power: lander_body::main_power(u[0]).unwrap_or(0.0),
            side_dir: side_power.map_or(0.0, |p| p.0),
            side_power: side_power.map_or(0.0, |p| p.1),
            main,
            side,
        };
        // Rapier's reduced-coordinate (multibody) lander ignores direct velocity changes, so
        // the impulse J enters as the constant force J / dt over the one step of this tick,
        // which changes the momentum by exactly J. Written every tick: zero when no engine
        // fires.
        let c = lander_body::rotate(frame.0.center_of_mass, angle);
        let com = Vec2::new((pos[0] + c[0]) as f32, (pos[1] + c[1]) as f32);
        let per_step = 1.0 / scene.physics.dt;
        let mut total = ExternalForce::default();
        for e in [main, side].into_iter().flatten() {
            let f = Vec2::new(
                (e.impulse[0] * per_step) as f32,
                (e.impulse[1] * per_step) as f32,
            );
            let p = Vec2::new(e.point[0] as f32, e.point[1] as f32);
            total += ExternalForce::at_point(f, p, com);
        }
        // Straight into the hull's body, with the calls bevy_rapier makes for a changed
        // `ExternalForce` (`apply_rigid_body_user_changes`), in their order: so that system
        // only runs when parts are handed over (`physics::rapier`), not over every body each
        // tick. A hull not yet in its world (never, when flying) gets the component, which
        // bevy_rapier applies when it hands the hull over.
        if let Some(h) = body
            && let Ok(mut set) = worlds.get_mut(link.0)
            && let Some(rb) = set.bodies.get_mut(h.0)
        {
            rb.reset_forces(true);
            rb.reset_torques(true);
            rb.add_force(total.force, true);
            rb.add_torque(total.torque, true);
        } else {
            *ext = total;
        }
    }
}

/// A hull the engines fire: its lander, pose and frame, its world, its body once handed over,
/// and its force before then.
type HullToFire<'a> = (
    &'a OfLander,
    &'a HullPose,
    &'a HullFrame,
    &'a RapierContextEntityLink,
    Option<&'a RapierRigidBodyHandle>,
    &'a mut ExternalForce,
);
