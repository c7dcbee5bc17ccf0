//! Latin hypercube designs in the unit box, optionally optimised for a space-filling criterion,
//! and the extension of an existing design by new points.
//!
//! Every design has exactly one point in each of the `n` equal strata of every dimension: the
//! optimiser only swaps values within a column, which keeps that property by construction. The
//! points sit at a random position inside their strata, except for [`LhsCriterion::Centered`].
//!
//! The optimised criteria ([`LhsCriterion::Maximin`], [`LhsCriterion::Correlation`],
//! [`LhsCriterion::Discrepancy`]) are minimised by the enhanced stochastic evolutionary
//! algorithm (ESE) of Jin, Chen and Sudjianto (2005), "An efficient algorithm for constructing
//! optimal design of computer experiments", J. Stat. Plan. Inference 134, 268-287:
//!
//! - the inner loop makes `M` steps; step `s` works on column `s mod d` (the paper's cyclic
//!   column choice, as in SMT), draws `J` random element exchanges (two rows swap their value in
//!   that column), and takes the best of them, accepting it when `Δ <= T * U(0,1)`, so a slightly
//!   worse design is accepted while the threshold `T` is positive;
//! - the outer loop adapts `T` from the inner loop's acceptance ratio `a` and improvement ratio
//!   `i`. When the best design improved (improvement process): `T *= 0.8` if `a >= 0.1` and
//!   `i < a`, unchanged if `a >= 0.1` and `i == a`, `T /= 0.8` otherwise. When it did not
//!   (exploration process): `T` rises quickly (`T /= 0.7`) from the time `a < 0.1` until `a > 0.8`,
//!   then falls slowly (`T *= 0.9`) until `a < 0.1` again;
//! - the best design seen is returned, so the result is never worse than the starting design.
//!
//! Defaults, from the paper: `J = n_e / 5` capped at 50 (at least 1), where
//! `n_e = r(r-1)/2` is the number of distinct exchanges in a column of `r` swappable rows;
//! `M = 2 n_e d / J` capped at 100; `T0 = 0.005 × criterion of the starting design`; the
//! multipliers 0.8, 0.9, 0.7 and the ratios 0.1, 0.8. The paper stops after a fixed number of
//! outer loops; here [`LhsSettings::iterations`] bounds the total number of candidate exchanges
//! evaluated (`J` per inner step), so the run time is `iterations` × the cost of one exchange
//! (`O(n)` for maximin and discrepancy, `O(d)` for correlation) whatever `n` and `d` are. The
//! improvement flag uses a relative tolerance of 1e-6 of the best value (SMT uses an absolute
//! 1e-3 on `phi_p`; a relative one also suits the much smaller discrepancy and correlation values).
//! [`latin_hypercube_until_stall`] also stops when `Stall::loops` outer loops in a row have
//! together improved the best value by less than `Stall::tolerance` of it, having evaluated
//! `Stall::exchanges_per_entry` candidate exchanges per entry of the design: the search then
//! spends its time on exchanges that no longer pay (the `sprung design` default for maximin
//! plans). Job plans keep the whole budget: a job's plan is a function of its stored seed and
//! settings, so a queued job written by an earlier release draws the same plan.
//!
//! Every exchange is evaluated incrementally, only the terms of the two swapped rows change:
//! - maximin: `phi_p = (sum_{i<j} d_ij^-p)^(1/p)` (Morris and Mitchell 1995, p = 10) from the
//!   stored squared distances, `2(n-2)` of which change (`O(n)`);
//! - correlation: the sum over column pairs of the squared Pearson correlation. A swap in a
//!   column keeps its mean and variance (the column is a permutation of the same values), so
//!   only the `d - 1` cross sums with that column change, each by
//!   `(x_jk - x_ik)(x_il - x_jl)` (`O(d)`);
//! - discrepancy: the squared centred L2 discrepancy (Hickernell 1998) written as
//!   `(13/12)^d + sum_ij c_ij`, whose rows `i` and `j` change by one factor per entry
//!   (Jin et al. 2005, section 4; `O(n)`).
//!
//! The maximin optimiser stores two `n × n` matrices and the discrepancy one one (8 MB each at
//! n = 1000).

use rand::Rng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

/// The exponent of the Morris-Mitchell criterion. Morris and Mitchell (1995) and SMT use values
/// of 10-50; 10 keeps `d^-p` far from overflow for any `n` we accept.
pub const PHI_P_EXPONENT: i32 = 10;

crate::core::names::name_table! {
    /// How the points sit in their strata and how the plan is improved after it is drawn.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum LhsCriterion: "criterion" {
        /// Optimised by ESE for maximin distance (Morris-Mitchell `phi_p`, see [`maximin_phi_p`]).
        Maximin = "maximin",
        /// Optimised by ESE for uncorrelated columns: minimises the sum of the squared pairwise
        /// column correlations. The sum, rather than the largest `|ρ|`, because every pair then
        /// counts and every exchange changes it, which the threshold search needs; the largest
        /// `|ρ|` only moves when the worst pair does. [`max_abs_column_correlation`] reports the
        /// result.
        Correlation = "correlation",
        /// Optimised by ESE for uniformity: minimises the centred L2 discrepancy
        /// ([`centered_l2_discrepancy`]).
        Discrepancy = "discrepancy",
        /// A plain random Latin hypercube: a random point in each stratum, random pairing.
        Random = "random",
        /// Every point at the centre of its strata, random pairing.
        Centered = "centered",
    }
}

/// Plan settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LhsSettings {
    /// Number of points (strata per dimension).
    pub samples: usize,
    /// Number of dimensions.
    pub dims: usize,
    /// Criterion.
    pub criterion: LhsCriterion,
    /// Most candidate exchanges the ESE optimiser evaluates (the optimised criteria only).
    pub iterations: usize,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
}

