//! Fitting a Gaussian process by maximum likelihood, predicting, and leave-one-out diagnostics.
//!
//! Model: `y(x) = f(x)ᵀβ + Z(x) (+ ε)`, `f` the mean basis (`[1]` or `[1, x1..xd]`), `Z` a
//! zero-mean process with variance `σ²` and correlation `R = C(l) + g I` (kernel correlation
//! plus a nugget `g`, relative to `σ²`). The nugget is either a fixed jitter or the noise
//! variance ratio `var(ε)/σ²`, estimated with the length scales. Inputs live in the unit box,
//! outputs are standardised before fitting. `β` (generalised least squares) and `σ²` are
//! profiled out, so the likelihood is maximised over `θ = (log l, [log g])` only, with its
//! analytic gradient `dL/dθ_k = ½ tr((α αᵀ/σ² - R⁻¹) ∂R/∂θ_k)`, `α = R⁻¹(y - Fβ)` (the
//! derivatives with respect to `β` and `σ²` vanish at their estimates), where
//! `∂R/∂log l_k = -(1/r dk/dr) d_k²/l_k²` elementwise and `∂R/∂log g = g I`.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::kernel::{Kernel, dist, squared_dist};
use super::linalg::{Factor, dot, mirror_lower, vectorised, weighted_sum};
use crate::core::doe::{LhsCriterion, LhsSettings, latin_hypercube};
use crate::core::optim::{LbfgsbSettings, LineSearch, minimize_lbfgsb};

/// Default jitter of a fixed-noise fit, relative to the process variance: `100 ε` (2.2e-14),
/// SMT's and egobox's nugget. The miss at the data and the error between points grow with the
/// jitter on smooth noise-free responses: with 1e-12, the former default, SMT's own Matérn 5/2
/// on the peers' 200 Branin points tests at NRMSE 4.84e-5 instead of 2.58e-5, exactly what
/// sprung's product Matérn 5/2 gave there (docs/BENCHMARKS.md, 2026-12-18, midday). Never below
/// [`jitter_floor`] of the number of points; raised ×100 only when every start fails, and the
/// raise is recorded.
pub const DEFAULT_JITTER: f64 = 100.0 * f64::EPSILON;
/// Smallest fixed jitter a caller may ask for (`--nugget`): below it `1 + g` is within a few
/// dozen ulps of 1.
pub const MIN_JITTER: f64 = 1e-14;
/// The smallest jitter a fit on `n` points uses: `n ε`, the scale of a Cholesky's backward
/// error on an `n`-point correlation matrix (the computed factor is exact for `R + ΔR` with
/// `|ΔR| ≤ γ_(n+1) |L||Lᵀ|`, `γ_k ≈ k ε`: Higham, "Accuracy and Stability of Numerical
/// Algorithms", 2nd ed., theorem 10.3). A smaller jitter is below the factorisation's own
/// round-off: on the peers' 1000 Branin points `100 ε` let the squared exponential's intervals
/// cover 0.857 of the test points, `n ε` (2.2e-13) 0.988, both more accurate than 1e-12.
pub fn jitter_floor(n: usize) -> f64 {
    n as f64 * f64::EPSILON
}
/// Largest nugget tried before giving up (relative to the process variance).
pub const MAX_NUGGET: f64 = 1e-2;
/// Bounds on an estimated noise ratio `g = var(ε)/σ²`. The lower one is the default jitter (the
/// fit is then an interpolation; see also [`LengthScaleRange`] for the round-off floors of the
/// outputs and of the factorisation); above 1 the noise outweighs the signal and the data no
/// longer say how the response varies.
pub const NOISE_BOUNDS: (f64, f64) = (DEFAULT_JITTER, 1.0);
/// Length scales are never below this (unit-box coordinates) whatever the design: below it
/// the correlation between points a thousandth of the range apart is already near 0.
pub const MIN_LENGTH_SCALE: f64 = 1e-3;
/// Upper bound on the length scales (unit-box coordinates): at a thousand ranges the
/// correlation across the whole box differs from 1 by ~1e-6, which the data cannot tell from a
/// trend; the optimiser stops earlier anyway when the matrix becomes singular.
pub const MAX_LENGTH_SCALE: f64 = 1e3;
/// Fits with at least this many points run their starts on two threads; below it a fit takes
/// milliseconds and threads would only contend with the job runner's workers.
pub const PARALLEL_FROM: usize = 128;

crate::core::names::name_table! {
    /// How the nugget is chosen.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub enum Noise: "noise" {
        /// `GpSettings::nugget` is a fixed jitter, multiplied by 100 (up to [`MAX_NUGGET`]) while
        /// the Cholesky fails: the process interpolates deterministic simulations.
        #[default]
        Fixed = "fixed",
        /// The nugget is the noise-to-signal variance ratio, estimated by maximum likelihood with
        /// the length scales within [`NOISE_BOUNDS`]: for noisy observations.
        Estimated = "estimated",
    }
}

crate::core::names::name_table! {
    /// The regression part of the model, estimated by generalised least squares.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub enum MeanFunction: "mean function" {
        /// `β0` (ordinary kriging).
        #[default]
        Constant = "constant",
        /// `β0 + Σ βk xk` in unit-box coordinates (universal kriging with a linear trend).
        Linear = "linear",
    }
}

impl MeanFunction {
    fn size(self, d: usize) -> usize {
        match self {
            MeanFunction::Constant => 1,
            MeanFunction::Linear => 1 + d,
        }
    }

    fn basis_into(self, p: &[f64], out: &mut [f64]) {
        out[0] = 1.0;
        if self == MeanFunction::Linear {
            out[1..].copy_from_slice(p);
        }
    }
}

/// Fit settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpSettings {
    /// Correlation function.
    pub kernel: Kernel,
    /// Number of optimiser starts, spread by a Latin hypercube in log hyperparameter space.
    pub starts: usize,
    /// Seed for the starts.
    pub seed: u64,
    /// Initial nugget (relative to the process variance); multiplied by 100 on failure. Unused
    /// when the noise is estimated.
    pub nugget: f64,
    /// Iterations per start.
    pub max_iter: usize,
    /// Fixed jitter or estimated noise.
    pub noise: Noise,
    /// Constant or linear mean.
    pub mean: MeanFunction,
    /// Whether the kernel and the mean function are chosen among candidates (see
    /// [`ModelChoice`]) rather than taken from `kernel` and `mean`.
    pub choose: ModelChoice,
}

/// Which parts of the model [`Gp::fit`] chooses by the LOO log predictive density.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ModelChoice {
    /// Try every kernel of [`Kernel::ALL`] (Matern 5/2, Matern 3/2 and squared exponential
    /// with one length scale per input, and the product Matern 5/2 and 3/2).
    pub kernel: bool,
    /// Try both mean functions.
    pub mean: bool,
}

impl ModelChoice {
    /// Choose both the kernel and the mean.
    pub const AUTO: Self = Self {
        kernel: true,
        mean: true,
    };

    fn any(self) -> bool {
        self.kernel || self.mean
    }
}

/// The name of the model-choice criterion, as stored and printed.
pub const SELECTION_CRITERION: &str = "loo_log_predictive_density";

/// Above this many points the automatic model choice compares its candidates on a seeded
/// random subset of this many points and fits only the chosen model to all of them (see
/// [`Gp::fit_candidates`]). One likelihood evaluation costs `O(n³)`: at 1000 points in 4-D the
/// ten candidates took 137 s against 31 s for one model (2026-12-17, this machine, loaded), while
/// a 300-point subset costs each candidate `(300/1000)³` = 2.7 % of that.
pub const SELECTION_SAMPLES: usize = 300;

/// One candidate of an automatic model choice and its criterion value.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateScore {
    /// Kernel.
    pub kernel: Kernel,
    /// Mean function.
    pub mean: MeanFunction,
    /// Mean leave-one-out log predictive density per point, of the standardised outputs
    /// (higher is better); `None` when the candidate could not be fitted.
    pub loo_log_density: Option<f64>,
    /// Its log marginal likelihood (for comparison; not the criterion).
    pub log_marginal_likelihood: Option<f64>,
    /// Its gain in LOO log predictive density over the reference candidate (see
    /// [`ModelSelection::reference`]): the mean over training points of the paired differences
    /// of their log densities (`None` for the reference itself, an unfitted candidate, or when
    /// the reference was not fitted).
    pub gain_over_reference: Option<f64>,
    /// The standard error of that gain: the sample sd of the paired differences over `√n`.
    pub gain_standard_error: Option<f64>,
    /// Its gain over the reference in the guard's refitted cross-validation
    /// ([`GUARD_CV_FOLDS`] folds, hyperparameters re-estimated without each fold): the mean
    /// over training points of the paired differences of held-out log density. `None` when the
    /// guard did not need it (the reference, a riskier candidate that failed the first test,
    /// or one ranked below the chosen model).
    pub cv_gain_over_reference: Option<f64>,
    /// The standard error of that gain.
    pub cv_gain_standard_error: Option<f64>,
    /// The rms of its standardised residuals `(y - mean) / sd` on the held-out points of that
    /// cross-validation (1 for calibrated intervals; see [`GUARD_CV_RMS_LIMIT`]).
    pub cv_standardised_rms: Option<f64>,
}

/// The guard of the automatic model choice, as stored. A candidate riskier than the
/// reference (the first tried, Matérn 5/2 with a constant mean by default), that is a smoother
/// kernel, a product form of another smoothness where the reference is isotropic, or more
/// mean terms, replaces it only when it passes two one-sided paired t tests at 5 %.
/// - Its gain in LOO log predictive density: the mean of the per-point differences exceeds
///   `t(0.95, n - 1)` (1.73 at n = 20, 1.645 for large n) of its standard errors
///   ([`guard_threshold`]). One standard error is not enough: on paper 003's 20 samples the
///   over-confident squared exponential gains 1.33 and 1.38 of them (closed form).
/// - The same test on held-out log densities of a [`GUARD_CV_FOLDS`]-fold cross-validation
///   in which both it and the reference are refitted without each fold, where its held-out
///   standardised residuals must also have an rms within [`GUARD_CV_RMS_LIMIT`]. The LOO
///   criterion cannot see that kind of overconfidence, because its hyperparameters have seen
///   the point left out. On the peers' suite (docs/peers/surrogates.md, 2026-12-17) the
///   squared exponential won the criterion on Borehole, OTL and piston from 50 points. There
///   its LOO standardised residuals had an rms of 1.1-1.2, but on 2000 test points 1.9-3.3
///   (95 % coverage 0.48-0.73). A 5-fold cross-validation with every fold refitted from
///   fresh starts (a script over `sprung fit`) put it below Matérn 5/2 on each of them (gains
///   -0.07 to -2.1 per point), and above it on Branin (+3.5 and +5.0, at 20 or more standard
///   errors), where its intervals held (coverage 0.99-1.0). The guard's refits start from
///   each model's own optimum, which is cheaper and less pessimistic (Borehole 200: +0.36 ±
///   0.18), so the held-out rms decides there (1.77 against the limit of 1.19).
///
/// A rougher kernel (Matérn 3/2) errs on the side of wider intervals: it needs only a
/// positive gain in that cross-validation. Requiring the t tests of it too left data from a
/// Matérn 3/2 process fitted as Matérn 3/2 in 4 of 10 seeds (8 with this rule). The other
/// form of the reference's kernel (the product Matérn 5/2 beside Matérn 5/2), its equal in
/// smoothness, needs a gain there of more than one standard error (see
/// `other_form_of_reference`; fits stored before 2026-12-18 guarded it as riskier).
pub const SELECTION_GUARD: &str = "paired_t_test_one_sided_5_percent";

/// Folds of the guard's refitted cross-validation (see [`SELECTION_GUARD`]). Each fold fit
/// starts from the candidate's own optimum, so the check costs this many single-start fits on
/// `(1 - 1/K)` of the points per candidate tested. Five folds hold out a fifth of the design,
/// so the held-out points sit farther from the rest, as new points do.
pub const GUARD_CV_FOLDS: usize = 5;

/// The largest rms of a riskier candidate's held-out standardised residuals in the guard's
/// cross-validation (or the reference's own, when that is larger): `1.96 / 1.645`, the rms at
/// which Gaussian errors would fall within ±1.96 sd only 90 % of the time, the bottom of the
/// coverage the surrogates promise (0.90-0.99). A gain in log density can come from
/// accuracy alone: on 200 Borehole points the squared exponential gained 0.36 ± 0.18 per
/// point over Matérn 5/2 in that cross-validation while its held-out rms was 1.77 (the
/// reference's 0.88), and 2.84 on 2000 test points (95 % coverage 0.66).
pub const GUARD_CV_RMS_LIMIT: f64 = 1.96 / 1.644_853_626_951_472_2;

/// Up to this many training points the automatic choice scores every candidate by the LOO log
/// density with its hyperparameters re-estimated without each point (one warm-started fit per
/// point); above it by the closed form, whose hyperparameters have seen the left-out point.
/// On few points that bias is large and favours the smoothest kernel: on 12 points of a Matérn
/// 5/2 process in two inputs the closed form put the squared exponential first in all ten
/// seeds (by 2.2-4.9 standard errors in eight), while on 300 held-out points that choice had a
/// median log density of -1.27 against -0.07 and a median 95 % coverage of 0.60 against 0.87
/// (docs/BENCHMARKS.md). Each point's share of the likelihood, so the bias, falls as `1/n`.
pub const REFIT_LOO_UP_TO: usize = 40;

/// How many standard errors a candidate's gain over the reference must exceed on `n` training
/// points: the 0.95 quantile of Student's t with `n - 1` degrees of freedom (tabulated to 10,
/// the Cornish-Fisher expansion to the third order in `1/ν` above, within 5e-5 of the exact
/// quantile there).
pub fn guard_threshold(n: usize) -> f64 {
    // t(0.95, ν), ν = 1..10 (scipy.stats.t.ppf, four decimals).
    const TABLE: [f64; 10] = [
        6.3138, 2.9200, 2.3534, 2.1318, 2.0150, 1.9432, 1.8946, 1.8595, 1.8331, 1.8125,
    ];
    let nu = n.saturating_sub(1).max(1);
    if nu <= TABLE.len() {
        return TABLE[nu - 1];
    }
    let z: f64 = 1.644_853_626_951_472_2;
    let v = nu as f64;
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * v)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * v * v)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * v.powi(3))
}

/// How an automatic model choice went: every candidate in the order tried and which one the
/// criterion and its guard chose.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSelection {
    /// Every candidate, in the order tried.
    pub candidates: Vec<CandidateScore>,
    /// Index of the chosen candidate.
    pub chosen: usize,
    /// Index of the runner-up by [`SELECTION_CRITERION`] among the others, when there were two
    /// fitted candidates.
    pub runner_up: Option<usize>,
    /// Points of the subset the candidates were compared on, when the data had more than
    /// [`SELECTION_SAMPLES`] (their criterion values are then of that subset); `None` when
    /// they were compared on all the data.
    pub selected_on_samples: Option<usize>,
    /// Index of the reference candidate (the first tried, `None` when it could not be fitted:
    /// then the highest criterion value decides alone).
    pub reference: Option<usize>,
    /// Index of the candidate with the highest criterion value.
    pub best_by_criterion: usize,
    /// Whether the guard kept the reference although another candidate had a higher criterion
    /// value (its gain was within `guard_threshold` standard errors).
    pub guard_kept_reference: bool,
    /// How many standard errors a gain had to exceed ([`guard_threshold`] of the number of
    /// training points).
    pub guard_threshold: f64,
    /// Whether the LOO densities were computed with hyperparameters re-estimated without each
    /// point (up to [`REFIT_LOO_UP_TO`] points) rather than in closed form.
    pub refitted_loo: bool,
    /// Whether the guard ran its refitted cross-validation (see [`SELECTION_GUARD`]) for at
    /// least one candidate.
    pub refitted_cv: bool,
    /// How the chosen model's variance was calibrated (of the subset's fit, when the choice
    /// was made on a subset).
    pub calibration: VarianceCalibration,
}

impl Default for GpSettings {
    fn default() -> Self {
        Self {
            kernel: Kernel::Matern52,
            starts: 8,
            seed: 0,
            nugget: DEFAULT_JITTER,
            max_iter: 200,
            noise: Noise::Fixed,
            mean: MeanFunction::Constant,
            choose: ModelChoice::default(),
        }
    }
}

/// Everything that defines a fitted process besides its data (see [`Gp::from_hyperparameters`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Hyperparameters {
    /// Correlation function.
    pub kernel: Kernel,
    /// Mean function.
    pub mean: MeanFunction,
    /// Length scales in unit-box coordinates, one per input.
    pub length_scales: Vec<f64>,
    /// Nugget relative to the process variance.
    pub nugget: f64,
    /// Whether the nugget was estimated (it then models noise) or a fixed jitter.
    pub noise: Noise,
    /// What the maximum-likelihood process variance is multiplied by (1 when uncalibrated; see
    /// [`VarianceCalibration`]).
    pub variance_factor: f64,
}

/// How the automatic model choice calibrated the chosen model's variance. The likelihood's
/// process variance is estimated with the hyperparameters that fit the data best, so on few
/// points it is often too small: the intervals are then too narrow where the data are thin.
/// The chosen model is refitted without each fold of a [`GUARD_CV_FOLDS`]-fold
/// cross-validation (the guard's), and when the rms of its held-out standardised residuals is
/// above 1 its whole covariance (process variance, and the noise, which is a ratio of it) is
/// multiplied by that rms squared: Bachoc's (2013) cross-validation estimate of the variance,
/// on refitted folds. The mean does not change. The factor is never below 1: a fold fit sees
/// four fifths of the points, so its errors overstate the full fit's, and a factor below 1
/// would narrow intervals on that biased evidence. The folds are the guard's, and so are
/// their fits when the guard has made them: each starts from the chosen model's optimum. On
/// the peers' suite (docs/peers, 2026-12-17, 2000 test points) the 95 % coverage rose from
/// 0.773 to 0.839 on 50 piston points (factor 1.45) and from 0.887 to 0.914 on 1000 borehole
/// points (1.30), by 0.01-0.02 on the other 200- and 1000-point rows whose factor was
/// 1.09-1.28, and stayed where it was on Hartmann-6 at 50 points (0.865, factor 1: these
/// warm-started folds do not see its overconfidence; more fresh starts per fold did not
/// either). On 20 points the factors are 1.6-4.6 and the coverage 0.85-1.0 (from
/// 0.67-0.97): wider than needed on Borehole (1.000), but no longer 0.67 on Hartmann-6.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VarianceCalibration {
    /// The rms of the chosen model's held-out standardised residuals in the refitted
    /// cross-validation (`None` when no fold could be refitted; the factor is then 1).
    pub cv_standardised_rms: Option<f64>,
    /// `max(1, rms²)`: what the process variance was multiplied by.
    pub variance_factor: f64,
}

