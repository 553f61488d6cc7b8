//! The numerics of the coupling, apart from the FMI calls: the derivative estimate of an exchanged
//! signal from its past values, the scale a coupling error is measured against, and the
//! accelerators of the iterative algorithm (Aitken's dynamic relaxation and the interface
//! quasi-Newton method IQN-ILS of Degroote, Bathe and Vierendeels 2009, as in preCICE).
//!
//! docs/cosim.md says which to use when and what they were measured to give.

use nalgebra::{DMatrix, DVector};

/// How `iterative` updates the values it iterates on between two sweeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Acceleration {
    /// Plain fixed point: the next iterate is what the sweep produced.
    None,
    /// Aitken's dynamic under-relaxation (one factor for all values, from the last two residuals).
    Aitken,
    /// Interface quasi-Newton, inverse Jacobian from least squares over the residual differences
    /// (IQN-ILS), with the columns of the last steps reused.
    IqnIls,
}

impl Acceleration {
    pub fn name(self) -> &'static str {
        match self {
            Acceleration::None => "none",
            Acceleration::Aitken => "aitken",
            Acceleration::IqnIls => "iqn-ils",
        }
    }
}

/// The slope at the newest of three points of a signal from its values `y0` (now), `y1` (one step
/// `h1` before) and `y2` (`h2` before that): the second-order backward difference; first-order
/// with two points (`y2` None); 0 with one.
pub fn backward_slope(y0: f64, y1: Option<(f64, f64)>, y2: Option<(f64, f64)>) -> f64 {
    match (y1, y2) {
        (Some((y1, h1)), Some((y2, h2))) if h1 > 0.0 && h2 > 0.0 => {
            let s = h1 + h2;
            (2.0 * h1 + h2) / (h1 * s) * y0 - s / (h1 * h2) * y1 + h1 / (h2 * s) * y2
        }
        (Some((y1, h1)), _) if h1 > 0.0 => (y0 - y1) / h1,
        _ => 0.0,
    }
}

/// The running range of one exchanged signal, for relative coupling errors.
#[derive(Clone, Copy, Debug)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

impl Range {
    pub fn new(v: f64) -> Self {
        Range { min: v, max: v }
    }
    pub fn add(&mut self, v: f64) {
        if v.is_finite() {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
        }
    }
    /// The scale an error of this signal is measured against: its range so far or its largest
    /// magnitude so far, whichever is larger (so the first steps of a run, when the range is
    /// still small, do not inflate the relative error); 0 for a signal that has been 0 throughout.
    pub fn scale(&self) -> f64 {
        let peak = self.max.abs().max(self.min.abs());
        (self.max - self.min).max(peak)
    }

    /// [`Range::scale`], at least `nominal` (the FMI `nominal` of the signal, when declared).
    pub fn scale_with(&self, nominal: Option<f64>) -> f64 {
        self.scale().max(nominal.unwrap_or(0.0))
    }
}

/// The fixed-point accelerator of one run: takes the iterate x_k and the sweep's result
/// H(x_k), both scaled to O(1), and gives x_{k+1}.
pub struct Accelerator {
    kind: Acceleration,
    /// Aitken's factor of the last iteration.
    omega: f64,
    /// The residual and the sweep result of the previous iteration of this step.
    last: Option<(DVector<f64>, DVector<f64>)>,
    /// IQN-ILS columns: differences of residuals (V) and of sweep results (W), newest first,
    /// over this step and the last `reuse` steps.
    v: Vec<DVector<f64>>,
    w: Vec<DVector<f64>>,
    /// How many columns each of the steps in `v` contributed, newest step first.
    per_step: Vec<usize>,
    reuse: usize,
}

/// The first relaxation factor (Aitken's start; IQN-ILS's first step without columns).
const OMEGA0: f64 = 0.5;

impl Accelerator {
    pub fn new(kind: Acceleration, reuse: usize) -> Self {
        Accelerator { kind, omega: OMEGA0, last: None, v: Vec::new(), w: Vec::new(), per_step: Vec::new(), reuse }
    }

    /// A new time step: the iteration history of the last one is kept only as IQN-ILS's reused
    /// columns.
    pub fn new_step(&mut self) {
        self.last = None;
        self.omega = OMEGA0;
        self.per_step.insert(0, 0);
        while self.per_step.len() > self.reuse + 1 {
            let drop = self.per_step.pop().unwrap_or(0);
            let keep = self.v.len().saturating_sub(drop);
            self.v.truncate(keep);
            self.w.truncate(keep);
        }
    }