/// When ESE gives up before its budget: after `loops` outer loops in a row whose improvements
/// of the best criterion value add up to less than `tolerance` of it, and which evaluated at
/// least `exchanges_per_entry` candidate exchanges per entry of the design (rows × columns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stall {
    /// Outer loops in a row.
    pub loops: usize,
    /// Relative improvement of the best value those loops must reach together.
    pub tolerance: f64,
    /// Candidate exchanges per design entry those loops must have evaluated. An outer loop
    /// evaluates at most 5000 (`J` ≤ 50 candidates in `M` ≤ 100 steps) whatever the size, so
    /// a large design sees few of its pairs in two loops: at 1000 × 10, 0.5 per entry.
    pub exchanges_per_entry: usize,
}

impl Stall {
    /// The `sprung design` default for maximin plans, chosen by measurement (docs/BENCHMARKS.md,
    /// 2026-12-17, seeds 0-4, of loops 1-3 × tolerance 1e-3, 3e-3, 1e-2): at 100 × 6 it stops
    /// at a mean minimum distance of 0.523 (full 100 000 exchanges: 0.550) in 12 ms instead of
    /// 52 ms, at 500 × 8 at 0.483 (0.520) in 103 ms instead of 271 ms; egobox's designs have
    /// 0.495 and 0.465. Two loops: one quiet loop is often followed by progress once the
    /// threshold has risen. Two exchanges per entry: at 1000 × 10 two quiet loops stopped at
    /// 0.526 (egobox 0.536), four (the 20 000 exchanges of two per entry) at 0.551 in 0.82 of
    /// the whole budget's time (0.562); below 500 × 10 two loops already cover it.
    pub const DEFAULT: Self = Self {
        loops: 2,
        tolerance: 1e-2,
        exchanges_per_entry: 2,
    };
}

/// Draws the design: `samples` rows of `dims` unit-box coordinates.
pub fn latin_hypercube(settings: &LhsSettings) -> Vec<Vec<f64>> {
    draw(settings, None)
}

/// [`latin_hypercube`] whose ESE search also stops when it stalls (see [`Stall`]); at most
/// `settings.iterations` candidate exchanges either way.
pub fn latin_hypercube_until_stall(settings: &LhsSettings, stall: Stall) -> Vec<Vec<f64>> {
    draw(settings, Some(stall))
}

fn draw(settings: &LhsSettings, stall: Option<Stall>) -> Vec<Vec<f64>> {
    let n = settings.samples;
    let d = settings.dims;
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let centred = settings.criterion == LhsCriterion::Centered;
    // Column-major: cols[k][i] is point i's coordinate in dimension k.
    let mut cols: Vec<Vec<f64>> = (0..d)
        .map(|_| {
            let mut strata: Vec<usize> = (0..n).collect();
            strata.shuffle(&mut rng);
            place_in_strata(&strata, n, centred, &mut rng)
        })
        .collect();
    let rows: Vec<usize> = (0..n).collect();
    optimise(settings, stall, &mut cols, &rows, &mut rng);
    to_rows(&cols, n)
}

/// `k` new points that extend `existing` (unit-box rows of `settings.dims` coordinates).
///
/// Each dimension is re-stratified into `n + k` equal strata, `n = existing.len()`. The new
/// points take strata that no existing point occupies; there are at least `k` of them, more when
/// existing points share a finer stratum, and then `k` evenly spread ones among the free strata
/// are used. Guaranteed: in every dimension each new point lies in its own stratum of the
/// `n + k`, one that no existing point occupies. When no two existing points share a stratum
/// (as when `n + k` is a multiple of `n` and `existing` is a Latin hypercube) the combined design
/// is itself a Latin hypercube of `n + k` points; otherwise it cannot be.
///
/// The new points' pairing is then optimised by ESE on `settings.criterion` of the combined
/// design, exchanging values only among the new rows (maximin, correlation, discrepancy; random
/// and centred keep the random pairing, centred puts the new points at their strata centres).
/// `settings.samples` is not used. Deterministic from `settings.seed`.
///
/// # Panics
/// When an existing row does not have `settings.dims` coordinates.
pub fn extend_design(existing: &[Vec<f64>], k: usize, settings: &LhsSettings) -> Vec<Vec<f64>> {
    let n = existing.len();
    let d = settings.dims;
    assert!(
        existing.iter().all(|p| p.len() == d),
        "every existing point must have {d} coordinates"
    );
    if k == 0 {
        return Vec::new();
    }
    let total = n + k;
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let centred = settings.criterion == LhsCriterion::Centered;
    let mut cols: Vec<Vec<f64>> = (0..d)
        .map(|dim| {
            let mut used = vec![false; total];
            for p in existing {
                used[stratum(p[dim], total)] = true;
            }
            let free: Vec<usize> = (0..total).filter(|&s| !used[s]).collect();
            // k evenly spread free strata (all of them when there are exactly k).
            let mut strata: Vec<usize> = (0..k)
                .map(|i| free[(2 * i + 1) * free.len() / (2 * k)])
                .collect();
            strata.shuffle(&mut rng);
            let mut col: Vec<f64> = existing.iter().map(|p| p[dim]).collect();
            col.extend(place_in_strata(&strata, total, centred, &mut rng));
            col
        })
        .collect();
    let rows: Vec<usize> = (n..total).collect();
    optimise(settings, None, &mut cols, &rows, &mut rng);
    to_rows(&cols, total).split_off(n)
}