impl VarianceCalibration {
    fn of_rms(rms: Option<f64>) -> Self {
        Self {
            cv_standardised_rms: rms,
            variance_factor: rms
                .filter(|r| r.is_finite())
                .map_or(1.0, |r| (r * r).max(1.0)),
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

/// Leave-one-out and likelihood diagnostics and the fitted hyperparameters, in the output's
/// units.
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
    /// Length scales in unit-box coordinates.
    pub length_scales: Vec<f64>,
    /// Nugget relative to the process variance.
    pub nugget: f64,
    /// Whether the nugget was estimated as noise.
    pub noise_estimated: bool,
    /// Nugget times process variance, in output units² (the noise variance when estimated).
    pub noise_variance: f64,
    /// The jitter the fit started from (the requested one, or [`jitter_floor`] of the points if
    /// larger) when the Cholesky failed with it and the fit raised it (×100 at a time) to
    /// [`Diagnostics::nugget`]; `None` when it was not raised (or the nugget was estimated).
    pub nugget_raised_from: Option<f64>,
    /// The automatic model choice, when the model was chosen.
    pub model_selection: Option<ModelSelection>,
    /// Process variance in output units² (calibrated: the likelihood's estimate times
    /// `variance_factor`).
    pub process_variance: f64,
    /// What the likelihood's process variance was multiplied by (see [`VarianceCalibration`]).
    pub variance_factor: f64,
    /// Mean coefficients in output units: `[β0]` or `[β0, β1..βd]` per unit-box coordinate.
    pub mean_coefficients: Vec<f64>,
}

/// A mean and standard deviation, in the output's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Posterior mean.
    pub mean: f64,
    /// Posterior standard deviation of the latent function (without observation noise).
    pub sd: f64,
}

/// Training data in the layout the numerics want: inputs row-major `n×d`, standardised
/// outputs, and the mean basis column-major `n×p`.
#[derive(Debug, Clone)]
struct Data {
    n: usize,
    d: usize,
    x: Vec<f64>,
    ys: Vec<f64>,
    mean: MeanFunction,
    p: usize,
    basis: Vec<f64>,
}

impl Data {
    fn new(x: &[Vec<f64>], ys: Vec<f64>, mean: MeanFunction) -> Self {
        let (n, d) = (x.len(), x[0].len());
        let p = mean.size(d);
        let mut basis = vec![0.0; n * p];
        let mut row = vec![0.0; p];
        for (i, xi) in x.iter().enumerate() {
            mean.basis_into(xi, &mut row);
            for (c, v) in row.iter().enumerate() {
                basis[i + c * n] = *v;
            }
        }
        Self {
            n,
            d,
            x: x.iter().flatten().copied().collect(),
            ys,
            mean,
            p,
            basis,
        }
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.x[i * self.d..(i + 1) * self.d]
    }

    /// Inputs divided by the length scales, row-major.
    fn scaled(&self, l: &[f64]) -> Vec<f64> {
        self.x
            .chunks_exact(self.d)
            .flat_map(|r| r.iter().zip(l).map(|(v, s)| v / s))
            .collect()
    }
}

/// The correlation matrix `C + gI` (column-major) and, if asked, the kernel's `1/r dk/dr` at
/// every pair (column-major upper triangle), both from one pass over the pairs; for product
/// kernels, whose derivatives need the correlation itself, that triangle holds `C`.
///
/// Column `j`'s pairs `i < j` are computed together, from the inputs input after input
/// (`xt[k * n + i]`), into the contiguous upper part of the column: the squared distances
/// (or a product kernel's polynomial factors and summed absolute differences) accumulate
/// input by input, then the kernel converts the whole slice with [`super::kernel::exp`], in
/// loops that [`vectorised`] compiles for the machine's vector width. The lower triangle is
/// the mirror. A fit and a rebuild from stored hyperparameters both come through here, so
/// they build the same matrix to the bit.
fn correlation(
    kernel: Kernel,
    data: &Data,
    xs: &[f64],
    nugget: f64,
    want_derivative: bool,
) -> (Vec<f64>, Vec<f64>) {
    let (n, d) = (data.n, data.d);
    let xt = transposed(xs, n, d);
    let mut r = vec![0.0; n * n];
    let mut w = if want_derivative {
        vec![0.0; n * n]
    } else {
        Vec::new()
    };
    vectorised!(<'a> (kernel: Kernel = kernel, xs: &'a [f64] = xs, xt: &'a [f64] = &xt, r: &'a mut [f64] = &mut r, w: &'a mut [f64] = &mut w, n: usize = n, d: usize = d) -> () {
        let mut acc = vec![0.0; n];
        let mut sum = vec![0.0; n];
        for j in 1..n {
            let xj = &xs[j * d..(j + 1) * d];
            let col = &mut r[j * n..j * n + j];
            if kernel.is_product() {
                let (poly, sum) = (&mut acc[..j], &mut sum[..j]);
                poly.fill(1.0);
                sum.fill(0.0);
                for (k, &xjk) in xj.iter().enumerate() {
                    let xk = &xt[k * n..k * n + j];
                    match kernel {
                        Kernel::Matern52Product => product_factors(Kernel::Matern52Product, xk, xjk, poly, sum),
                        _ => product_factors(Kernel::Matern32Product, xk, xjk, poly, sum),
                    }
                }
                let c = kernel.factor_rate();
                for ((v, p), s) in col.iter_mut().zip(&*poly).zip(&*sum) {
                    *v = p * super::kernel::exp(-c * s);
                }
                // Far apart in many inputs the polynomials could overflow: there the factors
                // one by one, as `Kernel::product_corr` does.
                for (i, v) in col.iter_mut().enumerate() {
                    if c * sum[i] >= 700.0 {
                        *v = kernel.corr_scaled(&xs[i * d..(i + 1) * d], xj);
                    }
                }
                if !w.is_empty() {
                    w[j * n..j * n + j].copy_from_slice(col);
                }
            } else {
                let sq = &mut acc[..j];
                sq.fill(0.0);
                for (k, &xjk) in xj.iter().enumerate() {
                    for (v, x) in sq.iter_mut().zip(&xt[k * n..k * n + j]) {
                        let t = x - xjk;
                        *v += t * t;
                    }
                }
                if w.is_empty() {
                    col.copy_from_slice(sq);
                    kernel.corr_of_squared_in_place(col);
                } else {
                    kernel.corr_and_dcorr_over_r_of_squared(sq, col, &mut w[j * n..j * n + j]);
                }
            }
        }
    });
    for j in 0..n {
        for i in 0..j {
            r[j + i * n] = r[i + j * n];
        }
        r[j + j * n] = 1.0 + nugget;
    }
    (r, w)
}

/// Row-major `n × d` inputs input after input: `xt[k * n + i] = xs[i * d + k]`.
fn transposed(xs: &[f64], n: usize, d: usize) -> Vec<f64> {
    (0..d * n).map(|t| xs[(t % n) * d + t / n]).collect()
}

/// One input's share of a product kernel's correlations between point `j` (coordinate `xjk`)
/// and the points before it (coordinates `xk`): `poly[i] *= p(|s_i|)`, `sum[i] += |s_i|`,
/// `s_i = xk[i] - xjk`. `kernel` is a constant at each call, so the loop has no branch.
#[inline(always)]
fn product_factors(kernel: Kernel, xk: &[f64], xjk: f64, poly: &mut [f64], sum: &mut [f64]) {
    for ((p, s), x) in poly.iter_mut().zip(sum.iter_mut()).zip(xk) {
        let a = (x - xjk).abs();
        *p *= kernel.factor_poly(a);
        *s += a;
    }
}

#[derive(Debug, Clone)]
struct Core {
    factor: Factor,
    /// `FᵀR⁻¹F`, factored.
    gram: Cholesky<f64, Dyn>,
    /// `R⁻¹F`, column-major `n×p`.
    rinv_f: Vec<f64>,
    beta: Vec<f64>,
    sigma2: f64,
    alpha: Vec<f64>,
    lml: f64,
}

impl Core {
    fn gram_solve(&self, v: &[f64]) -> Vec<f64> {
        self.gram
            .solve(&DVector::from_column_slice(v))
            .as_slice()
            .to_vec()
    }

    /// `uᵀ(FᵀR⁻¹F)⁻¹u`.
    fn gram_form(&self, u: &[f64]) -> f64 {
        u.iter().zip(self.gram_solve(u)).map(|(a, b)| a * b).sum()
    }
}

fn build_core(data: &Data, r: Vec<f64>) -> Option<Core> {
    let (n, p) = (data.n, data.p);
    let factor = Factor::new(r, n)?;
    let mut rinv_f = data.basis.clone();
    factor.solve_in_place(&mut rinv_f, p);
    let gram = DMatrix::from_fn(p, p, |a, b| {
        (0..n)
            .map(|i| data.basis[i + a * n] * rinv_f[i + b * n])
            .sum::<f64>()
    });
    let gram = Cholesky::new(gram)?;
    let fty = DVector::from_fn(p, |a, _| {
        (0..n).map(|i| rinv_f[i + a * n] * data.ys[i]).sum::<f64>()
    });
    let beta = gram.solve(&fty).as_slice().to_vec();
    let resid: Vec<f64> = (0..n)
        .map(|i| data.ys[i] - (0..p).map(|a| data.basis[i + a * n] * beta[a]).sum::<f64>())
        .collect();
    let alpha = factor.solve(&resid);
    let sigma2 = (resid.iter().zip(&alpha).map(|(a, b)| a * b).sum::<f64>() / n as f64).max(1e-300);
    let lml = -0.5 * n as f64 * (sigma2.ln() + 1.0 + (2.0 * std::f64::consts::PI).ln())
        - 0.5 * factor.log_det();
    if !lml.is_finite() || beta.iter().any(|b| !b.is_finite()) {
        return None;
    }
    Some(Core {
        factor,
        gram,
        rinv_f,
        beta,
        sigma2,
        alpha,
        lml,
    })
}

/// The hyperparameters being optimised: `θ = log l` with a fixed nugget, or `(log l, log g)`.
#[derive(Debug, Clone, Copy)]
enum Param {
    FixedNugget(f64),
    EstimatedNugget,
}

impl Param {
    fn unpack(self, theta: &[f64], d: usize) -> (Vec<f64>, f64) {
        let l = theta[..d].iter().map(|v| v.exp()).collect();
        let g = match self {
            Param::FixedNugget(g) => g,
            Param::EstimatedNugget => theta[d].exp(),
        };
        (l, g)
    }
}

/// Concentrated log likelihood and its gradient with respect to `θ`. The gradient's sum over
/// pairs runs column by column of the upper triangle, input by input over contiguous slices
/// (as in [`correlation`]), in [`weighted_sum`]'s partial sums.
fn lml_and_grad(
    kernel: Kernel,
    data: &Data,
    theta: &[f64],
    param: Param,
) -> Option<(f64, Vec<f64>)> {
    let (n, d) = (data.n, data.d);
    let (l, g) = param.unpack(theta, d);
    let xs = data.scaled(&l);
    let (r, w) = correlation(kernel, data, &xs, g, true);
    let core = build_core(data, r)?;
    let rinv = core.factor.inverse_by_triangles();
    let mut grad = vec![0.0; theta.len()];
    let a_scaled: Vec<f64> = core.alpha.iter().map(|a| a / core.sigma2).collect();
    let xt = transposed(&xs, n, d);
    let (grad_l, grad_g) = grad.split_at_mut(d);
    vectorised!(<'a> (kernel: Kernel = kernel, xs: &'a [f64] = &xs, xt: &'a [f64] = &xt, rinv: &'a [f64] = &rinv, w: &'a [f64] = &w, a_scaled: &'a [f64] = &a_scaled, alpha: &'a [f64] = &core.alpha, grad_l: &'a mut [f64] = grad_l, n: usize = n, d: usize = d) -> () {
        let mut c = vec![0.0; n];
        for j in 1..n {
            let xj = &xs[j * d..(j + 1) * d];
            let (rinv_j, w_j) = (&rinv[j * n..j * n + j], &w[j * n..j * n + j]);
            let c = &mut c[..j];
            // W_ij = α_i α_j / σ² - (R⁻¹)_ij, counted twice for the symmetric pair (the ½
            // cancels).
            for (((c, a), ri), wi) in c.iter_mut().zip(&a_scaled[..j]).zip(rinv_j).zip(w_j) {
                *c = -(a * alpha[j] - ri) * wi;
            }
            for (k, (gk, &xjk)) in grad_l.iter_mut().zip(xj).enumerate() {
                let xk = &xt[k * n..k * n + j];
                *gk += match kernel {
                    // ∂R_ij/∂log l_k = -R_ij s_k g'(s_k)/g(s_k), s_k = (x_ik - x_jk)/l_k.
                    Kernel::Matern52Product => weighted_sum(c, xk, |x| {
                        let s = x - xjk;
                        s * Kernel::Matern52Product.factor_dlog(s)
                    }),
                    Kernel::Matern32Product => weighted_sum(c, xk, |x| {
                        let s = x - xjk;
                        s * Kernel::Matern32Product.factor_dlog(s)
                    }),
                    // ∂R_ij/∂log l_k = -(1/r dk/dr) (x_ik - x_jk)²/l_k².
                    _ => weighted_sum(c, xk, |x| {
                        let t = x - xjk;
                        t * t
                    }),
                };
            }
        }
    });
    if let Param::EstimatedNugget = param {
        // ½ tr(W g I) = ½ g (|α|²/σ² - tr R⁻¹).
        let aa: f64 = core.alpha.iter().zip(&a_scaled).map(|(a, b)| a * b).sum();
        let tr: f64 = (0..n).map(|i| rinv[i + i * n]).sum();
        grad_g[0] = 0.5 * g * (aa - tr);
    }
    Some((core.lml, grad))
}

/// The concentrated log marginal likelihood of `y` (standardised) at the given
/// hyperparameters and its gradient with respect to `log l` (and `log g` with
/// [`Noise::Estimated`]): what the optimiser sees, exposed for benchmarks and checks.
pub fn lml_with_gradient(
    x: &[Vec<f64>],
    y: &[f64],
    h: &Hyperparameters,
) -> Result<(f64, Vec<f64>), GpError> {
    let (ys, _, _) = validate_and_standardise(x, y)?;
    let data = Data::new(x, ys, h.mean);
    let mut theta: Vec<f64> = h.length_scales.iter().map(|l| l.ln()).collect();
    let param = match h.noise {
        Noise::Fixed => Param::FixedNugget(h.nugget),
        Noise::Estimated => {
            theta.push(h.nugget.ln());
            Param::EstimatedNugget
        }
    };
    lml_and_grad(h.kernel, &data, &theta, param)
        .ok_or(GpError::NotPositiveDefinite { nugget: h.nugget })
}

/// Runs `job(0..count)` on up to `threads` scoped threads, each taking the next index when it
/// is free (starts differ in length, so a fixed split would leave a thread idle); the results
/// come back in index order whatever the timing, so callers stay deterministic.
fn run_indexed<T: Send>(count: usize, threads: usize, job: impl Fn(usize) -> T + Sync) -> Vec<T> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let threads = threads.clamp(1, count.max(1));
    if threads == 1 {
        return (0..count).map(job).collect();
    }
    let next = AtomicUsize::new(0);
    let mut out: Vec<(usize, T)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                let (job, next) = (&job, &next);
                s.spawn(move || {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= count {
                            break done;
                        }
                        done.push((i, job(i)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a fit thread panicked"))
            .collect()
    });
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, v)| v).collect()
}

/// A fitted process.
#[derive(Debug, Clone)]
pub struct Gp {
    kernel: Kernel,
    data: Data,
    y: Vec<f64>,
    y_mean: f64,
    y_std: f64,
    length_scales: Vec<f64>,
    nugget: f64,
    noise: Noise,
    core: Core,
    /// The requested jitter, when the Cholesky failed with it and it was raised.
    nugget_raised_from: Option<f64>,
    /// The automatic model choice that gave this process, if any.
    selection: Option<ModelSelection>,
    /// What `core.sigma2` (the likelihood's estimate) was multiplied by.
    variance_factor: f64,
    /// The training inputs divided by the length scales (row-major `n × d`) and the length
    /// scales' reciprocals: the per-point evaluations (the optimisers' objectives) then need
    /// no division and no allocation.
    scaled: Scaled,
}

/// [`Gp`]'s inputs in length-scale units.
#[derive(Debug, Clone, PartialEq)]
struct Scaled {
    /// Point after point (`x[j * d + k]`).
    x: Vec<f64>,
    /// The same, input after input (`xt[k * n + j]`), for loops over the data that vectorise.
    xt: Vec<f64>,
    inv_length_scales: Vec<f64>,
}

impl Scaled {
    fn new(data: &Data, length_scales: &[f64]) -> Self {
        let x = data.scaled(length_scales);
        let (n, d) = (data.n, data.d);
        let xt = transposed(&x, n, d);
        Self {
            x,
            xt,
            inv_length_scales: length_scales.iter().map(|l| 1.0 / l).collect(),
        }
    }
}

/// Length-scale bounds and the range of the optimiser's starts, from the design; and the
/// smallest estimated noise ratio, from the outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LengthScaleRange {
    /// Median distance from a training point to its nearest neighbour (unit box).
    pub spacing: f64,
    /// Lower bound: a tenth of the spacing (at least [`MIN_LENGTH_SCALE`]). Shorter scales make
    /// neighbouring points uncorrelated: the process is then white noise between them, which
    /// no design of this density can support.
    pub lower: f64,
    /// Upper bound, [`MAX_LENGTH_SCALE`].
    pub upper: f64,
    /// Starts are spread log-uniformly from the spacing up to `start_upper`.
    pub start_lower: f64,
    /// Five ranges, or ten spacings when the design is sparser than that.
    pub start_upper: f64,
    /// Smallest estimated noise ratio: [`NOISE_BOUNDS`]`.0`, or the square of the outputs'
    /// round-off in standardised units (64 ε max|y| / sd), or [`jitter_floor`] of the number
    /// of points, whichever is largest, so that an estimated noise never goes below what the
    /// numbers can resolve.
    pub noise_lower: f64,
}

