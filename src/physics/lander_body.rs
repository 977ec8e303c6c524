//! The lander's geometry and engines as plain functions of the scene (SPEC section 1).
//!
//! No Bevy or Rapier types: the Bevy plugin turns these numbers into bodies and impulses, and the
//! tests check the physics against them.

use crate::config::{SceneConfig, polygon_area};
use rand::RngExt;

use crate::state::StartDraw;
/// A point or vector in world metres.
pub use crate::state::V2;

/// One engine's push for one physics step: an impulse (N s) at a world point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineImpulse {
    pub impulse: V2,
    pub point: V2,
}

/// The dispersion pair `d0, d1 ~ U(-1, 1) * dispersion_px / scale` drawn once per tick and shared
/// by both engines, as the gym code does.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dispersion {
    pub d0: f64,
    pub d1: f64,
}

impl Dispersion {
    pub fn draw(cfg: &SceneConfig, rng: &mut impl rand::Rng) -> Self {
        let s = cfg.px(cfg.engines.dispersion_px);
        Self {
            d0: rng.random_range(-1.0..1.0) * s,
            d1: rng.random_range(-1.0..1.0) * s,
        }
    }
}

/// `tip = (sin a, cos a)`, `side = (-tip.y, tip.x)`.
pub fn tip_side(angle: f64) -> (V2, V2) {
    let tip = [angle.sin(), angle.cos()];
    (tip, [-tip[1], tip[0]])
}

/// Main engine power: fires only when `u1 > 0`, `m = (clip(u1, 0, 1) + 1) / 2` in [0.5, 1].
pub fn main_power(u1: f64) -> Option<f64> {
    (u1 > 0.0).then(|| (u1.clamp(0.0, 1.0) + 1.0) / 2.0)
}

/// Side engine: fires only when `|u2| > threshold`; returns `(dir, s)` with `dir = sign(u2)` and
/// `s = clip(|u2|, threshold, 1)`. `u2 < 0` fires the left engine, `u2 > 0` the right one.
pub fn side_power(u2: f64, threshold: f64) -> Option<(f64, f64)> {
    (u2.abs() > threshold).then(|| (u2.signum(), u2.abs().clamp(threshold, 1.0)))
}

/// The main engine's impulse `-P * m * o` at `pos + o` (SPEC 1), or `None` when it does not fire.
pub fn main_engine(
    cfg: &SceneConfig,
    pos: V2,
    angle: f64,
    u1: f64,
    d: Dispersion,
) -> Option<EngineImpulse> {
    let m = main_power(u1)?;
    let (tip, side) = tip_side(angle);
    let along = cfg.px(cfg.engines.main_offset_px) + 2.0 * d.d0;
    let o = [
        tip[0] * along + side[0] * d.d1,
        -tip[1] * along - side[1] * d.d1,
    ];
    let p = cfg.engines.main_power * m;
    Some(EngineImpulse {
        impulse: [-p * o[0], -p * o[1]],
        point: [pos[0] + o[0], pos[1] + o[1]],
    })
}

/// The side engine's impulse `-P * s * o` at `pos + o + (-tip.x * 17/30, tip.y * 14/30)` (SPEC 1).
pub fn side_engine(
    cfg: &SceneConfig,
    pos: V2,
    angle: f64,
    u2: f64,
    d: Dispersion,
) -> Option<EngineImpulse> {
    let e = &cfg.engines;
    let (dir, s) = side_power(u2, e.side_threshold)?;
    let (tip, side) = tip_side(angle);
    let lateral = 3.0 * d.d1 + dir * cfg.px(e.side_away_px);
    let o = [
        tip[0] * d.d0 + side[0] * lateral,
        -tip[1] * d.d0 - side[1] * lateral,
    ];
    let p = e.side_power * s;
    Some(EngineImpulse {
        impulse: [-p * o[0], -p * o[1]],
        point: [
            pos[0] + o[0] - tip[0] * cfg.px(e.side_tip_px),
            pos[1] + o[1] + tip[1] * cfg.px(e.side_height_px),
        ],
    })
}

/// Hull polygon in metres (body frame).
pub fn hull_vertices(cfg: &SceneConfig) -> Vec<V2> {
    cfg.lander
        .hull_vertices_px
        .iter()
        .map(|&(x, y)| [cfg.px(x), cfg.px(y)])
        .collect()
}

