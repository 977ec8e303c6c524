//! Maxwell's Demon Algorithm (SPEC 7): the human's input passes only where it agrees with the
//! autonomy; the autonomy never adds input of its own.

use crate::config::allocation::AllocationRule;

/// The sign as -1, 0 or +1 (so that 0 agrees only with 0).
fn sign(v: f64) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// MDA's applied control and which axes of the human's input were admitted. `rule` must be
/// one of MDA's two rules; the others are not MDA's (see [`super::rules`]).
pub(crate) fn allocate(
    rule: AllocationRule,
    human: [f64; 2],
    autonomy: [f64; 2],
) -> ([f64; 2], [bool; 2]) {
    match rule {
        AllocationRule::InnerProduct => {
            let ok = human[0] * autonomy[0] + human[1] * autonomy[1] >= 0.0;
            (if ok { human } else { [0.0; 2] }, [ok; 2])
        }
        _ => {
            let ok = agree(human, autonomy);
            (
                [
                    if ok[0] { human[0] } else { 0.0 },
                    if ok[1] { human[1] } else { 0.0 },
                ],
                ok,
            )
        }
    }
}

/// The per-axis agreement test: the signs are equal (0 agrees only with 0). MDA's per-axis rule
/// admits exactly these axes; for the rules that are not MDA it is what the logs' `admitted`
/// columns and the agreement statistics record.
pub(crate) fn agree(human: [f64; 2], autonomy: [f64; 2]) -> [bool; 2] {
    [
        sign(human[0]) == sign(autonomy[0]),
        sign(human[1]) == sign(autonomy[1]),
    ]
}

/// Agreement counters: ticks seen and ticks admitted, per thruster (main, side).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Agreement {
    pub(crate) ticks: u64,
    pub(crate) admitted: [u64; 2],
}

impl Agreement {
    pub(crate) fn record(&mut self, admitted: [bool; 2]) {
        self.ticks += 1;
        for (c, a) in self.admitted.iter_mut().zip(admitted) {
            *c += u64::from(a);
        }
    }

    /// Share of ticks admitted, per thruster (NaN before any tick).
    #[cfg_attr(
        not(feature = "window"),
        allow(dead_code, reason = "the overlay (gui) draws it")
    )]
    pub(crate) fn share(&self) -> [f64; 2] {
        self.admitted.map(|a| a as f64 / self.ticks as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inner_product_truth_table() {
        let r = AllocationRule::InnerProduct;
        // Agreeing, orthogonal and opposed inputs.
        assert_eq!(
            allocate(r, [0.8, 0.0], [0.5, 0.0]),
            ([0.8, 0.0], [true, true])
        );
        assert_eq!(
            allocate(r, [0.8, 0.0], [0.0, 1.0]),
            ([0.8, 0.0], [true, true])
        );
        assert_eq!(
            allocate(r, [0.8, 0.0], [-0.5, 0.0]),
            ([0.0, 0.0], [false, false])
        );
        // One axis agrees, the other disagrees more: all blocked.
        assert_eq!(
            allocate(r, [0.2, 1.0], [1.0, -1.0]),
            ([0.0, 0.0], [false, false])
        );
        // One axis agrees more than the other disagrees: all pass, including the disagreeing axis.
        assert_eq!(
            allocate(r, [1.0, 0.2], [1.0, -1.0]),
            ([1.0, 0.2], [true, true])
        );
        // No human input: nothing to add, admitted.
        assert_eq!(
            allocate(r, [0.0, 0.0], [1.0, 1.0]),
            ([0.0, 0.0], [true, true])
        );
    }

    #[test]
    fn per_axis_truth_table() {
        let r = AllocationRule::PerAxis;
        assert_eq!(
            allocate(r, [0.8, -0.6], [0.1, -1.0]),
            ([0.8, -0.6], [true, true])
        );
        assert_eq!(
            allocate(r, [0.8, -0.6], [0.1, 1.0]),
            ([0.8, 0.0], [true, false])
        );
        assert_eq!(
            allocate(r, [-0.8, -0.6], [0.1, 1.0]),
            ([0.0, 0.0], [false, false])
        );
        // Zero only agrees with zero.
        assert_eq!(
            allocate(r, [0.5, 0.0], [0.0, 0.0]),
            ([0.0, 0.0], [false, true])
        );
        assert_eq!(
            allocate(r, [0.0, 0.0], [0.3, -0.3]),
            ([0.0, 0.0], [false, false])
        );
    }

    #[test]
    fn the_autonomy_never_adds_input() {
        for rule in [AllocationRule::InnerProduct, AllocationRule::PerAxis] {
            for h in [[0.3, -0.7], [-1.0, 1.0], [0.0, 0.5]] {
                for a in [[1.0, 1.0], [-1.0, 0.2], [0.0, 0.0]] {
                    let (u, _) = allocate(rule, h, a);
                    for i in 0..2 {
                        assert!(u[i] == h[i] || u[i] == 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn agreement_counts_per_thruster() {
        let mut a = Agreement::default();
        a.record([true, false]);
        a.record([true, true]);
        assert_eq!(a.share(), [1.0, 0.5]);
    }
}
