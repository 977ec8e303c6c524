//! SPEC 1: the world, the lander, the engines, the physics step, the start and the goal.

use super::Checker;
use serde::{Deserialize, Serialize};

/// SPEC 1: world size, gravity and terrain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// Pixels per metre (SCALE = 30). Every `_px` field below is divided by it.
    pub scale: f64,
    /// World width in metres (600 px / 30 = 20 m).
    pub width: f64,
    /// World height in metres (400 px / 30 = 13.333 m).
    pub height: f64,
    /// Vertical gravity in m/s^2 (-10).
    pub gravity: f64,
    /// Number of terrain chunk x-positions (11: `cx[i] = i * W / 10`).
    pub terrain_chunks: usize,
    /// Random chunk heights are drawn from `U[0, height * terrain_max_fraction)` (1/2).
    pub terrain_max_fraction: f64,
    /// The helipad height as a fraction of the world height (1/4).
    pub helipad_fraction: f64,
    /// First and last index of the heights set to the helipad height (3..=7).
    pub helipad_first: usize,
    pub helipad_last: usize,
    /// Smoothing weight: `y[i] = w * (h[i-1] + h[i] + h[i+1])` (0.33).
    pub terrain_smoothing: f64,
    /// Terrain friction (0.1).
    pub terrain_friction: f64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            scale: 30.0,
            width: 600.0 / 30.0,
            height: 400.0 / 30.0,
            gravity: -10.0,
            terrain_chunks: 11,
            terrain_max_fraction: 0.5,
            helipad_fraction: 0.25,
            helipad_first: 3,
            helipad_last: 7,
            terrain_smoothing: 0.33,
            terrain_friction: 0.1,
        }
    }
}

/// SPEC 1: hull polygon and legs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LanderConfig {
    /// Hull polygon in pixels, counter-clockwise.
    pub hull_vertices_px: Vec<(f64, f64)>,
    /// Hull density in kg/m^2 (5); mass = density * area, as in Box2D.
    pub hull_density: f64,
    pub hull_friction: f64,
    pub hull_restitution: f64,
    /// Leg box half-extents in pixels (2, 8).
    pub leg_half_extents_px: (f64, f64),
    pub leg_density: f64,
    /// Box2D's default fixture friction; the gym code leaves the legs at it (0.2).
    pub leg_friction: f64,
    pub leg_restitution: f64,
    /// Horizontal leg offset in pixels (LEG_AWAY = 20).
    pub leg_away_px: f64,
    /// Vertical joint anchor on the leg in pixels (LEG_DOWN = 18).
    pub leg_down_px: f64,
    /// Leg rest angle `i * 0.05` rad.
    pub leg_angle: f64,
    /// Revolute joint motor: max torque (40 N m).
    pub leg_motor_torque: f64,
    /// Box2D's motor speed (0.3 rad/s times i). Rapier's legs hold their splayed angle with a
    /// torque-capped position servo instead (see `physics::world`), which needs no speed; the
    /// value is kept so the scene still states the SPEC's number.
    pub leg_motor_speed: f64,
    /// Joint limits of the left leg (i = -1), in rad; the right leg's are mirrored.
    pub left_leg_limits: (f64, f64),
}

impl Default for LanderConfig {
    fn default() -> Self {
        Self {
            hull_vertices_px: vec![
                (-14.0, 17.0),
                (-17.0, 0.0),
                (-17.0, -10.0),
                (17.0, -10.0),
                (17.0, 0.0),
                (14.0, 17.0),
            ],
            hull_density: 5.0,
            hull_friction: 0.1,
            hull_restitution: 0.0,
            leg_half_extents_px: (2.0, 8.0),
            leg_density: 1.0,
            leg_friction: 0.2,
            leg_restitution: 0.0,
            leg_away_px: 20.0,
            leg_down_px: 18.0,
            leg_angle: 0.05,
            leg_motor_torque: 40.0,
            leg_motor_speed: 0.3,
            left_leg_limits: (0.4, 0.9),
        }
    }
}