impl LengthScaleRange {
    /// From unit-box inputs `x` and raw outputs `y` (at least two points).
    pub fn of(x: &[Vec<f64>], y: &[f64]) -> Self {
        let n = x.len();
        let mut nn: Vec<f64> = (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&j| j != i)
                    .map(|j| dist(&x[i], &x[j]))
                    .fold(f64::INFINITY, f64::min)
            })
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        nn.sort_by(f64::total_cmp);
        let spacing = if nn.is_empty() { 0.1 } else { nn[nn.len() / 2] };
        let lower = (0.1 * spacing).max(MIN_LENGTH_SCALE);
        let start_lower = spacing.max(lower);
        let start_upper = (10.0 * spacing).clamp(5.0, MAX_LENGTH_SCALE);
        let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
        let sd = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len().max(1) as f64).sqrt();
        let big = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let resolution = if sd > 0.0 {
            64.0 * f64::EPSILON * big / sd
        } else {
            0.0
        };
        Self {
            spacing,
            lower,
            upper: MAX_LENGTH_SCALE,
            start_lower,
            start_upper,
            noise_lower: (resolution * resolution)
                .max(jitter_floor(n))
                .clamp(NOISE_BOUNDS.0, 1e-2),
        }
    }
}

/// Starting points in `θ` (log length scales, then the log noise ratio when estimated): a
/// random Latin hypercube over the start range, seeded.
fn lhs_starts(
    count: usize,
    d: usize,
    estimated: bool,
    range: &LengthScaleRange,
    seed: u64,
) -> Vec<Vec<f64>> {
    let dims = d + usize::from(estimated);
    let (s_lo, s_hi) = (range.start_lower.ln(), range.start_upper.ln());
    let (g_lo, g_hi) = (range.noise_lower.max(1e-6).ln(), 0.3f64.ln());
    latin_hypercube(&LhsSettings {
        samples: count.max(1),
        dims,
        criterion: LhsCriterion::Random,
        iterations: 0,
        seed,
    })
    .into_iter()
    .map(|u| {
        u.iter()
            .enumerate()
            .map(|(k, u)| {
                if k < d {
                    s_lo + u * (s_hi - s_lo)
                } else {
                    g_lo + u * (g_hi - g_lo)
                }
            })
            .collect()
    })
    .collect()
}

/// What one maximum-likelihood fit from given starts found.
struct Optimum {
    length_scales: Vec<f64>,
    nugget: f64,
    core: Core,
    /// The fixed jitter it started from, when it had to be raised.
    raised_from: Option<f64>,
}

/// Maximises the likelihood from every start (on two threads from [`PARALLEL_FROM`] points) and
/// rebuilds the best; a fixed jitter (at least [`MIN_JITTER`] and [`jitter_floor`] of the
/// points) is raised ×100 (up to [`MAX_NUGGET`]) while every start fails.
fn optimise(
    kernel: Kernel,
    data: &Data,
    settings: &GpSettings,
    range: &LengthScaleRange,
    starts: &[Vec<f64>],
) -> Result<Optimum, GpError> {
    let d = data.d;
    let estimated = settings.noise == Noise::Estimated;
    let mut lo = vec![range.lower.ln(); d];
    let mut hi = vec![range.upper.ln(); d];
    if estimated {
        lo.push(range.noise_lower.ln());
        hi.push(NOISE_BOUNDS.1.ln());
    }
    // Interpolated backtracking: a warm-started refit's unit first step is far too long, and
    // halving took about five evaluations to come back (docs/BENCHMARKS.md, 2026-12-18).
    let opt = LbfgsbSettings {
        max_iter: settings.max_iter,
        line_search: LineSearch::Interpolating,
        ..LbfgsbSettings::default()
    };
    let threads = if data.n >= PARALLEL_FROM {
        std::thread::available_parallelism().map_or(1, |c| c.get().min(2))
    } else {
        1
    };
    let first = settings.nugget.max(MIN_JITTER).max(jitter_floor(data.n));
    let mut nugget = first;
    loop {
        let param = if estimated {
            Param::EstimatedNugget
        } else {
            Param::FixedNugget(nugget)
        };
        let results = run_indexed(starts.len(), threads, |s| {
            minimize_lbfgsb(
                |t| {
                    lml_and_grad(kernel, data, t, param)
                        .map(|(v, g)| (-v, g.iter().map(|v| -v).collect()))
                },
                &starts[s],
                &lo,
                &hi,
                &opt,
            )
        });
        // The first of the best: ties go to the lower start index, independent of timing.
        let mut best: Option<(f64, Vec<f64>)> = None;
        for r in results.into_iter().flatten() {
            if best.as_ref().is_none_or(|b| r.value < b.0) {
                best = Some((r.value, r.x));
            }
        }
        if let Some((_, theta)) = best {
            let (l, g) = param.unpack(&theta, d);
            let (r, _) = correlation(kernel, data, &data.scaled(&l), g, false);
            if let Some(core) = build_core(data, r) {
                return Ok(Optimum {
                    length_scales: l,
                    nugget: g,
                    core,
                    raised_from: (!estimated && nugget > first).then_some(first),
                });
            }
        }
        if estimated {
            return Err(GpError::NotPositiveDefinite {
                nugget: NOISE_BOUNDS.1,
            });
        }
        if nugget >= MAX_NUGGET {
            return Err(GpError::NotPositiveDefinite { nugget });
        }
        nugget = (nugget * 100.0).min(MAX_NUGGET);
    }
}

impl Gp {
    /// Fits hyperparameters by maximum likelihood. `x`: (n, d) unit-box inputs; `y`: n outputs.
    /// With [`GpSettings::choose`], fits every candidate model and keeps the one of highest
    /// leave-one-out log predictive density (see [`Gp::fit_candidates`]).
    pub fn fit(x: &[Vec<f64>], y: &[f64], settings: &GpSettings) -> Result<Self, GpError> {
        if settings.choose.any() {
            return Self::fit_candidates(x, y, settings);
        }
        let (ys, y_mean, y_std) = validate_and_standardise(x, y)?;
        let data = Data::new(x, ys, settings.mean);
        let range = LengthScaleRange::of(x, y);
        let starts = lhs_starts(
            settings.starts,
            data.d,
            settings.noise == Noise::Estimated,
            &range,
            settings.seed,
        );
        let o = optimise(settings.kernel, &data, settings, &range, &starts)?;
        Ok(Self::from_optimum(
            settings.kernel,
            data,
            y,
            y_mean,
            y_std,
            settings.noise,
            o,
        ))
    }

    fn from_optimum(
        kernel: Kernel,
        data: Data,
        y: &[f64],
        y_mean: f64,
        y_std: f64,
        noise: Noise,
        o: Optimum,
    ) -> Self {
        Self {
            kernel,
            scaled: Scaled::new(&data, &o.length_scales),
            data,
            y: y.to_vec(),
            y_mean,
            y_std,
            length_scales: o.length_scales,
            nugget: o.nugget,
            noise,
            core: o.core,
            nugget_raised_from: o.raised_from,
            selection: None,
            variance_factor: 1.0,
        }
    }

    /// The automatic model choice. Candidates: every kernel of [`Kernel::ALL`] (or only
    /// `settings.kernel`) with each mean function (or only `settings.mean`), `settings.kernel`
    /// and `settings.mean` first. The first candidate gets all `settings.starts` starts; every
    /// later one starts from the best optimum found so far plus a quarter of the starts (at
    /// least one), since the optima of related kernels lie close in log length scale. The
    /// criterion is the mean leave-one-out log predictive density (closed form, see
    /// [`Gp::loo`]): unlike the likelihood of the training data it measures how well each
    /// model predicts data it has not seen, mean and variance together, so a model that
    /// overfits (too short scales, overconfident) or underfits (too smooth) loses. Ties go to
    /// the earlier candidate. Guard: the first candidate (`settings.kernel` with
    /// `settings.mean`, Matérn 5/2 with a constant mean by default) is the reference, and
    /// a riskier one replaces it only when its gain (the mean of the paired per-point differences of
    /// LOO log density) is significant ([`SELECTION_GUARD`], [`guard_threshold`] standard
    /// errors of that mean). On few points the mean density is decided by one or two points
    /// (paper 003's 20 samples chose an over-confident squared exponential by a gain of 0.12
    /// per point), so a gain within its own noise is no evidence against the reference. A
    /// riskier candidate must also gain significantly in a refitted [`GUARD_CV_FOLDS`]-fold
    /// cross-validation, a rougher one must gain there at all, and the other form of the
    /// reference's kernel by more than one standard error ([`SELECTION_GUARD`]).
    ///
    /// With more than [`SELECTION_SAMPLES`] points the candidates are compared on a seeded
    /// random subset of that many, and the chosen one is then fitted to all the points from the
    /// subset's optimum plus a quarter of the starts.
    pub fn fit_candidates(
        x: &[Vec<f64>],
        y: &[f64],
        settings: &GpSettings,
    ) -> Result<Self, GpError> {
        if x.len() > SELECTION_SAMPLES && y.len() == x.len() {
            return Self::fit_chosen_on_subset(x, y, settings);
        }
        let (ys, y_mean, y_std) = validate_and_standardise(x, y)?;
        let range = LengthScaleRange::of(x, y);
        let estimated = settings.noise == Noise::Estimated;
        let d = x[0].len();
        let kernels: Vec<Kernel> = if settings.choose.kernel {
            std::iter::once(settings.kernel)
                .chain(Kernel::ALL.into_iter().filter(|k| *k != settings.kernel))
                .collect()
        } else {
            vec![settings.kernel]
        };
        let means: Vec<MeanFunction> = if settings.choose.mean {
            let other = match settings.mean {
                MeanFunction::Constant => MeanFunction::Linear,
                MeanFunction::Linear => MeanFunction::Constant,
            };
            vec![settings.mean, other]
        } else {
            vec![settings.mean]
        };
        let lhs = lhs_starts(settings.starts, d, estimated, &range, settings.seed);
        let few = (settings.starts / 4).max(1);
        let refit = x.len() <= REFIT_LOO_UP_TO;
        let mut best_theta: Option<Vec<f64>> = None;
        let mut candidates = Vec::new();
        let mut fitted: Vec<Option<Self>> = Vec::new();
        let mut densities: Vec<Option<Vec<f64>>> = Vec::new();
        let mut first_error = None;
        for (i, (mean, kernel)) in means
            .iter()
            .flat_map(|m| kernels.iter().map(move |k| (*m, *k)))
            .enumerate()
        {
            let data = Data::new(x, ys.clone(), mean);
            let starts: Vec<Vec<f64>> = match &best_theta {
                None => lhs.clone(),
                Some(t) => std::iter::once(t.clone())
                    .chain(lhs_starts(
                        few,
                        d,
                        estimated,
                        &range,
                        settings.seed.wrapping_add(i as u64),
                    ))
                    .collect(),
            };
            let gp = optimise(kernel, &data, settings, &range, &starts)
                .map(|o| Self::from_optimum(kernel, data, y, y_mean, y_std, settings.noise, o));
            match gp {
                Ok(gp) => {
                    let lml = gp.core.lml;
                    let mut theta: Vec<f64> = gp.length_scales.iter().map(|l| l.ln()).collect();
                    if estimated {
                        theta.push(gp.nugget.ln());
                    }
                    let each = if refit {
                        gp.refitted_loo_log_densities(settings, &range, &theta)
                    } else {
                        gp.loo_log_densities()
                    };
                    let lpd = each.iter().sum::<f64>() / each.len() as f64;
                    let better = candidates
                        .iter()
                        .filter_map(|c: &CandidateScore| c.loo_log_density)
                        .all(|v| lpd > v);
                    if (better && lpd.is_finite()) || best_theta.is_none() {
                        best_theta = Some(theta);
                    }
                    candidates.push(CandidateScore {
                        kernel,
                        mean,
                        loo_log_density: lpd.is_finite().then_some(lpd),
                        log_marginal_likelihood: Some(lml),
                        gain_over_reference: None,
                        gain_standard_error: None,
                        cv_gain_over_reference: None,
                        cv_gain_standard_error: None,
                        cv_standardised_rms: None,
                    });
                    densities.push(lpd.is_finite().then_some(each));
                    fitted.push(Some(gp));
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                    candidates.push(CandidateScore {
                        kernel,
                        mean,
                        loo_log_density: None,
                        log_marginal_likelihood: None,
                        gain_over_reference: None,
                        gain_standard_error: None,
                        cv_gain_over_reference: None,
                        cv_gain_standard_error: None,
                        cv_standardised_rms: None,
                    });
                    densities.push(None);
                    fitted.push(None);
                }
            }
        }
        let mut order: Vec<usize> = (0..candidates.len())
            .filter(|&i| fitted[i].is_some())
            .collect();
        // Highest density first; a candidate whose density is not finite ranks last; the sort
        // is stable, so ties keep the order tried.
        order.sort_by(|&a, &b| {
            let v = |i: usize| candidates[i].loo_log_density.unwrap_or(f64::NEG_INFINITY);
            v(b).total_cmp(&v(a))
        });
        let Some(&best) = order.first() else {
            return Err(first_error.unwrap_or(GpError::NotPositiveDefinite { nugget: MAX_NUGGET }));
        };
        let reference = densities[0].as_ref().map(|_| 0);
        if let Some(base) = &densities[0] {
            for (c, each) in candidates.iter_mut().zip(&densities).skip(1) {
                if let Some(each) = each {
                    let (gain, se) = paired_gain(each, base);
                    c.gain_over_reference = Some(gain);
                    c.gain_standard_error = Some(se);
                }
            }
        }
        // The highest criterion value that clears the guard (the reference itself always does):
        // a significant gain over the reference, and for a riskier candidate a significant gain
        // in the refitted cross-validation too; without a fitted reference, the highest.
        let threshold = guard_threshold(x.len());
        let significant = |g: Option<f64>, se: Option<f64>| matches!((g, se), (Some(g), Some(se)) if g > threshold * se);
        let mut refitted_cv = false;
        let mut reference_cv: Option<(Vec<f64>, Option<f64>)> = None;
        // The chosen candidate's held-out rms, when the guard computed it.
        let mut chosen_cv_rms: Option<Option<f64>> = None;
        let chosen = match reference {
            None => best,
            Some(r) => {
                let mut pick = r;
                for &i in &order {
                    if i == r {
                        break;
                    }
                    let c = &candidates[i];
                    let risky = riskier(c, &candidates[r]);
                    let other_form = other_form_of_reference(c, &candidates[r]);
                    if risky && !significant(c.gain_over_reference, c.gain_standard_error) {
                        continue;
                    }
                    refitted_cv = true;
                    let cv = |k: usize| {
                        fitted[k]
                            .as_ref()
                            .expect("a fitted candidate")
                            .refitted_cv_log_densities(settings, &range, GUARD_CV_FOLDS)
                    };
                    let (base, base_rms) = reference_cv.get_or_insert_with(|| cv(r));
                    let (each, rms) = cv(i);
                    let (gain, se) = paired_gain(&each, base);
                    let c = &mut candidates[i];
                    c.cv_gain_over_reference = Some(gain);
                    c.cv_gain_standard_error = Some(se);
                    c.cv_standardised_rms = rms;
                    let calibrated = rms.is_some_and(|v| {
                        v <= GUARD_CV_RMS_LIMIT.max(base_rms.unwrap_or(GUARD_CV_RMS_LIMIT))
                    });
                    let passes = if risky {
                        significant(Some(gain), Some(se)) && calibrated
                    } else if other_form {
                        gain > se
                    } else {
                        gain > 0.0
                    };
                    if passes {
                        pick = i;
                        chosen_cv_rms = Some(rms);
                        break;
                    }
                }
                if pick == r {
                    chosen_cv_rms = reference_cv.as_ref().map(|(_, rms)| *rms);
                }
                pick
            }
        };
        let mut gp = fitted[chosen].take().expect("a fitted candidate");
        let rms = chosen_cv_rms.unwrap_or_else(|| {
            gp.refitted_cv_log_densities(settings, &range, GUARD_CV_FOLDS)
                .1
        });
        let calibration = VarianceCalibration::of_rms(rms);
        gp.scale_variance(calibration.variance_factor);
        gp.selection = Some(ModelSelection {
            runner_up: order.iter().copied().find(|&i| i != chosen),
            guard_kept_reference: reference == Some(chosen) && best != chosen,
            guard_threshold: threshold,
            refitted_loo: refit,
            refitted_cv,
            reference,
            best_by_criterion: best,
            candidates,
            chosen,
            selected_on_samples: None,
            calibration,
        });
        Ok(gp)
    }

    /// Multiplies the process variance (and with it the noise, a ratio of it) by `factor`
    /// over the likelihood's estimate.
    fn scale_variance(&mut self, factor: f64) {
        self.core.sigma2 *= factor / self.variance_factor;
        self.variance_factor = factor;
    }