/// Hull area in m^2.
pub fn hull_area(cfg: &SceneConfig) -> f64 {
    polygon_area(&cfg.lander.hull_vertices_px) / (cfg.world.scale * cfg.world.scale)
}

/// Hull mass as Box2D computes it (density * area).
pub fn hull_mass(cfg: &SceneConfig) -> f64 {
    cfg.lander.hull_density * hull_area(cfg)
}

/// Mass of one leg (density * box area).
pub fn leg_mass(cfg: &SceneConfig) -> f64 {
    let (hx, hy) = cfg.lander.leg_half_extents_px;
    cfg.lander.leg_density * 4.0 * cfg.px(hx) * cfg.px(hy)
}

/// Hull and both legs: the mass an impulse on the jointed lander accelerates.
pub fn lander_mass(cfg: &SceneConfig) -> f64 {
    hull_mass(cfg) + 2.0 * leg_mass(cfg)
}

/// The hull polygon's centroid in the body frame (its centre of mass), metres.
pub fn hull_centroid(cfg: &SceneConfig) -> V2 {
    let v = hull_vertices(cfg);
    let n = v.len();
    let (mut cx, mut cy, mut a2) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (v[i], v[(i + 1) % n]);
        let cross = p[0] * q[1] - q[0] * p[1];
        a2 += cross;
        cx += (p[0] + q[0]) * cross;
        cy += (p[1] + q[1]) * cross;
    }
    [cx / (3.0 * a2), cy / (3.0 * a2)]
}

/// Rotate a body-frame vector by `angle`.
pub fn rotate(v: V2, angle: f64) -> V2 {
    let (s, c) = angle.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// Leg `i` (-1 or +1): where its centre sits when the joint is at rest, its angle, its joint
/// anchors (on the hull, on the leg) and its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegLayout {
    pub i: f64,
    pub center: V2,
    pub angle: f64,
    pub anchor_hull: V2,
    pub anchor_leg: V2,
    pub limits: (f64, f64),
    pub motor_speed: f64,
}

/// The leg of side `i` for a hull at `pos` with angle `hull_angle`. SPEC 1 places the legs at
/// `(x0 - i*20/30, y0)` with angle `i * 0.05`; Box2D's joint then pulls them onto the anchor
/// and its limit swings them out to the splayed angle within the first few steps. We place them
/// where the joint already holds: the leg's anchor `(i*20/30, 18/30)` on the hull's origin, at
/// the splayed limit. (Rapier's correction of a violated limit is not momentum-conserving, so the
/// swing-out would leave the hull spinning.)
pub fn leg_layout(cfg: &SceneConfig, pos: V2, hull_angle: f64, i: f64) -> LegLayout {
    let l = &cfg.lander;
    let limits = if i < 0.0 {
        l.left_leg_limits
    } else {
        (-l.left_leg_limits.1, -l.left_leg_limits.0)
    };
    // The joint angle is measured from the rest angle i * 0.05 (Box2D's reference angle).
    let splayed = if i < 0.0 { limits.0 } else { limits.1 };
    let angle = hull_angle + i * l.leg_angle + splayed;
    let anchor_leg = [i * cfg.px(l.leg_away_px), cfg.px(l.leg_down_px)];
    let off = rotate(anchor_leg, angle);
    LegLayout {
        i,
        center: [pos[0] - off[0], pos[1] - off[1]],
        angle,
        anchor_hull: [0.0, 0.0],
        anchor_leg,
        limits,
        motor_speed: l.leg_motor_speed * i,
    }
}

/// Where leg `i` sits in the hull's body frame when its joint holds it at the splayed limit:
/// its centre and angle.
pub fn leg_on_hull(cfg: &SceneConfig, i: f64) -> (V2, f64) {
    let leg = leg_layout(cfg, [0.0, 0.0], 0.0, i);
    (leg.center, leg.angle)
}

/// The centre of mass, in the hull's body frame, of the hull and both legs held at their
/// splayed limits (the rigid lander's, [`crate::config::LegModel::Rigid`]).
pub fn lander_center_of_mass(cfg: &SceneConfig) -> V2 {
    let (mh, ml) = (hull_mass(cfg), leg_mass(cfg));
    let c = hull_centroid(cfg);
    let (mut x, mut y) = (mh * c[0], mh * c[1]);
    for i in [-1.0, 1.0] {
        let (p, _) = leg_on_hull(cfg, i);
        x += ml * p[0];
        y += ml * p[1];
    }
    let m = mh + 2.0 * ml;
    [x / m, y / m]
}

