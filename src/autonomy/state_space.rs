//! The Koopman model as the planners see it (SPEC 5, "Linearisation").
//!
//! With `M = K^T`: `z' = Kx z + Ku psi_u(x, u)` for the lifted state `z = psi_x = [x; 1]`.
//! `psi_u` is linear in `u` (`psi_u = D(x) u`), so `z' = A z + B(x) u` with `A = Kx` and
//! `B(x) = Ku D(x) = B0 + sum_i x_i Bx_i + cos(x3) Bc + sin(x3) Bs`; the linear basis has only
//! `B0`. Fixed-size matrices keep one planner step allocation-free.

use crate::config::Basis;
use crate::config::learning::NS;
use crate::config::learning::NX;
use crate::learning::koopman::Koopman;
use nalgebra::{SMatrix, SVector};

pub(crate) type Vec7 = SVector<f64, NX>;
pub(crate) type Mat7 = SMatrix<f64, NX, NX>;
pub(crate) type Mat72 = SMatrix<f64, NX, 2>;

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct StateSpace {
    pub(crate) a: Mat7,
    /// `A^T`, kept for the adjoint's backward pass.
    pub(crate) at: Mat7,
    pub(crate) b0: Mat72,
    pub(crate) bx: [Mat72; NS],
    pub(crate) bc: Mat72,
    pub(crate) bs: Mat72,
    pub(crate) nonlinear: bool,
}

impl StateSpace {
    pub(crate) fn from_koopman(m: &Koopman) -> Self {
        let (kx, ku) = m.state_space();
        let a = Mat7::from_fn(|i, j| kx[(i, j)]);
        let at = a.transpose();
        let col =
            |c0: usize, c1: usize| Mat72::from_fn(|i, j| ku[(i, if j == 0 { c0 } else { c1 })]);
        match m.basis {
            Basis::Linear => Self {
                a,
                at,
                b0: col(0, 1),
                bx: [Mat72::zeros(); NS],
                bc: Mat72::zeros(),
                bs: Mat72::zeros(),
                nonlinear: false,
            },
            Basis::Nonlinear => Self {
                a,
                at,
                b0: col(0, 1),
                bx: std::array::from_fn(|i| col(2 + i, 8 + i)),
                bc: col(14, 16),
                bs: col(15, 17),
                nonlinear: true,
            },
        }
    }

    /// `B(x)` at lifted state `z`.
    #[inline]
    pub(crate) fn b(&self, z: &Vec7) -> Mat72 {
        if !self.nonlinear {
            return self.b0;
        }
        let mut b = self.b0;
        for i in 0..NS {
            b += self.bx[i] * z[i];
        }
        let (s, c) = z[2].sin_cos();
        b + self.bc * c + self.bs * s
    }

    /// One tick: `z' = A z + B(z) u`; also returns `B(z)`.
    #[inline]
    pub(crate) fn step(&self, z: &Vec7, u: &[f64; 2]) -> (Vec7, Mat72) {
        let b = self.b(z);
        (Self::next(&(self.a * z), &b, u), b)
    }

    /// `z' = (A z) + B u` from `A z` and `B = B(z)` already computed: the same numbers as
    /// [`StateSpace::step`], for a caller that keeps them.
    #[inline]
    pub(crate) fn next(az: &Vec7, b: &Mat72, u: &[f64; 2]) -> Vec7 {
        az + b * nalgebra::Vector2::new(u[0], u[1])
    }
}

/// `[x; 1]`.
pub(crate) fn lift(x: &[f64; NS]) -> Vec7 {
    Vec7::from_fn(|i, _| if i < NS { x[i] } else { 1.0 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn step_matches_the_koopman_prediction() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for basis in [Basis::Linear, Basis::Nonlinear] {
            let m = Koopman::naive(basis, &mut rng);
            let ss = StateSpace::from_koopman(&m);
            let x = [0.4, -1.0, 0.3, 0.2, -0.7, 0.05];
            let u = [0.6, -0.9];
            let mut scratch = vec![0.0; basis.len()];
            basis.eval(&x, &u, &mut scratch);
            let want = m.predict_psi_x(&scratch);
            let (z, _) = ss.step(&lift(&x), &u);
            for i in 0..NX {
                assert!(
                    (z[i] - want[i]).abs() < 1e-12,
                    "{basis} {i}: {} vs {}",
                    z[i],
                    want[i]
                );
            }
        }
    }
}