/// SPEC 1: the engines, as impulses at offset points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EngineConfig {
    /// Main engine impulse factor (MAIN_ENGINE_POWER = 13).
    pub main_power: f64,
    /// Side engine impulse factor (SIDE_ENGINE_POWER = 0.6).
    pub side_power: f64,
    /// Main engine offset along the hull axis, pixels (4).
    pub main_offset_px: f64,
    /// Side engine lateral offset, pixels (SIDE_ENGINE_AWAY = 12).
    pub side_away_px: f64,
    /// Side engine height, pixels (SIDE_ENGINE_HEIGHT = 14).
    pub side_height_px: f64,
    /// The `-tip.x * 17/30` term of the side engine's point, pixels (17).
    pub side_tip_px: f64,
    /// Dispersion: `d0, d1 ~ U(-1, 1) * dispersion_px / scale`. 0 turns it off.
    pub dispersion_px: f64,
    /// The side engines fire only when `|u2| > side_threshold` (0.5).
    pub side_threshold: f64,
}

impl Default for EngineConfig {
    fn default() -> Self {
        Self {
            main_power: 13.0,
            side_power: 0.6,
            main_offset_px: 4.0,
            side_away_px: 12.0,
            side_height_px: 14.0,
            side_tip_px: 17.0,
            dispersion_px: 1.0,
            side_threshold: 0.5,
        }
    }
}

/// SPEC 1: the physics step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// One physics step per control tick, of this many seconds (1/50).
    pub dt: f64,
    /// Rapier solver iterations (Box2D used 180 velocity / 60 position iterations; Rapier's
    /// TGS-soft solver with the legs on reduced-coordinate joints needs far fewer).
    pub solver_iterations: usize,
    /// Internal PGS iterations of each solver iteration. With 1 the lander resting on its
    /// legs creeps a few millimetres over ten seconds on some seeds; 2 holds it still.
    pub pgs_iterations: usize,
    /// How the legs hang on the hull (see [`LegModel`]).
    pub legs: LegModel,
}

/// The legs' model in Rapier. SPEC 1's legs are bodies on motorised revolute joints (torque at
/// most 40 N m) that push each leg against its splayed limit. Held there, a leg moves with the
/// hull as one rigid body; it leaves its limit only when a ground contact's torque about the
/// joint beats the motor's 40 N m. In flight nothing does (a 0.07 kg leg under the engines'
/// accelerations needs well under 1 N m), and under the study's rule the first leg contact
/// ends the trial, so the two models give the same flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LegModel {
    /// One rigid body: the hull's polygon and both leg boxes (each with its own density,
    /// friction and restitution) at the splayed limits. The default: half the tick's cost of
    /// `Jointed`, and the same flight while the legs stay at their limits.
    Rigid,
    /// Each leg its own body on a reduced-coordinate (multibody) revolute joint held at its
    /// splayed limit by a servo capped at `lander.leg_motor_torque`: the legs give way under
    /// hard landings, as Box2D's do. For scenes where the lander lands on its legs
    /// (`trial.leg_contact_ends_trial: false`).
    Jointed,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            dt: 1.0 / 50.0,
            solver_iterations: 8,
            pgs_iterations: 2,
            legs: LegModel::Rigid,
        }
    }
}

/// How the start position is perturbed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum StartNoise {
    /// The paper: Gaussian noise of this standard deviation (0.2 m) on x and y.
    Gaussian(f64),
    /// The authors' code: uniform noise in `[-h, h]` (0.2 m) on x and y.
    Uniform(f64),
}

/// SPEC 1: the start of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartConfig {
    /// Nominal hull position (10.0, 13.3) m.
    pub position: (f64, f64),
    pub noise: StartNoise,
    /// Start angle `U(-a, a)` (0.05 rad, the code).
    pub angle_half_range: f64,
    /// Start force `U(-f, f)` N on each axis during the first step (1000).
    pub force_half_range: f64,
}

