//! The world of one trial: seeded terrain, the hull, and the legs: colliders of the hull's body
//! (the default) or bodies on their motorised joints (see [`LegModel`]).

use crate::config::{LegModel, SceneConfig};
use crate::lander::OfLander;
use crate::physics::lander_body::{self, V2};
use crate::physics::rapier::{LanderPhysics, Staged, rank};
use crate::schedule::TickSet;
use crate::seed;
use crate::state::Observation;
use crate::state::Scene;
use crate::state::StartDraw;
use crate::state::TrialStart;
use crate::state::{TrialPhase, TrialState};
use bevy::prelude::*;
use bevy_rapier2d::prelude::*;
use rand_chacha::ChaCha8Rng;

/// The hull's rigid body.
#[derive(Component, Debug)]
pub struct Hull;

/// The hull body's centroid and centre of mass for this trial's scene (see
/// [`lander_body::BodyFrame`]), so the tick does not recompute them.
#[derive(Component, Debug, Clone, Copy)]
pub struct HullFrame(pub lander_body::BodyFrame);

/// Where the hull was after the last step, as the tick reads it: its position, m, and its angle
/// from the x axis, rad, as f64s of the f32 pose Rapier gives it. The observer writes it after
/// each step ([`HullPose::of`] the body's pose); the engines read it before the next, when
/// nothing has moved the body since.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub(crate) struct HullPose {
    pub(crate) position: [f64; 2],
    pub(crate) angle: f64,
}

impl HullPose {
    /// The pose of `t` (a hull's spawned transform, or its body's pose in Rapier).
    pub(crate) fn of(t: &Transform) -> Self {
        let d = t.rotation * Vec3::X;
        Self {
            position: [f64::from(t.translation.x), f64::from(t.translation.y)],
            angle: f64::from(d.y).atan2(f64::from(d.x)),
        }
    }
}

/// A leg; `i` is -1 or +1 as in SPEC 1.
#[derive(Component, Debug)]
pub struct Leg {
    pub i: f64,
}

/// The terrain's surface points (for drawing and for pilots that look at the ground).
#[derive(Component, Debug, Clone)]
pub struct Terrain {
    pub points: Vec<V2>,
}

/// Everything despawned when the next trial starts, with its [`rank`]: parts leave Rapier in
/// that order, so Rapier's freed slots, and the numbers the next trial's parts get, are the same
/// in every build and App (see [`Staged`]).
#[derive(Component, Debug)]
pub struct TrialEntity(pub u8);

/// What ties a part of a trial's world to its lander and to the lander's Rapier world.
type Part = (OfLander, RapierContextEntityLink);

/// The current trial's random stream: terrain, start, then per-tick engine dispersion.
#[derive(Component)]
pub struct TrialRng(pub ChaCha8Rng);

/// The leg servo's stiffness (N m/rad) and damping (N m s/rad), force-based; the torque is
/// capped at `lander.leg_motor_torque`.
pub const LEG_MOTOR_STIFFNESS: f32 = 2.0e4;
pub const LEG_MOTOR_DAMPING: f32 = 1000.0;

/// Rapier collision groups: the lander collides with the terrain only.
pub const TERRAIN_GROUP: Group = Group::GROUP_1;
pub const LANDER_GROUP: Group = Group::GROUP_2;

/// Spawns a new trial's world whenever the trial state asks for one.
pub struct WorldPlugin;

impl Plugin for WorldPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, spawn_trial.in_set(TickSet::Reset));
    }
}

fn v(p: V2) -> Vec2 {
    Vec2::new(p[0] as f32, p[1] as f32)
}

