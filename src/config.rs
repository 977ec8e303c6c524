//! The scene: every constant of `SPEC.md` sections 1-4 as one RON-loadable value.
//!
//! `SceneConfig::default()` holds the study's values; `scenes/study.ron` spells them out and
//! `scenes/realtime.ron` is the 50-ticks-per-second preset. Every field has a default, so a scene
//! file needs to name only what it changes; an unknown field or a value out of range is refused
//! with a message that names the field.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// Everything the world, the lander, the trial rules, the timing and the input mapping need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct SceneConfig {
    pub world: WorldConfig,
    pub lander: LanderConfig,
    pub engines: EngineConfig,
    pub physics: PhysicsConfig,
    pub start: StartConfig,
    pub goal: GoalConfig,
    pub success: SuccessConfig,
    pub trial: TrialConfig,
    pub timing: TimingConfig,
    pub input: InputConfig,
    /// SPEC 6: the planners.
    pub autonomy: crate::autonomy::cost::AutonomyConfig,
    /// SPEC 7: the allocation rule.
    pub allocation: AllocationConfig,
    /// SPEC 5: learning.
    pub learning: LearningConfig,
    /// SPEC 8: the study protocol.
    pub protocol: crate::study::protocol::ProtocolConfig,
    /// The simulated participants of `mbsc study`.
    pub population: crate::study::participant::PopulationConfig,
    /// The scripted `human`, `noisy` and `laggy` pilots.
    pub pilots: crate::input::impaired::PilotsConfig,
}

/// SPEC 7: how MDA decides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct AllocationConfig {
    /// `per-axis` (the authors' code, SPEC 7's default) or `inner-product` (the paper's printed
    /// Algorithm 1, for comparison).
    pub rule: crate::allocation::mda::MdaRule,
}

/// How the Online condition's naive model starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum OnlineStart {
    /// Every entry of K drawn from U[0, 1) (the paper).
    Uniform,
    /// Every entry of K set to this value (the authors' code: 0.1).
    Constant(f64),
}

/// SPEC 5: the data filter and the online learner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearningConfig {
    /// A transition with |dx1| + |dx2| >= this many metres is a reset and is skipped (0.3).
    pub reset_jump: f64,
    /// The Online condition's starting model (the paper: uniform).
    pub online_start: OnlineStart,
    /// The online learner recomputes its inverse exactly every this many samples (0: never).
    pub online_refresh_every: u64,
}

impl Default for LearningConfig {
    fn default() -> Self {
        Self {
            reset_jump: 0.3,
            online_start: OnlineStart::Uniform,
            online_refresh_every: crate::learning::koopman::ONLINE_REFRESH_EVERY,
        }
    }
}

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
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            dt: 1.0 / 50.0,
            solver_iterations: 8,
            pgs_iterations: 2,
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

/// SPEC 3: when a trial is a success.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SuccessConfig {
    /// Distance of the hull's centre to the goal (< 0.9 m).
    pub max_distance: f64,
    /// |vx| bound (paper 1.0 m/s; the code used 1.5).
    pub max_vx: f64,
    /// |vy| bound (1.0 m/s).
    pub max_vy: f64,
    /// |angular velocity| bound (0.3 rad/s).
    pub max_angular_velocity: f64,
    /// "Upright": |angle| below this (the paper gives no number; we use 0.2 rad, about 11.5 deg).
    pub max_tilt: f64,
}

impl Default for SuccessConfig {
    fn default() -> Self {
        Self {
            max_distance: 0.9,
            max_vx: 1.0,
            max_vy: 1.0,
            max_angular_velocity: 0.3,
            max_tilt: 0.2,
        }
    }
}

/// SPEC 3: the failure rules that are options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrialConfig {
    /// The code ends a trial as a failure on any leg contact (true).
    pub leg_contact_ends_trial: bool,
    /// Not in the study: end a trial after this many recorded ticks (outcome `timeout`).
    pub timeout_ticks: Option<u32>,
}

impl Default for TrialConfig {
    fn default() -> Self {
        Self {
            leg_contact_ends_trial: true,
            timeout_ticks: None,
        }
    }
}

