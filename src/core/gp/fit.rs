//! Fitting a Gaussian process by maximum likelihood, predicting, and leave-one-out diagnostics.
//!
//! Model: `y(x) = beta + Z(x)`, `Z` a zero-mean process with variance `sigma²` and correlation
//! `R = C(l) + g I` (kernel correlation plus a nugget `g`, relative to `sigma²`). Inputs live in
//! the unit box, outputs are standardised before fitting. `beta` (generalised least squares)
//! and `sigma²` are profiled out, so the likelihood is maximised over `log l` only, with its
//! analytic gradient `dL/dθ_k = ½ tr((α αᵀ/σ² - R⁻¹) ∂R/∂θ_k)`, `α = R⁻¹(y - β1)`.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::kernel::Kernel;
use crate::core::doe::{LhsCriterion, LhsSettings, latin_hypercube};
use crate::core::optim::minimize_box;

/// Bounds on the length scales in unit-box coordinates: from 1 % of the range (a response
/// that changes on that scale cannot be learnt from tens of points anyway) to 100 ranges
/// (practically linear along that input).
pub const LENGTH_SCALE_BOUNDS: (f64, f64) = (1e-2, 1e2);
/// Largest nugget tried before giving up (relative to the process variance).
pub const MAX_NUGGET: f64 = 1e-2;

/// Fit settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpSettings {
    /// Correlation function.
    pub kernel: Kernel,
    /// Number of optimiser starts, spread by a Latin hypercube in log length-scale space.
    pub starts: usize,
    /// Seed for the starts.
    pub seed: u64,
    /// Initial nugget (relative to the process variance); multiplied by 100 on failure.
    pub nugget: f64,
    /// Iterations per start.
    pub max_iter: usize,
}

impl Default for GpSettings {
    fn default() -> Self {
        Self {
            kernel: Kernel::Matern52,
            starts: 8,
            seed: 0,
            nugget: 1e-8,
            max_iter: 200,
        }
    }
}

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GpError {
    /// Cholesky failed even with the largest nugget.
    #[error("kernel matrix not positive definite (nugget {nugget:e})")]
    NotPositiveDefinite {
        /// Largest nugget tried.
        nugget: f64,
    },
    /// Too few training points.
    #[error("need at least {min} training points, got {got}")]
    TooFewPoints {
        /// Minimum.
        min: usize,
        /// Given.
        got: usize,
    },
    /// Inputs or outputs are not finite or have inconsistent shapes.
    #[error("invalid training data: {0}")]
    InvalidData(String),
}

/// Leave-one-out and likelihood diagnostics, in the output's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// Training points used.
    pub n_samples: usize,
    /// LOO coefficient of determination `1 - Σe²/Σ(y-ȳ)²`.
    pub loo_q2: f64,
    /// LOO root mean square error.
    pub loo_rmse: f64,
    /// Largest absolute LOO error.
    pub loo_max_abs_error: f64,
    /// LOO residuals divided by their predicted standard deviations.
    pub loo_standardised_residuals: Vec<f64>,
    /// Fraction of points inside their LOO 95 % interval (`|z| <= 1.96`).
    pub loo_coverage_95: f64,
    /// Mean squared standardised LOO residual: 1 for well-calibrated variances, above 1 when
    /// the model is overconfident.
    pub variance_adequacy: f64,
    /// Concentrated log marginal likelihood of the standardised outputs.
    pub log_marginal_likelihood: f64,
}

/// A mean and standard deviation, in the output's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Posterior mean.
    pub mean: f64,
    /// Posterior standard deviation.
    pub sd: f64,
}

/// A fitted process.
#[derive(Debug, Clone)]
pub struct Gp {
    kernel: Kernel,
    x: Vec<Vec<f64>>,
    y: Vec<f64>,
    y_mean: f64,
    y_std: f64,
    length_scales: Vec<f64>,
    nugget: f64,
    core: Core,
}

