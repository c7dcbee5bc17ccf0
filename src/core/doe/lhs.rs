//! Latin hypercube designs in the unit box, optionally optimised for maximin distance.
//!
//! Every design has exactly one point in each of the `n` equal strata of every dimension: the
//! optimiser only swaps values within a column, which keeps that property by construction.
//! The maximin optimisation minimises the Morris-Mitchell criterion
//! `phi_p = (sum_{i<j} d_ij^-p)^(1/p)` (p = 10), a smooth surrogate of the smallest pairwise
//! distance, by stochastic column swaps that are kept when they improve it. Each swap is
//! evaluated incrementally: only the `2(n-2)+1` distances touching the two swapped rows change.

use rand::Rng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

/// The exponent of the Morris-Mitchell criterion. Morris and Mitchell (1995) and SMT use values
/// of 10-50; 10 keeps `d^-p` far from overflow for any `n` we accept.
pub const PHI_P_EXPONENT: i32 = 10;

/// How the points sit in their strata and how the plan is improved after it is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LhsCriterion {
    /// A plain random Latin hypercube: a random point in each stratum, random pairing.
    Random,
    /// Every point at the centre of its strata, random pairing.
    Centered,
    /// Optimised for maximin distance (Morris-Mitchell `phi_p`).
    Maximin,
}

impl LhsCriterion {
    /// Parses `random`, `centered` or `maximin`.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "random" => Some(Self::Random),
            "centered" => Some(Self::Centered),
            "maximin" => Some(Self::Maximin),
            _ => None,
        }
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
    /// Candidate swaps tried by the optimiser.
    pub iterations: usize,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
}

/// Draws the design: `samples` rows of `dims` unit-box coordinates.
pub fn latin_hypercube(settings: &LhsSettings) -> Vec<Vec<f64>> {
    let n = settings.samples;
    let d = settings.dims;
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    // Column-major: cols[k][i] is point i's coordinate in dimension k.
    let mut cols: Vec<Vec<f64>> = (0..d)
        .map(|_| {
            let mut strata: Vec<usize> = (0..n).collect();
            strata.shuffle(&mut rng);
            strata
                .into_iter()
                .map(|s| {
                    let offset = if settings.criterion == LhsCriterion::Centered {
                        0.5
                    } else {
                        rng.random::<f64>()
                    };
                    (s as f64 + offset) / n as f64
                })
                .collect()
        })
        .collect();
    if settings.criterion == LhsCriterion::Maximin && n > 2 {
        optimise_phi_p(&mut cols, settings.iterations, &mut rng);
    }
    (0..n)
        .map(|i| (0..d).map(|k| cols[k][i]).collect())
        .collect()
}

fn sq_dist(cols: &[Vec<f64>], i: usize, j: usize) -> f64 {
    cols.iter().map(|c| (c[i] - c[j]).powi(2)).sum()
}

fn inv_pow(d2: f64) -> f64 {
    // d^-p from the squared distance; coincident points count as huge but finite.
    d2.max(1e-300).powf(-(PHI_P_EXPONENT as f64) / 2.0)
}

fn optimise_phi_p(cols: &mut [Vec<f64>], iterations: usize, rng: &mut ChaCha8Rng) {
    let n = cols[0].len();
    let d = cols.len();
    let mut d2 = vec![0.0; n * n];
    for i in 0..n {
        for j in (i + 1)..n {
            let v = sq_dist(cols, i, j);
            d2[i * n + j] = v;
            d2[j * n + i] = v;
        }
    }
    let mut new_i = vec![0.0; n];
    let mut new_j = vec![0.0; n];
    for _ in 0..iterations {
        let k = rng.random_range(0..d);
        let i = rng.random_range(0..n);
        let mut j = rng.random_range(0..n - 1);
        if j >= i {
            j += 1;
        }
        let (xi, xj) = (cols[k][i], cols[k][j]);
        let mut delta = 0.0;
        for m in 0..n {
            if m == i || m == j {
                continue;
            }
            let xm = cols[k][m];
            let ni = d2[i * n + m] - (xi - xm).powi(2) + (xj - xm).powi(2);
            let nj = d2[j * n + m] - (xj - xm).powi(2) + (xi - xm).powi(2);
            new_i[m] = ni;
            new_j[m] = nj;
            delta += inv_pow(ni) + inv_pow(nj) - inv_pow(d2[i * n + m]) - inv_pow(d2[j * n + m]);
        }
        // The i-j distance itself is unchanged by swapping one coordinate between them.
        if delta < 0.0 {
            cols[k].swap(i, j);
            for m in 0..n {
                if m == i || m == j {
                    continue;
                }
                d2[i * n + m] = new_i[m];
                d2[m * n + i] = new_i[m];
                d2[j * n + m] = new_j[m];
                d2[m * n + j] = new_j[m];
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn settings(samples: usize, dims: usize, criterion: LhsCriterion, seed: u64) -> LhsSettings {
        LhsSettings {
            samples,
            dims,
            criterion,
            iterations: 2_000,
            seed,
        }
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
            n in 2usize..40, d in 1usize..7, seed in any::<u64>(), kind in 0usize..3
        ) {
            let c = [LhsCriterion::Random, LhsCriterion::Centered, LhsCriterion::Maximin][kind];
            let design = latin_hypercube(&settings(n, d, c, seed));
            prop_assert_eq!(design.len(), n);
            prop_assert!(one_point_per_stratum(&design));
        }

        #[test]
        fn maximin_optimisation_never_worsens_phi_p(n in 3usize..30, d in 1usize..5, seed in any::<u64>()) {
            // Same seed: the optimiser starts from the random design and only accepts improvements.
            let random = latin_hypercube(&settings(n, d, LhsCriterion::Random, seed));
            let opt = latin_hypercube(&settings(n, d, LhsCriterion::Maximin, seed));
            prop_assert!(maximin_phi_p(&opt) <= maximin_phi_p(&random) * (1.0 + 1e-12));
        }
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
    fn same_seed_gives_the_same_design() {
        let a = latin_hypercube(&settings(20, 4, LhsCriterion::Maximin, 7));
        let b = latin_hypercube(&settings(20, 4, LhsCriterion::Maximin, 7));
        let c = latin_hypercube(&settings(20, 4, LhsCriterion::Maximin, 8));
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn maximin_design_spreads_points_better_than_random_ones_on_average() {
        // Over 20 seeds the optimised 20x4 design's smallest distance beats the random one's mean.
        let (mut opt, mut rnd) = (0.0, 0.0);
        for seed in 0..20 {
            let mut s = settings(20, 4, LhsCriterion::Maximin, seed);
            s.iterations = 10_000;
            opt += min_pairwise_distance(&latin_hypercube(&s));
            rnd += min_pairwise_distance(&latin_hypercube(&settings(
                20,
                4,
                LhsCriterion::Random,
                seed,
            )));
        }
        assert!(opt > 1.3 * rnd, "optimised {opt} vs random {rnd}");
    }
}
