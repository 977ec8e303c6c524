//! Every allocation rule as a plain function of the tick's controls (SPEC 7's MDA and the rules
//! `mbsc compare` sets beside it; each rule's formula is documented on
//! [`AllocationRule`]'s variants).

use super::mda;
use crate::config::AllocationConfig;
use crate::config::AllocationRule;

/// What the rules may look at besides the two controls.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Context<'a> {
    /// The lander's distance to the goal (m): the confidence of `confidence-blend`.
    pub(crate) goal_distance: f64,
    /// `arbitration`'s candidates with their predicted costs over the planner's horizon.
    pub(crate) candidates: &'a [Candidate],
}

pub(crate) use crate::state::Candidate;

/// The applied control, and the per-axis flags the logs record as `admitted`: the axes MDA
/// let through under MDA's rules, the axes on which the two controls agree in sign under the
/// others.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Allocated {
    pub(crate) u: [f64; 2],
    pub(crate) admitted: [bool; 2],
}

/// `alpha u_a + (1 - alpha) u_h`.
pub(crate) fn blend(human: [f64; 2], autonomy: [f64; 2], alpha: f64) -> [f64; 2] {
    [0, 1].map(|i| alpha * autonomy[i] + (1.0 - alpha) * human[i])
}

/// Dragan and Srinivasa's distance confidence: `clamp(1 - d / D, 0, 1)`.
pub(crate) fn confidence(goal_distance: f64, full_distance: f64) -> f64 {
    (1.0 - goal_distance / full_distance).clamp(0.0, 1.0)
}

/// Reddy et al.'s arbitration for a continuous action: of the candidates whose cost is at most
/// `best + margin (worst - best)`, the one closest to the human's control (Euclidean; the first
/// listed on a tie). This is their rule `Q'(s, a) >= (1 - alpha) Q'(s, a*)` with the action
/// values shifted to start at 0 (`Q' = Q - min Q`), written in costs: `margin` is their
/// `alpha`, 0 the autonomy's best alone, 1 the human's always. `None` without a finite
/// candidate.
pub(crate) fn arbitrate(
    human: [f64; 2],
    candidates: &[Candidate],
    margin: f64,
) -> Option<[f64; 2]> {
    let finite = || candidates.iter().filter(|c| c.cost.is_finite());
    let best = finite().map(|c| c.cost).fold(f64::INFINITY, f64::min);
    let worst = finite().map(|c| c.cost).fold(f64::NEG_INFINITY, f64::max);
    if !best.is_finite() {
        return None;
    }
    let limit = best + margin * (worst - best);
    let dist = |u: [f64; 2]| (u[0] - human[0]).hypot(u[1] - human[1]);
    finite()
        .filter(|c| c.cost <= limit)
        .fold(None::<[f64; 2]>, |chosen, c| match chosen {
            Some(u) if dist(u) <= dist(c.u) => Some(u),
            _ => Some(c.u),
        })
}

/// `levels` values per axis, evenly from -1 to 1, every pair of them (main first).
pub(crate) fn candidate_grid(levels: usize) -> Vec<[f64; 2]> {
    let n = levels.max(2);
    let value = |k: usize| -1.0 + 2.0 * k as f64 / (n - 1) as f64;
    (0..n)
        .flat_map(|i| (0..n).map(move |j| [value(i), value(j)]))
        .collect()
}

/// The applied control under `cfg.rule`.
pub(crate) fn allocate(
    cfg: &AllocationConfig,
    human: [f64; 2],
    autonomy: [f64; 2],
    ctx: Context,
) -> Allocated {
    let agreed = mda::agree(human, autonomy);
    let u = match cfg.rule {
        AllocationRule::PerAxis | AllocationRule::InnerProduct => {
            let (u, admitted) = mda::allocate(cfg.rule, human, autonomy);
            return Allocated { u, admitted };
        }
        AllocationRule::Blend => blend(human, autonomy, cfg.blend_alpha),
        AllocationRule::ConfidenceBlend => blend(
            human,
            autonomy,
            confidence(ctx.goal_distance, cfg.confidence_distance),
        ),
        // Without candidates (none predicted) the autonomy's own control stands: it is the
        // best the planner found.
        AllocationRule::Arbitration => {
            arbitrate(human, ctx.candidates, cfg.arbitration_margin).unwrap_or(autonomy)
        }
        AllocationRule::AutonomyOnly => autonomy,
        AllocationRule::HumanOnly => human,
    };
    Allocated {
        u,
        admitted: agreed,
    }
}

