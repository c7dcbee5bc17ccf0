//! Variance-based sensitivity of a fitted process over the unit box (inputs independent and
//! uniform): first-order and total Sobol indices with their uncertainty, and main-effect curves
//! with a band.
//!
//! - **Indices** of the posterior mean by the pick-freeze estimators on `N` base rows `A`, `B`
//!   (one Latin hypercube of `2d` columns, seeded) and the mixed matrices `AB_i` (`A` with
//!   column `i` from `B`): first order `S_i = mean((f(B) - f̄)(f(AB_i) - f(A))) / V` (Saltelli
//!   et al. 2010, with `f(B)` centred on the mean `f̄` of `f(A)` and `f(B)`: the same
//!   expectation, since `f(AB_i) - f(A)` has mean zero, but an error that does not grow with
//!   the output's offset), total `T_i = mean((f(A) - f(AB_i))²) / (2V)` (Jansen 1999), `V` the variance of
//!   `f` over `A` and `B`. `N` is as large as the budget allows (evaluations of the mean cost
//!   `O(n d)` each).
//! - **Their sd** combines two parts: the surrogate's own uncertainty, the sd of the same
//!   estimators over joint posterior sample paths drawn on a smaller pick-freeze design (Marrel
//!   et al. 2009, "Calculations of Sobol indices for the Gaussian process metamodel"), and the
//!   Monte Carlo error of the point estimate, a bootstrap over its `N` rows.
//! - **Main effects** `E[f | x_i = g]` on a grid of `g`: the average of the process over the
//!   rows of a centred Latin hypercube of the other inputs with input `i` set to `g`, whose
//!   posterior mean and sd are exact for that average (a linear functional of the process,
//!   [`Gp::average_over`]); the band is ±1.96 sd. It is the surrogate's uncertainty only: the
//!   quadrature error of the rows (midpoint rule in every margin) is not in it.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fit::Gp;
use super::linalg::{Factor, dot, dot_counts, vectorised};
use crate::core::doe::{LhsCriterion, LhsSettings, latin_hypercube};

/// How much work the estimates take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensitivitySettings {
    /// Most base rows `N` for the posterior-mean estimates (fewer when the process is large:
    /// `N (d + 2) n` is kept below [`SensitivitySettings::mean_budget`]).
    pub max_base_rows: usize,
    /// Kernel evaluations allowed for the posterior-mean estimates.
    pub mean_budget: usize,
    /// Posterior sample paths for the surrogate's part of the sd.
    pub posterior_samples: usize,
    /// Points of the joint posterior draws (the small pick-freeze design has `points / (d+2)`
    /// rows).
    pub posterior_points: usize,
    /// Bootstrap resamples of the base rows for the Monte Carlo part of the sd.
    pub bootstrap: usize,
    /// Grid points of each main-effect curve.
    pub grid: usize,
    /// Rows of the centred Latin hypercube averaged at each grid point.
    pub main_effect_rows: usize,
    /// Seed of the designs and draws.
    pub seed: u64,
}

impl Default for SensitivitySettings {
    fn default() -> Self {
        Self {
            max_base_rows: 8192,
            mean_budget: 60_000_000,
            posterior_samples: 64,
            posterior_points: 600,
            bootstrap: 100,
            grid: 21,
            main_effect_rows: 256,
            seed: 0,
        }
    }
}

/// One input's main effect on a grid of its unit-box coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct MainEffect {
    /// Grid in unit-box coordinates, 0 to 1.
    pub x: Vec<f64>,
    /// Posterior mean of `E[f | x_i = x]` (output units).
    pub mean: Vec<f64>,
    /// `mean - 1.96 sd`.
    pub lo: Vec<f64>,
    /// `mean + 1.96 sd`.
    pub hi: Vec<f64>,
}

/// Sobol indices per input with their sd, and the main effects.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivity {
    /// First-order indices.
    pub first_order: Vec<f64>,
    /// Their sd.
    pub first_order_sd: Vec<f64>,
    /// Total indices.
    pub total: Vec<f64>,
    /// Their sd.
    pub total_sd: Vec<f64>,
    /// Variance of the posterior mean over the unit box (output units²).
    pub variance: f64,
    /// Base rows of the point estimates.
    pub base_rows: usize,
    /// One curve per input.
    pub main_effects: Vec<MainEffect>,
}

