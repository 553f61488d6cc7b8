//! Numerics: variable-step BDF2 coefficients and the block-tridiagonal linear solve.

use nalgebra::{Matrix4, Vector4};

/// Coefficients (a0, a1, a2) of the variable-step BDF2 derivative
/// y'(t_{n+1}) ~ (a0 y_{n+1} + a1 y_n + a2 y_{n-1}) / h_n, with omega = h_n / h_{n-1}:
/// a0 = (1 + 2 omega)/(1 + omega), a1 = -(1 + omega), a2 = omega^2/(1 + omega).
/// `omega = None` gives BDF1 (implicit Euler): (1, -1, 0). a0 + a1 + a2 = 0 in both cases.
/// Zero-stable for omega < 1 + sqrt(2); the driver keeps omega <= 2.
pub fn bdf_coefficients(omega: Option<f64>) -> (f64, f64, f64) {
    match omega {
        None => (1.0, -1.0, 0.0),
        Some(w) => ((1.0 + 2.0 * w) / (1.0 + w), -(1.0 + w), w * w / (1.0 + w)),
    }
}

/// A block-tridiagonal system with 4x4 blocks, rows i = 0..=n:
/// lower[i] x_{i-1} + diag[i] x_i + upper[i] x_{i+1} = rhs[i] (lower[0], upper[n] unused).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct BlockTridiag {
    pub lower: Vec<Matrix4<f64>>,
    pub diag: Vec<Matrix4<f64>>,
    pub upper: Vec<Matrix4<f64>>,
    pub rhs: Vec<Vector4<f64>>,
}

impl BlockTridiag {
    pub fn new(rows: usize) -> Self {
        BlockTridiag {
            lower: vec![Matrix4::zeros(); rows],
            diag: vec![Matrix4::zeros(); rows],
            upper: vec![Matrix4::zeros(); rows],
            rhs: vec![Vector4::zeros(); rows],
        }
    }

    pub fn rows(&self) -> usize {
        self.diag.len()
    }

    /// Zero all blocks and the right-hand side.
    pub fn clear(&mut self) {
        for i in 0..self.rows() {
            self.lower[i].fill(0.0);
            self.diag[i].fill(0.0);
            self.upper[i].fill(0.0);
            self.rhs[i].fill(0.0);
        }
    }

    /// Block Thomas algorithm (block LU without inter-block pivoting): factor, then solve for `rhs`.
    /// O(n) work. The solution is left in `rhs`. Returns false if a pivot block is singular or the
    /// result is not finite.
    pub fn solve_in_place(&mut self) -> bool {
        if !self.factor() {
            return false;
        }
        let mut b = std::mem::take(&mut self.rhs);
        let ok = self.solve_factored(&mut b);
        self.rhs = b;
        ok
    }

    /// Forward elimination of the matrix: diag[i] <- (diag[i] - lower[i] X_{i-1})^{-1},
    /// upper[i] <- X_i = diag[i] upper[i]; lower[i] is kept. Afterwards `solve_factored` solves for any
    /// right-hand side in 3 block mat-vecs a row. The 4x4 pivot blocks are inverted in closed form
    /// (cofactors; invariant under the very different row scales of the equations).
    pub fn factor(&mut self) -> bool {
        let n = self.rows();
        for i in 0..n {
            if i > 0 {
                let l = self.lower[i];
                let x = self.upper[i - 1];
                self.diag[i] -= l * x;
            }
            match self.diag[i].try_inverse() {
                Some(inv) => self.diag[i] = inv,
                None => return false,
            }
            if i + 1 < n {
                self.upper[i] = self.diag[i] * self.upper[i];
            }
        }
        self.diag.iter().all(|m| m.iter().all(|x| x.is_finite()))
    }

    /// Solve with the factors of [`BlockTridiag::factor`]; `b` (one vector a row) is overwritten by the solution.
    ///
    /// Both sweeps are a chain of dependent 4x4 mat-vecs (row i needs row i - 1, resp. i + 1), so
    /// their cost is the latency of that chain: the carried vector is kept in a local (registers)
    /// rather than re-read from `b`, which would put a store-to-load forwarding on the chain of every
    /// row. The arithmetic (and its order) is that of `b[i] -= lower[i] * b[i-1]; b[i] = diag[i] * b[i]`.
    pub fn solve_factored(&self, b: &mut [Vector4<f64>]) -> bool {
        let n = self.rows();
        assert_eq!(b.len(), n, "solve_factored: one right-hand side vector a row");
        if n == 0 {
            return true;
        }
        let mut prev = self.diag[0] * b[0];
        b[0] = prev;
        for ((bi, l), d) in b[1..].iter_mut().zip(&self.lower[1..]).zip(&self.diag[1..]) {
            prev = eliminate(l, d, &prev, bi);
            *bi = prev;
        }
        self.back_substitute(b).is_some()
    }

    /// The forward sweep of [`BlockTridiag::solve_factored`] for row `i` of `self.rhs`, rows 0..i
    /// having been swept: rhs_i <- diag[i] (rhs_i - lower[i] rhs_{i-1}), the same arithmetic. With it
    /// the forward sweep can follow the assembly row by row (`discrete::assemble_residual_forward`),
    /// where its latency chain overlaps the assembly's independent work.
    // inline(always): a call a row would keep the sweep from overlapping the assembly around it
    // (measured: ~3 us a step at n = 800, with inner_rows inlined too)
    #[inline(always)]
    pub fn forward_row(&mut self, i: usize) {
        self.rhs[i] =
            if i == 0 { self.diag[0] * self.rhs[0] } else { eliminate(&self.lower[i], &self.diag[i], &self.rhs[i - 1], &self.rhs[i]) };
    }

