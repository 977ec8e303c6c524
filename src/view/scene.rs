//! Drawing the world: its extent and a starfield, the filled terrain with the pad's flags, the
//! goal circle, and the hull (SPEC 1's polygon, shaded and outlined) and legs. The engines'
//! flames are particles ([`super::flames`]); motion between ticks is [`super::motion`]'s.

use crate::physics::lander_body::{self, V2};
use crate::physics::world::{Hull, Leg, Terrain};
use crate::schedule::FrameSet;
use crate::state::Scene;
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;

pub(crate) const WORLD_SKY: Color = Color::srgb(0.04, 0.06, 0.12);
pub(crate) const GROUND: Color = Color::srgb(0.34, 0.33, 0.36);
pub(crate) const GROUND_EDGE: Color = Color::srgb(0.75, 0.74, 0.78);
pub(crate) const HULL_TOP: Color = Color::srgb(0.70, 0.58, 0.98);
pub(crate) const HULL_BASE: Color = Color::srgb(0.34, 0.24, 0.62);
pub(crate) const OUTLINE: Color = Color::srgb(0.88, 0.86, 1.0);
pub(crate) const LEG: Color = Color::srgb(0.40, 0.31, 0.64);
pub(crate) const FLAG_POLE: Color = Color::srgb(0.85, 0.85, 0.88);
pub(crate) const FLAG: Color = Color::srgb(0.95, 0.80, 0.10);
pub(crate) const GOAL: Color = Color::srgb(0.2, 0.85, 0.3);

/// The world's backdrop, stars and goal, and the meshes of whatever the tick spawns.
pub(crate) struct ScenePlugin;

impl Plugin for ScenePlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Startup, (spawn_backdrop, spawn_goal, make_lander_look))
            .add_systems(Update, (dress_terrain, dress_lander).in_set(FrameSet::View));
    }
}

/// Stars in the sky, seeded (the same sky every run).
pub(crate) const STARS: usize = 260;

/// The world's extent (leaving it to the left or right ends a trial), a shade lighter than the
/// space around it, and a quiet starfield over both.
fn spawn_backdrop(
    mut commands: Commands,
    scene: Res<Scene>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    let (w, h) = (scene.world.width as f32, scene.world.height as f32);
    let m = super::frame::WORLD_MARGIN;
    commands.spawn((
        Name::new("World"),
        Mesh2d(meshes.add(Rectangle::new(w, h + m))),
        MeshMaterial2d(materials.add(WORLD_SKY)),
        Transform::from_xyz(w / 2.0, (h + m) / 2.0, -2.0),
    ));
    commands.spawn((
        Name::new("Stars"),
        Mesh2d(meshes.add(star_mesh(w + 2.0 * m, h + 2.0 * m, -m, -m))),
        MeshMaterial2d(materials.add(Color::WHITE)),
        Transform::from_xyz(0.0, 0.0, -1.5),
    ));
}

/// Small squares of varied brightness over `w` x `h` metres from `(x0, y0)`: the stars.
fn star_mesh(w: f32, h: f32, x0: f32, y0: f32) -> Mesh {
    // A fixed xorshift: decoration, not one of the program's seeded streams.
    let mut s: u32 = 0x9E37_79B9;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        s as f32 / u32::MAX as f32
    };
    let (mut pos, mut col, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..STARS {
        let (x, y) = (x0 + next() * w, y0 + next() * h);
        let r = 0.015 + 0.03 * next() * next();
        let b = 0.25 + 0.55 * next();
        let c = [b * 0.9, b * 0.93, b, 1.0];
        let base = pos.len() as u32;
        pos.extend([
            [x - r, y - r, 0.0],
            [x + r, y - r, 0.0],
            [x + r, y + r, 0.0],
            [x - r, y + r, 0.0],
        ]);
        col.extend([c; 4]);
        idx.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    mesh_2d(pos, idx).with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, col)
}

/// The goal circle (it turns gold for a moment after a success).
#[derive(Component)]
pub(crate) struct GoalRing;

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
pub(crate) fn ground_mesh(points: &[V2]) -> Mesh {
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
pub(crate) fn convex_mesh(vertices: &[V2]) -> Mesh {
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
    scene: Res<Scene>,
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
        // The pad's two flags, where the flat helipad begins and ends (as the Box2D demo
        // draws them: a pole 50 px tall and a pennant 25 px long).
        let px = |v: f64| scene.px(v) as f32;
        let pole = meshes.add(Rectangle::new(0.05, px(50.0)));
        let pennant = meshes.add(Triangle2d::new(
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, -px(10.0)),
            Vec2::new(px(25.0), -px(5.0)),
        ));
        let (pole_c, flag_c) = (materials.add(FLAG_POLE), materials.add(FLAG));
        let w = &scene.world;
        for k in [w.helipad_first + 1, w.helipad_last - 1] {
            let Some(p) = t.points.get(k) else { continue };
            let (x, y) = (p[0] as f32, p[1] as f32);
            commands.entity(e).with_children(|c| {
                c.spawn((
                    Mesh2d(pole.clone()),
                    MeshMaterial2d(pole_c.clone()),
                    Transform::from_xyz(x, y + px(25.0), 0.2),
                ));
                c.spawn((
                    Mesh2d(pennant.clone()),
                    MeshMaterial2d(flag_c.clone()),
                    Transform::from_xyz(x + 0.025, y + px(50.0), 0.2),
                ));
            });
        }
    }
}