/// Rows per block of the bootstrap's sums ([`RowTerms::sums_many`]): a block of the terms
/// (`3 + 3d` of them, 61 kB at four inputs) stays in L2 while every resample is summed over it.
const BOOTSTRAP_BLOCK: usize = 512;

/// The base matrices `A`, `B` (rows of `d`): one Latin hypercube of `2d` columns.
fn base_rows(rows: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    latin_hypercube(&LhsSettings {
        samples: rows.max(2),
        dims: 2 * d,
        criterion: LhsCriterion::Random,
        iterations: 0,
        seed,
    })
}

/// The points `A, B, AB_1..AB_d` of [`base_rows`], in that order.
fn pick_freeze(rows: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
    let ab = base_rows(rows, d, seed);
    let mut pts: Vec<Vec<f64>> = ab.iter().map(|r| r[..d].to_vec()).collect();
    pts.extend(ab.iter().map(|r| r[d..].to_vec()));
    for i in 0..d {
        pts.extend(ab.iter().map(|r| {
            let mut p = r[..d].to_vec();
            p[i] = r[d + i];
            p
        }));
    }
    pts
}

/// Splits values at [`pick_freeze`] points into `(fa, fb, fab)`.
fn split(values: &[f64], rows: usize, d: usize) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let chunk = |k: usize| values[k * rows..(k + 1) * rows].to_vec();
    (chunk(0), chunk(1), (0..d).map(|i| chunk(2 + i)).collect())
}

fn sd(values: &[f64]) -> f64 {
    let m = values.len() as f64;
    if m < 2.0 {
        return 0.0;
    }
    let mean = values.iter().sum::<f64>() / m;
    (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (m - 1.0)).sqrt()
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller.
    let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// `points` with coordinate `i` set to `value`: the points a main-effect average runs over.
pub(super) fn with_coordinate(points: &[Vec<f64>], i: usize, value: f64) -> Vec<Vec<f64>> {
    points
        .iter()
        .map(|p| {
            let mut q = p.clone();
            q[i] = value;
            q
        })
        .collect()
}

/// Moves each discrete input's coordinate to the centre of its level's interval (`levels[i]`
/// levels of equal width, as `Space::snap` places them): uniform coordinates then give every
/// level the same probability, the distribution the indices are taken over.
fn snap(p: &mut [f64], levels: &[Option<usize>]) {
    for (u, l) in p.iter_mut().zip(levels) {
        if let Some(l) = *l {
            let l = l.max(1) as f64;
            *u = ((*u * l).floor().clamp(0.0, l - 1.0) + 0.5) / l;
        }
    }
}

/// The main-effect grid of one input: `grid` evenly spaced points from 0 to 1, or the level
/// centres of a discrete input.
fn grid_of(levels: Option<usize>, grid: usize) -> Vec<f64> {
    match levels {
        Some(l) => (0..l.max(1))
            .map(|j| (j as f64 + 0.5) / l.max(1) as f64)
            .collect(),
        None => {
            let g = grid.max(2);
            (0..g).map(|k| k as f64 / (g - 1) as f64).collect()
        }
    }
}

/// The designs and random draws of a sensitivity analysis, which depend on the inputs, the
/// number of training points and the settings but not on the process: one job's surrogates
/// (fitted to the same samples) share them, so they are drawn once.
#[derive(Debug, Clone)]
pub struct SensitivityDesign {
    d: usize,
    n: usize,
    /// Base rows `A` and `B` of the point estimates.
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    /// The bootstrap's resamples of the base rows, as multiplicities.
    bootstrap_weights: Vec<Vec<u16>>,
    /// Rows of the small pick-freeze design of the posterior paths, and its points.
    small_rows: usize,
    small_points: Vec<Vec<f64>>,
    /// The paths' standard normals, path after path.
    normals: Vec<f64>,
    posterior_samples: usize,
    /// The centred Latin hypercube of the main effects, and each input's grid.
    main_effect_base: Vec<Vec<f64>>,
    grids: Vec<Vec<f64>>,
}

impl SensitivityDesign {
    /// The design for processes of `n` training points over `d` inputs; `levels[i]` is the
    /// number of levels of a discrete input (`None` when continuous; a shorter slice leaves
    /// the rest continuous).
    pub fn new(
        d: usize,
        n: usize,
        levels: &[Option<usize>],
        settings: &SensitivitySettings,
    ) -> Self {
        let levels: Vec<Option<usize>> = (0..d).map(|i| levels.get(i).copied().flatten()).collect();
        let rows = (settings.mean_budget / ((d + 2) * n.max(1)))
            .clamp(256, settings.max_base_rows.max(256));
        let ab = base_rows(rows, d, settings.seed);
        let part = |cols: std::ops::Range<usize>| -> Vec<Vec<f64>> {
            ab.iter()
                .map(|r| {
                    let mut p = r[cols.clone()].to_vec();
                    snap(&mut p, &levels);
                    p
                })
                .collect()
        };
        let (a, b) = (part(0..d), part(d..2 * d));
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ 0xb007);
        let bootstrap_weights = (0..settings.bootstrap)
            .map(|_| {
                // Counts, not floats: a quarter of the memory to fill and read. A row is drawn
                // once on average; 65 535 times is beyond any chance, and saturates.
                let mut w = vec![0u16; rows];
                for _ in 0..rows {
                    let r = &mut w[rng.random_range(0..rows)];
                    *r = r.saturating_add(1);
                }
                w
            })
            .collect();
        let small_rows = (settings.posterior_points / (d + 2)).max(8);
        let mut small_points = pick_freeze(small_rows, d, settings.seed.wrapping_add(1));
        for p in &mut small_points {
            snap(p, &levels);
        }
        let normals = (0..small_points.len() * settings.posterior_samples)
            .map(|_| normal(&mut rng))
            .collect();
        let mut main_effect_base = latin_hypercube(&LhsSettings {
            samples: settings.main_effect_rows.max(2),
            dims: d,
            criterion: LhsCriterion::Centered,
            iterations: 0,
            seed: settings.seed.wrapping_add(2),
        });
        for p in &mut main_effect_base {
            snap(p, &levels);
        }
        let grids = (0..d).map(|i| grid_of(levels[i], settings.grid)).collect();
        Self {
            d,
            n,
            a,
            b,
            bootstrap_weights,
            small_rows,
            small_points,
            normals,
            posterior_samples: settings.posterior_samples,
            main_effect_base,
            grids,
        }
    }

    /// Whether this design was drawn for `gp`'s inputs and training size.
    pub fn fits(&self, gp: &Gp) -> bool {
        gp.length_scales().len() == self.d && gp.n_samples() == self.n
    }
}

