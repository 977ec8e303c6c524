//! The floor under `physics-tick`: Rapier's own step of the study's lander, outside Bevy. It is
//! the scene's hull and legs as one rigid body (`LegModel::Rigid`, the default), over the scene's
//! terrain and ground, with the scene's gravity, time step and solver iterations, and the tick's
//! broad phase (`physics::rapier::broad_phase`). Each step gets a pilot's bang-bang impulses:
//! the main engine 20 ticks in 50 at 2.5 g, the side engines alternating every 30. The lander
//! starts again from the trial's start when it leaves the world, comes below the helipad or has
//! flown 20 s. No Bevy, no bevy_rapier sync, no schedule: what is left of a tick's cost above
//! this is the ECS's.

use crate::config::SceneConfig;
use crate::physics::lander_body;
use bevy_rapier2d::rapier::prelude::*;

/// One lander in a Rapier world of its own.
pub struct RapierFloor {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad: DefaultBroadPhase,
    narrow: NarrowPhase,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    ccd: CCDSolver,
    params: IntegrationParameters,
    gravity: Vector,
    body: RigidBodyHandle,
    start: (Vector, f32),
    /// The world's width and the helipad's height, m.
    width: f32,
    floor_y: f32,
    /// The main engine's impulse per step (2.5 g of the lander's mass) and the side engines'.
    main: f32,
    side: f32,
    step: u64,
    since_start: u64,
}

/// Steps a lander flies before it starts again (20 s at 60 steps a second).
const RESTART_AFTER: u64 = 1_200;

impl RapierFloor {
    /// The lander of `scene` on the terrain and start that trial seed `seed` draws.
    pub fn new(scene: &SceneConfig, seed: u64) -> Self {
        let mut rng = crate::seed::stream(seed, crate::seed::WORLD_STREAM);
        let terrain = lander_body::terrain_points(scene, &mut rng);
        let draw = lander_body::draw_start(scene, &mut rng);
        let v = |p: [f64; 2]| Vector::new(p[0] as f32, p[1] as f32);
        let (mut bodies, mut colliders) = (RigidBodySet::new(), ColliderSet::new());
        let ground_friction = scene.world.terrain_friction as f32;
        colliders.insert(
            ColliderBuilder::polyline(terrain.iter().map(|&p| v(p)).collect(), None)
                .friction(ground_friction)
                .build(),
        );
        colliders.insert(
            ColliderBuilder::segment(Vector::ZERO, Vector::new(scene.world.width as f32, 0.0))
                .friction(ground_friction)
                .build(),
        );
        let l = &scene.lander;
        let start = (v(draw.position), draw.angle as f32);
        let body = bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(start.0)
                .rotation(start.1)
                .can_sleep(false)
                .build(),
        );
        // A part of the lander's body: its shape, density, friction and restitution.
        let mut part = |shape: ColliderBuilder, density: f64, friction: f64, restitution: f64| {
            let c = shape
                .density(density as f32)
                .friction(friction as f32)
                .restitution(restitution as f32)
                .build();
            colliders.insert_with_parent(c, body, &mut bodies);
        };
        let hull = lander_body::hull_vertices(scene)
            .into_iter()
            .map(v)
            .collect();
        let hull = ColliderBuilder::convex_polyline(hull).expect("the hull polygon is convex");
        part(hull, l.hull_density, l.hull_friction, l.hull_restitution);
        let (hx, hy) = l.leg_half_extents_px;
        for i in [-1.0, 1.0] {
            let (center, angle) = lander_body::leg_on_hull(scene, i);
            let leg = ColliderBuilder::cuboid(scene.px(hx) as f32, scene.px(hy) as f32)
                .translation(v(center))
                .rotation(angle as f32);
            part(leg, l.leg_density, l.leg_friction, l.leg_restitution);
        }
        let params = IntegrationParameters {
            dt: scene.physics.dt as f32,
            num_solver_iterations: scene.physics.solver_iterations,
            num_internal_pgs_iterations: scene.physics.pgs_iterations,
            ..IntegrationParameters::default()
        };
        let mass = lander_body::lander_mass(scene) as f32;
        let g = scene.world.gravity.abs() as f32;
        let helipad = scene.world.height * scene.world.helipad_fraction;
        Self {
            bodies,
            colliders,
            pipeline: PhysicsPipeline::new(),
            islands: IslandManager::new(),
            broad: crate::physics::rapier::broad_phase(),
            narrow: NarrowPhase::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            ccd: CCDSolver::new(),
            gravity: Vector::new(0.0, scene.world.gravity as f32),
            body,
            start,
            width: scene.world.width as f32,
            floor_y: helipad as f32,
            main: 2.5 * mass * g * params.dt,
            side: 0.2 * mass * g * params.dt,
            params,
            step: 0,
            since_start: 0,
        }
    }

    /// One step: the impulses, Rapier's step, and a fresh start when the flight is over.
    pub fn step(&mut self) {
        let k = self.step;
        let up = if k % 50 < 20 { self.main } else { 0.0 };
        let side = if (k / 30).is_multiple_of(2) {
            self.side
        } else {
            -self.side
        };
        self.bodies[self.body].apply_impulse(Vector::new(side, up), true);
        self.pipeline.step(
            self.gravity,
            &self.params,
            &mut self.islands,
            &mut self.broad,
            &mut self.narrow,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.ccd,
            &(),
            &(),
        );
        self.step += 1;
        self.since_start += 1;
        let p = self.bodies[self.body].translation();
        if p.y < self.floor_y || p.x < 0.0 || p.x > self.width || self.since_start >= RESTART_AFTER
        {
            let b = &mut self.bodies[self.body];
            b.set_translation(self.start.0, true);
            b.set_rotation(Rotation::from_angle(self.start.1), true);
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(0.0, true);
            self.since_start = 0;
        }
    }

    /// Where the lander is (for a test that it flies).
    pub fn position(&self) -> [f32; 2] {
        let p = self.bodies[self.body].translation();
        [p.x, p.y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_floor_lander_flies_and_starts_again() {
        let scene = SceneConfig::default();
        let mut f = RapierFloor::new(&scene, 1);
        let start = f.position();
        let mut moved = 0.0f32;
        let mut restarts = 0;
        for _ in 0..5_000 {
            f.step();
            let p = f.position();
            moved = moved.max((p[0] - start[0]).hypot(p[1] - start[1]));
            if f.since_start == 0 {
                restarts += 1;
            }
        }
        assert!(moved > 1.0, "the impulses move the lander ({moved} m)");
        assert!(restarts >= 1, "a flight ends and starts again");
        let p = f.position();
        assert!(p[0] >= 0.0 && p[0] <= scene.world.width as f32);
    }
}
