//! Box-constrained quasi-Newton minimisation: a projected limited-memory BFGS in the manner of
//! Kim, Sra and Dhillon ("Tackling box-constrained optimization via a new projected
//! quasi-Newton approach", SIAM J. Sci. Comput. 32(6), 2010). Each iteration fixes the
//! variables that sit on a bound with the gradient pushing outwards, takes the L-BFGS direction
//! (two-loop recursion) in the remaining ones, and backtracks along the projected path
//! `P(x + a d)` until the Armijo condition holds.
//!
//! This is simpler than Byrd, Lu and Nocedal's L-BFGS-B (no generalised Cauchy point, no
//! subspace minimisation with the compact representation) but shares its stopping rules, which
//! are scipy's defaults and so scikit-learn's: stop when the relative decrease of `f` is below
//! `ftol` or the projected gradient is below `gtol` in every coordinate. On the smooth,
//! low-dimensional likelihoods it serves (at most a few tens of variables) it converges in a
//! few tens of iterations, several times fewer evaluations than the spectral projected
//! gradient in `bounded.rs`, which matters when one evaluation is a Cholesky of 1000 points.

use super::bounded::BoundedResult;

/// Settings of [`minimize_lbfgsb`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LbfgsbSettings {
    /// Correction pairs kept (scipy's `maxcor`, default 10).
    pub memory: usize,
    /// Iteration limit.
    pub max_iter: usize,
    /// Stop when `(f_old - f_new) / max(|f_old|, |f_new|, 1) <= ftol` (scipy's `ftol`,
    /// `factr * eps` = 2.2e-9 by default).
    pub ftol: f64,
    /// Stop when every projected gradient component `|P(x - g) - x|` is at most `gtol`
    /// (scipy's `pgtol`, 1e-5 by default).
    pub gtol: f64,
    /// How a rejected step is shortened.
    pub line_search: LineSearch,
    /// When no step along the quasi-Newton direction is accepted, drop the curvature pairs
    /// and try the scaled steepest descent before stopping. On a sharp ridge (the smoothed
    /// max of a Tchebycheff objective) the pairs go stale and the search stopped short of the
    /// optimum without it; on a smooth likelihood such a failure means round-off at the
    /// optimum, where retrying only costs evaluations.
    pub restart_when_stalled: bool,
    /// Largest coordinate move of the first trial step, and of a steepest-descent restart
    /// (scipy's is 1). A local search from a point known to be near the optimum, such as the
    /// previous optimum of a continuation, wants it small: a unit step can leave the basin.
    pub first_step: f64,
}

/// How the backtracking shortens a step that fails the Armijo condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineSearch {
    /// Halve it.
    #[default]
    Halving,
    /// To the minimum of the quadratic through `f(x)`, the slope `gᵀ(P(x + a d) - x) / a` and
    /// `f` at the rejected step `a` (Nocedal and Wright, "Numerical Optimization", 2nd ed.,
    /// eq. 3.57), kept within `[a/10, a/2]` (their safeguard, section 3.5); halving where the
    /// value is not finite. Where a step overshoots by orders of magnitude (a warm-started
    /// refit's unit first step, the quasi-Newton step across a ridge) one or two evaluations
    /// come back where halving needs five or more.
    Interpolating,
}

impl Default for LbfgsbSettings {
    fn default() -> Self {
        Self {
            memory: 10,
            max_iter: 200,
            ftol: 2.220_446_049_250_313e-9,
            gtol: 1e-5,
            line_search: LineSearch::Halving,
            restart_when_stalled: false,
            first_step: 1.0,
        }
    }
}

/// Sufficient-decrease constant of the Armijo backtracking.
const ARMIJO: f64 = 1e-4;
/// Backtracking halvings before the iteration is abandoned.
const MAX_BACKTRACKS: usize = 40;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn projected_gradient_norm(x: &[f64], g: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    (0..x.len())
        .map(|i| ((x[i] - g[i]).clamp(lo[i], hi[i]) - x[i]).abs())
        .fold(0.0, f64::max)
}