/// Spawns a new world for each lander whose trial is due, after despawning its old one.
fn spawn_trial(
    mut commands: Commands,
    scene: Res<Scene>,
    mut landers: Query<(Entity, &LanderPhysics, &mut TrialState, &mut Observation)>,
    old: Query<(Entity, &TrialEntity, &OfLander, Option<&Leg>)>,
) {
    for (lander, physics, mut trial, mut obs) in &mut landers {
        if trial.phase != TrialPhase::Spawn {
            continue;
        }
        let mut parts: Vec<_> = old
            .iter()
            .filter(|(_, _, of, _)| of.0 == lander)
            .map(|(e, part, _, leg)| (part.0, leg.map_or(0.0, |l| l.i), e))
            .collect();
        parts.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        for (_, _, e) in parts {
            commands.entity(e).despawn();
        }
        let mut rng = seed::stream(trial.seed, seed::WORLD_STREAM);
        let points = lander_body::terrain_points(&scene, &mut rng);
        let start = lander_body::draw_start(&scene, &mut rng);
        // Each part is the lander's, in the lander's own Rapier world.
        let part = (OfLander(lander), RapierContextEntityLink(physics.0));
        spawn_terrain(&mut commands, &scene, &points, part);
        spawn_hull_and_legs(&mut commands, &scene, &start, part);
        obs.reset_to(&scene, &start);
        commands
            .entity(lander)
            .insert((TrialRng(rng), TrialStart(start)));
        trial.phase = TrialPhase::Kick;
    }
}

/// Box2D mixes friction as the geometric mean; bevy_rapier has none, so the average is used
/// (equal for the terrain and the hull, 0.15 against 0.141 for the legs).
fn friction(coefficient: f64) -> Friction {
    Friction {
        coefficient: coefficient as f32,
        combine_rule: CoefficientCombineRule::Average,
    }
}

/// Friction and restitution of a lander part (Box2D takes the larger restitution).
fn surface(friction_coefficient: f64, restitution: f64) -> (Friction, Restitution) {
    (
        friction(friction_coefficient),
        Restitution {
            coefficient: restitution as f32,
            combine_rule: CoefficientCombineRule::Max,
        },
    )
}

/// The terrain and the floor: colliders with no body, which Rapier keeps fixed in place. (A
/// fixed body under each solved the same contacts with the same bits, and cost bevy_rapier a
/// write-back, a hash and a change check per body per tick.)
fn spawn_terrain(commands: &mut Commands, scene: &SceneConfig, points: &[V2], part: Part) {
    let friction = friction(scene.world.terrain_friction);
    let groups = CollisionGroups::new(TERRAIN_GROUP, LANDER_GROUP);
    commands.spawn((
        Name::new("Terrain"),
        TrialEntity(rank::TERRAIN),
        part,
        Terrain {
            points: points.to_vec(),
        },
        Staged {
            rank: rank::TERRAIN,
            body: None,
            collider: Collider::polyline(points.iter().map(|&p| v(p)).collect(), None),
        },
        friction,
        groups,
        Transform::IDENTITY,
    ));
    // The floor edge (0, 0)-(W, 0).
    commands.spawn((
        Name::new("Floor"),
        TrialEntity(rank::FLOOR),
        part,
        Staged {
            rank: rank::FLOOR,
            body: None,
            collider: Collider::segment(Vec2::ZERO, Vec2::new(scene.world.width as f32, 0.0)),
        },
        friction,
        groups,
        Transform::IDENTITY,
    ));
}