#[derive(Debug, Clone)]
struct Core {
    chol: Cholesky<f64, Dyn>,
    beta: f64,
    sigma2: f64,
    alpha: DVector<f64>,
    rinv_one: DVector<f64>,
    one_rinv_one: f64,
    lml: f64,
}

fn correlation(kernel: Kernel, x: &[Vec<f64>], l: &[f64], nugget: f64) -> DMatrix<f64> {
    let n = x.len();
    DMatrix::from_fn(n, n, |i, j| {
        let c = kernel.corr(Kernel::scaled_distance(&x[i], &x[j], l));
        if i == j { c + nugget } else { c }
    })
}

fn build_core(
    kernel: Kernel,
    x: &[Vec<f64>],
    ys: &DVector<f64>,
    l: &[f64],
    nugget: f64,
) -> Option<Core> {
    let n = x.len();
    let chol = Cholesky::new(correlation(kernel, x, l, nugget))?;
    let one = DVector::from_element(n, 1.0);
    let rinv_one = chol.solve(&one);
    let one_rinv_one = rinv_one.sum();
    let beta = rinv_one.dot(ys) / one_rinv_one;
    let resid = ys - DVector::from_element(n, beta);
    let alpha = chol.solve(&resid);
    let sigma2 = (resid.dot(&alpha) / n as f64).max(1e-300);
    let log_det: f64 = 2.0
        * chol
            .l_dirty()
            .diagonal()
            .iter()
            .map(|d| d.ln())
            .sum::<f64>();
    let lml =
        -0.5 * n as f64 * (sigma2.ln() + 1.0 + (2.0 * std::f64::consts::PI).ln()) - 0.5 * log_det;
    if !lml.is_finite() {
        return None;
    }
    Some(Core {
        chol,
        beta,
        sigma2,
        alpha,
        rinv_one,
        one_rinv_one,
        lml,
    })
}

/// Concentrated log likelihood and its gradient with respect to `log l`.
fn lml_and_grad(
    kernel: Kernel,
    x: &[Vec<f64>],
    ys: &DVector<f64>,
    log_l: &[f64],
    nugget: f64,
) -> Option<(f64, Vec<f64>)> {
    let l: Vec<f64> = log_l.iter().map(|v| v.exp()).collect();
    let core = build_core(kernel, x, ys, &l, nugget)?;
    let n = x.len();
    let rinv = core.chol.inverse();
    let mut grad = vec![0.0; l.len()];
    for i in 0..n {
        for j in (i + 1)..n {
            let r = Kernel::scaled_distance(&x[i], &x[j], &l);
            let w = -kernel.dcorr_over_r(r);
            // W_ij = α_i α_j / σ² - (R⁻¹)_ij, counted twice for the symmetric pair.
            let wij = core.alpha[i] * core.alpha[j] / core.sigma2 - rinv[(i, j)];
            for (k, g) in grad.iter_mut().enumerate() {
                let dk = (x[i][k] - x[j][k]) / l[k];
                *g += wij * w * dk * dk;
            }
        }
    }
    Some((core.lml, grad))
}