/// Minimises `f` over the box `[lo, hi]` from `x0` (projected onto the box first).
///
/// `f` returns the value and gradient, or `None` where it cannot be evaluated (for example a
/// kernel matrix that is not positive definite); the line search backs off from such points.
/// Returns `None` only when `f` cannot be evaluated at the (projected) start.
pub fn minimize_lbfgsb<F>(
    mut f: F,
    x0: &[f64],
    lo: &[f64],
    hi: &[f64],
    settings: &LbfgsbSettings,
) -> Option<BoundedResult>
where
    F: FnMut(&[f64]) -> Option<(f64, Vec<f64>)>,
{
    let n = x0.len();
    let mut x: Vec<f64> = (0..n).map(|i| x0[i].clamp(lo[i], hi[i])).collect();
    let (mut fx, mut g) = f(&x)?;
    if !fx.is_finite() || g.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut s_hist: Vec<Vec<f64>> = Vec::new();
    let mut y_hist: Vec<Vec<f64>> = Vec::new();
    let mut rho_hist: Vec<f64> = Vec::new();
    let mut iterations = 0;
    while iterations < settings.max_iter {
        if projected_gradient_norm(&x, &g, lo, hi) <= settings.gtol {
            break;
        }
        iterations += 1;
        // Variables held on their bound this iteration: the gradient points out of the box.
        let active: Vec<bool> = (0..n)
            .map(|i| (x[i] <= lo[i] && g[i] > 0.0) || (x[i] >= hi[i] && g[i] < 0.0))
            .collect();
        let mask = |v: &mut [f64]| {
            for (vi, a) in v.iter_mut().zip(&active) {
                if *a {
                    *vi = 0.0;
                }
            }
        };
        // Two-loop recursion on the free variables.
        let mut q = g.clone();
        mask(&mut q);
        let m = s_hist.len();
        let mut a = vec![0.0; m];
        for k in (0..m).rev() {
            let mut s = s_hist[k].clone();
            mask(&mut s);
            a[k] = rho_hist[k] * dot(&s, &q);
            for i in 0..n {
                if !active[i] {
                    q[i] -= a[k] * y_hist[k][i];
                }
            }
        }
        let gamma = match m {
            0 => {
                // First step: a move of `first_step` in the largest coordinate (scipy's is a
                // unit move).
                let gmax = q.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
                if gmax > 0.0 {
                    settings.first_step / gmax
                } else {
                    settings.first_step
                }
            }
            _ => {
                let (s, y) = (&s_hist[m - 1], &y_hist[m - 1]);
                dot(s, y) / dot(y, y)
            }
        };
        for v in q.iter_mut() {
            *v *= gamma;
        }
        for k in 0..m {
            let b = rho_hist[k] * dot(&y_hist[k], &q);
            for i in 0..n {
                if !active[i] {
                    q[i] += (a[k] - b) * s_hist[k][i];
                }
            }
        }
        let mut d: Vec<f64> = q.iter().map(|v| -v).collect();
        mask(&mut d);
        if dot(&d, &g) >= 0.0 {
            // Not a descent direction (curvature information gone stale near a bound):
            // forget it and take the scaled steepest descent step.
            s_hist.clear();
            y_hist.clear();
            rho_hist.clear();
            let gmax = g.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
            d = g
                .iter()
                .map(|v| -v * settings.first_step / gmax.max(1e-300))
                .collect();
            mask(&mut d);
        }
        // Projected backtracking: accept the first P(x + a d) with sufficient decrease.
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_BACKTRACKS {
            let xn: Vec<f64> = (0..n)
                .map(|i| (x[i] + step * d[i]).clamp(lo[i], hi[i]))
                .collect();
            let decrease: f64 = (0..n).map(|i| g[i] * (xn[i] - x[i])).sum();
            let value = f(&xn);
            if let Some((fnew, gnew)) = value.as_ref()
                && fnew.is_finite()
                && gnew.iter().all(|v| v.is_finite())
                && *fnew <= fx + ARMIJO * decrease
            {
                accepted = value.map(|(fnew, gnew)| (xn, fnew, gnew));
                break;
            }
            // The quadratic q(t) = fx + decrease t + c t² (t = 1 at this trial) through the
            // trial's value has its minimum at t = -decrease / 2c.
            let curvature = match value {
                Some((fnew, _))
                    if settings.line_search == LineSearch::Interpolating
                        && fnew.is_finite()
                        && decrease < 0.0 =>
                {
                    fnew - fx - decrease
                }
                _ => 0.0,
            };
            step *= if curvature > 0.0 {
                (-decrease / (2.0 * curvature)).clamp(0.1, 0.5)
            } else {
                0.5
            };
        }
        let Some((xn, fnew, gnew)) = accepted else {
            if settings.restart_when_stalled && !s_hist.is_empty() {
                // The curvature pairs led nowhere: forget them and try the scaled steepest
                // descent before giving up.
                s_hist.clear();
                y_hist.clear();
                rho_hist.clear();
                continue;
            }
            break;
        };
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gnew.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        // Keep the pair only with positive curvature (BFGS update stays positive definite).
        if sy > 1e-10 * dot(&y, &y).max(1e-300) {
            if s_hist.len() == settings.memory.max(1) {
                s_hist.remove(0);
                y_hist.remove(0);
                rho_hist.remove(0);
            }
            s_hist.push(s);
            y_hist.push(y);
            rho_hist.push(1.0 / sy);
        }
        let f_old = fx;
        x = xn;
        fx = fnew;
        g = gnew;
        if (f_old - fx) <= settings.ftol * f_old.abs().max(fx.abs()).max(1.0) {
            break;
        }
    }
    Some(BoundedResult {
        x,
        value: fx,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rosenbrock(x: &[f64]) -> Option<(f64, Vec<f64>)> {
        let (a, b) = (x[0], x[1]);
        Some((
            (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2),
            vec![
                -2.0 * (1.0 - a) - 400.0 * a * (b - a * a),
                200.0 * (b - a * a),
            ],
        ))
    }

    fn tight() -> LbfgsbSettings {
        LbfgsbSettings {
            max_iter: 1_000,
            ftol: 0.0,
            gtol: 1e-9,
            ..LbfgsbSettings::default()
        }
    }

    #[test]
    fn finds_the_rosenbrock_minimum_inside_the_box() {
        let r = minimize_lbfgsb(
            rosenbrock,
            &[-1.2, 1.0],
            &[-2.0, -2.0],
            &[2.0, 2.0],
            &tight(),
        )
        .unwrap();
        // The minimum (1, 1) is interior; at gtol 1e-9 the iterate is within ~1e-8 of it.
        assert!(
            (r.x[0] - 1.0).abs() < 1e-6 && (r.x[1] - 1.0).abs() < 1e-6,
            "{:?} after {} iterations",
            r.x,
            r.iterations
        );
        assert!(r.iterations < 100, "{} iterations", r.iterations);
    }

    #[test]
    fn finds_the_rosenbrock_minimum_on_an_active_bound() {
        // With x ≤ 0.5 the minimum lies on the bound x = 0.5: there f = 0.25 + 100 (y - 0.25)²
        // in y, so y = 0.25, and ∂f/∂x = -2(1 - 0.5) - 400·0.5·0 = -1 < 0 pushes out of the box
        // (the KKT condition of an upper bound).
        let r = minimize_lbfgsb(
            rosenbrock,
            &[-1.2, 1.0],
            &[-2.0, -2.0],
            &[0.5, 2.0],
            &tight(),
        )
        .unwrap();
        assert_eq!(r.x[0], 0.5);
        assert!((r.x[1] - 0.25).abs() < 1e-7, "{:?}", r.x);
        assert!((r.value - 0.25).abs() < 1e-12, "{}", r.value);
    }

    #[test]
    fn finds_the_minimum_at_a_corner() {
        // min (x-3)² + (y+1)² on [0,1]²: the projection of (3,-1) is (1,0).
        let f = |x: &[f64]| {
            Some((
                (x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2),
                vec![2.0 * (x[0] - 3.0), 2.0 * (x[1] + 1.0)],
            ))
        };
        let r = minimize_lbfgsb(f, &[0.5, 0.5], &[0.0, 0.0], &[1.0, 1.0], &tight()).unwrap();
        assert_eq!(r.x, vec![1.0, 0.0]);
    }

    #[test]
    fn interpolated_backtracking_comes_back_from_a_long_first_step_in_fewer_evaluations() {
        // f = 50 (x - 0.01)² from x = 0: the first step moves the largest coordinate by 1, a
        // hundred times the distance to the minimum. Halving needs the step below 0.02 (seven
        // halvings) before Armijo holds; the quadratic through f(0), f'(0) and f(1) is f itself,
        // so interpolation reaches 0.01 as soon as the [a/10, a/2] safeguard allows (0.1, then
        // 0.01). Both must end at the minimum.
        for (interpolate, most) in [(false, usize::MAX), (true, 6)] {
            let mut calls = 0;
            let f = |x: &[f64]| {
                calls += 1;
                Some((50.0 * (x[0] - 0.01).powi(2), vec![100.0 * (x[0] - 0.01)]))
            };
            let settings = LbfgsbSettings {
                line_search: if interpolate {
                    LineSearch::Interpolating
                } else {
                    LineSearch::Halving
                },
                ..tight()
            };
            let r = minimize_lbfgsb(f, &[0.0], &[-5.0], &[5.0], &settings).unwrap();
            assert!((r.x[0] - 0.01).abs() < 1e-9, "{interpolate}: {:?}", r.x);
            assert!(calls <= most, "{interpolate}: {calls} evaluations");
            if !interpolate {
                assert!(calls >= 9, "halving: {calls} evaluations");
            }
        }
    }

    /// The study's local searches' settings (`core::study::LOCAL_SEARCH`), with the restart
    /// as given.
    fn study_settings(restart_when_stalled: bool) -> LbfgsbSettings {
        LbfgsbSettings {
            restart_when_stalled,
            ..crate::core::study::LOCAL_SEARCH
        }
    }

    #[test]
    fn a_stalled_search_restarts_from_steepest_descent_and_reaches_the_tchebycheff_minimum() {
        use crate::core::study::{UTOPIA_MARGIN, smoothed_tchebycheff};
        // The study's smoothed Tchebycheff objective (`smoothed_tchebycheff`, as
        // `Surrogates::scalarised` uses it: the max of a = w_h (z_h - h) and b = w_c (z_c - c)
        // smoothed by a log-sum-exp of sharpness τ, plus ρ (a + b)) of two concave quadratic
        // scores on the unit square,
        //   h = 1 - (u - p)ᵀ A (u - p),  p = (-0.5, 0),  A = [[1, 0.9], [0.9, 1]],
        //   c = 1 - (u - q)ᵀ B (u - q),  q = (1, 0.5),   B = [[1, 0.5], [0.5, 1]],
        // at the ratio 0.7:0.3 from the utopia point (1, 1) + the study's margin 1e-3,
        // searched from the centre with the study's settings. Its minimum lies on the ridge
        // a = b, on the bound u1 = 0.
        let (wh, wc) = (0.7, 0.3);
        let (zh, zc) = (1.0 + UTOPIA_MARGIN, 1.0 + UTOPIA_MARGIN);
        let quadratic = |m: [[f64; 2]; 2], centre: [f64; 2], u: &[f64]| {
            let e = [u[0] - centre[0], u[1] - centre[1]];
            let me = [
                m[0][0] * e[0] + m[0][1] * e[1],
                m[1][0] * e[0] + m[1][1] * e[1],
            ];
            (e[0] * me[0] + e[1] * me[1], [2.0 * me[0], 2.0 * me[1]])
        };
        let f = |u: &[f64]| {
            let (qa, ga) = quadratic([[1.0, 0.9], [0.9, 1.0]], [-0.5, 0.0], u);
            let (qb, gb) = quadratic([[1.0, 0.5], [0.5, 1.0]], [1.0, 0.5], u);
            let (a, b) = (wh * (zh - (1.0 - qa)), wc * (zc - (1.0 - qb)));
            let (v, pa, pb) = smoothed_tchebycheff(a, b);
            Some((
                v,
                (0..2)
                    .map(|i| pa * wh * ga[i] + pb * wc * gb[i])
                    .collect::<Vec<f64>>(),
            ))
        };
        // The objective is convex (a log-sum-exp, increasing in both arguments, of convex
        // quadratics, plus their positive sum), so f(y) >= f(x) + ∇f(x)ᵀ(y - x) everywhere,
        // and the least of the right side over the box bounds the minimum from below:
        // f(x) + Σ min(g_i (0 - x_i), g_i (1 - x_i)). At the true minimum the bound is tight.
        let lower_bound = |x: &[f64]| {
            let (v, g) = f(x).unwrap();
            v + (0..2)
                .map(|i| (-g[i] * x[i]).min(g[i] * (1.0 - x[i])))
                .sum::<f64>()
        };
        let (lo, hi) = ([0.0, 0.0], [1.0, 1.0]);
        let on = minimize_lbfgsb(f, &[0.5, 0.5], &lo, &hi, &study_settings(true)).unwrap();
        let off = minimize_lbfgsb(f, &[0.5, 0.5], &lo, &hi, &study_settings(false)).unwrap();
        let minimum_at_least = lower_bound(&on.x);
        // With the restart the search ends within 1e-9 of the certified minimum (measured:
        // 4.4e-16, round-off; 1e-9 is five orders of magnitude below the shortfall without it).
        assert!(
            on.value - minimum_at_least < 1e-9,
            "with the restart: {} at {:?}, the minimum is at least {minimum_at_least}",
            on.value,
            on.x
        );
        // Without it the same search stops at iteration 27, at (0.22766, 1.3e-14): u1 sits
        // 1.3e-14 inside its bound, so it is not held there, and the quasi-Newton direction
        // (0.037, -0.044) pushes it into the bound, where the projection stops it, while the
        // move in u0 is uphill; 40 backtracks (down to 2⁻⁴⁰) find no decrease. Measured 4.8e-4
        // above the minimum, at 0.372120 against 0.371642; with the restart's branch switched
        // off in `minimize_lbfgsb`, the first assertion failed with that 0.372120.
        assert!(
            off.value - minimum_at_least > 1e-4,
            "without the restart: {} at {:?}, the minimum is at least {minimum_at_least}",
            off.value,
            off.x
        );
    }

    #[test]
    fn backs_off_from_points_where_the_objective_fails() {
        // f undefined for x > 1.5; the minimum of (x-1)² is inside the defined part.
        let f = |x: &[f64]| (x[0] <= 1.5).then(|| ((x[0] - 1.0).powi(2), vec![2.0 * (x[0] - 1.0)]));
        let r = minimize_lbfgsb(f, &[-3.0], &[-5.0], &[5.0], &tight()).unwrap();
        assert!((r.x[0] - 1.0).abs() < 1e-8, "{:?}", r.x);
    }
}
