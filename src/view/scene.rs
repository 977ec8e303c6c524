//! Drawing the world: camera fitted to the 20 x 13.33 m world, filled terrain, hull, legs,
//! engine flames that follow the throttle, and the goal circle.

use crate::physics::engines::EngineFiring;
use crate::physics::lander::{self, V2};
use crate::physics::world::{Hull, Leg, Terrain};
use crate::state::Scene;
use bevy::asset::RenderAssetUsages;
use bevy::camera::ScalingMode;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;

pub const SKY: Color = Color::srgb(0.01, 0.01, 0.03);
pub const WORLD_SKY: Color = Color::srgb(0.04, 0.06, 0.12);
pub const GROUND: Color = Color::srgb(0.34, 0.33, 0.36);
pub const GROUND_EDGE: Color = Color::srgb(0.75, 0.74, 0.78);
pub const HULL: Color = Color::srgb(0.55, 0.42, 0.85);
pub const LEG: Color = Color::srgb(0.42, 0.32, 0.66);
pub const GOAL: Color = Color::srgb(0.2, 0.85, 0.3);
pub const FLAME_CORE: Color = Color::srgb(1.0, 0.92, 0.55);
pub const FLAME_EDGE: Color = Color::srgb(1.0, 0.45, 0.1);

/// Camera, goal and the meshes of whatever the tick spawns.
pub struct ScenePlugin;

impl Plugin for ScenePlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(ClearColor(SKY))
            .add_systems(Startup, (spawn_camera, spawn_goal, make_lander_look))
            .add_systems(Update, (dress_terrain, dress_lander, draw_flames));
    }
}

/// Room above the world for the HUD, metres.
pub const HUD_MARGIN: f32 = 1.4;

fn spawn_camera(
    mut commands: Commands,
    scene: Res<Scene>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    let (w, h) = (scene.world.width as f32, scene.world.height as f32);
    let view_h = h + HUD_MARGIN;
    commands.spawn((
        Camera2d,
        Projection::from(OrthographicProjection {
            scaling_mode: ScalingMode::AutoMin {
                min_width: w,
                min_height: view_h,
            },
            ..OrthographicProjection::default_2d()
        }),
        Transform::from_xyz(w / 2.0, view_h / 2.0, 0.0),
    ));
    // The world's extent (leaving it to the left or right ends a trial), a shade lighter than
    // the space around it.
    commands.spawn((
        Name::new("World"),
        Mesh2d(meshes.add(Rectangle::new(w, view_h))),
        MeshMaterial2d(materials.add(WORLD_SKY)),
        Transform::from_xyz(w / 2.0, view_h / 2.0, -1.0),
    ));
}

/// The goal circle (it turns gold for a moment after a success).
#[derive(Component)]
pub struct GoalRing;

fn spawn_goal(
    mut commands: Commands,
    scene: Res<Scene>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    let r = scene.goal.radius as f32;
    commands.spawn((
        Name::new("Goal"),
        GoalRing,
        Mesh2d(meshes.add(Annulus::new(r - 0.06, r))),
        MeshMaterial2d(materials.add(GOAL)),
        Transform::from_xyz(
            scene.goal.position.0 as f32,
            scene.goal.position.1 as f32,
            -0.5,
        ),
    ));
}

/// A mesh of triangles from flat (x, y) positions.
fn mesh_2d(positions: Vec<[f32; 3]>, indices: Vec<u32>) -> Mesh {
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::RENDER_WORLD,
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_indices(Indices::U32(indices))
}