fn spawn_hull_and_legs(
    commands: &mut Commands,
    scene: &SceneConfig,
    start: &StartDraw,
    part: Part,
) {
    let l = &scene.lander;
    let groups = CollisionGroups::new(LANDER_GROUP, TERRAIN_GROUP);
    let pose = |p: V2, a: f64| {
        Transform::from_xyz(p[0] as f32, p[1] as f32, 0.0)
            .with_rotation(Quat::from_rotation_z(a as f32))
    };
    let verts: Vec<Vec2> = lander_body::hull_vertices(scene)
        .into_iter()
        .map(v)
        .collect();
    // The start force acts during the first step (the engines replace it from the next tick),
    // on the hull's centre of mass as Box2D's `ApplyForceToCenter` does: for the rigid lander
    // that is above the body's centre, so the push also turns it.
    let at = |p: V2| {
        let r = lander_body::rotate(p, start.angle);
        v([start.position[0] + r[0], start.position[1] + r[1]])
    };
    let frame = lander_body::BodyFrame::of(scene);
    let kick = ExternalForce::at_point(
        v(start.force),
        at(frame.hull_centroid),
        at(frame.center_of_mass),
    );
    let hull = commands
        .spawn((
            Name::new("Hull"),
            TrialEntity(rank::HULL),
            part,
            Hull,
            HullFrame(frame),
            HullPose::of(&pose(start.position, start.angle)),
            pose(start.position, start.angle),
            Staged {
                rank: rank::HULL,
                body: Some(RigidBody::Dynamic),
                collider: Collider::convex_polyline(verts).expect("the hull polygon is convex"),
            },
            ColliderMassProperties::Density(l.hull_density as f32),
            surface(l.hull_friction, l.hull_restitution),
            groups,
            Velocity::zero(),
            ReadMassProperties::default(),
            kick,
            Sleeping::disabled(),
        ))
        .id();
    let (hx, hy) = l.leg_half_extents_px;
    let leg_box = || Collider::cuboid(scene.px(hx) as f32, scene.px(hy) as f32);
    if scene.physics.legs == LegModel::Rigid {
        // The legs are colliders of the hull's body, fixed where their joints hold them (and
        // despawned with the hull, their parent).
        for i in [-1.0, 1.0] {
            let (center, angle) = lander_body::leg_on_hull(scene, i);
            commands.spawn((
                Name::new("Leg"),
                Leg { i },
                part,
                ChildOf(hull),
                pose(center, angle),
                Staged {
                    rank: rank::LEGS,
                    body: None,
                    collider: leg_box(),
                },
                ColliderMassProperties::Density(l.leg_density as f32),
                surface(l.leg_friction, l.leg_restitution),
                groups,
            ));
        }
        return;
    }
    for i in [-1.0, 1.0] {
        let leg = lander_body::leg_layout(scene, start.position, start.angle, i);
        // Box2D measures the joint angle from the reference angle i * 0.05 (the leg's rest
        // angle on the hull). Rapier's reduced-coordinate joint starts every new joint at
        // coordinate 0 and snaps the leg there, so the joint frame is rotated to make 0 the
        // splayed limit the leg spawns at: q = box2d_angle - splayed, limits shifted alike.
        let splayed = if i < 0.0 { leg.limits.0 } else { leg.limits.1 };
        let rel_splayed = i * l.leg_angle + splayed;
        let mut hinge = RevoluteJointBuilder::new()
            .local_anchor1(v(leg.anchor_hull))
            .local_anchor2(v(leg.anchor_leg))
            .limits([
                (leg.limits.0 - splayed) as f32,
                (leg.limits.1 - splayed) as f32,
            ])
            // The leg motor (Box2D: speed 0.3 * i towards the splayed limit, torque at most
            // 40). A velocity motor pushing into its own limit lets the legs fold under load
            // in Rapier, so the motor holds the splayed angle as a stiff position servo with
            // Box2D's torque cap.
            .motor_model(MotorModel::ForceBased)
            .motor_position(0.0, LEG_MOTOR_STIFFNESS, LEG_MOTOR_DAMPING)
            .motor_max_force(l.leg_motor_torque as f32)
            .build();
        hinge.set_local_axis2(Vec2::from_angle(-rel_splayed as f32));
        // The hinge is a reduced-coordinate (multibody) joint: the leg is exactly pinned to the
        // hull. As an ordinary impulse joint the 68:1 hull/leg mass ratio left it compliant, the
        // legs sank under load by an amount that depended on the solver iterations, and the
        // resting lander crept sideways by centimetres.
        commands.spawn((
            Name::new("Leg"),
            TrialEntity(rank::LEGS),
            part,
            Leg { i },
            pose(leg.center, leg.angle),
            Staged {
                rank: rank::LEGS,
                body: Some(RigidBody::Dynamic),
                collider: leg_box(),
            },
            ColliderMassProperties::Density(l.leg_density as f32),
            surface(l.leg_friction, l.leg_restitution),
            groups,
            Velocity::zero(),
            ReadMassProperties::default(),
            Sleeping::disabled(),
            MultibodyJoint::new(hull, TypedJoint::RevoluteJoint(hinge)),
        ));
    }
}