/// The pick-freeze estimators from values at `A` (`fa`), `B` (`fb`) and each `AB_i` (`fab[i]`)
/// as weighted sums of per-row terms: the estimates over the rows repeated `w[r]` times (all
/// ones for the point estimate, multiplicities for a bootstrap resample), with the values
/// centred on the full sample's mean first so that the sums of squares do not cancel.
struct RowTerms {
    d: usize,
    /// The [`RowTerms::width`] terms, each over the rows: `1` (so that the weights' total is
    /// one of the sums), `fa' + fb'`, `fa'² + fb'²` (`f' = f - mean`), then per input
    /// `D_i = f(AB_i) - f(A)`, then `fb' D_i`, then `D_i²`.
    terms: Vec<Vec<f64>>,
}

impl RowTerms {
    fn width(d: usize) -> usize {
        3 + 3 * d
    }

    fn new(fa: &[f64], fb: &[f64], fab: &[Vec<f64>]) -> Self {
        let (rows, d) = (fa.len(), fab.len());
        let m0 = (fa.iter().sum::<f64>() + fb.iter().sum::<f64>()) / (2 * rows) as f64;
        let (ca, cb): (Vec<f64>, Vec<f64>) = (
            fa.iter().map(|v| v - m0).collect(),
            fb.iter().map(|v| v - m0).collect(),
        );
        let diff: Vec<Vec<f64>> = fab
            .iter()
            .map(|f| f.iter().zip(fa).map(|(x, y)| x - y).collect())
            .collect();
        let mut terms = Vec::with_capacity(Self::width(d));
        terms.push(vec![1.0; rows]);
        terms.push(ca.iter().zip(&cb).map(|(x, y)| x + y).collect());
        terms.push(ca.iter().zip(&cb).map(|(x, y)| x * x + y * y).collect());
        terms.extend(diff.iter().cloned());
        terms.extend(
            diff.iter()
                .map(|d| d.iter().zip(&cb).map(|(x, y)| x * y).collect()),
        );
        terms.extend(diff.iter().map(|d| d.iter().map(|x| x * x).collect()));
        Self { d, terms }
    }