impl Gp {
    /// Fits hyperparameters by maximum likelihood. `x`: (n, d) unit-box inputs; `y`: n outputs.
    pub fn fit(x: &[Vec<f64>], y: &[f64], settings: &GpSettings) -> Result<Self, GpError> {
        let (ys, y_mean, y_std) = validate_and_standardise(x, y)?;
        let d = x[0].len();
        let (lo, hi) = (LENGTH_SCALE_BOUNDS.0.ln(), LENGTH_SCALE_BOUNDS.1.ln());
        let starts = latin_hypercube(&LhsSettings {
            samples: settings.starts.max(1),
            dims: d,
            criterion: LhsCriterion::Random,
            iterations: 0,
            seed: settings.seed,
        });
        // Starts spread over length scales 0.05..5 of the unit range, where the optimum of
        // tens of points almost always lies; the optimiser may leave that range.
        let (s_lo, s_hi) = (0.05f64.ln(), 5f64.ln());
        let mut nugget = settings.nugget.max(1e-12);
        loop {
            let mut best: Option<(f64, Vec<f64>)> = None;
            for s in &starts {
                let x0: Vec<f64> = s.iter().map(|u| s_lo + u * (s_hi - s_lo)).collect();
                let r = minimize_box(
                    |t| {
                        lml_and_grad(settings.kernel, x, &ys, t, nugget)
                            .map(|(v, g)| (-v, g.iter().map(|v| -v).collect()))
                    },
                    &x0,
                    &vec![lo; d],
                    &vec![hi; d],
                    settings.max_iter,
                    1e-6,
                );
                if let Some(r) = r
                    && best.as_ref().is_none_or(|b| r.value < b.0)
                {
                    best = Some((r.value, r.x));
                }
            }
            if let Some((_, log_l)) = best {
                let l: Vec<f64> = log_l.iter().map(|v| v.exp()).collect();
                if let Some(core) = build_core(settings.kernel, x, &ys, &l, nugget) {
                    return Ok(Self {
                        kernel: settings.kernel,
                        x: x.to_vec(),
                        y: y.to_vec(),
                        y_mean,
                        y_std,
                        length_scales: l,
                        nugget,
                        core,
                    });
                }
            }
            if nugget >= MAX_NUGGET {
                return Err(GpError::NotPositiveDefinite { nugget });
            }
            nugget = (nugget * 100.0).min(MAX_NUGGET);
        }
    }

    /// Rebuilds a process from stored hyperparameters (no optimisation). Deterministic: the
    /// same data and hyperparameters give the same predictions as the original fit.
    pub fn with_hyperparameters(
        x: &[Vec<f64>],
        y: &[f64],
        kernel: Kernel,
        length_scales: &[f64],
        nugget: f64,
    ) -> Result<Self, GpError> {
        let (ys, y_mean, y_std) = validate_and_standardise(x, y)?;
        if length_scales.len() != x[0].len()
            || length_scales.iter().any(|l| !(l.is_finite() && *l > 0.0))
        {
            return Err(GpError::InvalidData(
                "length scales must be positive, one per input".into(),
            ));
        }
        let core = build_core(kernel, x, &ys, length_scales, nugget)
            .ok_or(GpError::NotPositiveDefinite { nugget })?;
        Ok(Self {
            kernel,
            x: x.to_vec(),
            y: y.to_vec(),
            y_mean,
            y_std,
            length_scales: length_scales.to_vec(),
            nugget,
            core,
        })
    }

    /// The kernel.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Length scales in unit-box coordinates.
    pub fn length_scales(&self) -> &[f64] {
        &self.length_scales
    }

    /// The nugget actually used (relative to the process variance).
    pub fn nugget(&self) -> f64 {
        self.nugget
    }

    /// Process variance in output units².
    pub fn process_variance(&self) -> f64 {
        self.core.sigma2 * self.y_std * self.y_std
    }

    /// The constant mean in output units.
    pub fn mean_constant(&self) -> f64 {
        self.y_mean + self.y_std * self.core.beta
    }

    fn cross(&self, p: &[f64]) -> DVector<f64> {
        DVector::from_iterator(
            self.x.len(),
            self.x.iter().map(|xi| {
                self.kernel
                    .corr(Kernel::scaled_distance(p, xi, &self.length_scales))
            }),
        )
    }

    /// Posterior mean and standard deviation at a unit-box point, including the uncertainty of
    /// the estimated mean (universal kriging variance).
    pub fn predict(&self, p: &[f64]) -> Prediction {
        let r = self.cross(p);
        let mean_s = self.core.beta + r.dot(&self.core.alpha);
        let rinv_r = self.core.chol.solve(&r);
        let u = 1.0 - self.core.rinv_one.dot(&r);
        let var_s = self.core.sigma2 * (1.0 - r.dot(&rinv_r) + u * u / self.core.one_rinv_one);
        Prediction {
            mean: self.y_mean + self.y_std * mean_s,
            sd: self.y_std * var_s.max(0.0).sqrt(),
        }
    }