/// The stratum of `x` among `strata` equal ones of the unit interval (values outside clamp).
fn stratum(x: f64, strata: usize) -> usize {
    ((x * strata as f64).floor().max(0.0) as usize).min(strata - 1)
}

/// One coordinate per stratum index: its centre, or a uniform point inside it.
fn place_in_strata(strata: &[usize], n: usize, centred: bool, rng: &mut ChaCha8Rng) -> Vec<f64> {
    strata
        .iter()
        .map(|&s| {
            let offset = if centred { 0.5 } else { rng.random::<f64>() };
            (s as f64 + offset) / n as f64
        })
        .collect()
}

fn to_rows(cols: &[Vec<f64>], n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| cols.iter().map(|c| c[i]).collect())
        .collect()
}

/// Runs ESE on the settings' criterion (nothing for random and centred designs). With one
/// dimension every pairing gives the same set of points, so there is nothing to optimise.
fn optimise(
    settings: &LhsSettings,
    stall: Option<Stall>,
    cols: &mut [Vec<f64>],
    rows: &[usize],
    rng: &mut ChaCha8Rng,
) {
    if rows.len() < 2 || cols.len() < 2 || settings.iterations == 0 {
        return;
    }
    let budget = settings.iterations;
    match settings.criterion {
        LhsCriterion::Random | LhsCriterion::Centered => {}
        LhsCriterion::Maximin => ese(&mut PhiP::new(cols), cols, rows, budget, stall, rng),
        LhsCriterion::Correlation => {
            ese(&mut Correlation::new(cols), cols, rows, budget, stall, rng)
        }
        LhsCriterion::Discrepancy => ese(&mut Cl2::new(cols), cols, rows, budget, stall, rng),
    }
}

/// A criterion to minimise, kept up to date through element exchanges.
trait Objective {
    /// The current value.
    fn value(&self) -> f64;
    /// The change of the value if rows `i` and `j` exchanged their coordinate in column `k`.
    fn delta(&self, cols: &[Vec<f64>], k: usize, i: usize, j: usize) -> f64;
    /// Makes that exchange in `cols` and updates the state.
    fn exchange(&mut self, cols: &mut [Vec<f64>], k: usize, i: usize, j: usize);
    /// Recomputes the value from the stored terms, dropping accumulated rounding.
    fn refresh(&mut self);
}

/// The ESE search of Jin, Chen and Sudjianto (2005) over exchanges among `rows`; see the module
/// documentation. Leaves the best design seen in `cols`.
fn ese(
    obj: &mut impl Objective,
    cols: &mut [Vec<f64>],
    rows: &[usize],
    budget: usize,
    stall: Option<Stall>,
    rng: &mut ChaCha8Rng,
) {
    let d = cols.len();
    let r = rows.len();
    let exchanges = r * (r - 1) / 2;
    let j_candidates = (exchanges / 5).clamp(1, 50);
    let m_inner = (2 * exchanges * d / j_candidates).clamp(1, 100);
    let mut threshold = 0.005 * obj.value();
    let mut best = obj.value();
    // Exchanges accepted since the best design; undone at the end to return to it.
    let mut since_best: Vec<(usize, usize, usize)> = Vec::new();
    let mut heating = true;
    let mut evaluated = 0;
    // The best value when the search last made progress, the outer loops since, and the
    // candidate exchanges they evaluated.
    let (mut progress_best, mut stalled, mut quiet) = (best, 0usize, 0usize);
    while evaluated < budget {
        let loop_start = evaluated;
        let old_best = best;
        let (mut steps, mut accepted, mut improved) = (0usize, 0usize, 0usize);
        for step in 0..m_inner {
            if evaluated >= budget {
                break;
            }
            let k = step % d;
            let mut choice = (f64::INFINITY, 0, 0);
            for _ in 0..j_candidates.min(budget - evaluated) {
                let a = rng.random_range(0..r);
                let mut b = rng.random_range(0..r - 1);
                if b >= a {
                    b += 1;
                }
                let (i, j) = (rows[a], rows[b]);
                let delta = obj.delta(cols, k, i, j);
                if delta < choice.0 {
                    choice = (delta, i, j);
                }
                evaluated += 1;
            }
            steps += 1;
            let (delta, i, j) = choice;
            if delta <= threshold * rng.random::<f64>() {
                obj.exchange(cols, k, i, j);
                accepted += 1;
                since_best.push((k, i, j));
                if obj.value() < best {
                    best = obj.value();
                    since_best.clear();
                    improved += 1;
                }
            }
        }
        obj.refresh();
        let acceptance = accepted as f64 / steps as f64;
        if old_best - best > 1e-6 * old_best.abs() {
            if acceptance >= 0.1 && improved < accepted {
                threshold *= 0.8;
            } else if !(acceptance >= 0.1 && improved == accepted) {
                threshold /= 0.8;
            }
        } else {
            if acceptance < 0.1 {
                heating = true;
            } else if acceptance > 0.8 {
                heating = false;
            }
            if heating {
                threshold /= 0.7;
            } else {
                threshold *= 0.9;
            }
        }
        if let Some(stall) = stall {
            if progress_best - best >= stall.tolerance * progress_best.abs() {
                (progress_best, stalled, quiet) = (best, 0, 0);
            } else {
                stalled += 1;
                quiet += evaluated - loop_start;
                if stalled >= stall.loops && quiet >= stall.exchanges_per_entry * r * d {
                    break;
                }
            }
        }
    }
    for &(k, i, j) in since_best.iter().rev() {
        cols[k].swap(i, j);
    }
}

fn inv_pow(d2: f64) -> f64 {
    // d^-p from the squared distance; coincident points count as huge but finite.
    d2.max(1e-60).powi(-PHI_P_EXPONENT / 2)
}