/// The centre of mass of the hull's rigid body in its body frame: the whole lander's when the
/// legs are part of it, the hull polygon's when they are bodies of their own.
pub fn body_center_of_mass(cfg: &SceneConfig) -> V2 {
    match cfg.physics.legs {
        crate::config::LegModel::Rigid => lander_center_of_mass(cfg),
        crate::config::LegModel::Jointed => hull_centroid(cfg),
    }
}

/// The two points of the hull's rigid body that the tick needs, in its body frame: the hull
/// polygon's centroid (where Box2D's hull body has its centre) and the body's centre of mass.
/// Computed once per trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFrame {
    pub hull_centroid: V2,
    pub center_of_mass: V2,
}

impl BodyFrame {
    pub fn of(cfg: &SceneConfig) -> Self {
        Self {
            hull_centroid: hull_centroid(cfg),
            center_of_mass: body_center_of_mass(cfg),
        }
    }

    /// The velocity of the hull polygon's centroid (what Box2D reports as the hull's velocity),
    /// from the body's centre-of-mass velocity `v`, its angular velocity `w` and `angle`.
    pub fn hull_centroid_velocity(&self, v: V2, w: f64, angle: f64) -> V2 {
        let (h, b) = (self.hull_centroid, self.center_of_mass);
        let r = rotate([h[0] - b[0], h[1] - b[1]], angle);
        [v[0] - w * r[1], v[1] + w * r[0]]
    }
}

/// The terrain surface: `chunks` points `(cx[i], y[i])` (SPEC 1), drawn from `rng`.
pub fn terrain_points(cfg: &SceneConfig, rng: &mut impl rand::Rng) -> Vec<V2> {
    let w = &cfg.world;
    let n = w.terrain_chunks;
    let mut h: Vec<f64> = (0..=n)
        .map(|_| rng.random_range(0.0..1.0) * w.height * w.terrain_max_fraction)
        .collect();
    for hi in h.iter_mut().take(w.helipad_last + 1).skip(w.helipad_first) {
        *hi = w.height * w.helipad_fraction;
    }
    (0..n)
        .map(|i| {
            let prev = if i == 0 { h[n] } else { h[i - 1] };
            let x = i as f64 * w.width / (n - 1) as f64;
            [x, w.terrain_smoothing * (prev + h[i] + h[i + 1])]
        })
        .collect()
}

/// Draw the start (after the terrain, from the same trial stream): position noise on x then y,
/// the angle, then the force on x then y.
pub fn draw_start(cfg: &SceneConfig, rng: &mut impl rand::Rng) -> StartDraw {
    use crate::config::StartNoise;
    let s = &cfg.start;
    let mut noise = || match s.noise {
        StartNoise::Gaussian(sd) => gaussian(rng) * sd,
        StartNoise::Uniform(h) => rng.random_range(-1.0..=1.0) * h,
    };
    let position = [s.position.0 + noise(), s.position.1 + noise()];
    let a = s.angle_half_range;
    let angle = if a > 0.0 {
        rng.random_range(-a..a)
    } else {
        0.0
    };
    let f = s.force_half_range;
    let force = if f > 0.0 {
        [rng.random_range(-f..f), rng.random_range(-f..f)]
    } else {
        [0.0, 0.0]
    };
    StartDraw {
        position,
        angle,
        force,
    }
}