    /// The backward sweep of [`BlockTridiag::solve_factored`] on a forward-swept `b`
    /// (x_i = b_i - upper[i] x_{i+1}); `b` is overwritten by the solution. Returns its max-norm
    /// max_i |x_i|_inf, or None if it is not finite. Both are gathered in the sweep, off its latency
    /// chain (free, where two more passes over `b` were not): a component is finite iff x * 0 = 0
    /// (inf * 0 and NaN * 0 are NaN), and the max of finite values does not depend on the order.
    pub fn back_substitute(&self, b: &mut [Vector4<f64>]) -> Option<f64> {
        let n = self.rows();
        assert_eq!(b.len(), n, "back_substitute: one right-hand side vector a row");
        if n == 0 {
            return Some(0.0);
        }
        // componentwise max (a scalar max over the components would be a chain of four a row)
        let mut next = b[n - 1];
        let mut norm = next.abs();
        let mut nonfinite = next * 0.0;
        for (bi, u) in b[..n - 1].iter_mut().zip(&self.upper[..n - 1]).rev() {
            next = *bi - u * next;
            *bi = next;
            norm = norm.sup(&next.abs());
            nonfinite += next * 0.0;
        }
        (nonfinite == Vector4::zeros()).then(|| norm.max())
    }
}

/// One row of the forward sweep: diag (b - lower prev), with diag the inverted pivot block.
#[inline(always)]
fn eliminate(lower: &Matrix4<f64>, diag: &Matrix4<f64>, prev: &Vector4<f64>, b: &Vector4<f64>) -> Vector4<f64> {
    diag * (b - lower * prev)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn block_thomas_matches_dense_lu() {
        let n = 7;
        let mut sys = BlockTridiag::new(n);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for i in 0..n {
            for a in 0..4 {
                for b in 0..4 {
                    sys.lower[i][(a, b)] = rnd();
                    sys.upper[i][(a, b)] = rnd();
                    sys.diag[i][(a, b)] = rnd() + if a == b { 4.0 } else { 0.0 };
                }
                sys.rhs[i][a] = rnd();
            }
        }
        let mut dense = DMatrix::<f64>::zeros(4 * n, 4 * n);
        let mut b = nalgebra::DVector::<f64>::zeros(4 * n);
        for i in 0..n {
            for a in 0..4 {
                b[4 * i + a] = sys.rhs[i][a];
                for c in 0..4 {
                    dense[(4 * i + a, 4 * i + c)] = sys.diag[i][(a, c)];
                    if i > 0 {
                        dense[(4 * i + a, 4 * (i - 1) + c)] = sys.lower[i][(a, c)];
                    }
                    if i + 1 < n {
                        dense[(4 * i + a, 4 * (i + 1) + c)] = sys.upper[i][(a, c)];
                    }
                }
            }
        }
        let x = dense.lu().solve(&b).unwrap();
        assert!(sys.solve_in_place());
        for i in 0..n {
            for a in 0..4 {
                assert!((sys.rhs[i][a] - x[4 * i + a]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn forward_rows_and_back_substitution_are_the_solve_bit_for_bit() {
        let n = 9;
        let mut sys = BlockTridiag::new(n);
        for i in 0..n {
            for a in 0..4 {
                for b in 0..4 {
                    let v = ((7 * i + 3 * a + 5 * b) % 11) as f64 / 11.0 - 0.4;
                    sys.lower[i][(a, b)] = v;
                    sys.upper[i][(a, b)] = 0.5 * v;
                    sys.diag[i][(a, b)] = v + if a == b { 3.0 } else { 0.0 };
                }
                sys.rhs[i][a] = (i + a) as f64 * 0.37 - 1.0;
            }
        }
        assert!(sys.factor());
        let mut b = sys.rhs.clone();
        assert!(sys.solve_factored(&mut b));
        for i in 0..n {
            sys.forward_row(i);
        }
        let mut c = std::mem::take(&mut sys.rhs);
        let norm = sys.back_substitute(&mut c).unwrap();
        assert_eq!(b, c);
        assert_eq!(norm, c.iter().fold(0.0f64, |m, v| m.max(v.amax())));
        // a non-finite value anywhere is reported
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in [0, 4, n - 1] {
                let mut d = c.clone();
                d[i][2] = bad;
                assert!(sys.back_substitute(&mut d).is_none());
            }
        }
    }

    #[test]
    fn bdf2_is_exact_for_quadratics() {
        let w = 0.7;
        let (a0, a1, a2) = bdf_coefficients(Some(w));
        let (h, hp) = (0.3, 0.3 / w);
        let f = |t: f64| 2.0 + 3.0 * t - 1.5 * t * t;
        let df = |t: f64| 3.0 - 3.0 * t;
        let t1 = 1.0;
        let d = (a0 * f(t1) + a1 * f(t1 - h) + a2 * f(t1 - h - hp)) / h;
        assert!((d - df(t1)).abs() < 1e-12);
    }
}