    /// Every term's weighted sum over the rows.
    fn sums(&self, w: &[u16]) -> Vec<f64> {
        vectorised!(<'a> (terms: &'a [Vec<f64>] = &self.terms, w: &'a [u16] = w) -> Vec<f64> {
            let mut sums = Vec::with_capacity(terms.len());
            for t in terms {
                sums.push(dot_counts(t, w));
            }
            sums
        })
    }

    /// The variance of `f` over the weighted rows of `A` and `B`, and the mean's offset from
    /// the full sample's, from the [`RowTerms::sums`] `s` (`s[0]` the weights' total).
    fn variance_and_offset(s: &[f64]) -> (f64, f64) {
        let m = s[0];
        let delta = s[1] / (2.0 * m);
        let var = (s[2] - 2.0 * delta * s[1] + 2.0 * m * delta * delta) / (2.0 * m - 1.0);
        (var, delta)
    }

    /// [`RowTerms::sums`] for each of the weights `ws`, block of rows by block of rows: each
    /// block of the terms is read from memory once for all of `ws`, where one resample at a
    /// time read the whole 1 MB of terms (at 8192 rows and four inputs) from L3 each time.
    fn sums_many(&self, ws: &[Vec<u16>]) -> Vec<Vec<f64>> {
        vectorised!(<'a> (terms: &'a [Vec<f64>] = &self.terms, ws: &'a [Vec<u16>] = ws) -> Vec<Vec<f64>> {
            let rows = terms.first().map_or(0, Vec::len);
            let mut sums = vec![vec![0.0; terms.len()]; ws.len()];
            let mut buffer = [0.0f64; BOOTSTRAP_BLOCK];
            for start in (0..rows).step_by(BOOTSTRAP_BLOCK) {
                let end = (start + BOOTSTRAP_BLOCK).min(rows);
                let weights = &mut buffer[..end - start];
                for (w, s) in ws.iter().zip(sums.iter_mut()) {
                    for (f, c) in weights.iter_mut().zip(&w[start..end]) {
                        *f = f64::from(*c);
                    }
                    for (t, st) in terms.iter().zip(s.iter_mut()) {
                        *st += dot(&t[start..end], weights);
                    }
                }
            }
            sums
        })
    }

    fn estimates(&self, w: &[u16]) -> (Vec<f64>, Vec<f64>) {
        self.estimates_of_sums(&self.sums(w))
    }

    /// The estimates from the [`RowTerms::sums`] `s`.
    fn estimates_of_sums(&self, s: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let d = self.d;
        let m = s[0];
        let (var, delta) = Self::variance_and_offset(s);
        if var.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return (vec![0.0; d], vec![0.0; d]);
        }
        let (diff, fb_diff, diff_sq) = (&s[3..3 + d], &s[3 + d..3 + 2 * d], &s[3 + 2 * d..]);
        let first = (0..d)
            .map(|i| (fb_diff[i] - delta * diff[i]) / m / var)
            .collect();
        let total = (0..d).map(|i| diff_sq[i] / (2.0 * m) / var).collect();
        (first, total)
    }
}

/// Sensitivity of `gp` over the unit box of its `d` inputs, each uniform and independent;
/// `levels[i]` is the number of levels of a discrete input (`None` when continuous; a shorter
/// slice leaves the rest continuous).
pub fn sensitivity(
    gp: &Gp,
    levels: &[Option<usize>],
    settings: &SensitivitySettings,
) -> Sensitivity {
    let design = SensitivityDesign::new(gp.length_scales().len(), gp.n_samples(), levels, settings);
    sensitivity_with(gp, &design)
}

/// [`sensitivity`] on a design drawn for `gp` ([`SensitivityDesign::fits`]).
///
/// # Panics
/// If the design was drawn for other inputs or another training size.
pub fn sensitivity_with(gp: &Gp, design: &SensitivityDesign) -> Sensitivity {
    assert!(
        design.fits(gp),
        "a sensitivity design drawn for another process"
    );
    let d = design.d;
    // Three independent parts, on as many threads as the caller's rayon pool has.
    let (point, ((post_s, post_t), main_effects)) = rayon::join(
        || point_estimates(gp, design),
        || {
            rayon::join(
                || posterior_estimates(gp, design),
                || main_effects(gp, design),
            )
        },
    );
    let (boot_s, boot_t) = &point.bootstrap;
    let combine = |a: &[f64], b: &[f64]| (sd(a).powi(2) + sd(b).powi(2)).sqrt();
    let first_order_sd = (0..d).map(|i| combine(&boot_s[i], &post_s[i])).collect();
    let total_sd = (0..d).map(|i| combine(&boot_t[i], &post_t[i])).collect();
    Sensitivity {
        first_order: point.first_order,
        first_order_sd,
        total: point.total,
        total_sd,
        variance: point.variance,
        base_rows: design.a.len(),
        main_effects,
    }
}

