//! The Koopman observables of SPEC section 5: `psi(x, u) = [psi_x(x); psi_u(x, u)]`.
//!
//! `psi_x = [x1..x6, 1]` (7 functions). `psi_u` is linear in `u` for both bases, so it is
//! written `psi_u(x, u) = D(x) u` with `D(x) = d psi_u / du`; the planners use the same `D`.

use crate::config::learning::{Basis, NS, NX};

impl Basis {
    /// Writes `psi(x, u)` into `out` (length [`Basis::len`]).
    pub fn eval(self, x: &[f64; NS], u: &[f64; 2], out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.len());
        out[..NS].copy_from_slice(x);
        out[NS] = 1.0;
        out[NX] = u[0];
        out[NX + 1] = u[1];
        if self == Basis::Nonlinear {
            for i in 0..NS {
                out[NX + 2 + i] = u[0] * x[i];
                out[NX + 8 + i] = u[1] * x[i];
            }
            let (s, c) = x[2].sin_cos();
            out[NX + 14] = u[0] * c;
            out[NX + 15] = u[0] * s;
            out[NX + 16] = u[1] * c;
            out[NX + 17] = u[1] * s;
        }
    }

    /// `psi(x, u)` as a new vector.
    pub fn psi(self, x: &[f64; NS], u: &[f64; 2]) -> Vec<f64> {
        let mut v = vec![0.0; self.len()];
        self.eval(x, u, &mut v);
        v
    }

    /// `d psi_u / du` at `x`: `input_len` rows, one column per input.
    pub fn input_jacobian(self, x: &[f64; NS]) -> Vec<[f64; 2]> {
        let mut d = vec![[0.0; 2]; self.input_len()];
        d[0] = [1.0, 0.0];
        d[1] = [0.0, 1.0];
        if self == Basis::Nonlinear {
            for i in 0..NS {
                d[2 + i] = [x[i], 0.0];
                d[8 + i] = [0.0, x[i]];
            }
            let (s, c) = x[2].sin_cos();
            d[14] = [c, 0.0];
            d[15] = [s, 0.0];
            d[16] = [0.0, c];
            d[17] = [0.0, s];
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_the_specs() {
        assert_eq!(Basis::Linear.len(), 9);
        assert_eq!(Basis::Nonlinear.len(), 25);
    }

    #[test]
    fn psi_u_is_the_jacobian_times_u() {
        let x = [0.3, -1.2, 0.4, 2.0, -0.5, 0.1];
        let u = [0.7, -0.4];
        for b in [Basis::Linear, Basis::Nonlinear] {
            let p = b.psi(&x, &u);
            assert_eq!(&p[..NS], &x);
            assert_eq!(p[NS], 1.0);
            let d = b.input_jacobian(&x);
            for (j, row) in d.iter().enumerate() {
                let v = row[0] * u[0] + row[1] * u[1];
                assert!((p[NX + j] - v).abs() < 1e-15, "{b} function {j}");
            }
        }
        let p = Basis::Nonlinear.psi(&x, &u);
        assert!((p[NX + 2 + 3] - 0.7 * 2.0).abs() < 1e-15);
        assert!((p[NX + 15] - 0.7 * 0.4f64.sin()).abs() < 1e-15);
    }
}