/// The lander's meshes and colours, made once and shared by every trial's bodies.
#[derive(Resource)]
struct LanderLook {
    hull: Handle<Mesh>,
    hull_outline: Handle<Mesh>,
    leg: Handle<Mesh>,
    leg_outline: Handle<Mesh>,
    shaded: Handle<ColorMaterial>,
    outline: Handle<ColorMaterial>,
    leg_colour: Handle<ColorMaterial>,
}

/// A closed outline through `v`.
fn outline(v: &[V2]) -> Polyline2d {
    Polyline2d::new(
        v.iter()
            .chain(v.first())
            .map(|p| Vec2::new(p[0] as f32, p[1] as f32)),
    )
}

fn make_lander_look(
    mut commands: Commands,
    scene: Res<Scene>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    // SPEC 1's hull polygon, shaded from a lit top to a darker base.
    let v = lander_body::hull_vertices(&scene);
    let (lo, hi) = v.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p[1]), hi.max(p[1]))
    });
    let colours: Vec<[f32; 4]> = v
        .iter()
        .map(|p| {
            let t = ((p[1] - lo) / (hi - lo).max(1e-9)) as f32;
            HULL_BASE.mix(&HULL_TOP, t).to_linear().to_f32_array()
        })
        .collect();
    let hull = convex_mesh(&v).with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, colours);
    let (hx, hy) = scene.lander.leg_half_extents_px;
    let (hx, hy) = (scene.px(hx), scene.px(hy));
    let leg = [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]];
    commands.insert_resource(LanderLook {
        hull: meshes.add(hull),
        hull_outline: meshes.add(outline(&v)),
        leg: meshes.add(convex_mesh(&leg)),
        leg_outline: meshes.add(outline(&leg)),
        shaded: materials.add(Color::WHITE),
        outline: materials.add(OUTLINE),
        leg_colour: materials.add(LEG),
    });
}

/// Gives each newly spawned hull and leg its look, as a child drawn where
/// [`super::motion`] puts it between the last two physics states. A leg that is a collider of
/// the hull's body (the rigid lander) is drawn inside the hull's look, so it moves with it.
fn dress_lander(
    mut commands: Commands,
    look: Res<LanderLook>,
    hulls: Query<Entity, Added<Hull>>,
    legs: Query<(Entity, &Transform, Option<&ChildOf>), Added<Leg>>,
) {
    let on_hull = |leg: Option<&ChildOf>| leg.is_some_and(|c| hulls.contains(c.parent()));
    let drawn = |mesh: &Handle<Mesh>, line: &Handle<Mesh>, fill: &Handle<ColorMaterial>| {
        (
            (Mesh2d(mesh.clone()), MeshMaterial2d(fill.clone())),
            (
                Mesh2d(line.clone()),
                MeshMaterial2d(look.outline.clone()),
                Transform::from_xyz(0.0, 0.0, 0.05),
            ),
        )
    };
    for hull in &hulls {
        let (body, line) = drawn(&look.hull, &look.hull_outline, &look.shaded);
        let rigid_legs: Vec<Transform> = legs
            .iter()
            .filter(|(_, _, parent)| parent.is_some_and(|p| p.parent() == hull))
            .map(|(_, t, _)| *t)
            .collect();
        commands
            .entity(hull)
            .insert(Visibility::default())
            .with_children(|c| {
                c.spawn((
                    super::motion::Smoothed { z: 0.3 },
                    body,
                    Transform::default(),
                ))
                .with_children(|h| {
                    h.spawn(line);
                    // Behind the hull (0.2 below its look).
                    for t in rigid_legs {
                        let (leg, leg_line) = drawn(&look.leg, &look.leg_outline, &look.leg_colour);
                        h.spawn((leg, t.with_translation(t.translation - Vec3::Z * 0.2)))
                            .with_child(leg_line);
                    }
                });
            });
    }
    for (e, _, parent) in &legs {
        if on_hull(parent) {
            continue;
        }
        let (leg, line) = drawn(&look.leg, &look.leg_outline, &look.leg_colour);
        commands
            .entity(e)
            .insert(Visibility::default())
            .with_children(|c| {
                c.spawn((
                    super::motion::Smoothed { z: 0.1 },
                    leg,
                    Transform::default(),
                ))
                .with_child(line);
            });
    }
}