/// Per input, the estimates of each resample (bootstrap or posterior path).
type Draws = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// The estimates on the posterior mean and their bootstrap over the base rows.
struct PointEstimates {
    first_order: Vec<f64>,
    total: Vec<f64>,
    /// Variance of the posterior mean over the base rows.
    variance: f64,
    /// The Monte Carlo error's resamples.
    bootstrap: Draws,
}

/// [`PointEstimates`] on the design's base rows.
fn point_estimates(gp: &Gp, design: &SensitivityDesign) -> PointEstimates {
    let d = design.d;
    let rows = design.a.len();
    let (fa, fb, fab) = gp.pick_freeze_means(&design.a, &design.b);
    let terms = RowTerms::new(&fa, &fb, &fab);
    // Every row once: one pass over the terms gives the estimates and the variance.
    let all = terms.sums(&vec![1; rows]);
    let (first_order, total) = terms.estimates_of_sums(&all);
    let variance = RowTerms::variance_and_offset(&all).0;
    let resamples: Vec<(Vec<f64>, Vec<f64>)> = {
        use rayon::prelude::*;
        // A few chunks of resamples, in parallel: each reads the terms once.
        let chunk = design.bootstrap_weights.len().div_ceil(4).max(1);
        let chunks: Vec<Vec<(Vec<f64>, Vec<f64>)>> = design
            .bootstrap_weights
            .par_chunks(chunk)
            .map(|ws| {
                terms
                    .sums_many(ws)
                    .iter()
                    .map(|s| terms.estimates_of_sums(s))
                    .collect()
            })
            .collect();
        chunks.into_iter().flatten().collect()
    };
    let mut boot_s = vec![Vec::new(); d];
    let mut boot_t = vec![Vec::new(); d];
    for (s, t) in resamples {
        for i in 0..d {
            boot_s[i].push(s[i]);
            boot_t[i].push(t[i]);
        }
    }
    PointEstimates {
        first_order,
        total,
        variance,
        bootstrap: (boot_s, boot_t),
    }
}

/// The surrogate's uncertainty: the estimators over joint posterior paths on the small
/// design (none when its covariance cannot be factored even with jitter).
fn posterior_estimates(gp: &Gp, design: &SensitivityDesign) -> Draws {
    let d = design.d;
    let small = design.small_rows;
    let spts = &design.small_points;
    let m = spts.len();
    let cov = gp.posterior_covariance(spts);
    let smean = gp.predict_mean_batch(spts);
    let scale = (0..m).map(|i| cov[i + i * m]).fold(0.0f64, f64::max);
    let mut jitter = 1e-10 * scale.max(f64::MIN_POSITIVE);
    let factor = loop {
        let mut c = cov.clone();
        for i in 0..m {
            c[i + i * m] += jitter;
        }
        // Several hundred points: faer's blocked factor (linalg::Factor picks it).
        if let Some(f) = Factor::new(c, m) {
            break Some(f);
        }
        if jitter > 1e-2 * scale {
            break None;
        }
        jitter *= 100.0;
    };
    let mut post_s = vec![Vec::new(); d];
    let mut post_t = vec![Vec::new(); d];
    if let Some(factor) = factor {
        // All the paths in one product.
        let paths = factor.lower_mul(&design.normals, design.posterior_samples);
        let once = vec![1; small];
        for path in paths.chunks(m) {
            let f: Vec<f64> = smean.iter().zip(path).map(|(a, b)| a + b).collect();
            let (fa, fb, fab) = split(&f, small, d);
            let (s, t) = RowTerms::new(&fa, &fb, &fab).estimates(&once);
            for i in 0..d {
                post_s[i].push(s[i]);
                post_t[i].push(t[i]);
            }
        }
    }
    (post_s, post_t)
}