/// `phi_p` from the squared distances of every pair.
struct PhiP {
    n: usize,
    d2: Vec<f64>,
    /// `d_ij^-p` of every pair, kept to halve the powers an exchange computes.
    inv: Vec<f64>,
    /// `sum_{i<j} d_ij^-p`.
    sum: f64,
}

impl PhiP {
    fn new(cols: &[Vec<f64>]) -> Self {
        let n = cols[0].len();
        let mut d2 = vec![0.0; n * n];
        for i in 0..n {
            for j in (i + 1)..n {
                let v: f64 = cols.iter().map(|c| (c[i] - c[j]).powi(2)).sum();
                d2[i * n + j] = v;
                d2[j * n + i] = v;
            }
        }
        let inv = d2.iter().map(|&v| inv_pow(v)).collect();
        let mut s = Self {
            n,
            d2,
            inv,
            sum: 0.0,
        };
        s.refresh();
        s
    }

    /// The change of the sum, visiting each changed pair's new squared distances.
    fn sum_delta(
        &self,
        col: &[f64],
        i: usize,
        j: usize,
        mut visit: impl FnMut(usize, f64, f64, f64, f64),
    ) -> f64 {
        let n = self.n;
        let (xi, xj) = (col[i], col[j]);
        let (di, dj) = (&self.d2[i * n..(i + 1) * n], &self.d2[j * n..(j + 1) * n]);
        let (pi, pj) = (&self.inv[i * n..(i + 1) * n], &self.inv[j * n..(j + 1) * n]);
        let mut delta = 0.0;
        for m in 0..n {
            if m == i || m == j {
                continue;
            }
            // The i-j distance itself is unchanged by swapping one coordinate between them.
            let xm = col[m];
            let change = (xj - xm).powi(2) - (xi - xm).powi(2);
            let (ni, nj) = (di[m] + change, dj[m] - change);
            let (qi, qj) = (inv_pow(ni), inv_pow(nj));
            visit(m, ni, nj, qi, qj);
            delta += qi + qj - pi[m] - pj[m];
        }
        delta
    }
}

impl Objective for PhiP {
    fn value(&self) -> f64 {
        self.sum.powf(1.0 / PHI_P_EXPONENT as f64)
    }

    fn delta(&self, cols: &[Vec<f64>], k: usize, i: usize, j: usize) -> f64 {
        let s = self.sum_delta(&cols[k], i, j, |_, _, _, _, _| {});
        (self.sum + s).max(0.0).powf(1.0 / PHI_P_EXPONENT as f64) - self.value()
    }

    fn exchange(&mut self, cols: &mut [Vec<f64>], k: usize, i: usize, j: usize) {
        let n = self.n;
        let mut changed = Vec::with_capacity(n);
        let s = self.sum_delta(&cols[k], i, j, |m, ni, nj, qi, qj| {
            changed.push((m, ni, nj, qi, qj))
        });
        for (m, ni, nj, qi, qj) in changed {
            self.d2[i * n + m] = ni;
            self.d2[m * n + i] = ni;
            self.d2[j * n + m] = nj;
            self.d2[m * n + j] = nj;
            self.inv[i * n + m] = qi;
            self.inv[m * n + i] = qi;
            self.inv[j * n + m] = qj;
            self.inv[m * n + j] = qj;
        }
        self.sum += s;
        cols[k].swap(i, j);
    }

    fn refresh(&mut self) {
        let n = self.n;
        self.sum = (0..n)
            .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
            .map(|(i, j)| self.inv[i * n + j])
            .sum();
    }
}

/// The sum of the squared column correlations from the centred cross sums.
struct Correlation {
    d: usize,
    /// `sum_i (x_ik - mean_k)^2` per column: fixed, a swap permutes the column.
    ss: Vec<f64>,
    /// `cross[k * d + l] = sum_i (x_ik - mean_k)(x_il - mean_l)`.
    cross: Vec<f64>,
    value: f64,
}

impl Correlation {
    fn new(cols: &[Vec<f64>]) -> Self {
        let d = cols.len();
        let centred: Vec<Vec<f64>> = cols
            .iter()
            .map(|c| {
                let mean = c.iter().sum::<f64>() / c.len() as f64;
                c.iter().map(|v| v - mean).collect()
            })
            .collect();
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let ss = centred.iter().map(|c| dot(c, c)).collect();
        let mut cross = vec![0.0; d * d];
        for k in 0..d {
            for l in 0..d {
                cross[k * d + l] = dot(&centred[k], &centred[l]);
            }
        }
        let mut s = Self {
            d,
            ss,
            cross,
            value: 0.0,
        };
        s.refresh();
        s
    }

    fn term(&self, k: usize, l: usize, cross: f64) -> f64 {
        let denom = self.ss[k] * self.ss[l];
        if denom > 0.0 {
            cross * cross / denom
        } else {
            0.0
        }
    }
}

impl Objective for Correlation {
    fn value(&self) -> f64 {
        self.value
    }

    fn delta(&self, cols: &[Vec<f64>], k: usize, i: usize, j: usize) -> f64 {
        let dk = cols[k][j] - cols[k][i];
        (0..self.d)
            .filter(|&l| l != k)
            .map(|l| {
                let old = self.cross[k * self.d + l];
                let new = old + dk * (cols[l][i] - cols[l][j]);
                self.term(k, l, new) - self.term(k, l, old)
            })
            .sum()
    }