    /// [`Gp::fit_candidates`] for more than [`SELECTION_SAMPLES`] points: the choice on a
    /// seeded random subset, then the chosen model on all the points.
    fn fit_chosen_on_subset(
        x: &[Vec<f64>],
        y: &[f64],
        settings: &GpSettings,
    ) -> Result<Self, GpError> {
        use rand::SeedableRng;
        use rand::seq::SliceRandom;
        let mut pick: Vec<usize> = (0..x.len()).collect();
        pick.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(
            settings.seed ^ 0x5e1e_c7ed,
        ));
        pick.truncate(SELECTION_SAMPLES);
        pick.sort_unstable();
        let xs: Vec<Vec<f64>> = pick.iter().map(|&i| x[i].clone()).collect();
        let ys: Vec<f64> = pick.iter().map(|&i| y[i]).collect();
        let small = Self::fit_candidates(&xs, &ys, settings)?;
        let sel = small
            .selection
            .clone()
            .expect("fit_candidates records its choice");
        let (kernel, mean) = (
            sel.candidates[sel.chosen].kernel,
            sel.candidates[sel.chosen].mean,
        );
        let (ys_all, y_mean, y_std) = validate_and_standardise(x, y)?;
        let range = LengthScaleRange::of(x, y);
        let estimated = settings.noise == Noise::Estimated;
        let mut theta: Vec<f64> = small.length_scales.iter().map(|l| l.ln()).collect();
        if estimated {
            theta.push(small.nugget.ln());
        }
        let starts: Vec<Vec<f64>> = std::iter::once(theta)
            .chain(lhs_starts(
                (settings.starts / 4).max(1),
                x[0].len(),
                estimated,
                &range,
                settings.seed,
            ))
            .collect();
        let data = Data::new(x, ys_all, mean);
        let o = optimise(kernel, &data, settings, &range, &starts)?;
        let mut gp = Self::from_optimum(kernel, data, y, y_mean, y_std, settings.noise, o);
        gp.scale_variance(sel.calibration.variance_factor);
        gp.selection = Some(ModelSelection {
            selected_on_samples: Some(pick.len()),
            ..sel
        });
        Ok(gp)
    }

    /// The automatic model choice that produced this process (`None` for a fit of one named
    /// model or a rebuild from stored hyperparameters).
    pub fn selection(&self) -> Option<&ModelSelection> {
        self.selection.as_ref()
    }

    /// Mean leave-one-out log predictive density per point of the standardised outputs:
    /// `(1/n) Σ log N(e_i; 0, s_i²)` with the closed-form residuals and sds of [`Gp::loo`].
    pub fn loo_log_density(&self) -> f64 {
        let each = self.loo_log_densities();
        each.iter().sum::<f64>() / each.len() as f64
    }

    /// Each training point's leave-one-out log predictive density (standardised outputs) with
    /// the hyperparameters re-estimated without the point: one likelihood fit per point, started
    /// from `theta` (this fit's log length scales, and log noise ratio when estimated), of the
    /// observation (latent variance plus noise). A point whose refit fails keeps its
    /// closed-form density.
    fn refitted_loo_log_densities(
        &self,
        settings: &GpSettings,
        range: &LengthScaleRange,
        theta: &[f64],
    ) -> Vec<f64> {
        use rayon::prelude::*;
        let n = self.data.n;
        let closed = self.loo_log_densities();
        // The refits are independent: on the caller's rayon pool, collected in point order,
        // so the densities do not depend on the thread count.
        (0..n)
            .into_par_iter()
            .map(|i| {
                let others: Vec<usize> = (0..n).filter(|&j| j != i).collect();
                match self.refit_on(&others, settings, range, theta) {
                    Some(gp) => gp.observation_score(self.data.row(i), self.y[i]).0,
                    None => closed[i],
                }
            })
            .collect()
    }

    /// Each training point's held-out log predictive density (standardised outputs) in a
    /// `folds`-fold cross-validation with the hyperparameters re-estimated without each fold
    /// (one fit per fold, started from this fit's optimum). The folds are a random partition
    /// seeded by `settings.seed`, so two candidates scored with the same settings are paired
    /// point by point. A fold whose refit fails keeps its points' closed-form LOO densities.
    /// Also returns the rms of the held-out standardised residuals `(y - mean) / sd` (`None`
    /// when no fold could be refitted).
    fn refitted_cv_log_densities(
        &self,
        settings: &GpSettings,
        range: &LengthScaleRange,
        folds: usize,
    ) -> (Vec<f64>, Option<f64>) {
        use rand::SeedableRng;
        use rand::seq::SliceRandom;
        let n = self.data.n;
        let mut theta: Vec<f64> = self.length_scales.iter().map(|l| l.ln()).collect();
        if self.noise == Noise::Estimated {
            theta.push(self.nugget.ln());
        }
        let mut perm: Vec<usize> = (0..n).collect();
        perm.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(
            settings.seed ^ 0xcf01_d5ee,
        ));
        let mut fold_of = vec![0; n];
        for (k, &i) in perm.iter().enumerate() {
            fold_of[i] = k % folds;
        }
        let closed = self.loo_log_densities();
        let mut out = closed.clone();
        let mut z2 = Vec::new();
        // The folds' refits on the caller's rayon pool, used in fold order.
        use rayon::prelude::*;
        let refits: Vec<Option<Self>> = (0..folds.min(n))
            .into_par_iter()
            .map(|f| {
                let rest: Vec<usize> = (0..n).filter(|&j| fold_of[j] != f).collect();
                self.refit_on(&rest, settings, range, &theta)
            })
            .collect();
        for (f, refit) in refits.into_iter().enumerate() {
            if let Some(gp) = refit {
                for i in (0..n).filter(|&j| fold_of[j] == f) {
                    let (density, z) = gp.observation_score(self.data.row(i), self.y[i]);
                    out[i] = density;
                    z2.push(z * z);
                }
            }
        }
        let rms = (!z2.is_empty()).then(|| (z2.iter().sum::<f64>() / z2.len() as f64).sqrt());
        (out, rms)
    }

    /// This model refitted to the training points `keep` (same kernel, mean and noise
    /// treatment, one start from `theta`, outputs standardised as in this fit); `None` when the
    /// fit fails.
    fn refit_on(
        &self,
        keep: &[usize],
        settings: &GpSettings,
        range: &LengthScaleRange,
        theta: &[f64],
    ) -> Option<Self> {
        let xm: Vec<Vec<f64>> = keep.iter().map(|&j| self.data.row(j).to_vec()).collect();
        let pick = |v: &[f64]| -> Vec<f64> { keep.iter().map(|&j| v[j]).collect() };
        let data = Data::new(&xm, pick(&self.data.ys), self.mean_function());
        let ym = pick(&self.y);
        optimise(self.kernel, &data, settings, range, &[theta.to_vec()])
            .ok()
            .map(|o| {
                Self::from_optimum(
                    self.kernel,
                    data,
                    &ym,
                    self.y_mean,
                    self.y_std,
                    self.noise,
                    o,
                )
            })
    }

    /// The log density of observing `y` (original units) at the unit-box point `p`, of the
    /// standardised outputs, and the standardised residual `(y - mean) / sd`: the latent sd
    /// and the noise (or jitter) together, as in the closed-form LOO's `σ²/Q_ii`.
    fn observation_score(&self, p: &[f64], y: f64) -> (f64, f64) {
        let pred = self.predict(p);
        let var = pred.sd * pred.sd + self.noise_variance();
        let (e, s) = ((y - pred.mean) / self.y_std, var.sqrt() / self.y_std);
        if s > 0.0 {
            let z = e / s;
            (
                -0.5 * (2.0 * std::f64::consts::PI * s * s).ln() - 0.5 * z * z,
                z,
            )
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        }
    }

    /// Each training point's leave-one-out log predictive density `log N(e_i; 0, s_i²)` of the
    /// standardised outputs (see [`Gp::loo_log_density`]).
    pub fn loo_log_densities(&self) -> Vec<f64> {
        self.loo()
            .iter()
            .map(|(e, s)| {
                let (e, s) = (e / self.y_std, s / self.y_std);
                if s > 0.0 {
                    -0.5 * (2.0 * std::f64::consts::PI * s * s).ln() - 0.5 * (e / s).powi(2)
                } else {
                    f64::NEG_INFINITY
                }
            })
            .collect()
    }

    /// Rebuilds a constant-mean process from stored hyperparameters (no optimisation).
    /// Deterministic: the same data and hyperparameters give the same predictions as the
    /// original fit.
    pub fn with_hyperparameters(
        x: &[Vec<f64>],
        y: &[f64],
        kernel: Kernel,
        length_scales: &[f64],
        nugget: f64,
    ) -> Result<Self, GpError> {
        Self::from_hyperparameters(
            x,
            y,
            &Hyperparameters {
                kernel,
                mean: MeanFunction::Constant,
                length_scales: length_scales.to_vec(),
                nugget,
                noise: Noise::Fixed,
                variance_factor: 1.0,
            },
        )
    }

    /// Rebuilds a process of any mean and noise model from stored hyperparameters.
    pub fn from_hyperparameters(
        x: &[Vec<f64>],
        y: &[f64],
        h: &Hyperparameters,
    ) -> Result<Self, GpError> {
        let (ys, y_mean, y_std) = validate_and_standardise(x, y)?;
        if h.length_scales.len() != x[0].len()
            || h.length_scales.iter().any(|l| !(l.is_finite() && *l > 0.0))
        {
            return Err(GpError::InvalidData(
                "length scales must be positive, one per input".into(),
            ));
        }
        if !(h.nugget.is_finite() && h.nugget >= 0.0) {
            return Err(GpError::InvalidData(
                "the nugget must be finite, >= 0".into(),
            ));
        }
        let data = Data::new(x, ys, h.mean);
        let (r, _) = correlation(
            h.kernel,
            &data,
            &data.scaled(&h.length_scales),
            h.nugget,
            false,
        );
        if !(h.variance_factor.is_finite() && h.variance_factor > 0.0) {
            return Err(GpError::InvalidData(
                "the variance factor must be finite, > 0".into(),
            ));
        }
        let mut core =
            build_core(&data, r).ok_or(GpError::NotPositiveDefinite { nugget: h.nugget })?;
        core.sigma2 *= h.variance_factor;
        Ok(Self {
            kernel: h.kernel,
            scaled: Scaled::new(&data, &h.length_scales),
            data,
            y: y.to_vec(),
            y_mean,
            y_std,
            length_scales: h.length_scales.clone(),
            nugget: h.nugget,
            noise: h.noise,
            core,
            nugget_raised_from: None,
            selection: None,
            variance_factor: h.variance_factor,
        })
    }

    /// This process with one more training point `(p, y)` and the same hyperparameters (no
    /// optimisation): what a batch acquisition uses to "believe" a chosen point's predicted
    /// value before choosing the next (kriging believer, Ginsbourger et al. 2010). The
    /// posterior variance depends on the inputs only (and on the process variance, which is
    /// re-estimated with the extra point), so it shrinks around `p`.
    pub fn condition_on(&self, p: &[f64], y: f64) -> Result<Self, GpError> {
        let mut x: Vec<Vec<f64>> = (0..self.data.n)
            .map(|i| self.data.row(i).to_vec())
            .collect();
        x.push(p.to_vec());
        let mut ys = self.y.clone();
        ys.push(y);
        Self::from_hyperparameters(&x, &ys, &self.hyperparameters())
    }

    /// Training points.
    pub fn n_samples(&self) -> usize {
        self.data.n
    }

    /// The kernel.
    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// The mean function.
    pub fn mean_function(&self) -> MeanFunction {
        self.data.mean
    }

    /// Whether the nugget was estimated (as noise) or fixed.
    pub fn noise(&self) -> Noise {
        self.noise
    }

    /// The hyperparameters, enough to rebuild this process with [`Gp::from_hyperparameters`].
    pub fn hyperparameters(&self) -> Hyperparameters {
        Hyperparameters {
            kernel: self.kernel,
            mean: self.data.mean,
            length_scales: self.length_scales.clone(),
            nugget: self.nugget,
            noise: self.noise,
            variance_factor: self.variance_factor,
        }
    }

    /// Length scales in unit-box coordinates.
    pub fn length_scales(&self) -> &[f64] {
        &self.length_scales
    }

    /// The nugget actually used (relative to the process variance).
    pub fn nugget(&self) -> f64 {
        self.nugget
    }

    /// The jitter the fit started from, when it had to raise it (see
    /// [`Diagnostics::nugget_raised_from`]).
    pub fn nugget_raised_from(&self) -> Option<f64> {
        self.nugget_raised_from
    }

    /// Process variance in output units².
    pub fn process_variance(&self) -> f64 {
        self.core.sigma2 * self.y_std * self.y_std
    }

    /// `nugget × process variance` in output units²: the estimated noise variance with
    /// [`Noise::Estimated`], the jitter's share otherwise.
    pub fn noise_variance(&self) -> f64 {
        self.nugget * self.process_variance()
    }

    /// The constant mean (the intercept at the origin of the unit box for a linear mean) in
    /// output units.
    pub fn mean_constant(&self) -> f64 {
        self.y_mean + self.y_std * self.core.beta[0]
    }

    /// Mean coefficients in output units: `[β0]`, or `[β0, β1..βd]` per unit-box coordinate.
    pub fn mean_coefficients(&self) -> Vec<f64> {
        let mut out: Vec<f64> = self.core.beta.iter().map(|b| b * self.y_std).collect();
        out[0] += self.y_mean;
        out
    }

    fn basis(&self, p: &[f64]) -> Vec<f64> {
        let mut f = vec![0.0; self.data.p];
        self.data.mean.basis_into(p, &mut f);
        f
    }

    fn cross(&self, p: &[f64]) -> Vec<f64> {
        vectorised!(<'a> (gp: &'a Gp = self, p: &'a [f64] = p) -> Vec<f64> { gp.cross_inline(p) })
    }

    /// [`Gp::cross`] for callers already in [`vectorised`].
    #[inline(always)]
    fn cross_inline(&self, p: &[f64]) -> Vec<f64> {
        let l = &self.length_scales;
        if self.kernel.is_product() {
            (0..self.data.n)
                .map(|i| self.kernel.corr_between(p, self.data.row(i), l))
                .collect()
        } else {
            let mut r: Vec<f64> = (0..self.data.n)
                .map(|i| Kernel::squared_scaled_distance(p, self.data.row(i), l))
                .collect();
            self.kernel.corr_of_squared_in_place(&mut r);
            r
        }
    }

    /// The correlations between the scaled point `ps` and every scaled datum, into `r`.
    #[inline(always)]
    fn scaled_cross_into(&self, ps: &[f64], r: &mut [f64]) {
        let (d, xs) = (self.data.d, &self.scaled.x);
        if self.kernel.is_product() {
            for (ri, x) in r.iter_mut().zip(xs.chunks_exact(d)) {
                *ri = self.kernel.corr_scaled(ps, x);
            }
        } else {
            for (ri, x) in r.iter_mut().zip(xs.chunks_exact(d)) {
                *ri = squared_dist(ps, x);
            }
            self.kernel.corr_of_squared_in_place(r);
        }
    }

    /// `f(p) - FᵀR⁻¹r`: how far the mean's estimate at `p` leans on the data.
    fn mean_residual(&self, f: &[f64], r: &[f64]) -> Vec<f64> {
        let n = self.data.n;
        (0..self.data.p)
            .map(|a| {
                f[a] - self.core.rinv_f[a * n..(a + 1) * n]
                    .iter()
                    .zip(r)
                    .map(|(x, y)| x * y)
                    .sum::<f64>()
            })
            .collect()
    }

    fn mean_std(&self, f: &[f64], r: &[f64]) -> f64 {
        f.iter()
            .zip(&self.core.beta)
            .map(|(a, b)| a * b)
            .sum::<f64>()
            + r.iter()
                .zip(&self.core.alpha)
                .map(|(a, b)| a * b)
                .sum::<f64>()
    }

    /// Posterior mean and standard deviation at a unit-box point, including the uncertainty of
    /// the estimated mean (universal kriging variance).
    pub fn predict(&self, p: &[f64]) -> Prediction {
        let r = self.cross(p);
        let f = self.basis(p);
        let mean_s = self.mean_std(&f, &r);
        let u = self.mean_residual(&f, &r);
        let mut v = r;
        self.core.factor.lower_solve_in_place(&mut v, 1);
        let var_s = self.core.sigma2
            * (1.0 - v.iter().map(|a| a * a).sum::<f64>() + self.core.gram_form(&u));
        Prediction {
            mean: self.y_mean + self.y_std * mean_s,
            sd: self.y_std * var_s.max(0.0).sqrt(),
        }
    }

    /// [`Gp::predict`] at many points, with the triangular solves done a block of points at a
    /// time (blocked, SIMD on large models), so much faster than a loop of `predict`.
    pub fn predict_batch(&self, points: &[Vec<f64>]) -> Vec<Prediction> {
        vectorised!(<'a> (gp: &'a Gp = self, points: &'a [Vec<f64>] = points) -> Vec<Prediction> {
            gp.predict_batch_inline(points)
        })
    }

    #[inline(always)]
    fn predict_batch_inline(&self, points: &[Vec<f64>]) -> Vec<Prediction> {
        const BLOCK: usize = 256;
        let (n, d) = (self.data.n, self.data.d);
        let mut out = Vec::with_capacity(points.len());
        let mut ps = vec![0.0; d];
        for chunk in points.chunks(BLOCK) {
            let m = chunk.len();
            let mut k = vec![0.0; n * m];
            for (j, p) in chunk.iter().enumerate() {
                for (s, (v, l)) in ps.iter_mut().zip(p.iter().zip(&self.length_scales)) {
                    *s = v / l;
                }
                self.scaled_cross_into(&ps, &mut k[j * n..(j + 1) * n]);
            }
            let partial: Vec<(f64, f64)> = chunk
                .iter()
                .enumerate()
                .map(|(j, p)| {
                    let f = self.basis(p);
                    let r = &k[j * n..(j + 1) * n];
                    (
                        self.mean_std(&f, r),
                        self.core.gram_form(&self.mean_residual(&f, r)),
                    )
                })
                .collect();
            self.core.factor.lower_solve_in_place(&mut k, m);
            for (j, (mean_s, g)) in partial.into_iter().enumerate() {
                let q: f64 = k[j * n..(j + 1) * n].iter().map(|a| a * a).sum();
                let var_s = self.core.sigma2 * (1.0 - q + g);
                out.push(Prediction {
                    mean: self.y_mean + self.y_std * mean_s,
                    sd: self.y_std * var_s.max(0.0).sqrt(),
                });
            }
        }
        out
    }

    /// [`Gp::predict_mean`] at many points, with the training points scaled once per fit and no
    /// allocation per point (the sensitivity estimates evaluate tens of thousands).
    pub fn predict_mean_batch(&self, points: &[Vec<f64>]) -> Vec<f64> {
        vectorised!(<'a> (gp: &'a Gp = self, points: &'a [Vec<f64>] = points) -> Vec<f64> {
            gp.predict_mean_batch_inline(points)
        })
    }

    #[inline(always)]
    fn predict_mean_batch_inline(&self, points: &[Vec<f64>]) -> Vec<f64> {
        let (n, d) = (self.data.n, self.data.d);
        let (mut ps, mut r, mut f) = (vec![0.0; d], vec![0.0; n], vec![0.0; self.data.p]);
        points
            .iter()
            .map(|p| {
                for (s, (v, l)) in ps.iter_mut().zip(p.iter().zip(&self.length_scales)) {
                    *s = v / l;
                }
                self.scaled_cross_into(&ps, &mut r);
                self.data.mean.basis_into(p, &mut f);
                self.y_mean + self.y_std * self.mean_std(&f, &r)
            })
            .collect()
    }

    /// The posterior mean alone at a unit-box point (no variance: `O(n d)`), in output units.
    pub fn predict_mean(&self, p: &[f64]) -> f64 {
        let r = self.cross(p);
        self.y_mean + self.y_std * self.mean_std(&self.basis(p), &r)
    }

    /// The joint posterior covariance of the latent process at `points` (unit box), `m×m`
    /// column-major in output units², by the universal-kriging formulas of [`Gp::covariance`]
    /// with the triangular solves done for all points at once.
    pub fn posterior_covariance(&self, points: &[Vec<f64>]) -> Vec<f64> {
        vectorised!(<'a> (gp: &'a Gp = self, points: &'a [Vec<f64>] = points) -> Vec<f64> {
            gp.posterior_covariance_inline(points)
        })
    }

    #[inline(always)]
    fn posterior_covariance_inline(&self, points: &[Vec<f64>]) -> Vec<f64> {
        let (n, m) = (self.data.n, points.len());
        let mut v = Vec::with_capacity(n * m);
        let mut g = Vec::with_capacity(m);
        for p in points {
            let r = self.cross_inline(p);
            let u = self.mean_residual(&self.basis(p), &r);
            g.push((self.core.gram_solve(&u), u));
            v.extend(r);
        }
        self.core.factor.lower_solve_in_place(&mut v, m);
        let scale = self.core.sigma2 * self.y_std * self.y_std;
        // The points divided by the length scales once, not once per pair.
        let d = self.data.d;
        let inv = &self.scaled.inv_length_scales;
        let scaled: Vec<f64> = points
            .iter()
            .flat_map(|p| p.iter().zip(inv).map(|(x, s)| x * s))
            .collect();
        let mut out = vec![0.0; m * m];
        // The lower triangle column by column, each column's correlations in one pass and
        // its entries written in order; then the upper triangle as its mirror, tile by tile.
        // (Writing both at once put every second write a column away: a cache miss each,
        // most of the time at 600 points.) Entry (a, b), a >= b, is formed as (b, a) was
        // before, so the values are the same to the bit.
        let mut kb = vec![0.0; m];
        for b in 0..m {
            let pb = &scaled[b * d..(b + 1) * d];
            let col = &mut kb[b..];
            if self.kernel.is_product() {
                for (i, k) in col.iter_mut().enumerate() {
                    *k = self
                        .kernel
                        .corr_scaled(pb, &scaled[(b + i) * d..(b + i + 1) * d]);
                }
            } else {
                for (i, k) in col.iter_mut().enumerate() {
                    *k = squared_dist(pb, &scaled[(b + i) * d..(b + i + 1) * d]);
                }
                self.kernel.corr_of_squared_in_place(col);
            }
            let vb = &v[b * n..(b + 1) * n];
            let entries = out[b + b * m..(b + 1) * m].iter_mut().zip(col.iter());
            for (i, (o, k)) in entries.enumerate() {
                let a = b + i;
                let vv = dot(vb, &v[a * n..(a + 1) * n]);
                let trend = dot(&g[b].1, &g[a].0);
                *o = scale * (k - vv + trend);
            }
        }
        mirror_lower(&mut out, m);
        out
    }

    /// Posterior mean and standard deviation of the process's average over `points` (unit
    /// box), a linear functional: mean of the means, and variance `σ²(k̄̄ - |L⁻¹k̄|² + ūᵀG⁻¹ū)`
    /// with `k̄̄` the average correlation between the points, `k̄` the average correlation
    /// vector to the data and `ū` the averaged mean residual.
    pub fn average_over(&self, points: &[Vec<f64>]) -> Prediction {
        self.average_over_with(points, self.mean_correlation(points))
    }

    /// `k̄̄` of [`Gp::average_over`]: the correlation averaged over every ordered pair of
    /// `points`, the diagonal included. Every kernel here is stationary (a function of the
    /// points' difference), so it is the same for point sets that differ by one shift, or
    /// only in a coordinate that all of them share: the main-effect curves compute it once
    /// per input, not once per grid point.
    pub fn mean_correlation(&self, points: &[Vec<f64>]) -> f64 {
        vectorised!(<'a> (gp: &'a Gp = self, points: &'a [Vec<f64>] = points) -> f64 {
            gp.mean_correlation_inline(points)
        })
    }

    #[inline(always)]
    fn mean_correlation_inline(&self, points: &[Vec<f64>]) -> f64 {
        let m = points.len() as f64;
        let l = &self.length_scales;
        let mut kk = 0.0;
        let mut row = vec![0.0; points.len()];
        for (i, a) in points.iter().enumerate() {
            kk += 1.0;
            let row = &mut row[..i];
            if self.kernel.is_product() {
                for (k, b) in row.iter_mut().zip(points) {
                    *k = self.kernel.corr_between(a, b, l);
                }
            } else {
                for (k, b) in row.iter_mut().zip(points) {
                    *k = Kernel::squared_scaled_distance(a, b, l);
                }
                self.kernel.corr_of_squared_in_place(row);
            }
            for k in row.iter() {
                kk += 2.0 * k;
            }
        }
        kk / (m * m)
    }

    /// [`Gp::average_over`] given the points' [`Gp::mean_correlation`].
    pub fn average_over_with(&self, points: &[Vec<f64>], mean_correlation: f64) -> Prediction {
        let (n, m) = (self.data.n, points.len() as f64);
        let mut kbar = vec![0.0; n];
        let mut fbar = vec![0.0; self.data.p];
        for p in points {
            for (a, r) in kbar.iter_mut().zip(self.cross(p)) {
                *a += r / m;
            }
            for (a, f) in fbar.iter_mut().zip(self.basis(p)) {
                *a += f / m;
            }
        }
        self.average_from(kbar, &fbar, mean_correlation)
    }

    /// The average's prediction from its averaged correlations to the data `kbar`, averaged
    /// basis `fbar` and mean correlation `kk` (the formulas of [`Gp::average_over`]).
    fn average_from(&self, kbar: Vec<f64>, fbar: &[f64], kk: f64) -> Prediction {
        let mean_s = self.mean_std(fbar, &kbar);
        let u = self.mean_residual(fbar, &kbar);
        let mut v = kbar;
        self.core.factor.lower_solve_in_place(&mut v, 1);
        let var_s = self.core.sigma2
            * (kk - v.iter().map(|a| a * a).sum::<f64>() + self.core.gram_form(&u));
        Prediction {
            mean: self.y_mean + self.y_std * mean_s,
            sd: self.y_std * var_s.max(0.0).sqrt(),
        }
    }

    /// The main-effect curve of input `i`: [`Gp::average_over_with`] of `points` with their
    /// coordinate `i` set to each of `values`, given the [`Gp::mean_correlation`] of such a
    /// set (the same for every value). The points' distances to the data over the other
    /// inputs are computed once (for a product kernel, the other inputs' factors averaged
    /// once), so each value costs one kernel evaluation per point and datum (per datum).
    pub fn averages_along(
        &self,
        points: &[Vec<f64>],
        i: usize,
        values: &[f64],
        mean_correlation: f64,
    ) -> Vec<Prediction> {
        let (n, d, m) = (self.data.n, self.data.d, points.len());
        let inv = &self.scaled.inv_length_scales;
        let xs = &self.scaled.x;
        let mut fbar = vec![0.0; self.data.p];
        fbar[0] = 1.0;
        if self.data.mean == MeanFunction::Linear {
            for p in points {
                for k in 0..d {
                    fbar[k + 1] += p[k] / m as f64;
                }
            }
        }
        let curve = |kbar_at: &dyn Fn(f64) -> Vec<f64>| -> Vec<Prediction> {
            values
                .iter()
                .map(|&g| {
                    let mut f = fbar.clone();
                    if self.data.mean == MeanFunction::Linear {
                        f[i + 1] = g;
                    }
                    self.average_from(kbar_at(g), &f, mean_correlation)
                })
                .collect()
        };
        if self.kernel.is_product() {
            // k = g(s_i) Π_{k≠i} g(s_k): the average over the points of the other factors,
            // times the one factor of the value.
            let other: Vec<f64> = (0..n)
                .map(|j| {
                    let x = &xs[j * d..(j + 1) * d];
                    points
                        .iter()
                        .map(|p| {
                            self.kernel.product_corr(
                                (0..d).filter(|&k| k != i).map(|k| p[k] * inv[k] - x[k]),
                            )
                        })
                        .sum::<f64>()
                        / m as f64
                })
                .collect();
            curve(&|g| {
                (0..n)
                    .map(|j| other[j] * self.kernel.corr((g * inv[i] - xs[j * d + i]).abs()))
                    .collect()
            })
        } else {
            // Squared scaled distances over the other inputs, point-major.
            let partial: Vec<f64> = points
                .iter()
                .flat_map(|p| {
                    (0..n).map(move |j| {
                        (0..d)
                            .filter(|&k| k != i)
                            .map(|k| (p[k] * inv[k] - xs[j * d + k]).powi(2))
                            .sum::<f64>()
                    })
                })
                .collect();
            curve(&|g| {
                vectorised!(<'a> (gp: &'a Gp = self, partial: &'a [f64] = &partial, i: usize = i, g: f64 = g)
                    -> Vec<f64> { gp.isotropic_average_along_inline(partial, i, g) })
            })
        }
    }

    /// [`Gp::averages_along`]'s averaged correlations to the data at value `g` of input `i`,
    /// for an isotropic kernel, from the points' squared distances over the other inputs
    /// (`partial`, point-major).
    #[inline(always)]
    fn isotropic_average_along_inline(&self, partial: &[f64], i: usize, g: f64) -> Vec<f64> {
        let (n, d) = (self.data.n, self.data.d);
        let (inv, xs) = (&self.scaled.inv_length_scales, &self.scaled.x);
        let t: Vec<f64> = (0..n)
            .map(|j| (g * inv[i] - xs[j * d + i]).powi(2))
            .collect();
        // Point-major like `partial`: datum j's term repeats every n.
        let mut corr: Vec<f64> = partial
            .iter()
            .zip(t.iter().cycle())
            .map(|(r2, t)| r2 + t)
            .collect();
        self.kernel.corr_of_squared_in_place(&mut corr);
        let mut kbar = vec![0.0; n];
        for row in corr.chunks_exact(n) {
            for (a, c) in kbar.iter_mut().zip(row) {
                *a += c;
            }
        }
        let m = (partial.len() / n) as f64;
        kbar.iter().map(|a| a / m).collect()
    }

    /// The posterior means at the points of a pick-freeze (Saltelli) design: rows `a` and `b`
    /// (unit box, `d` coordinates each), and for each input `i` the rows of `a` with
    /// coordinate `i` taken from `b`, returned as `(f(A), f(B), [f(AB_i)])`. Equal to
    /// [`Gp::predict_mean_batch`] at those points, but each row's distances to the data are
    /// assembled from per-input terms computed once for `a` and `b`. Blocks of rows run in
    /// parallel on the caller's rayon pool (each row's values do not depend on the blocks).
    pub fn pick_freeze_means(
        &self,
        a: &[Vec<f64>],
        b: &[Vec<f64>],
    ) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
        use rayon::prelude::*;
        const BLOCK_ROWS: usize = 512;
        let blocks: Vec<_> = a
            .par_chunks(BLOCK_ROWS)
            .zip(b.par_chunks(BLOCK_ROWS))
            .map(|(a, b)| self.pick_freeze_block(a, b))
            .collect();
        let (mut fa, mut fb) = (Vec::with_capacity(a.len()), Vec::with_capacity(a.len()));
        let mut fab: Vec<Vec<f64>> = (0..self.data.d)
            .map(|_| Vec::with_capacity(a.len()))
            .collect();
        for (ba, bb, bab) in blocks {
            fa.extend(ba);
            fb.extend(bb);
            for (f, g) in fab.iter_mut().zip(bab) {
                f.extend(g);
            }
        }
        (fa, fb, fab)
    }

    /// [`Gp::pick_freeze_means`] of one block of rows.
    fn pick_freeze_block(
        &self,
        a: &[Vec<f64>],
        b: &[Vec<f64>],
    ) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
        vectorised!(<'a> (gp: &'a Gp = self, a: &'a [Vec<f64>] = a, b: &'a [Vec<f64>] = b)
            -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) { gp.pick_freeze_block_inline(a, b) })
    }

    #[inline(always)]
    fn pick_freeze_block_inline(
        &self,
        a: &[Vec<f64>],
        b: &[Vec<f64>],
    ) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
        let (n, d, rows) = (self.data.n, self.data.d, a.len());
        let inv = &self.scaled.inv_length_scales;
        let beta = &self.core.beta;
        let linear = self.data.mean == MeanFunction::Linear;
        let mut fa = vec![0.0; rows];
        let mut fb = vec![0.0; rows];
        let mut fab = vec![vec![0.0; rows]; d];
        let (mut ta, mut tb, mut acc) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
        // Isotropic kernels: one row's squared distances to every datum, to `A`, to `B` and to
        // each `AB_i` (`d + 2` blocks of `n`), turned into correlations in one pass.
        let mut corr = vec![0.0; n * (d + 2)];
        let (mut da, mut db) = (vec![0.0; n * d], vec![0.0; n * d]);
        for r in 0..rows {
            let (pa, pb) = (&a[r], &b[r]);
            let (mut sa, mut sb) = (0.0, 0.0);
            acc.fill(0.0);
            if self.kernel.is_product() {
                for (j, x) in self.scaled.x.chunks_exact(d).enumerate() {
                    let alpha = self.core.alpha[j];
                    for k in 0..d {
                        ta[k] = pa[k] * inv[k] - x[k];
                        tb[k] = pb[k] * inv[k] - x[k];
                    }
                    sa += alpha * self.kernel.product_corr(ta.iter().copied());
                    sb += alpha * self.kernel.product_corr(tb.iter().copied());
                    for (i, c) in acc.iter_mut().enumerate() {
                        *c += alpha
                            * self
                                .kernel
                                .product_corr((0..d).map(|k| if k == i { tb[k] } else { ta[k] }));
                    }
                }
            } else {
                // Input after input over the data, as `scaled.xt`: the per-input squared
                // differences to `A` and `B` (`da`, `db`), their sums `r_A`, `r_B` (the
                // first two blocks of `corr`), and `r_A - da_i + db_i` for each `AB_i`.
                let xt = &self.scaled.xt;
                for k in 0..d {
                    let (ak, bk) = (pa[k] * inv[k], pb[k] * inv[k]);
                    let x = &xt[k * n..(k + 1) * n];
                    for ((u, v), x) in da[k * n..(k + 1) * n]
                        .iter_mut()
                        .zip(&mut db[k * n..(k + 1) * n])
                        .zip(x)
                    {
                        *u = (ak - x).powi(2);
                        *v = (bk - x).powi(2);
                    }
                }
                let (ra, rest) = corr.split_at_mut(n);
                let (rb, rab) = rest.split_at_mut(n);
                ra.fill(0.0);
                rb.fill(0.0);
                for k in 0..d {
                    for (r, u) in ra.iter_mut().zip(&da[k * n..(k + 1) * n]) {
                        *r += u;
                    }
                    for (r, v) in rb.iter_mut().zip(&db[k * n..(k + 1) * n]) {
                        *r += v;
                    }
                }
                for (i, out) in rab.chunks_exact_mut(n).enumerate() {
                    let (u, v) = (&da[i * n..(i + 1) * n], &db[i * n..(i + 1) * n]);
                    for (((o, r), u), v) in out.iter_mut().zip(ra.iter()).zip(u).zip(v) {
                        *o = (r - u + v).max(0.0);
                    }
                }
                self.kernel.corr_of_squared_in_place(&mut corr);
                let alpha = &self.core.alpha;
                let mut blocks = corr.chunks_exact(n);
                sa = dot(alpha, blocks.next().unwrap_or_default());
                sb = dot(alpha, blocks.next().unwrap_or_default());
                for (s, c) in acc.iter_mut().zip(blocks) {
                    *s = dot(alpha, c);
                }
            }
            let trend = |p: &[f64]| -> f64 {
                if linear {
                    beta[0] + (0..d).map(|k| beta[k + 1] * p[k]).sum::<f64>()
                } else {
                    beta[0]
                }
            };
            let ma = trend(pa);
            fa[r] = self.y_mean + self.y_std * (ma + sa);
            fb[r] = self.y_mean + self.y_std * (trend(pb) + sb);
            for i in 0..d {
                let shift = if linear {
                    beta[i + 1] * (pb[i] - pa[i])
                } else {
                    0.0
                };
                fab[i][r] = self.y_mean + self.y_std * (ma + shift + acc[i]);
            }
        }
        debug_assert_eq!(self.scaled.x.len(), n * d);
        (fa, fb, fab)
    }

    /// Posterior covariance of the process at two unit-box points, in output units².
    pub fn covariance(&self, a: &[f64], b: &[f64]) -> f64 {
        let (ra, rb) = (self.cross(a), self.cross(b));
        let k_ab = self.kernel.corr_between(a, b, &self.length_scales);
        let ua = self.mean_residual(&self.basis(a), &ra);
        let ub = self.mean_residual(&self.basis(b), &rb);
        let (mut va, mut vb) = (ra, rb);
        self.core.factor.lower_solve_in_place(&mut va, 1);
        self.core.factor.lower_solve_in_place(&mut vb, 1);
        let cross: f64 = va.iter().zip(&vb).map(|(p, q)| p * q).sum();
        let trend: f64 = ua
            .iter()
            .zip(self.core.gram_solve(&ub))
            .map(|(p, q)| p * q)
            .sum();
        self.core.sigma2 * (k_ab - cross + trend) * self.y_std * self.y_std
    }

    /// Posterior mean and its gradient with respect to the unit-box coordinates.
    pub fn mean_and_gradient(&self, p: &[f64]) -> (f64, Vec<f64>) {
        let mut grad = vec![0.0; p.len()];
        let mean = self.add_weighted_mean_and_gradient(p, 1.0, &mut grad);
        (mean, grad)
    }

    /// `weight` times the posterior mean at `p`, with `weight` times its gradient added to
    /// `grad`: [`Gp::mean_and_gradient`] without allocating, for objectives that sum
    /// several processes.
    pub fn add_weighted_mean_and_gradient(&self, p: &[f64], weight: f64, grad: &mut [f64]) -> f64 {
        vectorised!(<'a> (gp: &'a Gp = self, p: &'a [f64] = p, weight: f64 = weight, grad: &'a mut [f64] = grad)
            -> f64 { gp.add_weighted_mean_and_gradient_inline(p, weight, grad) })
    }

    #[inline(always)]
    fn add_weighted_mean_and_gradient_inline(
        &self,
        p: &[f64],
        weight: f64,
        grad: &mut [f64],
    ) -> f64 {
        let d = p.len();
        let beta = &self.core.beta;
        let s = weight * self.y_std;
        let mut mean = beta[0];
        if self.data.mean == MeanFunction::Linear {
            for k in 0..d {
                mean += beta[k + 1] * p[k];
                grad[k] += s * beta[k + 1];
            }
        }
        let inv = &self.scaled.inv_length_scales;
        if self.kernel.is_product() {
            for (i, xs) in self.scaled.x.chunks_exact(d).enumerate() {
                let a = self.core.alpha[i];
                // ∂k/∂p_k = k g'(s_k)/g(s_k) / l_k, s_k = (p_k - x_ik)/l_k.
                let c = self
                    .kernel
                    .product_corr((0..d).map(|k| p[k] * inv[k] - xs[k]));
                mean += a * c;
                for k in 0..d {
                    let sk = p[k] * inv[k] - xs[k];
                    grad[k] += s * a * c * self.kernel.factor_dlog(sk) * inv[k];
                }
            }
        } else {
            // ∂k/∂p_k = (1/r dk/dr) (p_k - x_ik) / l_k², a chunk of data at a time on the
            // stack (no allocation: the optimisers call this tens of thousands of times),
            // input after input over the chunk (`scaled.xt`) so that the loops vectorise.
            const CHUNK: usize = 16;
            let (n, xt) = (self.data.n, &self.scaled.xt);
            let (mut r2, mut c, mut w) = ([0.0; CHUNK], [0.0; CHUNK], [0.0; CHUNK]);
            for start in (0..n).step_by(CHUNK) {
                let len = CHUNK.min(n - start);
                let (r2, c, w) = (&mut r2[..len], &mut c[..len], &mut w[..len]);
                r2.fill(0.0);
                for k in 0..d {
                    let pk = p[k] * inv[k];
                    for (r, x) in r2.iter_mut().zip(&xt[k * n + start..k * n + start + len]) {
                        *r += (pk - x).powi(2);
                    }
                }
                self.kernel.corr_and_dcorr_over_r_of_squared(r2, c, w);
                let a = &self.core.alpha[start..start + len];
                mean += dot(a, c);
                // w_j a_j, reusing `c`.
                for ((c, w), a) in c.iter_mut().zip(w.iter()).zip(a) {
                    *c = w * a;
                }
                for k in 0..d {
                    let pk = p[k] * inv[k];
                    let x = &xt[k * n + start..k * n + start + len];
                    let g: f64 = c.iter().zip(x).map(|(aw, x)| aw * (pk - x)).sum();
                    grad[k] += s * g * inv[k];
                }
            }
        }
        weight * (self.y_mean + self.y_std * mean)
    }

    /// Posterior standard deviation (as [`Gp::predict`]'s) and its gradient with respect to
    /// the unit-box coordinates. With `r` the correlations to the data, `w = R⁻¹r`, `u = f -
    /// FᵀR⁻¹r` and `G = FᵀR⁻¹F`, the variance `σ²(1 - rᵀw + uᵀG⁻¹u)` has the partial
    /// derivatives `σ²(-2 ∂rᵀw + 2 (G⁻¹u)ᵀ(∂f - FᵀR⁻¹∂r))`, and `∂sd = ∂var / (2 sd)`
    /// (zero where the sd is).
    pub fn sd_and_gradient(&self, p: &[f64]) -> (f64, Vec<f64>) {
        let (n, d) = (self.data.n, p.len());
        let l = &self.length_scales;
        let r = self.cross(p);
        // ∂r_i/∂p_k, row-major n × d, by the formulas of `mean_and_gradient`.
        let mut dr = vec![0.0; n * d];
        for i in 0..n {
            let xi = self.data.row(i);
            let radial = (!self.kernel.is_product())
                .then(|| self.kernel.dcorr_over_r(Kernel::scaled_distance(p, xi, l)));
            for k in 0..d {
                dr[i * d + k] = match radial {
                    Some(w) => w * (p[k] - xi[k]) / (l[k] * l[k]),
                    None => r[i] * self.kernel.factor_dlog((p[k] - xi[k]) / l[k]) / l[k],
                };
            }
        }
        let f = self.basis(p);
        let u = self.mean_residual(&f, &r);
        let gu = self.core.gram_solve(&u);
        let w = self.core.factor.solve(&r);
        let var_s = self.core.sigma2
            * (1.0 - r.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>() + self.core.gram_form(&u));
        let sd = self.y_std * var_s.max(0.0).sqrt();
        if var_s <= 0.0 {
            return (sd, vec![0.0; d]);
        }
        let grad = (0..d)
            .map(|k| {
                let drw: f64 = (0..n).map(|i| dr[i * d + k] * w[i]).sum();
                let trend: f64 = (0..self.data.p)
                    .map(|a| {
                        // ∂f_a/∂p_k: 1 for the linear mean's own coordinate, else 0.
                        let df = if a == k + 1 { 1.0 } else { 0.0 };
                        let fr: f64 = (0..n)
                            .map(|i| self.core.rinv_f[a * n + i] * dr[i * d + k])
                            .sum();
                        gu[a] * (df - fr)
                    })
                    .sum();
                let dvar = self.core.sigma2 * (-2.0 * drw + 2.0 * trend);
                self.y_std * self.y_std * dvar / (2.0 * sd)
            })
            .collect();
        (sd, grad)
    }

    /// Closed-form leave-one-out residuals (Dubrule 1983, with the GLS mean re-estimated):
    /// `e_i = α_i / Q_ii`, `var_i = σ² / Q_ii`, `Q = R⁻¹ - R⁻¹F (FᵀR⁻¹F)⁻¹ FᵀR⁻¹` (so that
    /// `Q y = α`). Returns `(residual, sd)` per point in output units, residual = observed -
    /// predicted.
    pub fn loo(&self) -> Vec<(f64, f64)> {
        let n = self.data.n;
        let rinv = self.core.factor.inverse_by_triangles();
        (0..n)
            .map(|i| {
                let ri: Vec<f64> = (0..self.data.p)
                    .map(|a| self.core.rinv_f[i + a * n])
                    .collect();
                let q = rinv[i + i * n] - self.core.gram_form(&ri);
                (
                    self.y_std * self.core.alpha[i] / q,
                    self.y_std * (self.core.sigma2 / q).sqrt(),
                )
            })
            .collect()
    }

    /// Leave-one-out and likelihood diagnostics, with the hyperparameters.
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
            length_scales: self.length_scales.clone(),
            nugget: self.nugget,
            noise_estimated: self.noise == Noise::Estimated,
            noise_variance: self.noise_variance(),
            nugget_raised_from: self.nugget_raised_from,
            model_selection: self.selection.clone(),
            process_variance: self.process_variance(),
            variance_factor: self.variance_factor,
            mean_coefficients: self.mean_coefficients(),
        }
    }
}