    /// The next iterate from the iterate `x` and the sweep result `hx` (scaled).
    pub fn next(&mut self, x: &DVector<f64>, hx: &DVector<f64>) -> DVector<f64> {
        let r = hx - x;
        let out = match self.kind {
            Acceleration::None => hx.clone(),
            Acceleration::Aitken => {
                if let Some((r_old, _)) = &self.last {
                    let dr = &r - r_old;
                    let d = dr.norm_squared();
                    if d > 0.0 {
                        self.omega = -self.omega * r_old.dot(&dr) / d;
                    }
                }
                x + &r * self.omega
            }
            Acceleration::IqnIls => {
                if let Some((r_old, hx_old)) = &self.last {
                    self.v.insert(0, &r - r_old);
                    self.w.insert(0, hx - hx_old);
                    if let Some(c) = self.per_step.first_mut() {
                        *c += 1;
                    } else {
                        self.per_step.push(1);
                    }
                }
                match self.least_squares(&r) {
                    Some(alpha) => {
                        let mut next = hx.clone();
                        for (a, wc) in alpha.iter().zip(&self.w) {
                            next += wc * *a;
                        }
                        next
                    }
                    None => x + &r * OMEGA0,
                }
            }
        };
        self.last = Some((r, hx.clone()));
        out
    }

    /// alpha minimising |V alpha + r| over the columns kept (at most as many as rows, newest
    /// first, skipping columns that are nearly dependent on newer ones).
    fn least_squares(&self, r: &DVector<f64>) -> Option<DVector<f64>> {
        let m = r.len();
        if self.v.is_empty() || m == 0 {
            return None;
        }
        let k = self.v.len().min(m);
        let v = DMatrix::from_columns(&self.v[..k]);
        let svd = v.svd(true, true);
        let smax = svd.singular_values.max();
        if !(smax > 0.0) {
            return None;
        }
        let rhs = -r;
        let alpha = svd.solve(&rhs, 1e-10 * smax).ok()?;
        alpha.iter().all(|a| a.is_finite()).then_some(alpha)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backward_slope_is_exact_for_a_parabola_on_uneven_steps() {
        let f = |t: f64| 3.0 - 2.0 * t + 5.0 * t * t;
        let df = |t: f64| -2.0 + 10.0 * t;
        let (t0, h1, h2) = (1.3, 0.01, 0.03);
        let s = backward_slope(f(t0), Some((f(t0 - h1), h1)), Some((f(t0 - h1 - h2), h2)));
        assert!((s - df(t0)).abs() < 1e-9, "{s} vs {}", df(t0));
        // two points: first order, exact for a line
        let g = |t: f64| 1.0 + 4.0 * t;
        assert!((backward_slope(g(2.0), Some((g(1.9), 0.1)), None) - 4.0).abs() < 1e-12);
        assert_eq!(backward_slope(1.0, None, None), 0.0);
    }

    #[test]
    fn range_scale_is_the_range_or_the_peak() {
        let mut r = Range::new(100.0);
        assert_eq!(r.scale(), 100.0);
        r.add(80.0);
        r.add(120.0);
        assert_eq!(r.scale(), 120.0);
        r.add(-100.0);
        assert_eq!(r.scale(), 220.0);
        r.add(f64::NAN);
        assert_eq!(r.scale(), 220.0);
    }

    /// A linear fixed point x = A x + b with |eigenvalue| > 1 (plain iteration diverges): IQN-ILS
    /// solves it in (rows + 1) iterations, Aitken converges, the plain fixed point does not.
    #[test]
    fn accelerators_on_a_linear_map_that_the_plain_fixed_point_cannot_solve() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.6, 0.3, 0.2, -0.9]);
        let b = DVector::from_vec(vec![1.0, -2.0]);
        let exact = (DMatrix::identity(2, 2) - &a).try_inverse().unwrap() * &b;
        let run = |kind: Acceleration, iters: usize| {
            let mut acc = Accelerator::new(kind, 0);
            acc.new_step();
            let mut x = DVector::zeros(2);
            for _ in 0..iters {
                let hx = &a * &x + &b;
                x = acc.next(&x, &hx);
            }
            (&x - &exact).norm()
        };
        assert!(run(Acceleration::IqnIls, 4) < 1e-10, "{}", run(Acceleration::IqnIls, 4));
        assert!(run(Acceleration::Aitken, 40) < 1e-8, "{}", run(Acceleration::Aitken, 40));
        assert!(run(Acceleration::None, 40) > 1.0);
    }

    /// Reused columns: the second step of the same linear map converges in fewer iterations.
    #[test]
    fn iqn_ils_reuses_the_columns_of_the_previous_step() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.6, 0.3, 0.2, -0.9]);
        let solve = |acc: &mut Accelerator, b: &DVector<f64>| -> usize {
            acc.new_step();
            let mut x = DVector::zeros(2);
            for k in 1..50 {
                let hx = &a * &x + b;
                if (&hx - &x).norm() < 1e-10 {
                    return k;
                }
                x = acc.next(&x, &hx);
            }
            50
        };
        let mut acc = Accelerator::new(Acceleration::IqnIls, 2);
        let first = solve(&mut acc, &DVector::from_vec(vec![1.0, -2.0]));
        let second = solve(&mut acc, &DVector::from_vec(vec![1.1, -1.9]));
        assert!(second < first, "first step {first} sweeps, second {second}");
        assert!(second <= 2, "{second}");
    }
}