/// Main effects over a centred Latin hypercube of the other inputs: each margin at its
/// strata's midpoints, so every term of one other input averages out by the midpoint rule
/// (a random subset of the base rows left 6 (x1 - 1/2) (x3 - 1/2) a slope of 0.1 in x3).
/// The inputs' curves in parallel.
fn main_effects(gp: &Gp, design: &SensitivityDesign) -> Vec<MainEffect> {
    use rayon::prelude::*;
    let me_base = &design.main_effect_base;
    (0..design.d)
        .into_par_iter()
        .map(|i| {
            let grid = design.grids[i].clone();
            // The points of every grid value share coordinate i and nothing else changes:
            // one mean correlation serves the whole curve (Gp::mean_correlation).
            let kk = gp.mean_correlation(&with_coordinate(me_base, i, grid[0]));
            let avg = gp.averages_along(me_base, i, &grid, kk);
            MainEffect {
                mean: avg.iter().map(|a| a.mean).collect(),
                lo: avg.iter().map(|a| a.mean - 1.96 * a.sd).collect(),
                hi: avg.iter().map(|a| a.mean + 1.96 * a.sd).collect(),
                x: grid,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::gp::{GpSettings, ModelChoice};

    /// The pick-freeze estimates written out from their definitions, over the rows `rows`
    /// (with repeats): the reference for [`RowTerms::estimates`].
    fn estimates(fa: &[f64], fb: &[f64], fab: &[Vec<f64>], rows: &[usize]) -> (Vec<f64>, Vec<f64>) {
        let m = rows.len() as f64;
        let mean = rows.iter().map(|&r| fa[r] + fb[r]).sum::<f64>() / (2.0 * m);
        let var = rows
            .iter()
            .map(|&r| (fa[r] - mean).powi(2) + (fb[r] - mean).powi(2))
            .sum::<f64>()
            / (2.0 * m - 1.0);
        if var.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return (vec![0.0; fab.len()], vec![0.0; fab.len()]);
        }
        let first = fab
            .iter()
            .map(|f| {
                rows.iter()
                    .map(|&r| (fb[r] - mean) * (f[r] - fa[r]))
                    .sum::<f64>()
                    / m
                    / var
            })
            .collect();
        let total = fab
            .iter()
            .map(|f| rows.iter().map(|&r| (fa[r] - f[r]).powi(2)).sum::<f64>() / (2.0 * m) / var)
            .collect();
        (first, total)
    }

    fn fit(f: impl Fn(&[f64]) -> f64, n: usize, d: usize, seed: u64) -> Gp {
        let x = latin_hypercube(&LhsSettings {
            samples: n,
            dims: d,
            criterion: LhsCriterion::Maximin,
            iterations: 20_000,
            seed,
        });
        let y: Vec<f64> = x.iter().map(|p| f(p)).collect();
        Gp::fit(
            &x,
            &y,
            &GpSettings {
                choose: ModelChoice::AUTO,
                ..GpSettings::default()
            },
        )
        .unwrap()
    }

    fn check(got: &Sensitivity, s1: &[f64], st: &[f64], tol: f64) {
        for i in 0..s1.len() {
            assert!(
                (got.first_order[i] - s1[i]).abs() < tol && (got.total[i] - st[i]).abs() < tol,
                "input {i}: S1 {} (want {}), ST {} (want {}); all {got:?}",
                got.first_order[i],
                s1[i],
                got.total[i],
                st[i]
            );
            assert!(got.first_order_sd[i].is_finite() && got.total_sd[i].is_finite());
        }
    }

    /// The bootstrap's weighted sums give the estimates of the rows repeated by their
    /// weights, to round-off, also for values far from zero (centring keeps the sums of
    /// squares from cancelling): values of spread 1 at an offset of 1e4 carry about
    /// 1e4 · 2.2e-16 = 2e-12 of rounding each, so the two agree to 1e-9 where uncentred sums
    /// of squares (1e8 each) would not.
    #[test]
    fn the_posterior_covariance_agrees_with_the_predictions_and_the_pairwise_covariances() {
        // Diagonal: each point's predicted variance; off it, Gp::covariance of the pair and,
        // from the variance of their average (Gp::average_over), 4 Var((f(a) + f(b)) / 2) -
        // var_a - var_b = 2 cov_ab: three code paths of their own. Every variance is a
        // difference of terms of the process variance's size, so the round-off is relative
        // to it. 40 points cross the mirror's tiles of 32.
        let gp = fit(|x| (3.0 * x[0]).sin() + x[1] * x[1], 15, 2, 5);
        let points = base_rows(40, 1, 8);
        let m = points.len();
        let cov = gp.posterior_covariance(&points);
        let var: Vec<f64> = points.iter().map(|p| gp.predict(p).sd.powi(2)).collect();
        let tol = 1e-9 * gp.process_variance();
        for a in 0..m {
            assert!(
                (cov[a + a * m] - var[a]).abs() <= tol,
                "diagonal {a}: {} against {}",
                cov[a + a * m],
                var[a]
            );
            for b in 0..m {
                assert_eq!(cov[a + b * m], cov[b + a * m], "({a}, {b})");
                let pair = gp.covariance(&points[a], &points[b]);
                assert!(
                    (cov[a + b * m] - pair).abs() <= tol,
                    "({a}, {b}): {} against {pair}",
                    cov[a + b * m]
                );
            }
        }
        for (a, b) in [(0, 1), (3, 37), (31, 32), (39, 0), (20, 33)] {
            let avg = gp
                .average_over(&[points[a].clone(), points[b].clone()])
                .sd
                .powi(2);
            let expected = (4.0 * avg - var[a] - var[b]) / 2.0;
            assert!(
                (cov[a + b * m] - expected).abs() <= 4.0 * tol,
                "({a}, {b}): {} against {expected}",
                cov[a + b * m]
            );
        }
    }

    #[test]
    fn blocked_sums_of_many_resamples_equal_each_resample_summed_alone() {
        // 1300 rows: two whole blocks of BOOTSTRAP_BLOCK and a partial one.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let rows = 1300;
        let mut draw =
            |offset: f64| -> Vec<f64> { (0..rows).map(|_| offset + rng.random::<f64>()).collect() };
        let (fa, fb) = (draw(5.0), draw(5.0));
        let fab: Vec<Vec<f64>> = (0..2).map(|_| draw(5.0)).collect();
        let terms = RowTerms::new(&fa, &fb, &fab);
        let ws: Vec<Vec<u16>> = (0..7)
            .map(|_| (0..rows).map(|_| rng.random_range(0..4u16)).collect())
            .collect();
        let blocked = terms.sums_many(&ws);
        assert_eq!(blocked.len(), ws.len());
        for (w, got) in ws.iter().zip(&blocked) {
            for (t, g) in terms.terms.iter().zip(got) {
                // The plain sequential sum; the two orders of summation differ by round-off,
                // at most rows · ε of the sum of magnitudes.
                let (sum, magnitude) = t.iter().zip(w).fold((0.0, 0.0), |(s, m), (x, c)| {
                    (s + x * f64::from(*c), m + (x * f64::from(*c)).abs())
                });
                assert!(
                    (g - sum).abs() <= rows as f64 * f64::EPSILON * magnitude,
                    "{g} against {sum}"
                );
            }
        }
    }

    #[test]
    fn weighted_row_terms_equal_the_estimates_over_repeated_rows() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let rows = 300;
        let mut draw =
            |offset: f64| -> Vec<f64> { (0..rows).map(|_| offset + rng.random::<f64>()).collect() };
        let (fa, fb) = (draw(1e4), draw(1e4));
        let fab: Vec<Vec<f64>> = (0..3)
            .map(|i| fa.iter().map(|v| v + 0.3 * i as f64 * (v - 1e4)).collect())
            .collect();
        let terms = RowTerms::new(&fa, &fb, &fab);
        let pick: Vec<usize> = (0..rows).map(|_| rng.random_range(0..rows)).collect();
        let mut w = vec![0u16; rows];
        for &r in &pick {
            w[r] += 1;
        }
        let (s, t) = estimates(&fa, &fb, &fab, &pick);
        let (sw, tw) = terms.estimates(&w);
        for i in 0..3 {
            assert!(
                (s[i] - sw[i]).abs() < 1e-9 && (t[i] - tw[i]).abs() < 1e-9,
                "{i}: {s:?} {sw:?} {t:?} {tw:?}"
            );
        }
    }

    #[test]
    fn ishigami_indices_from_200_samples_are_within_003_of_the_closed_form() {
        // Ishigami and Homma (1990), a = 7, b = 0.1, inputs uniform on [-π, π]: exact indices
        // S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437) (Saltelli et al. 2008,
        // "Global Sensitivity Analysis: The Primer", and SALib's documentation).
        let pi = std::f64::consts::PI;
        let f = |u: &[f64]| {
            let x: Vec<f64> = u.iter().map(|v| -pi + 2.0 * pi * v).collect();
            x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
        };
        let gp = fit(f, 200, 3, 3);
        let s = sensitivity(&gp, &[], &SensitivitySettings::default());
        eprintln!(
            "Ishigami, 200 samples: S1 {:.4?} ± {:.4?}, ST {:.4?} ± {:.4?}",
            s.first_order, s.first_order_sd, s.total, s.total_sd
        );
        check(&s, &[0.3139, 0.4424, 0.0], &[0.5576, 0.4424, 0.2437], 0.03);
        // The main effect of x2 is 7 sin²(x2) + const: highest at x2 = ±π/2 (u = 0.25, 0.75),
        // lowest at u = 0, 0.5, 1, with a 7-unit swing.
        let me = &s.main_effects[1];
        let at = |u: f64| me.mean[(u * 20.0).round() as usize];
        assert!((at(0.25) - at(0.5) - 7.0).abs() < 0.5, "{me:?}");
        assert!(
            me.lo
                .iter()
                .zip(&me.mean)
                .zip(&me.hi)
                .all(|((l, m), h)| l <= m && m <= h)
        );
    }

    #[test]
    fn linear_function_with_one_interaction_has_its_closed_form_indices() {
        // f = x1 + 2 x2 + 3 x4 + 6 (x1 - 1/2)(x3 - 1/2), x uniform on the unit box. Its ANOVA
        // terms are the four summands, with variances V1 = 1/12, V2 = 4/12, V3 = 0, V4 = 9/12
        // and V13 = 36/144 = 3/12 (Var(x - 1/2) = 1/12), V = 17/12: S1 = (1, 4, 0, 9)/17,
        // ST = (1 + 3, 4, 3, 9)/17. The function is smooth and low-order, so the fit is close
        // to exact and the estimates are limited by their Monte Carlo error (bootstrap sd
        // about 0.005 at N = 8192), well inside 0.02.
        let f = |x: &[f64]| x[0] + 2.0 * x[1] + 3.0 * x[3] + 6.0 * (x[0] - 0.5) * (x[2] - 0.5);
        let gp = fit(f, 50, 4, 5);
        let s = sensitivity(&gp, &[], &SensitivitySettings::default());
        let s1: Vec<f64> = [1.0, 4.0, 0.0, 9.0].iter().map(|v| v / 17.0).collect();
        let st: Vec<f64> = [4.0, 4.0, 3.0, 9.0].iter().map(|v| v / 17.0).collect();
        check(&s, &s1, &st, 0.02);
        // The main effects E[f | x_i] are straight lines of slope (1, 2, 0, 3): the
        // interaction averages out when either of its inputs is fixed.
        for (i, (me, slope)) in s.main_effects.iter().zip([1.0, 2.0, 0.0, 3.0]).enumerate() {
            let got = me.mean[me.mean.len() - 1] - me.mean[0];
            assert!(
                (got - slope).abs() < 0.05,
                "input {i}: slope {got}, want {slope}"
            );
        }
    }

    #[test]
    fn a_discrete_input_is_averaged_over_its_levels() {
        // f = x1 + 3 l(x2) with x2 discrete on 3 levels at unit centres 1/6, 1/2, 5/6 and
        // l = (0, 0, 1) there (a step the surrogate can only see at the level centres):
        // V1 = 1/12, V2 = 9 Var(Bernoulli(1/3)) = 9 * 2/9 = 2, so S = ST = (1/25, 24/25) when
        // the index is taken over the three levels, as the data was sampled.
        let f = |x: &[f64]| x[0] + if x[1] > 2.0 / 3.0 { 3.0 } else { 0.0 };
        let mut x = latin_hypercube(&LhsSettings {
            samples: 30,
            dims: 2,
            criterion: LhsCriterion::Maximin,
            iterations: 5_000,
            seed: 9,
        });
        for p in &mut x {
            snap(p, &[None, Some(3)]);
        }
        let y: Vec<f64> = x.iter().map(|p| f(p)).collect();
        let gp = Gp::fit(&x, &y, &GpSettings::default()).unwrap();
        let s = sensitivity(&gp, &[None, Some(3)], &SensitivitySettings::default());
        check(
            &s,
            &[1.0 / 25.0, 24.0 / 25.0],
            &[1.0 / 25.0, 24.0 / 25.0],
            0.02,
        );
        assert_eq!(s.main_effects[1].x, vec![1.0 / 6.0, 0.5, 5.0 / 6.0]);
        assert_eq!(
            s.main_effects[0].x.len(),
            SensitivitySettings::default().grid
        );
    }
}
