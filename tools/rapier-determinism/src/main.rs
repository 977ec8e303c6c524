//! The lander's physics in plain Rapier: a 7-vertex hull with two leg boxes on one body, falling
//! under thrust impulses onto a polyline terrain, reset on contact; steps per second.
use rapier2d::prelude::*;
use std::time::Instant;

fn main() {
    let steps: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(200_000);
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let terrain: Vec<Vector> = (0..12).map(|i| Vector::new(i as f32 * 20.0 / 11.0, if (4..7).contains(&i) { 6.0 } else { 3.0 + (i as f32 * 1.7).sin() })).collect();
    colliders.insert(ColliderBuilder::polyline(terrain, None).build());
    let hull = [(-14.0f32, 17.0f32), (-17.0, 0.0), (-17.0, -10.0), (17.0, -10.0), (17.0, 0.0), (14.0, 17.0)]
        .map(|(x, y)| Vector::new(x / 30.0, y / 30.0));
    let body = bodies.insert(RigidBodyBuilder::dynamic().translation(Vector::new(10.0, 13.0)).build());
    colliders.insert_with_parent(ColliderBuilder::convex_polyline(hull.to_vec()).unwrap().density(5.0).build(), body, &mut bodies);
    for s in [-1.0f32, 1.0] {
        colliders.insert_with_parent(ColliderBuilder::cuboid(2.0 / 30.0, 8.0 / 30.0).translation(Vector::new(s * 0.6, -0.5)).density(1.0).build(), body, &mut bodies);
    }
    let mut params = IntegrationParameters::default();
    params.dt = 1.0 / 50.0;
    let mut pipeline = PhysicsPipeline::new();
    let mut islands = IslandManager::new();
    let mut broad = DefaultBroadPhase::new();
    let mut narrow = NarrowPhase::new();
    let mut impulse_joints = ImpulseJointSet::new();
    let mut multibody_joints = MultibodyJointSet::new();
    let mut ccd = CCDSolver::new();
    let gravity = Vector::new(0.0, -10.0);
    let t0 = Instant::now();
    let mut checksum = 0.0f64;
    for k in 0..steps {
        let b = &mut bodies[body];
        // A pilot's bang-bang thrust: up for 20 ticks in 50, side every other 30.
        let up = if k % 50 < 20 { 60.0 } else { 0.0 };
        let side = if (k / 30) % 2 == 0 { 4.0 } else { -4.0 };
        b.apply_impulse(Vector::new(side, up), true);
        pipeline.step(gravity, &params, &mut islands, &mut broad, &mut narrow, &mut bodies, &mut colliders, &mut impulse_joints, &mut multibody_joints, &mut ccd, &(), &());
        let p = bodies[body].translation();
        checksum += f64::from(p.x) + f64::from(p.y);
        if p.y < 4.0 || p.x < 0.0 || p.x > 20.0 || k % 400 == 399 {
            let b = &mut bodies[body];
            b.set_translation(Vector::new(10.0, 13.0), true);
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(0.0, true);
            b.set_rotation(Rotation::identity(), true);
        }
    }
    let s = t0.elapsed().as_secs_f64();
    println!("{steps} steps in {s:.3} s: {:.0} steps/s (checksum {checksum:.6})", steps as f64 / s);
}