/// One standard normal draw.
fn gaussian(rng: &mut impl rand::Rng) -> f64 {
    use rand_distr::{Distribution, StandardNormal};
    StandardNormal.sample(rng)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn cfg() -> SceneConfig {
        SceneConfig::default()
    }

    #[test]
    fn masses_are_density_times_area() {
        let c = cfg();
        assert!((hull_mass(&c) - 5.0 * 867.0 / 900.0).abs() < 1e-12);
        assert!((leg_mass(&c) - 64.0 / 900.0).abs() < 1e-12);
    }

    #[test]
    fn main_engine_pushes_up_when_upright() {
        let c = cfg();
        let imp = main_engine(&c, [10.0, 10.0], 0.0, 1.0, Dispersion::default()).unwrap();
        assert!((imp.impulse[1] - 13.0 * 4.0 / 30.0).abs() < 1e-12);
        assert!(imp.impulse[0].abs() < 1e-12);
        assert!(imp.point[1] < 10.0, "fires below the hull origin");
        assert!(main_engine(&c, [0.0, 0.0], 0.0, 0.0, Dispersion::default()).is_none());
        assert!(main_engine(&c, [0.0, 0.0], 0.0, -0.5, Dispersion::default()).is_none());
        // minimum power is one half
        let low = main_engine(&c, [0.0, 0.0], 0.0, 1e-9, Dispersion::default()).unwrap();
        assert!((low.impulse[1] - 0.5 * 13.0 * 4.0 / 30.0).abs() < 1e-9);
    }

    #[test]
    fn side_engine_threshold_and_direction() {
        let c = cfg();
        let d = Dispersion::default();
        assert!(side_engine(&c, [0.0, 0.0], 0.0, 0.5, d).is_none());
        let r = side_engine(&c, [0.0, 0.0], 0.0, 1.0, d).unwrap();
        let l = side_engine(&c, [0.0, 0.0], 0.0, -1.0, d).unwrap();
        // u2 > 0 pushes +x above the centre of mass: clockwise torque.
        let com = hull_centroid(&c);
        let torque = |e: EngineImpulse| {
            (e.point[0] - com[0]) * e.impulse[1] - (e.point[1] - com[1]) * e.impulse[0]
        };
        assert!(r.impulse[0] > 0.0 && torque(r) < 0.0);
        assert!(l.impulse[0] < 0.0 && torque(l) > 0.0);
        assert!((r.impulse[0] - 0.6 * 12.0 / 30.0).abs() < 1e-12);
    }

    #[test]
    fn terrain_has_flat_helipad_and_is_seeded() {
        let c = cfg();
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let pa = terrain_points(&c, &mut a);
        assert_eq!(pa, terrain_points(&c, &mut b));
        assert_eq!(pa.len(), 11);
        let pad = 0.33 * 3.0 * c.world.height / 4.0;
        for p in &pa[4..=6] {
            assert!((p[1] - pad).abs() < 1e-12);
        }
        assert!((pa[10][0] - 20.0).abs() < 1e-12);
    }

    #[test]
    fn leg_layout_satisfies_joint() {
        let c = cfg();
        for i in [-1.0, 1.0] {
            let leg = leg_layout(&c, [10.0, 13.3], 0.02, i);
            let anchor = rotate(leg.anchor_leg, leg.angle);
            assert!((leg.center[0] + anchor[0] - 10.0).abs() < 1e-12);
            assert!((leg.center[1] + anchor[1] - 13.3).abs() < 1e-12);
        }
        assert_eq!(leg_layout(&c, [0.0, 0.0], 0.0, 1.0).limits, (-0.9, -0.4));
    }

    #[test]
    fn the_rigid_landers_centre_of_mass_lies_below_the_hulls_on_its_axis() {
        let c = cfg();
        let (h, l) = (hull_centroid(&c), lander_center_of_mass(&c));
        // The legs are mirror images: the centre stays on the axis, pulled down towards them.
        assert!(l[0].abs() < 1e-12 && h[0].abs() < 1e-12);
        let (leg, _) = leg_on_hull(&c, 1.0);
        let m = lander_mass(&c);
        let want = (hull_mass(&c) * h[1] + 2.0 * leg_mass(&c) * leg[1]) / m;
        assert!((l[1] - want).abs() < 1e-12 && l[1] < h[1], "{l:?} {h:?}");
    }

    #[test]
    fn the_hull_centroid_moves_with_the_spin_about_the_bodys_centre() {
        let c = cfg();
        // No spin: the body's velocity. Spinning counter-clockwise about a centre below the
        // hull's centroid moves the centroid to the left.
        let f = BodyFrame::of(&c);
        assert_eq!(f.hull_centroid_velocity([1.0, 2.0], 0.0, 0.3), [1.0, 2.0]);
        let v = f.hull_centroid_velocity([0.0, 0.0], 1.0, 0.0);
        let d = hull_centroid(&c)[1] - lander_center_of_mass(&c)[1];
        assert!((v[0] + d).abs() < 1e-12 && v[1].abs() < 1e-12, "{v:?}");
        let mut j = cfg();
        j.physics.legs = crate::config::LegModel::Jointed;
        let f = BodyFrame::of(&j);
        assert_eq!(f.hull_centroid_velocity([0.0, 0.0], 1.0, 0.0), [0.0, 0.0]);
    }
}