/// The ground below the surface points, down to y = 0, as quads.
pub fn ground_mesh(points: &[V2]) -> Mesh {
    let mut pos = Vec::new();
    let mut idx = Vec::new();
    for s in points.windows(2) {
        let base = pos.len() as u32;
        pos.extend([
            [s[0][0] as f32, 0.0, 0.0],
            [s[1][0] as f32, 0.0, 0.0],
            [s[1][0] as f32, s[1][1] as f32, 0.0],
            [s[0][0] as f32, s[0][1] as f32, 0.0],
        ]);
        idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    mesh_2d(pos, idx)
}

/// A convex polygon as a triangle fan.
pub fn convex_mesh(vertices: &[V2]) -> Mesh {
    let pos = vertices
        .iter()
        .map(|v| [v[0] as f32, v[1] as f32, 0.0])
        .collect();
    let idx = (1..vertices.len() as u32 - 1)
        .flat_map(|i| [0, i, i + 1])
        .collect();
    mesh_2d(pos, idx)
}

fn dress_terrain(
    mut commands: Commands,
    new: Query<(Entity, &Terrain), Added<Terrain>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    for (e, t) in &new {
        let edge: Vec<Vec2> = t
            .points
            .iter()
            .map(|p| Vec2::new(p[0] as f32, p[1] as f32))
            .collect();
        commands.entity(e).insert((
            Mesh2d(meshes.add(ground_mesh(&t.points))),
            MeshMaterial2d(materials.add(GROUND)),
            Visibility::default(),
        ));
        commands.entity(e).with_child((
            Mesh2d(meshes.add(Polyline2d::new(edge))),
            MeshMaterial2d(materials.add(GROUND_EDGE)),
            Transform::from_xyz(0.0, 0.0, 0.1),
        ));
    }
}

/// The lander's meshes and colours, made once and shared by every trial's bodies.
#[derive(Resource)]
struct LanderLook {
    hull: (Handle<Mesh>, Handle<ColorMaterial>),
    leg: (Handle<Mesh>, Handle<ColorMaterial>),
}

fn make_lander_look(
    mut commands: Commands,
    scene: Res<Scene>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    let (hx, hy) = scene.lander.leg_half_extents_px;
    let leg = Rectangle::new(2.0 * scene.px(hx) as f32, 2.0 * scene.px(hy) as f32);
    commands.insert_resource(LanderLook {
        hull: (
            meshes.add(convex_mesh(&lander::hull_vertices(&scene))),
            materials.add(HULL),
        ),
        leg: (meshes.add(leg), materials.add(LEG)),
    });
}

/// Give each newly spawned hull and leg its mesh.
fn dress_lander(
    mut commands: Commands,
    look: Res<LanderLook>,
    hulls: Query<Entity, Added<Hull>>,
    legs: Query<Entity, Added<Leg>>,
) {
    let parts = hulls
        .iter()
        .map(|e| (e, &look.hull))
        .chain(legs.iter().map(|e| (e, &look.leg)));
    for (e, (mesh, material)) in parts {
        commands.entity(e).insert((
            Mesh2d(mesh.clone()),
            MeshMaterial2d(material.clone()),
            Visibility::default(),
        ));
    }
}

/// Flames: a fan of lines from each firing engine's point, against its impulse, as long as the
/// throttle is high. Decoration only: nothing here pushes the lander.
fn draw_flames(mut gizmos: Gizmos, firing: Res<EngineFiring>) {
    let flame = |g: &mut Gizmos, imp: &lander::EngineImpulse, power: f64, length: f32| {
        let p = Vec2::new(imp.point[0] as f32, imp.point[1] as f32);
        let dir = -Vec2::new(imp.impulse[0] as f32, imp.impulse[1] as f32).normalize_or_zero();
        let len = length * power as f32;
        let side = dir.perp();
        for k in -3..=3 {
            let spread = k as f32 * 0.06;
            let tip = p
                + (dir + side * spread).normalize_or_zero() * len * (1.0 - 0.08 * (k as f32).abs());
            let c = if k == 0 { FLAME_CORE } else { FLAME_EDGE };
            g.line_2d(p + side * spread * 0.5, tip, c);
        }
    };
    if let Some(m) = firing.main {
        flame(&mut gizmos, &m, firing.main_power, 1.1);
    }
    if let Some(s) = firing.side {
        flame(&mut gizmos, &s, firing.side_power, 0.45);
    }
}