    /// Posterior covariance of the process at two unit-box points, in output units².
    pub fn covariance(&self, a: &[f64], b: &[f64]) -> f64 {
        let ra = self.cross(a);
        let rb = self.cross(b);
        let k_ab = self
            .kernel
            .corr(Kernel::scaled_distance(a, b, &self.length_scales));
        let ua = 1.0 - self.core.rinv_one.dot(&ra);
        let ub = 1.0 - self.core.rinv_one.dot(&rb);
        let cov_s = self.core.sigma2
            * (k_ab - ra.dot(&self.core.chol.solve(&rb)) + ua * ub / self.core.one_rinv_one);
        cov_s * self.y_std * self.y_std
    }

    /// Posterior mean and its gradient with respect to the unit-box coordinates.
    pub fn mean_and_gradient(&self, p: &[f64]) -> (f64, Vec<f64>) {
        let mut mean = self.core.beta;
        let mut grad = vec![0.0; p.len()];
        for (i, xi) in self.x.iter().enumerate() {
            let r = Kernel::scaled_distance(p, xi, &self.length_scales);
            let a = self.core.alpha[i];
            mean += a * self.kernel.corr(r);
            let w = self.kernel.dcorr_over_r(r);
            for k in 0..p.len() {
                grad[k] += a * w * (p[k] - xi[k]) / (self.length_scales[k] * self.length_scales[k]);
            }
        }
        (
            self.y_mean + self.y_std * mean,
            grad.into_iter().map(|g| g * self.y_std).collect(),
        )
    }

    /// Closed-form leave-one-out residuals (Dubrule 1983, with the GLS mean re-estimated):
    /// `e_i = α_i / Q_ii`, `var_i = σ² / Q_ii`, `Q = R⁻¹ - R⁻¹1 1ᵀR⁻¹ / 1ᵀR⁻¹1`.
    /// Returns `(residual, sd)` per point in output units, residual = observed - predicted.
    pub fn loo(&self) -> Vec<(f64, f64)> {
        let rinv = self.core.chol.inverse();
        (0..self.x.len())
            .map(|i| {
                let q = rinv[(i, i)] - self.core.rinv_one[i].powi(2) / self.core.one_rinv_one;
                (
                    self.y_std * self.core.alpha[i] / q,
                    self.y_std * (self.core.sigma2 / q).sqrt(),
                )
            })
            .collect()
    }

    /// Leave-one-out and likelihood diagnostics.
    pub fn diagnostics(&self) -> Diagnostics {
        let loo = self.loo();
        let n = loo.len() as f64;
        let ybar = self.y.iter().sum::<f64>() / n;
        let sst: f64 = self.y.iter().map(|v| (v - ybar).powi(2)).sum();
        let sse: f64 = loo.iter().map(|(e, _)| e * e).sum();
        let z: Vec<f64> = loo
            .iter()
            .map(|(e, s)| if *s > 0.0 { e / s } else { 0.0 })
            .collect();
        Diagnostics {
            n_samples: loo.len(),
            loo_q2: if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN },
            loo_rmse: (sse / n).sqrt(),
            loo_max_abs_error: loo.iter().map(|(e, _)| e.abs()).fold(0.0, f64::max),
            loo_coverage_95: z.iter().filter(|v| v.abs() <= 1.96).count() as f64 / n,
            variance_adequacy: z.iter().map(|v| v * v).sum::<f64>() / n,
            loo_standardised_residuals: z,
            log_marginal_likelihood: self.core.lml,
        }
    }
}