/// SPEC 2: wall-clock pacing of control ticks in the game (headless runs ignore it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimingConfig {
    /// Control ticks per second of wall-clock time: 10 in the study (simulated time runs at
    /// 0.2x), 50 in the real-time preset.
    pub ticks_per_second: f64,
}

impl Default for TimingConfig {
    fn default() -> Self {
        Self {
            ticks_per_second: 10.0,
        }
    }
}

/// Which hand holds the main-thruster stick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Hand {
    Left,
    #[default]
    Right,
}

/// SPEC 4: the gamepad mapping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputConfig {
    /// The dominant hand's stick (vertical axis) drives the main engine (right).
    pub dominant_hand: Hand,
    /// The study's side-axis inversion (true). The study read the pad through ROS `joy`, whose
    /// horizontal axes are positive to the left, and inverted them: pushing the stick left fired
    /// the left engine (u2 < 0). `true` reproduces that; `false` flips the side axis.
    pub invert_side_axis: bool,
    /// Stick values with |v| below this are read as 0; above it the range is rescaled to [0, 1].
    pub dead_zone: f64,
}

impl Default for InputConfig {
    fn default() -> Self {
        Self {
            dominant_hand: Hand::Right,
            invert_side_axis: true,
            dead_zone: 0.05,
        }
    }
}

/// A scene file that could not be used.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError(pub String);

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ConfigError {}

impl SceneConfig {
    /// The real-time preset: 50 control ticks per second of wall time.
    pub fn realtime() -> Self {
        Self {
            timing: TimingConfig {
                ticks_per_second: 50.0,
            },
            ..Self::default()
        }
    }

