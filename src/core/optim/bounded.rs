//! Box-constrained minimisation by the spectral projected gradient method (SPG2 of Birgin,
//! Martinez and Raydan, SIAM J. Optim. 10(4), 2000): a projected gradient step with the
//! Barzilai-Borwein step length and a non-monotone Armijo line search. It needs only values and
//! gradients, handles optima on the bounds exactly (they are common here: the stiffest spring
//! is often best) and has no tuning knobs beyond the tolerances below.

/// Result of one minimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundedResult {
    /// The best point found.
    pub x: Vec<f64>,
    /// Its objective value.
    pub value: f64,
    /// Iterations used.
    pub iterations: usize,
}

/// Memory of the non-monotone line search (SPG2's M).
const NONMONOTONE_MEMORY: usize = 10;
/// Sufficient-decrease constant (SPG2's gamma).
const ARMIJO: f64 = 1e-4;
/// Bounds on the spectral step length (SPG2's lambda_min, lambda_max).
const STEP_MIN: f64 = 1e-10;
const STEP_MAX: f64 = 1e10;

fn project(x: &mut [f64], lo: &[f64], hi: &[f64]) {
    for i in 0..x.len() {
        x[i] = x[i].clamp(lo[i], hi[i]);
    }
}

/// Minimises `f` over the box `[lo, hi]` from `x0`.
///
/// `f` returns the value and gradient, or `None` where it cannot be evaluated (for example a
/// kernel matrix that is not positive definite); such points are treated as infinitely bad.
/// Stops when the projected-gradient step is below `tol` in every coordinate or after
/// `max_iter` iterations.
pub fn minimize_box<F>(
    mut f: F,
    x0: &[f64],
    lo: &[f64],
    hi: &[f64],
    max_iter: usize,
    tol: f64,
) -> Option<BoundedResult>
where
    F: FnMut(&[f64]) -> Option<(f64, Vec<f64>)>,
{
    let n = x0.len();
    let mut x = x0.to_vec();
    project(&mut x, lo, hi);
    let (mut fx, mut g) = f(&x)?;
    if !fx.is_finite() {
        return None;
    }
    let mut history = vec![fx];
    let mut step = {
        let mut p: Vec<f64> = x.iter().zip(&g).map(|(a, b)| a - b).collect();
        project(&mut p, lo, hi);
        let norm = p
            .iter()
            .zip(&x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if norm > 0.0 {
            (1.0 / norm).clamp(STEP_MIN, STEP_MAX)
        } else {
            1.0
        }
    };
    let mut iterations = 0;
    while iterations < max_iter {
        let mut trial: Vec<f64> = x.iter().zip(&g).map(|(a, b)| a - step * b).collect();
        project(&mut trial, lo, hi);
        let d: Vec<f64> = trial.iter().zip(&x).map(|(a, b)| a - b).collect();
        if d.iter().all(|v| v.abs() <= tol) {
            break;
        }
        iterations += 1;
        let gd: f64 = g.iter().zip(&d).map(|(a, b)| a * b).sum();
        let f_ref = history.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..40 {
            let xn: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + alpha * b).collect();
            if let Some((fn_, gn)) = f(&xn)
                && fn_.is_finite()
                && fn_ <= f_ref + ARMIJO * alpha * gd
            {
                accepted = Some((xn, fn_, gn));
                break;
            }
            alpha *= 0.5;
        }
        let Some((xn, fn_, gn)) = accepted else { break };
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy: f64 = s.iter().zip(&y).map(|(a, b)| a * b).sum();
        let ss: f64 = s.iter().map(|v| v * v).sum();
        step = if sy <= 0.0 {
            STEP_MAX
        } else {
            (ss / sy).clamp(STEP_MIN, STEP_MAX)
        };
        x = xn;
        fx = fn_;
        g = gn;
        history.push(fx);
        if history.len() > NONMONOTONE_MEMORY {
            history.remove(0);
        }
    }
    debug_assert_eq!(x.len(), n);
    Some(BoundedResult {
        x,
        value: fx,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_rosenbrock_minimum_inside_the_box() {
        let f = |x: &[f64]| {
            let (a, b) = (x[0], x[1]);
            let v = (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
            let g = vec![
                -2.0 * (1.0 - a) - 400.0 * a * (b - a * a),
                200.0 * (b - a * a),
            ];
            Some((v, g))
        };
        let r = minimize_box(f, &[-1.2, 1.0], &[-2.0, -2.0], &[2.0, 2.0], 5_000, 1e-10).unwrap();
        assert!(
            (r.x[0] - 1.0).abs() < 1e-4 && (r.x[1] - 1.0).abs() < 1e-4,
            "{:?}",
            r.x
        );
    }

    #[test]
    fn stops_exactly_on_an_active_bound() {
        // min (x-3)² + (y+1)² on [0,1]²: the projection of (3,-1) is (1,0).
        let f = |x: &[f64]| {
            Some((
                (x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2),
                vec![2.0 * (x[0] - 3.0), 2.0 * (x[1] + 1.0)],
            ))
        };
        let r = minimize_box(f, &[0.5, 0.5], &[0.0, 0.0], &[1.0, 1.0], 100, 1e-12).unwrap();
        assert_eq!(r.x, vec![1.0, 0.0]);
    }
}