    fn exchange(&mut self, cols: &mut [Vec<f64>], k: usize, i: usize, j: usize) {
        self.value += self.delta(cols, k, i, j);
        let d = self.d;
        let dk = cols[k][j] - cols[k][i];
        for l in (0..d).filter(|&l| l != k) {
            let c = self.cross[k * d + l] + dk * (cols[l][i] - cols[l][j]);
            self.cross[k * d + l] = c;
            self.cross[l * d + k] = c;
        }
        cols[k].swap(i, j);
    }

    fn refresh(&mut self) {
        let d = self.d;
        self.value = (0..d)
            .flat_map(|k| ((k + 1)..d).map(move |l| (k, l)))
            .map(|(k, l)| self.term(k, l, self.cross[k * d + l]))
            .sum();
    }
}

/// Hickernell's one-dimensional cross factor `1 + |a|/2 + |b|/2 - |a - b|/2` of centred
/// coordinates `a = x - 1/2`, `b = y - 1/2`; at least 1.
fn cl2_cross(a: f64, b: f64) -> f64 {
    1.0 + 0.5 * a.abs() + 0.5 * b.abs() - 0.5 * (a - b).abs()
}

/// The factor `1 + |a| / 2 - a^2 / 2` of a point's own term; at least 1 for `|a| <= 1/2`.
fn cl2_own(a: f64) -> f64 {
    1.0 + 0.5 * a.abs() - 0.5 * a * a
}

/// The squared centred L2 discrepancy as `(13/12)^d + sum_ij c_ij` (Jin et al. 2005, section 4):
/// `c_ij = prod_k cl2_cross(z_ik, z_jk) / n^2` for `i != j` and
/// `c_ii = prod_k (1 + |z_ik|) / n^2 - 2 prod_k cl2_own(z_ik) / n`. An exchange in column `k`
/// multiplies each entry of rows `i` and `j` by a ratio of one-dimensional factors.
struct Cl2 {
    n: usize,
    /// `prod_k cl2_cross(z_ik, z_jk)`, `n × n`, the diagonal holds `prod_k (1 + |z_ik|)`.
    cross: Vec<f64>,
    /// `prod_k cl2_own(z_ik)` per row.
    own: Vec<f64>,
    /// `(13/12)^d`.
    constant: f64,
    value: f64,
}

impl Cl2 {
    fn new(cols: &[Vec<f64>]) -> Self {
        let n = cols[0].len();
        let z: Vec<Vec<f64>> = cols
            .iter()
            .map(|c| c.iter().map(|v| v - 0.5).collect())
            .collect();
        let mut cross = vec![1.0; n * n];
        let mut own = vec![1.0; n];
        for zk in &z {
            for i in 0..n {
                own[i] *= cl2_own(zk[i]);
                for j in 0..n {
                    cross[i * n + j] *= cl2_cross(zk[i], zk[j]);
                }
            }
        }
        // cl2_cross(a, a) = 1 + |a|: the diagonal is already the own product of the double sum.
        let mut s = Self {
            n,
            cross,
            own,
            constant: (13.0f64 / 12.0).powi(cols.len() as i32),
            value: 0.0,
        };
        s.refresh();
        s
    }

    /// The change of `sum_ij c_ij`, visiting each changed off-diagonal entry's new products.
    fn sum_delta(
        &self,
        col: &[f64],
        i: usize,
        j: usize,
        mut visit: impl FnMut(usize, f64, f64),
    ) -> (f64, [f64; 4]) {
        let n = self.n;
        let nf = n as f64;
        let (zi, zj) = (col[i] - 0.5, col[j] - 0.5);
        let (ri, rj) = (
            &self.cross[i * n..(i + 1) * n],
            &self.cross[j * n..(j + 1) * n],
        );
        let mut off = 0.0;
        for m in 0..n {
            if m == i || m == j {
                continue;
            }
            // c_ij itself is unchanged: its factor in column k is symmetric in the two values.
            let zm = col[m] - 0.5;
            let (fi, fj) = (cl2_cross(zi, zm), cl2_cross(zj, zm));
            let (ni, nj) = (ri[m] * fj / fi, rj[m] * fi / fj);
            visit(m, ni, nj);
            off += ni - ri[m] + nj - rj[m];
        }
        // Row i takes z_j and row j takes z_i in column k.
        let (ai, aj) = (1.0 + zi.abs(), 1.0 + zj.abs());
        let (oi, oj) = (cl2_own(zi), cl2_own(zj));
        let new = [
            ri[i] * aj / ai,
            rj[j] * ai / aj,
            self.own[i] * oj / oi,
            self.own[j] * oi / oj,
        ];
        let diag = (new[0] - ri[i] + new[1] - rj[j]) / (nf * nf)
            - 2.0 * (new[2] - self.own[i] + new[3] - self.own[j]) / nf;
        (2.0 * off / (nf * nf) + diag, new)
    }
}

impl Objective for Cl2 {
    fn value(&self) -> f64 {
        self.value
    }

    fn delta(&self, cols: &[Vec<f64>], k: usize, i: usize, j: usize) -> f64 {
        self.sum_delta(&cols[k], i, j, |_, _, _| {}).0
    }

    fn exchange(&mut self, cols: &mut [Vec<f64>], k: usize, i: usize, j: usize) {
        let n = self.n;
        let mut changed = Vec::with_capacity(n);
        let (delta, new) = self.sum_delta(&cols[k], i, j, |m, ni, nj| changed.push((m, ni, nj)));
        for (m, ni, nj) in changed {
            self.cross[i * n + m] = ni;
            self.cross[m * n + i] = ni;
            self.cross[j * n + m] = nj;
            self.cross[m * n + j] = nj;
        }
        self.cross[i * n + i] = new[0];
        self.cross[j * n + j] = new[1];
        self.own[i] = new[2];
        self.own[j] = new[3];
        self.value += delta;
        cols[k].swap(i, j);
    }

