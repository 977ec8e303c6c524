//! The engines' flames as particles: each firing engine sheds sparks from its nozzle, against
//! its thrust, at a rate and speed that follow its throttle; they cool from white-yellow to red
//! and fade. Decoration only: nothing here pushes the lander.

use super::motion::{PoseHistory, TicksRunning, alpha};
use crate::physics::engines::EngineFiring;
use crate::physics::lander_body::EngineImpulse;
use crate::physics::world::Hull;
use crate::schedule::FrameSet;
use bevy::prelude::*;

/// Sparks per second at full throttle: main engine, side engine.
pub(crate) const MAIN_RATE: f32 = 420.0;
pub(crate) const SIDE_RATE: f32 = 220.0;
/// Spark speed at full throttle, m/s, and life, s.
pub(crate) const MAIN_SPEED: f32 = 7.0;
pub(crate) const SIDE_SPEED: f32 = 4.5;
pub(crate) const MAIN_LIFE: f32 = 0.35;
pub(crate) const SIDE_LIFE: f32 = 0.22;
/// The most sparks alive at once.
pub(crate) const MAX_SPARKS: usize = 600;

const HOT: Color = Color::srgb(1.0, 0.95, 0.7);
const WARM: Color = Color::srgb(1.0, 0.55, 0.12);
const COOL: Color = Color::srgb(0.7, 0.15, 0.05);

#[derive(Debug, Clone, Copy)]
struct Spark {
    pos: Vec2,
    vel: Vec2,
    age: f32,
    life: f32,
    size: f32,
}

#[derive(Resource, Default)]
struct Sparks {
    alive: Vec<Spark>,
    /// Fractional sparks owed to each engine from the last frame.
    owed: [f32; 2],
    rng: u32,
}

impl Sparks {
    /// A number in [0, 1) (a fixed xorshift: decoration, not a seeded stream of the study).
    fn unit(&mut self) -> f32 {
        let mut s = if self.rng == 0 { 0x2545_F491 } else { self.rng };
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        self.rng = s;
        s as f32 / u32::MAX as f32
    }
}

pub(crate) struct FlamesPlugin;

impl Plugin for FlamesPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Sparks>()
            .add_systems(Update, (shed, draw).chain().in_set(FrameSet::View));
    }
}

#[allow(clippy::too_many_arguments)]
fn shed(
    time: Res<Time>,
    fixed: Res<Time<Fixed>>,
    running: TicksRunning,
    firing: Single<&EngineFiring>,
    hull: Query<&PoseHistory, With<Hull>>,
    mut sparks: ResMut<Sparks>,
) {
    let dt = time.delta_secs().min(0.1);
    for s in &mut sparks.alive {
        s.pos += s.vel * dt;
        s.age += dt;
    }
    sparks.alive.retain(|s| s.age < s.life);
    // New sparks only while the lander flies (not in the menu or paused).
    let Ok(h) = hull.single() else {
        return;
    };
    if !running.get() {
        return;
    }
    let a = alpha(&fixed, running.get());
    let engines: [(Option<EngineImpulse>, f64, f32, f32, f32); 2] = [
        (
            firing.main,
            firing.main_power,
            MAIN_RATE,
            MAIN_SPEED,
            MAIN_LIFE,
        ),
        (
            firing.side,
            firing.side_power,
            SIDE_RATE,
            SIDE_SPEED,
            SIDE_LIFE,
        ),
    ];
    for (k, (imp, power, rate, speed, life)) in engines.into_iter().enumerate() {
        let Some(imp) = imp else {
            sparks.owed[k] = 0.0;
            continue;
        };
        let p = power as f32;
        let nozzle = h.drawn_point(a, Vec2::new(imp.point[0] as f32, imp.point[1] as f32));
        let dir = -Vec2::new(imp.impulse[0] as f32, imp.impulse[1] as f32).normalize_or_zero();
        sparks.owed[k] += rate * p * dt;
        while sparks.owed[k] >= 1.0 && sparks.alive.len() < MAX_SPARKS {
            sparks.owed[k] -= 1.0;
            let spread = (sparks.unit() - 0.5) * 0.5;
            let v = (dir + dir.perp() * spread).normalize_or_zero()
                * speed
                * p
                * (0.55 + 0.45 * sparks.unit());
            let spark = Spark {
                pos: nozzle + dir.perp() * (sparks.unit() - 0.5) * 0.12,
                vel: v,
                age: 0.0,
                life: life * (0.6 + 0.4 * sparks.unit()),
                size: 0.05 + 0.05 * sparks.unit(),
            };
            sparks.alive.push(spark);
        }
        sparks.owed[k] = sparks.owed[k].min(1.0);
    }
}

fn draw(sparks: Res<Sparks>, mut gizmos: Gizmos) {
    for s in &sparks.alive {
        let t = s.age / s.life;
        let c = if t < 0.35 {
            HOT.mix(&WARM, t / 0.35)
        } else {
            WARM.mix(&COOL, (t - 0.35) / 0.65)
        };
        gizmos
            .circle_2d(
                Isometry2d::from_translation(s.pos),
                s.size * (1.0 - 0.6 * t),
                c.with_alpha(1.0 - t),
            )
            .resolution(6);
    }
}