impl Default for StartConfig {
    fn default() -> Self {
        Self {
            position: (10.0, 13.3),
            noise: StartNoise::Gaussian(0.2),
            angle_half_range: 0.05,
            force_half_range: 1000.0,
        }
    }
}

/// SPEC 1: the goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GoalConfig {
    pub position: (f64, f64),
    /// Drawn radius of the goal circle (1.0 m).
    pub radius: f64,
}

impl Default for GoalConfig {
    fn default() -> Self {
        Self {
            position: (10.0, 6.0),
            radius: 1.0,
        }
    }
}

impl WorldConfig {
    /// Range checks of the `world` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        let w = self;
        c.positive("world.scale", w.scale);
        c.positive("world.width", w.width);
        c.positive("world.height", w.height);
        c.check(
            "world.gravity",
            w.gravity < 0.0 && w.gravity >= -100.0,
            "must be downward, in [-100, 0) m/s^2 (the study's -10)",
            w.gravity,
        );
        c.check(
            "world.terrain_chunks",
            (3..=1000).contains(&w.terrain_chunks),
            "must be in 3..=1000",
            w.terrain_chunks,
        );
        c.fraction("world.terrain_max_fraction", w.terrain_max_fraction);
        c.fraction("world.helipad_fraction", w.helipad_fraction);
        c.check(
            "world.helipad_last",
            w.helipad_first <= w.helipad_last && w.helipad_last <= w.terrain_chunks,
            "must satisfy helipad_first <= helipad_last <= terrain_chunks",
            w.helipad_last,
        );
        c.non_negative("world.terrain_smoothing", w.terrain_smoothing);
        c.non_negative("world.terrain_friction", w.terrain_friction);
    }
}

/// Box2D's `b2_maxPolygonVertices`.
pub const BOX2D_MAX_POLYGON_VERTICES: usize = 8;

/// Why Box2D could not build this polygon (pixels), or `None`: it must have 3 to 8 finite,
/// distinct vertices, turn left at every vertex (convex, counter-clockwise, no three in a
/// line) and wind once around its inside (no self-crossing star).
pub fn hull_problem(v: &[(f64, f64)]) -> Option<String> {
    let n = v.len();
    if !(3..=BOX2D_MAX_POLYGON_VERTICES).contains(&n) {
        return Some(format!("has {n} vertices"));
    }
    if let Some(i) = v.iter().position(|p| !(p.0.is_finite() && p.1.is_finite())) {
        return Some(format!("has a vertex that is not finite (vertex {i})"));
    }
    for i in 0..n {
        for j in i + 1..n {
            if (v[i].0 - v[j].0).hypot(v[i].1 - v[j].1) < 1e-9 {
                return Some(format!("repeats a vertex (vertices {i} and {j})"));
            }
        }
    }
    let mut winding = 0.0;
    for i in 0..n {
        let (a, b, c) = (v[i], v[(i + 1) % n], v[(i + 2) % n]);
        let (e1, e2) = ((b.0 - a.0, b.1 - a.1), (c.0 - b.0, c.1 - b.1));
        let cross = e1.0 * e2.1 - e1.1 * e2.0;
        let j = (i + 1) % n;
        if cross.abs() <= 1e-9 * (e1.0.hypot(e1.1) * e2.0.hypot(e2.1)) {
            return Some(format!("has three vertices in a line (around vertex {j})"));
        }
        if cross < 0.0 {
            return Some(format!(
                "is not convex and counter-clockwise (it turns clockwise at vertex {j})"
            ));
        }
        winding += cross.atan2(e1.0 * e2.0 + e1.1 * e2.1);
    }
    if (winding - std::f64::consts::TAU).abs() > 1e-6 {
        return Some("crosses itself (it winds round more than once)".into());
    }
    None
}