/// The human's share of one tick's applied control: how much nearer the applied control is to
/// the human's than to the autonomy's, `|u - u_a| / (|u - u_h| + |u - u_a|)` (L1): 1 when the
/// human's control is applied, 0 when the autonomy's is, `1 - alpha` under a blend. `None`
/// when the two controls are equal (no conflict to share) or the applied control is neither's
/// and both are equally far.
pub(crate) fn human_share(human: [f64; 2], autonomy: [f64; 2], applied: [f64; 2]) -> Option<f64> {
    let l1 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() + (a[1] - b[1]).abs();
    if l1(human, autonomy) == 0.0 {
        return None;
    }
    let (to_h, to_a) = (l1(applied, human), l1(applied, autonomy));
    (to_h + to_a > 0.0).then(|| to_a / (to_h + to_a))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(rule: AllocationRule) -> AllocationConfig {
        AllocationConfig {
            rule,
            ..AllocationConfig::default()
        }
    }

    /// One recorded tick: trial 0, step 14 of `mbsc simulate --pilot human --condition online
    /// --trials 3 --seed 1`, where the two disagree on the side engine. Each rule against its
    /// formula worked by hand.
    #[test]
    fn each_rule_gives_its_formula_on_a_recorded_tick() {
        let h = [0.35745913, -0.8301059];
        let a = [0.9842854, 0.17658485];
        // The state's goal-relative (x, y) = (0.85916615, 6.4574966): 6.514402 m from the goal.
        let ctx = Context {
            goal_distance: 0.85916615f64.hypot(6.4574966),
            candidates: &[],
        };
        let near = |u: [f64; 2], want: [f64; 2]| {
            assert!(
                (u[0] - want[0]).abs() < 1e-6 && (u[1] - want[1]).abs() < 1e-6,
                "{u:?} against {want:?}"
            )
        };
        let run = |rule| allocate(&cfg(rule), h, a, ctx);
        // MDA per axis: main agrees (both > 0), side does not: the logged applied control.
        assert_eq!(run(AllocationRule::PerAxis).u, [0.35745913, 0.0]);
        assert_eq!(run(AllocationRule::PerAxis).admitted, [true, false]);
        // Inner product: 0.35746 * 0.98429 - 0.83011 * 0.17658 = 0.20526 >= 0: all passes.
        assert_eq!(run(AllocationRule::InnerProduct).u, h);
        assert_eq!(run(AllocationRule::InnerProduct).admitted, [true, true]);
        // Even blend: the mean, [0.670872, -0.326761].
        near(run(AllocationRule::Blend).u, [0.670872265, -0.326760525]);
        assert_eq!(run(AllocationRule::Blend).admitted, [true, false]);
        // Confidence at 6.514402 m of 10: alpha = 0.348560, [0.575946, -0.479214].
        near(
            run(AllocationRule::ConfidenceBlend).u,
            [0.575945591, -0.479213938],
        );
        assert_eq!(run(AllocationRule::AutonomyOnly).u, a);
        assert_eq!(run(AllocationRule::HumanOnly).u, h);
        // Arbitration without candidates keeps the autonomy's control.
        assert_eq!(run(AllocationRule::Arbitration).u, a);
        // With candidates: best 10, worst 13, margin 0.2: limit 10.6. Of the admissible
        // [1, 0.5] (cost 10, 1.477 from the human's) and [0.5, 0] (10.4, 0.842), [0.5, 0] is
        // nearer; [0.5, -1] (13, 0.222) is nearest but too costly.
        let candidates = [
            Candidate {
                u: [1.0, 0.5],
                cost: 10.0,
            },
            Candidate {
                u: [0.5, 0.0],
                cost: 10.4,
            },
            Candidate {
                u: [0.5, -1.0],
                cost: 13.0,
            },
        ];
        let ctx = Context {
            candidates: &candidates,
            ..ctx
        };
        assert_eq!(
            allocate(&cfg(AllocationRule::Arbitration), h, a, ctx).u,
            [0.5, 0.0]
        );
    }

    #[test]
    fn confidence_falls_with_the_distance() {
        assert_eq!(confidence(0.0, 10.0), 1.0);
        assert!((confidence(2.5, 10.0) - 0.75).abs() < 1e-12);
        assert_eq!(confidence(10.0, 10.0), 0.0);
        assert_eq!(confidence(30.0, 10.0), 0.0);
    }

    #[test]
    fn arbitration_passes_the_human_when_the_human_is_good_enough() {
        let h = [0.2, 0.2];
        let c = [
            Candidate { u: h, cost: 1.5 },
            Candidate {
                u: [1.0, 0.0],
                cost: 1.0,
            },
            Candidate {
                u: [-1.0, -1.0],
                cost: 6.0,
            },
        ];
        // The range is 5: the human's 0.5 above the best is a tenth of it.
        assert_eq!(arbitrate(h, &c, 0.1), Some(h));
        assert_eq!(arbitrate(h, &c, 0.09), Some([1.0, 0.0]));
        // 0: the best alone; 1: the human's (here a candidate) always.
        assert_eq!(arbitrate(h, &c, 0.0), Some([1.0, 0.0]));
        assert_eq!(arbitrate(h, &c, 1.0), Some(h));
        // Nothing finite: no choice.
        let nan = [Candidate {
            u: h,
            cost: f64::NAN,
        }];
        assert_eq!(arbitrate(h, &nan, 0.05), None);
    }

    #[test]
    fn the_grid_spans_the_square() {
        let g = candidate_grid(5);
        assert_eq!(g.len(), 25);
        assert_eq!(g[0], [-1.0, -1.0]);
        assert_eq!(g[24], [1.0, 1.0]);
        assert!(g.contains(&[0.0, 0.5]));
    }

    #[test]
    fn the_human_share_is_one_minus_alpha_under_a_blend() {
        let (h, a) = ([0.6, -1.0], [0.9, 0.4]);
        for alpha in [0.0, 0.25, 0.5, 1.0] {
            let u = blend(h, a, alpha);
            assert!((human_share(h, a, u).unwrap() - (1.0 - alpha)).abs() < 1e-12);
        }
        assert_eq!(human_share(h, h, h), None);
        // MDA blocking the side axis: |u - u_a| = 0.3 + 0.4, |u - u_h| = 1: 0.7 / 1.7.
        let s = human_share(h, a, [0.6, 0.0]).unwrap();
        assert!((s - 0.7 / 1.7).abs() < 1e-12);
    }
}