/// Kernels by smoothness of their sample paths: Matérn 3/2 < Matérn 5/2 < squared exponential,
/// product forms as their factors.
fn smoothness(k: Kernel) -> u8 {
    match k {
        Kernel::Matern32 | Kernel::Matern32Product => 1,
        Kernel::Matern52 | Kernel::Matern52Product => 2,
        Kernel::SquaredExponential => 3,
    }
}

/// Whether candidate `c` errs further than `reference` towards over-confidence: a smoother
/// kernel, a product form of another smoothness where the reference is isotropic, or more
/// mean terms. A product kernel has a sharper correlation along the diagonals than an
/// isotropic one of the same length scales. On 20 points in 6 and 8 inputs (OTL and
/// Borehole, docs/peers) the product Matérn 3/2 won the criterion within one of its standard
/// errors, with 95 % coverage of 0.74 and 0.89 on test points. The other form of the
/// reference's own kernel is not riskier but its equal ([`other_form_of_reference`]).
fn riskier(c: &CandidateScore, reference: &CandidateScore) -> bool {
    let terms = |m: MeanFunction| match m {
        MeanFunction::Constant => 0,
        MeanFunction::Linear => 1,
    };
    smoothness(c.kernel) > smoothness(reference.kernel)
        || (c.kernel.is_product()
            && !reference.kernel.is_product()
            && smoothness(c.kernel) != smoothness(reference.kernel))
        || terms(c.mean) > terms(reference.mean)
}