fn validate_and_standardise(
    x: &[Vec<f64>],
    y: &[f64],
) -> Result<(DVector<f64>, f64, f64), GpError> {
    const MIN_POINTS: usize = 3;
    if x.len() < MIN_POINTS {
        return Err(GpError::TooFewPoints {
            min: MIN_POINTS,
            got: x.len(),
        });
    }
    if x.len() != y.len() {
        return Err(GpError::InvalidData(format!(
            "{} inputs but {} outputs",
            x.len(),
            y.len()
        )));
    }
    let d = x[0].len();
    if d == 0
        || x.iter()
            .any(|r| r.len() != d || r.iter().any(|v| !v.is_finite()))
        || y.iter().any(|v| !v.is_finite())
    {
        return Err(GpError::InvalidData(
            "inputs must be finite rows of equal length, outputs finite".into(),
        ));
    }
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let sd = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    // A constant output is standardised with sd 1: the fit then returns that constant.
    let sd = if sd > 0.0 { sd } else { 1.0 };
    Ok((
        DVector::from_iterator(y.len(), y.iter().map(|v| (v - mean) / sd)),
        mean,
        sd,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<f64>) {
        let x = latin_hypercube(&LhsSettings {
            samples: n,
            dims: 3,
            criterion: LhsCriterion::Maximin,
            iterations: 2000,
            seed,
        });
        let y = x
            .iter()
            .map(|p| (3.0 * p[0]).sin() + p[1] * p[1] - 0.5 * p[2] + 2.0)
            .collect();
        (x, y)
    }

    #[test]
    fn posterior_interpolates_the_training_data_up_to_the_nugget() {
        let (x, y) = data(20, 1);
        for kernel in [
            Kernel::Matern52,
            Kernel::Matern32,
            Kernel::SquaredExponential,
        ] {
            let gp = Gp::fit(
                &x,
                &y,
                &GpSettings {
                    kernel,
                    ..GpSettings::default()
                },
            )
            .unwrap();
            let g = gp.nugget();
            let bound = g * gp.core.alpha.amax() * gp.y_std;
            for (i, (p, v)) in x.iter().zip(&y).enumerate() {
                let pred = gp.predict(p);
                // (C + gI)α = y - β1 gives y_i - μ(x_i) = g α_i exactly (standardised units):
                // the mean misses the data by the nugget's share and no more.
                let miss = v - pred.mean;
                assert!(
                    (miss - g * gp.core.alpha[i] * gp.y_std).abs() < 1e-9 + 1e-6 * bound,
                    "{kernel:?}: miss {miss}"
                );
                assert!(
                    miss.abs() <= bound * (1.0 + 1e-6) + 1e-12,
                    "{kernel:?}: miss {miss} > {bound}"
                );
                assert!(pred.sd < 1e-2, "sd at a training point {}", pred.sd);
            }
        }
    }

    #[test]
    fn likelihood_gradient_matches_central_differences() {
        let (x, y) = data(15, 2);
        let (ys, _, _) = validate_and_standardise(&x, &y).unwrap();
        for kernel in [
            Kernel::Matern52,
            Kernel::Matern32,
            Kernel::SquaredExponential,
        ] {
            let t = [(-0.7f64), 0.1, 0.9];
            let (_, g) = lml_and_grad(kernel, &x, &ys, &t, 1e-6).unwrap();
            for k in 0..3 {
                let h = 1e-5;
                let mut tp = t;
                tp[k] += h;
                let mut tm = t;
                tm[k] -= h;
                let fd = (lml_and_grad(kernel, &x, &ys, &tp, 1e-6).unwrap().0
                    - lml_and_grad(kernel, &x, &ys, &tm, 1e-6).unwrap().0)
                    / (2.0 * h);
                // Central difference truncation ~h² · f''' and round-off ~1e-16/h: both < 1e-6.
                assert!(
                    (fd - g[k]).abs() < 1e-5 * (1.0 + g[k].abs()),
                    "{kernel:?} k={k}: {fd} vs {}",
                    g[k]
                );
            }
        }
    }

    #[test]
    fn loo_residuals_equal_refits_without_the_point() {
        let (x, y) = data(12, 3);
        // The identity holds for any hyperparameters; moderate ones keep R well conditioned so
        // that the comparison is limited by round-off (~1e-12), not by conditioning.
        let gp =
            Gp::with_hyperparameters(&x, &y, Kernel::Matern52, &[0.4, 0.7, 1.1], 1e-8).unwrap();
        let loo = gp.loo();
        for i in 0..x.len() {
            let mut xr = x.clone();
            let mut yr = y.clone();
            xr.remove(i);
            yr.remove(i);
            let refit =
                Gp::with_hyperparameters(&xr, &yr, gp.kernel(), gp.length_scales(), gp.nugget())
                    .unwrap();
            let p = refit.predict(&x[i]);
            // The GLS-mean predictor is affine-equivariant, so the refit's own standardisation
            // does not matter for the mean; its variance scales with its own σ² estimate.
            assert!(
                ((y[i] - p.mean) - loo[i].0).abs() < 1e-7,
                "point {i}: {} vs {}",
                y[i] - p.mean,
                loo[i].0
            );
            // σ²/Q_ii is the variance of the held-out observation, whose correlation with itself
            // is 1 + g: the refit's latent variance plus σ² g.
            let var_same_sigma = p.sd.powi(2) * gp.process_variance() / refit.process_variance()
                + gp.process_variance() * gp.nugget();
            let sd_same_sigma = var_same_sigma.sqrt();
            assert!(
                (sd_same_sigma / loo[i].1 - 1.0).abs() < 1e-9,
                "point {i}: sd {sd_same_sigma} vs {}",
                loo[i].1
            );
        }
    }

    #[test]
    fn covariance_at_one_point_is_the_predictive_variance_and_is_symmetric() {
        let (x, y) = data(15, 6);
        let gp = Gp::fit(&x, &y, &GpSettings::default()).unwrap();
        let (a, b) = ([0.2, 0.7, 0.4], [0.9, 0.1, 0.5]);
        let sd = gp.predict(&a).sd;
        assert!((gp.covariance(&a, &a) - sd * sd).abs() < 1e-12 * (1.0 + sd * sd));
        assert!((gp.covariance(&a, &b) - gp.covariance(&b, &a)).abs() < 1e-12);
        // Cauchy-Schwarz for a valid covariance.
        assert!(
            gp.covariance(&a, &b).powi(2)
                <= gp.covariance(&a, &a) * gp.covariance(&b, &b) * (1.0 + 1e-9)
        );
    }

    #[test]
    fn mean_gradient_matches_central_differences() {
        let (x, y) = data(15, 4);
        let gp = Gp::fit(&x, &y, &GpSettings::default()).unwrap();
        let p = [0.3, 0.6, 0.45];
        let (_, g) = gp.mean_and_gradient(&p);
        for k in 0..3 {
            let h = 1e-6;
            let mut a = p;
            a[k] += h;
            let mut b = p;
            b[k] -= h;
            let fd = (gp.predict(&a).mean - gp.predict(&b).mean) / (2.0 * h);
            assert!(
                (fd - g[k]).abs() < 1e-5 * (1.0 + g[k].abs()),
                "k={k}: {fd} vs {}",
                g[k]
            );
        }
    }

    #[test]
    fn smooth_function_gets_a_high_loo_q2() {
        let (x, y) = data(30, 5);
        let d = Gp::fit(&x, &y, &GpSettings::default())
            .unwrap()
            .diagnostics();
        assert!(d.loo_q2 > 0.95, "Q2 {}", d.loo_q2);
    }

    #[test]
    fn too_few_or_non_finite_points_are_errors() {
        assert!(matches!(
            Gp::fit(&[vec![0.1], vec![0.2]], &[1.0, 2.0], &GpSettings::default()),
            Err(GpError::TooFewPoints { .. })
        ));
        assert!(matches!(
            Gp::fit(
                &[vec![0.1], vec![0.2], vec![0.3]],
                &[1.0, f64::NAN, 2.0],
                &GpSettings::default()
            ),
            Err(GpError::InvalidData(_))
        ));
    }
}