    /// Parse RON text; `origin` names the source in messages.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let cfg: SceneConfig = ron::Options::default()
            .from_str(text)
            .map_err(|e| ConfigError(format!("{origin}: {e}")))?;
        cfg.validate()
            .map_err(|e| ConfigError(format!("{origin}: {e}")))?;
        Ok(cfg)
    }

    /// Load and validate a scene file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError(format!("cannot read scene file {}: {e}", path.display())))?;
        Self::from_ron_str(&text, &path.display().to_string())
    }

    /// The scene as RON text (what `scenes/study.ron` holds).
    pub fn to_ron_string(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default().struct_names(false))
            .expect("a scene always serialises")
    }

    /// Check every value against its range; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut c = Checker::default();
        let w = &self.world;
        c.positive("world.scale", w.scale);
        c.positive("world.width", w.width);
        c.positive("world.height", w.height);
        c.finite("world.gravity", w.gravity);
        c.check(
            "world.terrain_chunks",
            w.terrain_chunks >= 3,
            "must be at least 3",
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

        let l = &self.lander;
        c.check(
            "lander.hull_vertices_px",
            l.hull_vertices_px.len() >= 3 && polygon_area(&l.hull_vertices_px) > 0.0,
            "must be a counter-clockwise polygon of at least 3 vertices",
            l.hull_vertices_px.len(),
        );
        c.positive("lander.hull_density", l.hull_density);
        c.non_negative("lander.hull_friction", l.hull_friction);
        c.fraction("lander.hull_restitution", l.hull_restitution);
        c.positive("lander.leg_half_extents_px.0", l.leg_half_extents_px.0);
        c.positive("lander.leg_half_extents_px.1", l.leg_half_extents_px.1);
        c.positive("lander.leg_density", l.leg_density);
        c.non_negative("lander.leg_friction", l.leg_friction);
        c.fraction("lander.leg_restitution", l.leg_restitution);
        c.finite("lander.leg_away_px", l.leg_away_px);
        c.finite("lander.leg_down_px", l.leg_down_px);
        c.finite("lander.leg_angle", l.leg_angle);
        c.non_negative("lander.leg_motor_torque", l.leg_motor_torque);
        c.finite("lander.leg_motor_speed", l.leg_motor_speed);
        c.check(
            "lander.left_leg_limits",
            l.left_leg_limits.0 <= l.left_leg_limits.1,
            "must be (lower, upper) with lower <= upper",
            format!("{:?}", l.left_leg_limits),
        );

        let e = &self.engines;
        c.non_negative("engines.main_power", e.main_power);
        c.non_negative("engines.side_power", e.side_power);
        c.finite("engines.main_offset_px", e.main_offset_px);
        c.finite("engines.side_away_px", e.side_away_px);
        c.finite("engines.side_height_px", e.side_height_px);
        c.finite("engines.side_tip_px", e.side_tip_px);
        c.non_negative("engines.dispersion_px", e.dispersion_px);
        c.fraction("engines.side_threshold", e.side_threshold);

        let p = &self.physics;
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

        let s = &self.start;
        c.check(
            "start.position.0",
            s.position.0 > 0.0 && s.position.0 < w.width,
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

        let g = &self.goal;
        c.check(
            "goal.position.0",
            g.position.0 > 0.0 && g.position.0 < w.width,
            "must lie inside the world (0, width)",
            g.position.0,
        );
        c.positive("goal.position.1", g.position.1);
        c.positive("goal.radius", g.radius);

        let su = &self.success;
        c.positive("success.max_distance", su.max_distance);
        c.positive("success.max_vx", su.max_vx);
        c.positive("success.max_vy", su.max_vy);
        c.positive("success.max_angular_velocity", su.max_angular_velocity);
        c.positive("success.max_tilt", su.max_tilt);

        if let Some(t) = self.trial.timeout_ticks {
            c.check(
                "trial.timeout_ticks",
                t >= 1,
                "must be at least 1 when given",
                t,
            );
        }
        let t = &self.timing;
        c.check(
            "timing.ticks_per_second",
            t.ticks_per_second >= 1.0 && t.ticks_per_second <= 1000.0,
            "must be in [1, 1000]",
            t.ticks_per_second,
        );
        c.check(
            "input.dead_zone",
            (0.0..0.95).contains(&self.input.dead_zone),
            "must be in [0, 0.95)",
            self.input.dead_zone,
        );

        let a = &self.autonomy;
        c.check(
            "autonomy.horizon",
            (2..=1000).contains(&a.horizon),
            "must be in 2..=1000",
            a.horizon,
        );
        for (name, w) in [
            ("autonomy.q", &a.q[..]),
            ("autonomy.q_terminal", &a.q_terminal[..]),
            ("autonomy.lqr_q", &a.lqr_q[..]),
        ] {
            c.check(
                name,
                w.iter().all(|v| v.is_finite() && *v >= 0.0),
                "must be finite weights >= 0",
                w,
            );
        }
        for (name, w) in [("autonomy.r", &a.r), ("autonomy.lqr_r", &a.lqr_r)] {
            c.check(
                name,
                w.iter().all(|v| v.is_finite() && *v > 0.0),
                "must be finite weights > 0",
                w,
            );
        }
        c.check(
            "autonomy.x_desired",
            a.x_desired.iter().all(|v| v.is_finite()),
            "must be finite",
            a.x_desired,
        );
        c.check(
            "autonomy.backtrack_base",
            a.backtrack_base > 0.0 && a.backtrack_base < 1.0,
            "must be in (0, 1)",
            a.backtrack_base,
        );
        c.check(
            "autonomy.backtrack_steps",
            (1..=60).contains(&a.backtrack_steps),
            "must be in 1..=60",
            a.backtrack_steps,
        );
        c.check(
            "autonomy.classic_lambda",
            a.classic_lambda.is_finite() && a.classic_lambda < 0.0,
            "must be < 0",
            a.classic_lambda,
        );
        c.positive("autonomy.classic_max_duration", a.classic_max_duration);
        c.check(
            "autonomy.classic_halvings",
            a.classic_halvings <= 20,
            "must be at most 20",
            a.classic_halvings,
        );
        c.positive("autonomy.lqr_tolerance", a.lqr_tolerance);
        c.check(
            "autonomy.lqr_max_iterations",
            a.lqr_max_iterations >= 1,
            "must be at least 1",
            a.lqr_max_iterations,
        );
        c.non_negative("autonomy.handover_radius", a.handover_radius);
        c.check(
            "autonomy.nonlinear_planner",
            a.nonlinear_planner != crate::autonomy::cost::PlannerKind::Lqr,
            "must be `sac` or `sac-classic` (the linear variant is the LQR one)",
            a.nonlinear_planner,
        );

        if let Err(e) = self.protocol.validate() {
            c.check("protocol", false, &e, "");
        }
        let l = &self.learning;
        c.positive("learning.reset_jump", l.reset_jump);
        if let OnlineStart::Constant(v) = l.online_start {
            c.finite("learning.online_start", v);
        }
        let pi = &self.pilots;
        c.human("pilots.human", &pi.human);
        c.human("population.centre", &self.population.centre);
        c.fraction("pilots.noisy_probability", pi.noisy_probability);
        c.fraction("pilots.laggy_probability", pi.laggy_probability);
        c.finish()
    }

    /// Pixels to metres.
    pub fn px(&self, v: f64) -> f64 {
        v / self.world.scale
    }
}