/// Whether `c`'s kernel is the reference's kernel in its other form (the product Matérn 5/2
/// beside Matérn 5/2): as smooth, so not riskier, but a different shape, so it must beat the
/// reference in the guard's refitted cross-validation by more than one standard error of the
/// gain (a rougher kernel needs only a positive gain). The product Matérn 5/2 is the peers'
/// model (SMT, egobox), and fitted alone sprung finds SMT's optimum (test NRMSE 0.13213
/// against SMT's 0.13213 on Branin at 20 points, 0.4466 against 0.4465 on Hartmann-6 at 200).
/// Guarded as riskier (fits stored before 2026-12-18) it was refused on Branin at 20 points
/// (refitted gain 0.10 ± 0.09 per point, 1.2 standard errors) and on Borehole at 200 (0.12 ±
/// 0.08, and a held-out rms of 1.23 against the limit of 1.19), where it predicts new points
/// with 0.63x and 0.77x Matérn 5/2's error (docs/BENCHMARKS.md, 2026-12-18). A positive
/// gain alone was not enough: on 50 maximin Borehole points a gain of 0.6 standard errors
/// chose it, and its intervals covered 0.81 of 1000 new points against 0.91 for Matérn 5/2.
fn other_form_of_reference(c: &CandidateScore, reference: &CandidateScore) -> bool {
    c.kernel != reference.kernel
        && c.kernel.is_product() != reference.kernel.is_product()
        && smoothness(c.kernel) == smoothness(reference.kernel)
        && c.mean == reference.mean
}