impl LanderConfig {
    /// Range checks of the `lander` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        let l = self;
        if let Some(problem) = hull_problem(&l.hull_vertices_px) {
            c.fail(format!(
                "field `lander.hull_vertices_px` {problem}: Box2D builds only convex, counter-clockwise polygons of 3 to {BOX2D_MAX_POLYGON_VERTICES} distinct vertices, no three in a line"
            ));
        }
        c.positive("lander.hull_density", l.hull_density);
        c.non_negative("lander.hull_friction", l.hull_friction);
        c.fraction("lander.hull_restitution", l.hull_restitution);
        c.positive("lander.leg_half_extents_px.0", l.leg_half_extents_px.0);
        c.positive("lander.leg_half_extents_px.1", l.leg_half_extents_px.1);
        c.positive("lander.leg_density", l.leg_density);
        c.non_negative("lander.leg_friction", l.leg_friction);
        c.fraction("lander.leg_restitution", l.leg_restitution);
        c.within("lander.leg_away_px", l.leg_away_px, -100.0, 100.0);
        c.within("lander.leg_down_px", l.leg_down_px, -100.0, 100.0);
        c.within("lander.leg_angle", l.leg_angle, -1.5, 1.5);
        c.non_negative("lander.leg_motor_torque", l.leg_motor_torque);
        c.within("lander.leg_motor_speed", l.leg_motor_speed, -100.0, 100.0);
        c.check(
            "lander.left_leg_limits",
            l.left_leg_limits.0 <= l.left_leg_limits.1,
            "must be (lower, upper) with lower <= upper",
            format!("{:?}", l.left_leg_limits),
        );
    }
}

impl EngineConfig {
    /// Range checks of the `engines` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        let e = self;
        c.non_negative("engines.main_power", e.main_power);
        c.non_negative("engines.side_power", e.side_power);
        c.within("engines.main_offset_px", e.main_offset_px, -100.0, 100.0);
        c.within("engines.side_away_px", e.side_away_px, -100.0, 100.0);
        c.within("engines.side_height_px", e.side_height_px, -100.0, 100.0);
        c.within("engines.side_tip_px", e.side_tip_px, -100.0, 100.0);
        c.non_negative("engines.dispersion_px", e.dispersion_px);
        c.fraction("engines.side_threshold", e.side_threshold);
    }
}

impl PhysicsConfig {
    /// Range checks of the `physics` section.
    pub(super) fn validate(&self, c: &mut Checker) {
        let p = self;
        c.check(
            "physics.dt",
            p.dt > 0.0 && p.dt <= 0.1,
            "must be in (0, 0.1] s",
            p.dt,
        );
        c.check(
            "physics.solver_iterations",
            (1..=500).contains(&p.solver_iterations),
            "must be in 1..=500",
            p.solver_iterations,
        );
        c.check(
            "physics.pgs_iterations",
            (1..=50).contains(&p.pgs_iterations),
            "must be in 1..=50",
            p.pgs_iterations,
        );
    }
}

impl StartConfig {
    /// Range checks of the `start` section (inside a world `width` wide).
    pub(super) fn validate(&self, c: &mut Checker, width: f64) {
        let s = self;
        c.check(
            "start.position.0",
            s.position.0 > 0.0 && s.position.0 < width,
            "must lie inside the world (0, width)",
            s.position.0,
        );
        c.positive("start.position.1", s.position.1);
        match s.noise {
            StartNoise::Gaussian(v) => c.non_negative("start.noise", v),
            StartNoise::Uniform(v) => c.non_negative("start.noise", v),
        }
        c.non_negative("start.angle_half_range", s.angle_half_range);
        c.non_negative("start.force_half_range", s.force_half_range);
    }
}

impl GoalConfig {
    /// Range checks of the `goal` section (inside a world `width` wide).
    pub(super) fn validate(&self, c: &mut Checker, width: f64) {
        let g = self;
        c.check(
            "goal.position.0",
            g.position.0 > 0.0 && g.position.0 < width,
            "must lie inside the world (0, width)",
            g.position.0,
        );
        c.positive("goal.position.1", g.position.1);
        c.positive("goal.radius", g.radius);
    }
}