/// Shoelace area of a polygon (positive when counter-clockwise).
pub fn polygon_area(v: &[(f64, f64)]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f64>()
        / 2.0
}

/// Collects the first failed range check.
#[derive(Default)]
struct Checker {
    first: Option<String>,
}

impl Checker {
    fn check(&mut self, field: &str, ok: bool, rule: &str, got: impl fmt::Debug) {
        if !ok && self.first.is_none() {
            self.first = Some(format!("field `{field}` {rule} (got {got:?})"));
        }
    }
    fn finite(&mut self, field: &str, v: f64) {
        self.check(field, v.is_finite(), "must be a finite number", v);
    }
    fn positive(&mut self, field: &str, v: f64) {
        self.check(field, v.is_finite() && v > 0.0, "must be > 0", v);
    }
    fn non_negative(&mut self, field: &str, v: f64) {
        self.check(field, v.is_finite() && v >= 0.0, "must be >= 0", v);
    }
    fn fraction(&mut self, field: &str, v: f64) {
        self.check(field, (0.0..=1.0).contains(&v), "must be in [0, 1]", v);
    }
    fn human(&mut self, field: &str, h: &crate::input::impaired::HumanParams) {
        self.check(
            &format!("{field}.delay_ticks"),
            h.delay_ticks <= 600,
            "must be at most 600",
            h.delay_ticks,
        );
        self.positive(&format!("{field}.gain"), h.gain);
        self.fraction(&format!("{field}.motor_noise"), h.motor_noise);
        self.fraction(&format!("{field}.lapse"), h.lapse);
        self.fraction(&format!("{field}.learning_rate"), h.learning_rate);
    }
    fn finish(self) -> Result<(), ConfigError> {
        match self.first {
            None => Ok(()),
            Some(m) => Err(ConfigError(m)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_round_trips_through_ron() {
        let cfg = SceneConfig::default();
        let text = cfg.to_ron_string();
        assert_eq!(SceneConfig::from_ron_str(&text, "mem").unwrap(), cfg);
    }

    #[test]
    fn unknown_field_is_named() {
        let err = SceneConfig::from_ron_str("(engines: (main_powr: 13.0))", "x.ron").unwrap_err();
        assert!(err.0.contains("main_powr"), "{err}");
    }

    #[test]
    fn out_of_range_is_named() {
        let err = SceneConfig::from_ron_str("(physics: (dt: -0.5))", "x.ron").unwrap_err();
        assert!(err.0.contains("physics.dt"), "{err}");
        let err = SceneConfig::from_ron_str("(input: (dead_zone: 2.0))", "x.ron").unwrap_err();
        assert!(err.0.contains("input.dead_zone"), "{err}");
    }

    #[test]
    fn partial_file_keeps_defaults() {
        let cfg = SceneConfig::from_ron_str("(timing: (ticks_per_second: 50.0))", "x").unwrap();
        assert_eq!(cfg, SceneConfig::realtime());
    }

    #[test]
    fn hull_area_matches_box2d() {
        // 867 px^2 (a 34x10 box plus a 34..28 x 17 trapezoid).
        assert!((polygon_area(&LanderConfig::default().hull_vertices_px) - 867.0).abs() < 1e-9);
    }
}