/// The mean of the paired differences `a_i - b_i` and its standard error (sample sd over
/// `√n`; 0 for a single pair).
fn paired_gain(a: &[f64], b: &[f64]) -> (f64, f64) {
    let n = a.len() as f64;
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let mean = d.iter().sum::<f64>() / n;
    if a.len() < 2 {
        return (mean, 0.0);
    }
    let var = d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn validate_and_standardise(x: &[Vec<f64>], y: &[f64]) -> Result<(Vec<f64>, f64, f64), GpError> {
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
    Ok((y.iter().map(|v| (v - mean) / sd).collect(), mean, sd))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::gp::sensitivity::with_coordinate;

    const KERNELS: [Kernel; 5] = Kernel::ALL;
    /// The identities below hold for any nugget; their tolerances need round-off (about the
    /// condition number times ε) well below them, which the former default jitter of 1e-8
    /// gives on these smooth responses and the 1e-12 default, whose optimum has far longer
    /// length scales, does not. The default's own accuracy is tested on its own.
    const IDENTITY_NUGGET: f64 = 1e-8;
    const MEANS: [MeanFunction; 2] = [MeanFunction::Constant, MeanFunction::Linear];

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

    fn amax(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, a| m.max(a.abs()))
    }

    #[test]
    fn the_batch_mean_is_the_pointwise_mean() {
        let (x, y) = data(20, 5);
        let points = latin_hypercube(&LhsSettings {
            samples: 50,
            dims: 3,
            criterion: LhsCriterion::Random,
            iterations: 0,
            seed: 3,
        });
        for kernel in KERNELS {
            for mean in MEANS {
                let gp = Gp::fit(
                    &x,
                    &y,
                    &GpSettings {
                        kernel,
                        mean,
                        ..GpSettings::default()
                    },
                )
                .unwrap();
                let batch = gp.predict_mean_batch(&points);
                // The same sums; the scaled differences p/l - x/l and (p - x)/l differ in
                // the last bits, a few ε in each correlation, which the weights α (large at
                // the default 1e-12 jitter) multiply: 64 ε Σ|α| in standardised units.
                let alpha_sum: f64 = gp.core.alpha.iter().map(|a| a.abs()).sum();
                let tol = 64.0 * f64::EPSILON * alpha_sum * gp.y_std;
                for (p, b) in points.iter().zip(&batch) {
                    let one = gp.predict_mean(p);
                    assert!(
                        (one - b).abs() <= tol,
                        "{kernel:?}: {one} {b}, tolerance {tol}"
                    );
                }
            }
        }
    }

    /// The main-effect curves reuse one mean correlation per input: for every kernel, point
    /// sets that differ only in a coordinate they all share have the same one, and the
    /// average with it given equals the average computed from scratch.
    #[test]
    fn the_mean_correlation_of_points_sharing_a_coordinate_does_not_depend_on_its_value() {
        let (x, y) = data(20, 4);
        let base = latin_hypercube(&LhsSettings {
            samples: 16,
            dims: 3,
            criterion: LhsCriterion::Centered,
            iterations: 0,
            seed: 9,
        });
        for kernel in KERNELS {
            let gp = Gp::fit(
                &x,
                &y,
                &GpSettings {
                    kernel,
                    ..GpSettings::default()
                },
            )
            .unwrap();
            for i in 0..3 {
                let at = |g: f64| with_coordinate(&base, i, g);
                let kk = gp.mean_correlation(&at(0.0));
                // A correlation average: positive, and below 1 unless the points coincide.
                assert!(kk > 0.0 && kk < 1.0, "{kernel:?}: {kk}");
                for g in [0.1, 0.5, 0.97] {
                    assert_eq!(gp.mean_correlation(&at(g)), kk, "{kernel:?} x{i} = {g}");
                    assert_eq!(gp.average_over_with(&at(g), kk), gp.average_over(&at(g)));
                }
            }
        }
    }

    #[test]
    fn posterior_interpolates_the_training_data_up_to_the_nugget() {
        let (x, y) = data(20, 1);
        for kernel in KERNELS {
            for mean in MEANS {
                let gp = Gp::fit(
                    &x,
                    &y,
                    &GpSettings {
                        kernel,
                        mean,
                        nugget: IDENTITY_NUGGET,
                        ..GpSettings::default()
                    },
                )
                .unwrap();
                let g = gp.nugget();
                let bound = g * amax(&gp.core.alpha) * gp.y_std;
                for (i, (p, v)) in x.iter().zip(&y).enumerate() {
                    let pred = gp.predict(p);
                    // (C + gI)α = y - Fβ gives y_i - μ(x_i) = g α_i exactly (standardised
                    // units): the mean misses the data by the nugget's share and no more.
                    let miss = v - pred.mean;
                    assert!(
                        (miss - g * gp.core.alpha[i] * gp.y_std).abs() < 1e-9 + 1e-6 * bound,
                        "{kernel:?} {mean:?}: miss {miss}"
                    );
                    assert!(
                        miss.abs() <= bound * (1.0 + 1e-6) + 1e-9,
                        "{kernel:?} {mean:?}: miss {miss} > {bound}"
                    );
                    assert!(pred.sd < 1e-2, "sd at a training point {}", pred.sd);
                }
            }
        }
    }

    #[test]
    fn default_jitter_interpolates_a_smooth_function_to_near_machine_precision() {
        // A smooth, noise-free response on 30 points: with the default relative jitter the mean
        // passes through the data to ~1e-10 of their range; the former fixed 1e-8 misses by
        // four orders more (the miss is g·α, see the test above).
        let x = latin_hypercube(&LhsSettings {
            samples: 30,
            dims: 2,
            criterion: LhsCriterion::Maximin,
            iterations: 2000,
            seed: 1,
        });
        let y: Vec<f64> = x
            .iter()
            .map(|p| (6.0 * p[0]).sin() + (4.0 * p[1]).cos() * p[0])
            .collect();
        let range = y.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v))
            - y.iter().fold(f64::INFINITY, |m, v| m.min(*v));
        let worst = |nugget: f64| {
            let gp = Gp::fit(
                &x,
                &y,
                &GpSettings {
                    nugget,
                    ..GpSettings::default()
                },
            )
            .unwrap();
            assert_eq!(gp.nugget(), nugget, "not raised");
            x.iter()
                .zip(&y)
                .map(|(p, v)| (gp.predict(p).mean - v).abs() / range)
                .fold(0.0, f64::max)
        };
        let (new, old) = (worst(DEFAULT_JITTER), worst(1e-8));
        // Measured: 5.7e-11 and 5.7e-7 (the miss is proportional to the jitter here, the
        // optimum's length scales barely move); 1e-9 leaves an order of magnitude of room.
        assert!(new < 1e-9, "relative miss {new:e}");
        assert!(old > 100.0 * new, "{old:e} vs {new:e}");
    }

    #[test]
    fn data_from_a_matern32_process_are_fitted_as_matern32_in_most_seeds() {
        use rand::{Rng, SeedableRng};
        // Sample paths of a Matern 3/2 process (length scale 0.3, unit variance) at 60 points
        // of [0, 1], drawn through the Cholesky factor of their covariance; each is fitted
        // with the kernel chosen among all five. In one dimension the product Matern 3/2 is
        // the same correlation as the isotropic one, so either counts.
        let (n, l) = (60, [0.3]);
        let mut chosen = Vec::new();
        let seeds = 0..10u64;
        for seed in seeds.clone() {
            let x = latin_hypercube(&LhsSettings {
                samples: n,
                dims: 1,
                criterion: LhsCriterion::Maximin,
                iterations: 2000,
                seed,
            });
            let k = DMatrix::from_fn(n, n, |i, j| {
                Kernel::Matern32.corr_between(&x[i], &x[j], &l) + if i == j { 1e-10 } else { 0.0 }
            });
            let chol = Cholesky::new(k).unwrap();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100 + seed);
            let z = DVector::from_fn(n, |_, _| {
                let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
                (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
            });
            let y = chol.l() * z;
            let gp = Gp::fit(
                &x,
                y.as_slice(),
                &GpSettings {
                    choose: ModelChoice {
                        kernel: true,
                        mean: false,
                    },
                    seed,
                    ..GpSettings::default()
                },
            )
            .unwrap();
            let sel = gp.selection().unwrap();
            assert_eq!(sel.candidates.len(), Kernel::ALL.len());
            assert_eq!(sel.candidates[sel.chosen].kernel, gp.kernel());
            assert!(sel.runner_up.is_some_and(|r| r != sel.chosen));
            chosen.push(gp.kernel());
        }
        let m32 = chosen
            .iter()
            .filter(|k| matches!(k, Kernel::Matern32 | Kernel::Matern32Product))
            .count();
        // Measured: 8 of 10 (the others Matern 5/2); "most" is more than half.
        assert!(2 * m32 > seeds.count(), "chosen: {chosen:?}");
    }

    #[test]
    fn the_product_matern52_replaces_matern52_where_it_predicts_new_points_better() {
        // Branin on 20 points: the product Matérn 5/2 (the peers' model) fits it better than
        // Matérn 5/2, but on so few points its refitted cross-validation gain is not always
        // significant. As the reference's other form it needs a gain of more than one
        // standard error there. Checked on 1000 uniform random points of the true function
        // against Matérn 5/2 fitted alone (the choice's reference candidate: same starts).
        use super::super::test_functions::branin;
        let test = uniform_points(1000, 2, 17);
        let fit_both = |x: &[Vec<f64>], seed: u64| {
            let y: Vec<f64> = x.iter().map(|p| branin(p)).collect();
            let settings = GpSettings {
                seed,
                ..GpSettings::default()
            };
            let auto = GpSettings {
                choose: ModelChoice::AUTO,
                ..settings
            };
            (
                Gp::fit(x, &y, &auto).unwrap(),
                Gp::fit(x, &y, &settings).unwrap(),
            )
        };
        // Held-out RMSE relative to the reference's, and the 95 % coverage.
        let score = |auto: &Gp, reference: &Gp, scale: &dyn Fn(&[f64]) -> Vec<f64>| {
            let rmse = |gp: &Gp| {
                let sse: f64 = test
                    .iter()
                    .map(|p| (gp.predict_mean(&scale(p)) - branin(p)).powi(2))
                    .sum();
                (sse / test.len() as f64).sqrt()
            };
            let covered = test
                .iter()
                .filter(|p| {
                    let q = auto.predict(&scale(p));
                    (q.mean - branin(p)).abs() <= 1.96 * q.sd
                })
                .count();
            (
                rmse(auto) / rmse(reference),
                covered as f64 / test.len() as f64,
            )
        };
        let is_product = |gp: &Gp| {
            (gp.kernel(), gp.mean_function()) == (Kernel::Matern52Product, MeanFunction::Constant)
        };

        // The peers' Branin design at n = 20 (benches/peers: scipy LatinHypercube, seed 2026),
        // scaled to its own box as `sprung fit` does. The rule before 2026-12-18 refused the
        // product form there (refitted gain 0.10 ± 0.09, 1.2 standard errors; docs/peers).
        let u: [[f64; 2]; 20] = [
            [0.5308654411389837, 0.34897796970120987],
            [0.8534017551865374, 0.523665908695257],
            [0.8115476554189994, 0.6073248967596088],
            [0.9683782730556206, 0.7516575065913818],
            [0.13976962277645394, 0.6848197402105424],
            [0.9219432004189271, 0.12532451175380088],
            [0.15800517709116227, 0.9669959504732291],
            [0.2034927817917159, 0.8227630784128411],
            [0.49417278148647126, 0.36241662567634825],
            [0.25011305723231325, 0.7231750298763109],
            [0.7584103892273925, 0.593351386985004],
            [0.6805828672752292, 0.8507895116729374],
            [0.3818598163104701, 0.18993239230521827],
            [0.7439557294345602, 0.07120450636172325],
            [0.3020067112355714, 0.4903940121434135],
            [0.06949197262689613, 0.9308693816561577],
            [0.02993517879488758, 0.24646806210076547],
            [0.5788022601796315, 0.02166601059973471],
            [0.4030416735010327, 0.258054460741756],
            [0.6237133400249084, 0.44269849626834795],
        ];
        let (lo, hi): (Vec<f64>, Vec<f64>) = (0..2)
            .map(|k| {
                let col = u.iter().map(|p| p[k]);
                (col.clone().fold(1.0, f64::min), col.fold(0.0, f64::max))
            })
            .unzip();
        let scale =
            |p: &[f64]| -> Vec<f64> { (0..2).map(|k| (p[k] - lo[k]) / (hi[k] - lo[k])).collect() };
        let x: Vec<Vec<f64>> = u.iter().map(|p| scale(p)).collect();
        // The fits see the scaled points; the true function is evaluated at the unscaled ones.
        let y: Vec<f64> = u.iter().map(|p| branin(p)).collect();
        let settings = GpSettings::default();
        let auto = Gp::fit(
            &x,
            &y,
            &GpSettings {
                choose: ModelChoice::AUTO,
                ..settings
            },
        )
        .unwrap();
        let reference = Gp::fit(&x, &y, &settings).unwrap();
        let sel = auto.selection().unwrap();
        let c = &sel.candidates[sel.chosen];
        assert!(is_product(&auto), "{sel:?}");
        let (g, se) = (
            c.cv_gain_over_reference.unwrap(),
            c.cv_gain_standard_error.unwrap(),
        );
        assert!(se < g && g <= sel.guard_threshold * se, "{c:?}");
        let (ratio, cover) = score(&auto, &reference, &scale);
        // Measured on the peers' 2000 test points: NRMSE 0.132 against 0.209 (0.63x).
        assert!(ratio < 0.8, "{ratio} {cover}");

        // Maximin designs, seeds 0-9 (measured: chosen in 6, RMSE 0.51-0.62x Matérn 5/2's,
        // coverage 0.90-1.00).
        let mut chosen = Vec::new();
        for seed in 0..10u64 {
            let x = maximin(20, 2, seed);
            let (auto, reference) = fit_both(&x, seed);
            if is_product(&auto) {
                let (ratio, cover) = score(&auto, &reference, &|p: &[f64]| p.to_vec());
                assert!(ratio < 0.8 && cover >= 0.88, "seed {seed}: {ratio} {cover}");
                chosen.push(seed);
            }
        }
        assert!(chosen.len() >= 5, "chosen in seeds {chosen:?}");
    }

    /// A sample path of a zero-mean, unit-variance process with `kernel` and length scales `l`
    /// at `x`, drawn through the Cholesky factor of its covariance (seeded normal draws).
    fn process_sample(kernel: Kernel, x: &[Vec<f64>], l: &[f64], seed: u64) -> Vec<f64> {
        use rand::{Rng, SeedableRng};
        let n = x.len();
        let k = DMatrix::from_fn(n, n, |i, j| {
            kernel.corr_between(&x[i], &x[j], l) + if i == j { 1e-10 } else { 0.0 }
        });
        let chol = Cholesky::new(k).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let z = DVector::from_fn(n, |_, _| {
            let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        });
        (chol.l() * z).as_slice().to_vec()
    }

    fn maximin(samples: usize, dims: usize, seed: u64) -> Vec<Vec<f64>> {
        latin_hypercube(&LhsSettings {
            samples,
            dims,
            criterion: LhsCriterion::Maximin,
            iterations: 2000,
            seed,
        })
    }

    /// The default fit with the automatic model choice.
    fn fit_auto(x: &[Vec<f64>], y: &[f64]) -> Gp {
        Gp::fit(
            x,
            y,
            &GpSettings {
                choose: ModelChoice::AUTO,
                ..GpSettings::default()
            },
        )
        .unwrap()
    }

    /// The pick-freeze means (distances assembled from per-input terms) and the main-effect
    /// averages (distances over the other inputs computed once) equal the direct formulas
    /// (`predict_mean_batch` at every point, `average_over_with` at every value) to
    /// round-off, for a radial and a product kernel, with a constant and a linear mean.
    #[test]
    fn the_sensitivity_shortcuts_equal_the_direct_formulas() {
        let f = |p: &[f64]| p[0].sin() + 2.0 * p[1] * p[2] + (3.0 * p[3]).cos();
        let x = uniform_points(25, 4, 11);
        let y: Vec<f64> = x.iter().map(|p| f(p)).collect();
        let a = uniform_points(40, 4, 12);
        let b = uniform_points(40, 4, 13);
        for kernel in [Kernel::Matern52, Kernel::Matern32Product] {
            for mean in [MeanFunction::Constant, MeanFunction::Linear] {
                let gp = Gp::fit(
                    &x,
                    &y,
                    &GpSettings {
                        kernel,
                        mean,
                        ..GpSettings::default()
                    },
                )
                .unwrap();
                let (fa, fb, fab) = gp.pick_freeze_means(&a, &b);
                // Both sum n terms α_j k_j of either sign: round-off of a few ulps of Σ|α_j|
                // (in output units) apart.
                let tol = 16.0
                    * f64::EPSILON
                    * gp.y_std
                    * (1.0 + gp.core.alpha.iter().map(|a| a.abs()).sum::<f64>());
                let close = |p: f64, q: f64| (p - q).abs() <= tol;
                let direct_a = gp.predict_mean_batch(&a);
                let direct_b = gp.predict_mean_batch(&b);
                assert!(fa.iter().zip(&direct_a).all(|(p, q)| close(*p, *q)));
                assert!(fb.iter().zip(&direct_b).all(|(p, q)| close(*p, *q)));
                for (i, got) in fab.iter().enumerate() {
                    let mixed: Vec<Vec<f64>> = a
                        .iter()
                        .zip(&b)
                        .map(|(pa, pb)| {
                            let mut p = pa.clone();
                            p[i] = pb[i];
                            p
                        })
                        .collect();
                    let direct = gp.predict_mean_batch(&mixed);
                    assert!(
                        got.iter().zip(&direct).all(|(p, q)| close(*p, *q)),
                        "{kernel:?} {mean:?} input {i}"
                    );
                }
                let values = [0.0, 0.3, 1.0];
                for i in 0..4 {
                    let at = |g: f64| with_coordinate(&a, i, g);
                    let kk = gp.mean_correlation(&at(0.0));
                    let along = gp.averages_along(&a, i, &values, kk);
                    for (g, got) in values.iter().zip(&along) {
                        let direct = gp.average_over_with(&at(*g), kk);
                        assert!(
                            close(got.mean, direct.mean) && close(got.sd, direct.sd),
                            "{kernel:?} {mean:?} input {i} at {g}: {got:?} vs {direct:?}"
                        );
                    }
                }
            }
        }
    }

    /// `n` uniform random points of the unit box in `d` inputs.
    fn uniform_points(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| (0..d).map(|_| rng.random::<f64>()).collect())
            .collect()
    }

    /// The fraction of the points `test` where the true function `f` lies within the
    /// process's 95 % interval (mean ± 1.96 sd).
    fn coverage_95(gp: &Gp, test: &[Vec<f64>], f: fn(&[f64]) -> f64) -> f64 {
        gp.predict_batch(test)
            .iter()
            .zip(test)
            .filter(|(q, p)| (q.mean - f(p)).abs() <= 1.96 * q.sd)
            .count() as f64
            / test.len() as f64
    }

    #[test]
    fn guard_threshold_is_the_student_t_quantile() {
        // scipy.stats.t.ppf(0.95, ν) for ν = 1, 4, 10, 11, 19, 40, 999 (SciPy 1.17).
        for (n, want) in [
            (2, 6.3138),
            (5, 2.1318),
            (11, 1.8125),
            (12, 1.79588),
            (20, 1.72913),
            (41, 1.68385),
            (1000, 1.64638),
        ] {
            let got = guard_threshold(n);
            // The table has four decimals, the expansion is within 5e-5 from ν = 11.
            assert!((got - want).abs() < 1e-4, "n = {n}: {got} vs {want}");
        }
    }

    #[test]
    fn guard_keeps_matern52_on_few_samples_of_a_matern52_process() {
        // Twelve points of a Matern 5/2 process in two inputs: the squared exponential is the
        // wrong, over-confident model (infinitely smooth paths). The closed-form LOO density
        // without the guard put it first in all ten seeds, by 2.2-4.9 standard errors in eight
        // (on 300 held-out points: median log density -1.27 against -0.07 for Matern 5/2,
        // median 95 % coverage 0.60 against 0.87). With the refitted LOO and the guard it is
        // chosen in one (measured; two before the guard's refitted cross-validation), and in
        // five seeds the guard keeps the reference over a candidate of higher criterion.
        let mut kept_by_guard = 0;
        let mut chosen = Vec::new();
        for seed in 0..10u64 {
            let x = maximin(12, 2, seed);
            let y = process_sample(Kernel::Matern52, &x, &[0.4, 0.4], 200 + seed);
            let gp = Gp::fit(
                &x,
                &y,
                &GpSettings {
                    choose: ModelChoice::AUTO,
                    seed,
                    ..GpSettings::default()
                },
            )
            .unwrap();
            let sel = gp.selection().unwrap();
            assert_eq!(sel.reference, Some(0));
            assert!(sel.refitted_loo);
            assert_eq!(sel.candidates[0].kernel, Kernel::Matern52);
            let best = &sel.candidates[sel.best_by_criterion];
            if sel.guard_kept_reference {
                kept_by_guard += 1;
                let (g, se) = (
                    best.gain_over_reference.unwrap(),
                    best.gain_standard_error.unwrap(),
                );
                // Stopped by the first test (a riskier candidate whose gain is within the
                // threshold) or by the refitted cross-validation, which then recorded its gain.
                let by_gain = riskier(best, &sel.candidates[0]) && g <= sel.guard_threshold * se;
                let by_cv = best.cv_gain_over_reference.is_some();
                assert!(g > 0.0 && (by_gain || by_cv), "{g} ± {se}: {best:?}");
            }
            chosen.push((gp.kernel(), gp.mean_function()));
        }
        let se = chosen
            .iter()
            .filter(|(k, _)| *k == Kernel::SquaredExponential)
            .count();
        assert!(se <= 2, "chosen: {chosen:?}");
        assert!(kept_by_guard >= 1, "the guard never decided: {chosen:?}");
    }

    #[test]
    fn guard_still_switches_on_a_smooth_function_with_enough_samples() {
        // An analytic function of two inputs on 40 points: smoother than any Matern path, so
        // the squared exponential (or a product kernel) predicts better, and by a gain far
        // outside its noise. Checked on 500 held-out points against the reference's own fit.
        let f = |p: &[f64]| (5.0 * p[0]).sin() * (3.0 * p[1]).cos() + p[0] * p[1];
        let x = maximin(40, 2, 1);
        let y: Vec<f64> = x.iter().map(|p| f(p)).collect();
        let test = maximin(500, 2, 99);
        let rmse = |gp: &Gp| {
            (test
                .iter()
                .map(|p| (gp.predict(p).mean - f(p)).powi(2))
                .sum::<f64>()
                / test.len() as f64)
                .sqrt()
        };
        let auto = fit_auto(&x, &y);
        let sel = auto.selection().unwrap();
        assert_ne!(sel.chosen, 0, "kept the reference: {sel:?}");
        assert!(!sel.guard_kept_reference);
        let c = &sel.candidates[sel.chosen];
        let (g, se) = (
            c.gain_over_reference.unwrap(),
            c.gain_standard_error.unwrap(),
        );
        assert!(g > sel.guard_threshold * se, "{g} ± {se}");
        let reference = Gp::fit(&x, &y, &GpSettings::default()).unwrap();
        assert!(
            rmse(&auto) < 0.5 * rmse(&reference),
            "{:?}: {} vs Matern 5/2 {}",
            auto.kernel(),
            rmse(&auto),
            rmse(&reference)
        );
    }

    #[test]
    fn the_refitted_cross_validation_stops_an_over_confident_squared_exponential() {
        // 50 points of the borehole function in 8 inputs: the squared exponential has the
        // highest LOO density by a significant gain, but its intervals are too narrow on new
        // points, which only a cross-validation with refitted hyperparameters shows. Checked
        // on 1000 uniform random points of the true function: the choice covers at least 0.90
        // of them with its 95 % intervals, the squared exponential fitted alone under 0.85
        // (measured: Matérn 5/2 chosen, 0.911 against 0.779).
        use super::super::test_functions::borehole;
        let x = maximin(50, 8, 3);
        let y: Vec<f64> = x.iter().map(|p| borehole(p)).collect();
        let test = uniform_points(1000, 8, 8);
        let coverage = |gp: &Gp| coverage_95(gp, &test, borehole);
        let auto = fit_auto(&x, &y);
        let sel = auto.selection().unwrap();
        let best = &sel.candidates[sel.best_by_criterion];
        assert_eq!(best.kernel, Kernel::SquaredExponential, "{sel:?}");
        assert!(
            best.gain_over_reference.unwrap()
                > sel.guard_threshold * best.gain_standard_error.unwrap(),
            "{best:?}"
        );
        assert!(
            sel.refitted_cv && best.cv_gain_over_reference.is_some(),
            "{sel:?}"
        );
        assert_ne!(auto.kernel(), Kernel::SquaredExponential);
        let se = Gp::fit(
            &x,
            &y,
            &GpSettings {
                kernel: Kernel::SquaredExponential,
                ..GpSettings::default()
            },
        )
        .unwrap();
        let (chosen, smooth) = (coverage(&auto), coverage(&se));
        assert!(
            chosen >= 0.90 && smooth < 0.85,
            "{:?}: {chosen} vs {smooth}",
            auto.kernel()
        );
    }

    #[test]
    fn the_calibrated_variance_widens_overconfident_intervals_and_keeps_the_mean() {
        // 50 points of Hartmann-6: the likelihood's variance of the chosen model is too small
        // (its refitted cross-validation residuals have an rms above 1), so intervals from it
        // miss the true function on new points more often than 5 % of the time. Checked on
        // 1000 uniform random points of the true function: the calibrated intervals cover at
        // least 0.90 of them and more than the likelihood's variance does, the mean is the
        // same, and every sd is the uncalibrated one times the square root of the factor
        // (measured: Matérn 5/2, rms 1.38, coverage 0.948 against 0.896).
        use super::super::test_functions::hartmann6;
        let x = maximin(50, 6, 5);
        let y: Vec<f64> = x.iter().map(|p| hartmann6(p)).collect();
        let test = uniform_points(1000, 6, 9);
        let coverage = |gp: &Gp| coverage_95(gp, &test, hartmann6);
        let auto = fit_auto(&x, &y);
        let cal = auto.selection().unwrap().calibration;
        let rms = cal.cv_standardised_rms.unwrap();
        assert!(rms > 1.0, "{cal:?}");
        assert_eq!(cal.variance_factor, rms * rms);
        assert_eq!(auto.hyperparameters().variance_factor, cal.variance_factor);
        let plain = Gp::from_hyperparameters(
            &x,
            &y,
            &Hyperparameters {
                variance_factor: 1.0,
                ..auto.hyperparameters()
            },
        )
        .unwrap();
        for p in &test[..50] {
            let (a, b) = (auto.predict(p), plain.predict(p));
            // The mean does not depend on the variance; the sd is a product (round-off only).
            assert!(
                (a.mean - b.mean).abs() <= 1e-12 * (1.0 + b.mean.abs()),
                "{a:?} {b:?}"
            );
            assert!(
                (a.sd - b.sd * rms).abs() <= 1e-12 * b.sd * rms,
                "{a:?} {b:?}"
            );
        }
        // Rebuilt from the stored hyperparameters, the calibrated process is the same.
        let again = Gp::from_hyperparameters(&x, &y, &auto.hyperparameters()).unwrap();
        assert_eq!(again.predict(&test[0]), auto.predict(&test[0]));
        let (calibrated, likelihood) = (coverage(&auto), coverage(&plain));
        assert!(
            calibrated >= 0.90 && calibrated > likelihood,
            "{:?} factor {}: {calibrated} vs {likelihood}",
            auto.kernel(),
            cal.variance_factor
        );
    }

    #[test]
    fn above_the_selection_size_the_choice_uses_a_subset_and_the_fit_all_points() {
        let f = |p: &[f64]| (3.0 * p[0]).sin() + p[1] * p[1] - 0.5 * p[2] + p[0] * p[2];
        let points = |n, seed| {
            latin_hypercube(&LhsSettings {
                samples: n,
                dims: 3,
                criterion: LhsCriterion::Random,
                iterations: 0,
                seed,
            })
        };
        let auto = GpSettings {
            choose: ModelChoice {
                kernel: true,
                mean: true,
            },
            starts: 4,
            ..GpSettings::default()
        };
        let x = points(SELECTION_SAMPLES, 1);
        let y: Vec<f64> = x.iter().map(|p| f(p)).collect();
        let gp = Gp::fit(&x, &y, &auto).unwrap();
        assert_eq!(gp.selection().unwrap().selected_on_samples, None);

        let n = SELECTION_SAMPLES + 100;
        let x = points(n, 2);
        let y: Vec<f64> = x.iter().map(|p| f(p)).collect();
        let gp = Gp::fit(&x, &y, &auto).unwrap();
        let sel = gp.selection().unwrap();
        assert_eq!(sel.selected_on_samples, Some(SELECTION_SAMPLES));
        assert_eq!(sel.candidates[sel.chosen].kernel, gp.kernel());
        assert_eq!(gp.n_samples(), n);
        // Conditioned on every point: with a 1e-12 jitter the mean interpolates all of them,
        // the 100 outside the subset too (a process of the subset alone would miss those by
        // its prediction error, about 1e-3 here). Bound: 1e-6 of the outputs' range (~3).
        let worst = x
            .iter()
            .zip(&y)
            .map(|(p, v)| (gp.predict_mean(p) - v).abs())
            .fold(0.0, f64::max);
        assert!(worst < 3e-6, "largest training residual {worst:e}");
        // The refit from the subset's optimum with a quarter of the starts predicts new points
        // as well as a fit of the same model from all the starts (within 10 %: both find the
        // same optimum up to the optimiser's tolerance).
        let full = Gp::fit(
            &x,
            &y,
            &GpSettings {
                kernel: gp.kernel(),
                mean: gp.hyperparameters().mean,
                choose: ModelChoice::default(),
                ..auto
            },
        )
        .unwrap();
        let test = points(200, 3);
        let rmse = |g: &Gp| {
            (test
                .iter()
                .map(|p| (g.predict_mean(p) - f(p)).powi(2))
                .sum::<f64>()
                / test.len() as f64)
                .sqrt()
        };
        let (a, b) = (rmse(&gp), rmse(&full));
        assert!(
            a <= 1.1 * b,
            "test RMSE {a:e} against {b:e} from all the starts"
        );
    }

    #[test]
    fn likelihood_gradient_matches_central_differences() {
        let (x, y) = data(15, 2);
        let (ys, _, _) = validate_and_standardise(&x, &y).unwrap();
        for mean in MEANS {
            let data = Data::new(&x, ys.clone(), mean);
            for kernel in KERNELS {
                for (param, t) in [
                    (Param::FixedNugget(1e-6), vec![-0.7f64, 0.1, 0.9]),
                    (
                        Param::EstimatedNugget,
                        vec![-0.7f64, 0.1, 0.9, (1e-2f64).ln()],
                    ),
                ] {
                    let (_, g) = lml_and_grad(kernel, &data, &t, param).unwrap();
                    for k in 0..t.len() {
                        let h = 1e-5;
                        let mut tp = t.clone();
                        tp[k] += h;
                        let mut tm = t.clone();
                        tm[k] -= h;
                        let fd = (lml_and_grad(kernel, &data, &tp, param).unwrap().0
                            - lml_and_grad(kernel, &data, &tm, param).unwrap().0)
                            / (2.0 * h);
                        // Central difference truncation ~h² f''' and round-off ~1e-16/h:
                        // both < 1e-6.
                        assert!(
                            (fd - g[k]).abs() < 1e-5 * (1.0 + g[k].abs()),
                            "{kernel:?} {mean:?} {param:?} k={k}: {fd} vs {}",
                            g[k]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn nalgebra_and_faer_paths_give_the_same_likelihood_and_gradient() {
        // 70 points go through faer; the same matrix through nalgebra must agree to round-off.
        let (x, y) = data(70, 9);
        let (ys, _, _) = validate_and_standardise(&x, &y).unwrap();
        let data = Data::new(&x, ys, MeanFunction::Linear);
        let l = [0.3, 0.5, 0.8];
        for kernel in KERNELS {
            let (r, _) = correlation(kernel, &data, &data.scaled(&l), 1e-6, false);
            let large = build_core(&data, r.clone()).unwrap();
            assert!(matches!(large.factor, Factor::Large(_)));
            let small = Factor::new_nalgebra(r, data.n).unwrap();
            assert!(
                (large.factor.log_det() - small.log_det()).abs() < 1e-8,
                "{kernel:?}"
            );
        }
    }

    #[test]
    fn loo_residuals_equal_refits_without_the_point() {
        let (x, y) = data(12, 3);
        for (kernel, mean) in KERNELS
            .into_iter()
            .flat_map(|k| MEANS.into_iter().map(move |m| (k, m)))
        {
            // The identity holds for any hyperparameters; moderate ones keep R well
            // conditioned so that the comparison is limited by round-off (~1e-12), not by
            // conditioning.
            let h = Hyperparameters {
                kernel,
                mean,
                length_scales: vec![0.4, 0.7, 1.1],
                nugget: 1e-8,
                noise: Noise::Fixed,
                variance_factor: 1.0,
            };
            let gp = Gp::from_hyperparameters(&x, &y, &h).unwrap();
            let loo = gp.loo();
            for i in 0..x.len() {
                let mut xr = x.clone();
                let mut yr = y.clone();
                xr.remove(i);
                yr.remove(i);
                let refit = Gp::from_hyperparameters(&xr, &yr, &gp.hyperparameters()).unwrap();
                let p = refit.predict(&x[i]);
                // The GLS-mean predictor is affine-equivariant (the basis holds the constant),
                // so the refit's own standardisation does not matter for the mean; its
                // variance scales with its own σ² estimate.
                assert!(
                    ((y[i] - p.mean) - loo[i].0).abs() < 1e-7,
                    "{kernel:?} {mean:?} point {i}: {} vs {}",
                    y[i] - p.mean,
                    loo[i].0
                );
                // σ²/Q_ii is the variance of the held-out observation, whose correlation with
                // itself is 1 + g: the refit's latent variance plus σ² g.
                let var_same_sigma = p.sd.powi(2) * gp.process_variance()
                    / refit.process_variance()
                    + gp.process_variance() * gp.nugget();
                let sd_same_sigma = var_same_sigma.sqrt();
                assert!(
                    (sd_same_sigma / loo[i].1 - 1.0).abs() < 1e-9,
                    "{kernel:?} {mean:?} point {i}: sd {sd_same_sigma} vs {}",
                    loo[i].1
                );
            }
        }
    }

    #[test]
    fn estimated_noise_recovers_the_noise_level() {
        use rand::{Rng, SeedableRng};
        let x = latin_hypercube(&LhsSettings {
            samples: 100,
            dims: 2,
            criterion: LhsCriterion::Maximin,
            iterations: 2000,
            seed: 11,
        });
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let sd = 0.1;
        let y: Vec<f64> = x
            .iter()
            .map(|p| {
                // Box-Muller normal noise.
                let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
                let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                (3.0 * p[0]).sin() + (2.0 * p[1]).cos() + sd * z
            })
            .collect();
        let gp = Gp::fit(
            &x,
            &y,
            &GpSettings {
                noise: Noise::Estimated,
                ..GpSettings::default()
            },
        )
        .unwrap();
        let est = gp.noise_variance().sqrt();
        // With ~90 residual degrees of freedom the ML variance estimate has a relative sd of
        // about √(2/90) ≈ 15 %, i.e. ~7.5 % on the sd; ±30 % is four of those, leaving room
        // for the small downward bias of ML (not REML) estimates.
        assert!((est / sd - 1.0).abs() < 0.3, "estimated noise sd {est}");
        assert_eq!(gp.noise(), Noise::Estimated);
        let d = gp.diagnostics();
        assert!(d.noise_estimated);
        assert!((d.noise_variance - est * est).abs() < 1e-12);
        // The latent mean is smoother than the data: it misses them by about the noise.
        let rms = (x
            .iter()
            .zip(&y)
            .map(|(p, v)| (gp.predict(p).mean - v).powi(2))
            .sum::<f64>()
            / 100.0)
            .sqrt();
        assert!(rms > 0.5 * sd && rms < 1.5 * sd, "rms {rms}");
    }

    #[test]
    fn a_linear_trend_is_recovered_by_the_linear_mean() {
        let (x, _) = data(20, 8);
        let y: Vec<f64> = x
            .iter()
            .map(|p| 1.0 + 2.0 * p[0] - 3.0 * p[1] + 0.5 * p[2])
            .collect();
        let gp = Gp::fit(
            &x,
            &y,
            &GpSettings {
                mean: MeanFunction::Linear,
                ..GpSettings::default()
            },
        )
        .unwrap();
        // The GLS estimate of an exactly linear response is exact whatever R is.
        for (c, e) in gp.mean_coefficients().iter().zip([1.0, 2.0, -3.0, 0.5]) {
            assert!((c - e).abs() < 1e-6, "{:?}", gp.mean_coefficients());
        }
        let p = gp.predict(&[0.9, 0.1, 0.3]);
        assert!((p.mean - (1.0 + 1.8 - 0.3 + 0.15)).abs() < 1e-6);
    }

    #[test]
    fn quasi_newton_fits_reach_at_least_the_likelihood_of_the_gradient_method() {
        // The optimiser was SPG with a 1e-6 step tolerance; L-BFGS-B with scipy's stopping
        // rules must not find worse optima from the same starts.
        use crate::core::optim::minimize_box;
        let (x, y) = data(25, 7);
        let (ys, _, _) = validate_and_standardise(&x, &y).unwrap();
        let data = Data::new(&x, ys, MeanFunction::Constant);
        for kernel in KERNELS {
            let settings = GpSettings {
                kernel,
                nugget: IDENTITY_NUGGET,
                ..GpSettings::default()
            };
            let lml = Gp::fit(&x, &y, &settings)
                .unwrap()
                .diagnostics()
                .log_marginal_likelihood;
            let range = LengthScaleRange::of(&x, &y);
            let starts = lhs_starts(settings.starts, 3, false, &range, settings.seed);
            let (lo, hi) = (range.lower.ln(), range.upper.ln());
            let spg = starts
                .iter()
                .filter_map(|x0| {
                    minimize_box(
                        |t| {
                            lml_and_grad(kernel, &data, t, Param::FixedNugget(IDENTITY_NUGGET))
                                .map(|(v, g)| (-v, g.iter().map(|v| -v).collect()))
                        },
                        x0,
                        &[lo; 3],
                        &[hi; 3],
                        200,
                        1e-6,
                    )
                })
                .map(|r| -r.value)
                .fold(f64::NEG_INFINITY, f64::max);
            // Both stop within ~1e-6 (relative) of an optimum; 1e-4 absolute is far above that
            // and far below any difference between distinct local optima.
            assert!(lml >= spg - 1e-4, "{kernel:?}: L-BFGS-B {lml} < SPG {spg}");
        }
    }

    #[test]
    fn batch_prediction_equals_single_predictions() {
        let cases = [
            (15, MeanFunction::Constant, Kernel::Matern52),
            (80, MeanFunction::Linear, Kernel::Matern52),
            (15, MeanFunction::Constant, Kernel::Matern52Product),
            (80, MeanFunction::Linear, Kernel::Matern32Product),
        ];
        for (n, mean, kernel) in cases {
            let (x, y) = data(n, 12);
            let gp = Gp::fit(
                &x,
                &y,
                &GpSettings {
                    kernel,
                    mean,
                    starts: 2,
                    nugget: IDENTITY_NUGGET,
                    ..GpSettings::default()
                },
            )
            .unwrap();
            let pts = latin_hypercube(&LhsSettings {
                samples: 300,
                dims: 3,
                criterion: LhsCriterion::Random,
                iterations: 0,
                seed: 4,
            });
            for (p, b) in pts.iter().zip(gp.predict_batch(&pts)) {
                let s = gp.predict(p);
                assert!((s.mean - b.mean).abs() < 1e-10, "{s:?} {b:?}");
                assert!((s.sd - b.sd).abs() < 1e-8, "{s:?} {b:?}");
            }
        }
    }

    #[test]
    fn starts_on_threads_come_back_in_order() {
        let out = run_indexed(7, 2, |i| {
            // Later starts finish first; the order must not depend on it.
            std::thread::sleep(std::time::Duration::from_millis((7 - i as u64) * 2));
            i * 10
        });
        assert_eq!(out, vec![0, 10, 20, 30, 40, 50, 60]);
        let (x, y) = data(PARALLEL_FROM, 13);
        let s = GpSettings {
            starts: 3,
            ..GpSettings::default()
        };
        let (a, b) = (Gp::fit(&x, &y, &s).unwrap(), Gp::fit(&x, &y, &s).unwrap());
        assert_eq!(a.length_scales(), b.length_scales());
    }

    #[test]
    fn covariance_at_one_point_is_the_predictive_variance_and_is_symmetric() {
        let (x, y) = data(15, 6);
        for mean in MEANS {
            let gp = Gp::fit(
                &x,
                &y,
                &GpSettings {
                    mean,
                    ..GpSettings::default()
                },
            )
            .unwrap();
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
    }

    /// A fit with default settings for every kernel and mean function.
    fn fitted_for_each_kernel_and_mean(
        x: &[Vec<f64>],
        y: &[f64],
    ) -> Vec<(Kernel, MeanFunction, Gp)> {
        KERNELS
            .into_iter()
            .flat_map(|k| MEANS.into_iter().map(move |m| (k, m)))
            .map(|(kernel, mean)| {
                let settings = GpSettings {
                    kernel,
                    mean,
                    nugget: IDENTITY_NUGGET,
                    ..GpSettings::default()
                };
                (kernel, mean, Gp::fit(x, y, &settings).unwrap())
            })
            .collect()
    }

    #[test]
    fn mean_gradient_matches_central_differences() {
        let (x, y) = data(15, 4);
        for (kernel, mean, gp) in fitted_for_each_kernel_and_mean(&x, &y) {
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
                    "{kernel:?} {mean:?} k={k}: {fd} vs {}",
                    g[k]
                );
            }
        }
    }

    #[test]
    fn sd_gradient_matches_central_differences_and_the_sd_matches_predict() {
        // Every kernel and mean function (the linear mean adds the universal-kriging trend
        // term), at points between the data. The sd is the root of 1 minus a number near 1
        // (times σ²), so its round-off is about 1e-16 σ²/sd; differences of step 1e-4 keep
        // that below 1e-9 of the slope, and their O(h²) truncation near 1e-8: 1e-4 relative
        // tolerance, far below what a wrong term would give.
        let (x, y) = data(15, 4);
        for (kernel, mean, gp) in fitted_for_each_kernel_and_mean(&x, &y) {
            for p in [[0.3, 0.6, 0.45], [0.05, 0.9, 0.7]] {
                let (sd, g) = gp.sd_and_gradient(&p);
                let want = gp.predict(&p).sd;
                // The same variance by a full solve instead of a triangular one: both subtract
                // a number near 1 from 1, so they agree to round-off of the process variance.
                assert!(
                    (sd * sd - want * want).abs() <= 1e-12 * gp.process_variance(),
                    "{sd} vs {want}"
                );
                assert!(sd > 0.0);
                for k in 0..3 {
                    let h = 1e-4;
                    let mut a = p;
                    a[k] += h;
                    let mut b = p;
                    b[k] -= h;
                    let fd = (gp.predict(&a).sd - gp.predict(&b).sd) / (2.0 * h);
                    assert!(
                        (fd - g[k]).abs() < 1e-4 * (sd + g[k].abs()),
                        "{kernel:?} {mean:?} {p:?} k={k}: {fd} vs {}",
                        g[k]
                    );
                }
            }
        }
    }

    #[test]
    fn smooth_function_gets_a_high_loo_q2() {
        let (x, y) = data(30, 5);
        let d = Gp::fit(&x, &y, &GpSettings::default())
            .unwrap()
            .diagnostics();
        assert!(d.loo_q2 > 0.95, "Q2 {}", d.loo_q2);
        assert_eq!(d.length_scales.len(), 3);
        assert_eq!(d.mean_coefficients.len(), 1);
        assert!(!d.noise_estimated);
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