    fn refresh(&mut self) {
        let nf = self.n as f64;
        self.value = self.constant - 2.0 * self.own.iter().sum::<f64>() / nf
            + self.cross.iter().sum::<f64>() / (nf * nf);
    }
}

/// Squared distances of every pair of points.
fn pair_sq_distances(points: &[Vec<f64>]) -> impl Iterator<Item = f64> + '_ {
    (0..points.len()).flat_map(move |i| {
        ((i + 1)..points.len()).map(move |j| {
            points[i]
                .iter()
                .zip(&points[j])
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
        })
    })
}

/// The Morris-Mitchell criterion `phi_p` of a design (rows are points); lower is better.
pub fn maximin_phi_p(points: &[Vec<f64>]) -> f64 {
    pair_sq_distances(points)
        .map(inv_pow)
        .sum::<f64>()
        .powf(1.0 / PHI_P_EXPONENT as f64)
}

/// The smallest Euclidean distance between two points of a design.
pub fn min_pairwise_distance(points: &[Vec<f64>]) -> f64 {
    pair_sq_distances(points)
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

/// The largest absolute Pearson correlation between two columns of a design (rows are points);
/// 0 with fewer than two columns, and a constant column counts as uncorrelated.
pub fn max_abs_column_correlation(points: &[Vec<f64>]) -> f64 {
    let d = points.first().map_or(0, Vec::len);
    let n = points.len() as f64;
    let col = |k: usize| -> Vec<f64> {
        let mean = points.iter().map(|p| p[k]).sum::<f64>() / n;
        points.iter().map(|p| p[k] - mean).collect()
    };
    let cols: Vec<Vec<f64>> = (0..d).map(col).collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut worst: f64 = 0.0;
    for k in 0..d {
        for l in (k + 1)..d {
            let denom = (dot(&cols[k], &cols[k]) * dot(&cols[l], &cols[l])).sqrt();
            if denom > 0.0 {
                worst = worst.max((dot(&cols[k], &cols[l]) / denom).abs());
            }
        }
    }
    worst
}

/// The squared centred L2 discrepancy of a design in the unit box (Hickernell 1998), the value
/// `scipy.stats.qmc.discrepancy(points, method="CD")` returns; lower is more uniform:
/// `(13/12)^d - 2/n sum_i prod_k (1 + |z_ik|/2 - z_ik^2/2)
///  + 1/n^2 sum_ij prod_k (1 + |z_ik|/2 + |z_jk|/2 - |x_ik - x_jk|/2)` with `z = x - 1/2`.
pub fn centered_l2_discrepancy(points: &[Vec<f64>]) -> f64 {
    let n = points.len() as f64;
    let d = points.first().map_or(0, Vec::len);
    let z: Vec<Vec<f64>> = points
        .iter()
        .map(|p| p.iter().map(|v| v - 0.5).collect())
        .collect();
    let own: f64 = z
        .iter()
        .map(|p| p.iter().map(|&a| cl2_own(a)).product::<f64>())
        .sum();
    let cross: f64 = z
        .iter()
        .flat_map(|p| {
            z.iter().map(move |q| {
                p.iter()
                    .zip(q)
                    .map(|(&a, &b)| cl2_cross(a, b))
                    .product::<f64>()
            })
        })
        .sum();
    (13.0f64 / 12.0).powi(d as i32) - 2.0 * own / n + cross / (n * n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::Rng;

    const ALL: [LhsCriterion; 5] = [
        LhsCriterion::Random,
        LhsCriterion::Centered,
        LhsCriterion::Maximin,
        LhsCriterion::Correlation,
        LhsCriterion::Discrepancy,
    ];

    fn settings(samples: usize, dims: usize, criterion: LhsCriterion, seed: u64) -> LhsSettings {
        LhsSettings {
            samples,
            dims,
            criterion,
            iterations: 2_000,
            seed,
        }
    }

    /// The criterion's own metric, lower is better.
    fn metric(c: LhsCriterion, design: &[Vec<f64>]) -> f64 {
        match c {
            LhsCriterion::Maximin => maximin_phi_p(design),
            LhsCriterion::Correlation => sum_sq_correlations(design),
            _ => centered_l2_discrepancy(design),
        }
    }

    fn sum_sq_correlations(design: &[Vec<f64>]) -> f64 {
        let d = design[0].len();
        let mut s = 0.0;
        for k in 0..d {
            for l in (k + 1)..d {
                let pair: Vec<Vec<f64>> = design.iter().map(|p| vec![p[k], p[l]]).collect();
                s += max_abs_column_correlation(&pair).powi(2);
            }
        }
        s
    }

    fn strata_of(design: &[Vec<f64>], k: usize, strata: usize) -> Vec<usize> {
        design.iter().map(|p| stratum(p[k], strata)).collect()
    }

    fn one_point_per_stratum(design: &[Vec<f64>]) -> bool {
        let n = design.len();
        let d = design.first().map_or(0, Vec::len);
        (0..d).all(|k| {
            let mut seen = vec![false; n];
            design.iter().all(|p| {
                let s = (p[k] * n as f64).floor() as usize;
                s < n && !std::mem::replace(&mut seen[s], true)
            })
        })
    }

    proptest! {
        #[test]
        fn lhs_puts_one_point_per_stratum_in_each_dimension(
            n in 1usize..40, d in 1usize..7, seed in any::<u64>(), kind in 0usize..5
        ) {
            let design = latin_hypercube(&settings(n, d, ALL[kind], seed));
            prop_assert_eq!(design.len(), n);
            prop_assert!(design.iter().all(|p| p.len() == d));
            prop_assert!(one_point_per_stratum(&design));
        }

        #[test]
        fn ese_never_returns_a_design_worse_than_its_start(
            n in 2usize..30, d in 1usize..5, seed in any::<u64>(), kind in 2usize..5
        ) {
            // Same seed: the optimiser starts from the random design.
            let c = ALL[kind];
            let random = latin_hypercube(&settings(n, d, LhsCriterion::Random, seed));
            let opt = latin_hypercube(&settings(n, d, c, seed));
            prop_assert!(metric(c, &opt) <= metric(c, &random) * (1.0 + 1e-9) + 1e-15);
        }

        #[test]
        fn extension_puts_new_points_in_distinct_strata_unused_by_the_old_ones(
            with_old in any::<bool>(), k in 1usize..25, d in 1usize..5, seed in any::<u64>(),
            kind in 0usize..5, old_seed in any::<u64>(), old_n in 1usize..25,
        ) {
            // Any old design, here a Latin hypercube of an unrelated size so old points may share
            // the finer strata.
            let old = if with_old {
                latin_hypercube(&settings(old_n, d, LhsCriterion::Random, old_seed))
            } else {
                Vec::new()
            };
            let s = settings(0, d, ALL[kind], seed);
            let new = extend_design(&old, k, &s);
            prop_assert_eq!(new.len(), k);
            let total = old.len() + k;
            for dim in 0..d {
                let used = strata_of(&old, dim, total);
                let mut fresh = strata_of(&new, dim, total);
                prop_assert!(fresh.iter().all(|s| !used.contains(s)));
                fresh.sort_unstable();
                fresh.dedup();
                prop_assert_eq!(fresh.len(), k);
            }
            prop_assert!(new.iter().flatten().all(|v| (0.0..1.0).contains(v)));
        }
    }

    #[test]
    fn extending_a_latin_hypercube_to_a_multiple_of_its_size_gives_a_latin_hypercube() {
        for (n, k) in [(10, 10), (10, 20), (7, 7), (1, 5)] {
            let old = latin_hypercube(&settings(n, 3, LhsCriterion::Maximin, 3));
            let new = extend_design(&old, k, &settings(0, 3, LhsCriterion::Maximin, 4));
            let all: Vec<Vec<f64>> = old.iter().chain(&new).cloned().collect();
            assert!(one_point_per_stratum(&all), "{n} + {k}");
        }
    }

    #[test]
    fn extension_is_deterministic_and_its_ese_improves_the_combined_design() {
        let old = latin_hypercube(&settings(10, 4, LhsCriterion::Maximin, 1));
        let mut s = settings(0, 4, LhsCriterion::Maximin, 9);
        assert_eq!(extend_design(&old, 10, &s), extend_design(&old, 10, &s));
        assert!(extend_design(&old, 0, &s).is_empty());
        let combined =
            |new: Vec<Vec<f64>>| -> Vec<Vec<f64>> { old.iter().cloned().chain(new).collect() };
        let (mut opt, mut rnd) = (0.0, 0.0);
        for seed in 0..10 {
            s.seed = seed;
            s.criterion = LhsCriterion::Maximin;
            opt += maximin_phi_p(&combined(extend_design(&old, 10, &s)));
            s.criterion = LhsCriterion::Random;
            let random = combined(extend_design(&old, 10, &s));
            rnd += maximin_phi_p(&random);
        }
        assert!(opt < rnd, "optimised {opt} vs random pairing {rnd}");
    }

    fn random_exchanges(obj: &mut impl Objective, cols: &mut [Vec<f64>], seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = cols[0].len();
        for _ in 0..500 {
            let k = rng.random_range(0..cols.len());
            let i = rng.random_range(0..n);
            let j = (i + rng.random_range(1..n)) % n;
            let before = obj.value();
            let delta = obj.delta(cols, k, i, j);
            obj.exchange(cols, k, i, j);
            assert!((obj.value() - before - delta).abs() <= 1e-12 * before.abs().max(1e-12));
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs()
    }

    #[test]
    fn incremental_criteria_agree_with_the_full_computation_after_random_exchanges() {
        for (n, d) in [(12, 3), (40, 6)] {
            let start = latin_hypercube(&settings(n, d, LhsCriterion::Random, 5));
            let mut cols: Vec<Vec<f64>> = (0..d)
                .map(|k| start.iter().map(|p| p[k]).collect())
                .collect();

            let mut c = cols.clone();
            let mut phi = PhiP::new(&c);
            random_exchanges(&mut phi, &mut c, 1);
            assert!(close(phi.value(), maximin_phi_p(&to_rows(&c, n))));

            let mut c = cols.clone();
            let mut corr = Correlation::new(&c);
            random_exchanges(&mut corr, &mut c, 2);
            assert!(close(corr.value(), sum_sq_correlations(&to_rows(&c, n))));

            let mut cl2 = Cl2::new(&cols);
            random_exchanges(&mut cl2, &mut cols, 3);
            let full = centered_l2_discrepancy(&to_rows(&cols, n));
            assert!(close(cl2.value(), full), "{} vs {full}", cl2.value());
        }
    }

    #[test]
    fn centred_l2_discrepancy_matches_scipy() {
        // scipy 1.17.1: scipy.stats.qmc.discrepancy(X, method='CD') on these points gives
        // 0.07113795500578712, and 0.08333333333333326 (= 1/12, the closed form
        // 13/12 - 2 + 1 for one point at the centre) for [[0.5]].
        let x = vec![
            vec![0.1, 0.7, 0.35],
            vec![0.45, 0.2, 0.9],
            vec![0.8, 0.55, 0.05],
            vec![0.3, 0.95, 0.6],
        ];
        assert!((centered_l2_discrepancy(&x) - 0.07113795500578712).abs() < 1e-14);
        assert!((centered_l2_discrepancy(&[vec![0.5]]) - 1.0 / 12.0).abs() < 1e-15);
    }

    #[test]
    fn max_abs_column_correlation_finds_the_worst_pair() {
        let x = vec![
            vec![0.0, 0.0, 1.0],
            vec![1.0, 1.0, 0.0],
            vec![2.0, 2.0, 1.0],
        ];
        assert!((max_abs_column_correlation(&x) - 1.0).abs() < 1e-12);
        let y = vec![vec![0.0, 1.0], vec![1.0, 0.0], vec![2.0, 1.0]];
        assert!(max_abs_column_correlation(&y).abs() < 1e-12);
        assert_eq!(max_abs_column_correlation(&[vec![0.3]]), 0.0);
    }

    #[test]
    fn centred_designs_put_every_coordinate_at_a_stratum_centre() {
        let design = latin_hypercube(&settings(10, 3, LhsCriterion::Centered, 4));
        for p in &design {
            for v in p {
                let k = v * 10.0 - 0.5;
                assert!((k - k.round()).abs() < 1e-12, "{v}");
            }
        }
    }

    #[test]
    fn the_stall_rule_stops_early_with_a_design_as_spread_as_egoboxs() {
        // egobox 0.x `Lhs` (its optimised ESE), 100 x 6, seeds 0-4, on this machine: mean
        // minimum distance 0.4949 (docs/BENCHMARKS.md, peer comparison). The stalled search
        // must reach it on every seed, keep the Latin property and the seed's determinism,
        // and stop before the budget's full run, which it can only match or undercut.
        for seed in 0..3 {
            let s = LhsSettings {
                samples: 100,
                dims: 6,
                criterion: LhsCriterion::Maximin,
                iterations: 100_000,
                seed,
            };
            let stalled = latin_hypercube_until_stall(&s, Stall::DEFAULT);
            assert!(one_point_per_stratum(&stalled));
            assert_eq!(stalled, latin_hypercube_until_stall(&s, Stall::DEFAULT));
            let d = min_pairwise_distance(&stalled);
            assert!(d >= 0.4949, "seed {seed}: {d}");
            let full = latin_hypercube(&s);
            assert_ne!(stalled, full, "seed {seed}: ran the whole budget");
            assert!(maximin_phi_p(&full) <= maximin_phi_p(&stalled));
        }
    }

    #[test]
    fn a_large_design_stalls_only_after_two_exchanges_per_entry_and_beats_egobox() {
        // egobox 0.x `Lhs`, 1000 x 10, seeds 0-4: mean minimum distance 0.5359 (docs/
        // BENCHMARKS.md, peer comparison); two quiet loops alone stopped seed 0 at 0.50-0.53.
        let s = LhsSettings {
            samples: 1000,
            dims: 10,
            criterion: LhsCriterion::Maximin,
            iterations: 100_000,
            seed: 0,
        };
        let stalled = latin_hypercube_until_stall(&s, Stall::DEFAULT);
        let d = min_pairwise_distance(&stalled);
        assert!(d >= 0.5359, "{d}");
        let two_loops = latin_hypercube_until_stall(
            &s,
            Stall {
                exchanges_per_entry: 0,
                ..Stall::DEFAULT
            },
        );
        assert!(maximin_phi_p(&stalled) < maximin_phi_p(&two_loops));
        assert_ne!(stalled, latin_hypercube(&s), "ran the whole budget");
    }

    #[test]
    fn same_seed_gives_the_same_design() {
        for c in ALL {
            let a = latin_hypercube(&settings(20, 4, c, 7));
            let b = latin_hypercube(&settings(20, 4, c, 7));
            let other = latin_hypercube(&settings(20, 4, c, 8));
            assert_eq!(a, b, "{c:?}");
            assert_ne!(a, other, "{c:?}");
        }
    }

    #[test]
    fn each_optimised_criterion_beats_random_designs_on_its_own_metric_on_average() {
        // Over 20 seeds of (20, 4): lower phi_p (and a larger smallest distance), smaller
        // correlations, lower discrepancy than the random designs the optimiser started from.
        for c in [
            LhsCriterion::Maximin,
            LhsCriterion::Correlation,
            LhsCriterion::Discrepancy,
        ] {
            let (mut opt, mut rnd) = (0.0, 0.0);
            let (mut opt_min, mut rnd_min) = (0.0, 0.0);
            for seed in 0..20 {
                let mut s = settings(20, 4, c, seed);
                s.iterations = 10_000;
                let o = latin_hypercube(&s);
                let r = latin_hypercube(&settings(20, 4, LhsCriterion::Random, seed));
                opt += metric(c, &o);
                rnd += metric(c, &r);
                opt_min += min_pairwise_distance(&o);
                rnd_min += min_pairwise_distance(&r);
            }
            assert!(opt < 0.9 * rnd, "{c:?}: optimised {opt} vs random {rnd}");
            if c == LhsCriterion::Maximin {
                assert!(
                    opt_min > 1.3 * rnd_min,
                    "optimised {opt_min} vs random {rnd_min}"
                );
            }
        }
    }

    #[test]
    fn criteria_parse_from_their_names() {
        for c in ALL {
            let name = format!("{c:?}").to_lowercase();
            assert_eq!(LhsCriterion::from_name(&name), Some(c));
            assert!(LhsCriterion::NAMES.contains(&name.as_str()));
        }
        assert_eq!(LhsCriterion::from_name("entropy"), None);
    }
}
