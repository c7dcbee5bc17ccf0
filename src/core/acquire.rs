//! Sequential sampling: where to put `k` more samples of a study, by space filling around the
//! existing design, by maximum predictive variance, or by expected improvement (EI) of the
//! weighted total for one handling:comfort ratio (Bayesian optimisation, the future work of
//! paper 003).
//!
//! Batches of the two model-based methods are chosen one point at a time by the **kriging
//! believer** rule (Ginsbourger, Le Riche and Carraro 2010, "Kriging is well-suited to
//! parallelize optimization"): after each choice every process is conditioned on its own
//! posterior mean at the chosen point (same hyperparameters), which leaves the means unchanged
//! and shrinks the variances there, so the next choice goes elsewhere. For EI the best total
//! is updated with the believed total, as in the paper's rule.
//!
//! Each point maximises its criterion over the design space: [`CANDIDATES`] seeded random
//! points (discrete coordinates snapped to their levels, so every candidate is a setting the
//! knobs can take), then the best [`POLISH_STARTS`] of them polished by the bounded SPG
//! optimiser on the continuous coordinates, the discrete ones held at their levels. A point
//! closer than [`MIN_SEPARATION`] to a sample or an earlier choice is never taken.

use crate::core::doe::{LhsCriterion, LhsSettings, Space, extend_design, latin_hypercube};
use crate::core::gp::{GpError, Prediction};
use crate::core::optim::minimize_box;
use crate::core::study::{Ratio, ScoreOf, Surrogates, normal_cdf};

/// How the new samples are placed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Acquisition {
    /// New points in the free strata of the `(n + k)`-grid, pairing optimised for maximin
    /// ([`extend_design`]); needs no surrogate.
    SpaceFilling,
    /// Largest posterior variance: the sum over the processes of each one's variance relative
    /// to its process variance, so every process counts alike whatever its unit.
    MaxVariance,
    /// Largest expected improvement of `w_h handling + w_c comfort` over the best sample's.
    ExpectedImprovement(Ratio),
}

impl Acquisition {
    /// Stable name used in requests and responses.
    pub fn name(self) -> &'static str {
        self.method().name()
    }

    /// The method without its ratio.
    pub fn method(self) -> Method {
        match self {
            Acquisition::SpaceFilling => Method::SpaceFilling,
            Acquisition::MaxVariance => Method::MaxVariance,
            Acquisition::ExpectedImprovement(_) => Method::ExpectedImprovement,
        }
    }
}

crate::core::names::name_table! {
    /// An [`Acquisition`] without its ratio: what an extension request names.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Method: "extension method" {
        /// [`Acquisition::SpaceFilling`].
        SpaceFilling = "space_filling",
        /// [`Acquisition::MaxVariance`].
        MaxVariance = "max_variance",
        /// [`Acquisition::ExpectedImprovement`].
        ExpectedImprovement = "expected_improvement",
    }
}

/// Every method's name, in the order they are documented.
pub const METHOD_NAMES: [&str; 3] = Method::NAMES;

/// Random candidates per chosen point: 1024 cover a 4-parameter box with one point per cell
/// of about 0.18 on a side, finer than the length scales the fits find (0.3 to 3).
pub const CANDIDATES: usize = 1024;
/// Best candidates polished by the bounded optimiser.
pub const POLISH_STARTS: usize = 4;
/// Smallest Euclidean distance, in unit-box coordinates, of a new point to any sample or
/// earlier choice: closer points add almost nothing and make the kernel matrix near-singular.
pub const MIN_SEPARATION: f64 = 1e-2;
/// Step of the central differences that give the polish its gradient (unit-box coordinates;
/// the criteria are smooth at scales of the length scales, 0.1 and above).
pub const FD_STEP: f64 = 1e-6;
/// ESE exchanges of the space-filling extension's pairing.
pub const SPACE_FILLING_ITERATIONS: usize = 2000;
/// SPG iterations of one polish.
const POLISH_ITERATIONS: usize = 100;

/// Why no batch could be chosen.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AcquireError {
    /// Fewer untried settings than asked for (a small discrete space).
    #[error(
        "the design space has only {found} untried settings at least {MIN_SEPARATION} (unit box) from the existing samples; asked for {asked}"
    )]
    Exhausted {
        /// Points that could be chosen.
        found: usize,
        /// Points asked for.
        asked: usize,
    },
    /// Conditioning a process on a chosen point failed.
    #[error(transparent)]
    Gp(#[from] GpError),
}

/// `E[max(T - best, 0)]` for `T ~ N(mean, sd²)`: `(μ - f*) Φ(z) + σ φ(z)`, `z = (μ - f*)/σ`
/// (Jones, Schonlau and Welch 1998, eq. 15); `max(μ - f*, 0)` when `σ = 0`.
pub fn expected_improvement(p: Prediction, best: f64) -> f64 {
    let gain = p.mean - best;
    if p.sd <= 0.0 || !p.sd.is_finite() {
        return gain.max(0.0);
    }
    let z = gain / p.sd;
    let pdf = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    (gain * normal_cdf(z) + p.sd * pdf).max(0.0)
}

/// Sum over the processes of the posterior variance at `u` over the process variance.
pub fn relative_variance(sur: &Surrogates, u: &[f64]) -> f64 {
    sur.processes
        .iter()
        .map(|p| {
            let sd = p.gp.predict(u).sd;
            sd * sd / p.gp.process_variance().max(f64::MIN_POSITIVE)
        })
        .sum()
}

/// `k` space-filling points around `existing` (unit-box rows): [`extend_design`] with the
/// maximin criterion, discrete coordinates snapped to their levels.
pub fn space_filling(space: &Space, existing: &[Vec<f64>], k: usize, seed: u64) -> Vec<Vec<f64>> {
    extend_design(
        existing,
        k,
        &LhsSettings {
            samples: k,
            dims: space.len(),
            criterion: LhsCriterion::Maximin,
            iterations: SPACE_FILLING_ITERATIONS,
            seed,
        },
    )
    .into_iter()
    .map(|u| space.snap(&u))
    .collect()
}

fn separated(u: &[f64], taken: &[Vec<f64>]) -> bool {
    taken.iter().all(|t| {
        t.iter()
            .zip(u)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
            >= MIN_SEPARATION
    })
}

/// The criterion of a model-based method at `u` (larger is better).
fn criterion(sur: &Surrogates, method: Acquisition, best: f64, u: &[f64]) -> f64 {
    match method {
        // Constrained EI (Schonlau, Welch & Jones 1998): the improvement over the best
        // feasible sample, weighted by the probability that the point is feasible.
        Acquisition::ExpectedImprovement(r) => {
            let ei = expected_improvement(sur.score(ScoreOf::Total(r), u), best);
            if sur.is_constrained() {
                ei * sur.probability_feasible(u)
            } else {
                ei
            }
        }
        _ => relative_variance(sur, u),
    }
}

/// Maximises `value` from `start` over the continuous coordinates (discrete ones held),
/// with central-difference gradients; returns the better of the polished point and `start`.
fn polish(space: &Space, value: &dyn Fn(&[f64]) -> f64, start: &[f64], scale: f64) -> Vec<f64> {
    let d = start.len();
    let (mut lo, mut hi) = (vec![0.0; d], vec![1.0; d]);
    for (k, dim) in space.dims().iter().enumerate() {
        if dim.level_count().is_some() {
            (lo[k], hi[k]) = (start[k], start[k]);
        }
    }
    let f = |u: &[f64]| {
        let v = -value(u) / scale;
        let mut g = vec![0.0; d];
        let mut p = u.to_vec();
        for k in 0..d {
            let (a, b) = ((u[k] - FD_STEP).max(lo[k]), (u[k] + FD_STEP).min(hi[k]));
            if b > a {
                p[k] = b;
                let fb = -value(&p) / scale;
                p[k] = a;
                let fa = -value(&p) / scale;
                p[k] = u[k];
                g[k] = (fb - fa) / (b - a);
            }
        }
        v.is_finite().then_some((v, g))
    };
    match minimize_box(f, start, &lo, &hi, POLISH_ITERATIONS, 1e-9) {
        Some(r) if value(&r.x) > value(start) => r.x,
        _ => start.to_vec(),
    }
}

/// `k` new unit-box points for a model-based method (see the module documentation), distinct
/// from `existing` (every stored sample: done, pending or failed). `sur` is trained on the
/// done ones. Space filling is [`space_filling`] and ignores `sur`.
pub fn acquire_batch(
    sur: &Surrogates,
    space: &Space,
    existing: &[Vec<f64>],
    method: Acquisition,
    k: usize,
    seed: u64,
) -> Result<Vec<Vec<f64>>, AcquireError> {
    if method == Acquisition::SpaceFilling {
        return Ok(space_filling(space, existing, k, seed));
    }
    let d = space.len();
    let mut believed = sur.clone();
    let mut taken = existing.to_vec();
    let mut best = match method {
        Acquisition::ExpectedImprovement(r) => sur.best_total(r),
        _ => f64::NEG_INFINITY,
    };
    let mut out = Vec::with_capacity(k);
    for step in 0..k {
        let candidates: Vec<Vec<f64>> = latin_hypercube(&LhsSettings {
            samples: CANDIDATES,
            dims: d,
            criterion: LhsCriterion::Random,
            iterations: 0,
            seed: seed.wrapping_add(step as u64),
        })
        .into_iter()
        .map(|u| space.snap(&u))
        .filter(|u| separated(u, &taken))
        .collect();
        if candidates.is_empty() {
            return Err(AcquireError::Exhausted {
                found: out.len(),
                asked: k,
            });
        }
        let mut scored: Vec<(f64, &Vec<f64>)> = candidates
            .iter()
            .map(|u| (criterion(&believed, method, best, u), u))
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        // Where EI vanishes everywhere (the surrogates are sure nothing beats the best
        // sample), the most uncertain point is the most informative one left.
        let step_method = if scored[0].0 > 0.0 {
            method
        } else {
            Acquisition::MaxVariance
        };
        if step_method != method {
            for s in scored.iter_mut() {
                s.0 = relative_variance(&believed, s.1);
            }
            scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        }
        let value = |u: &[f64]| criterion(&believed, step_method, best, u);
        let scale = scored[0].0.abs().max(f64::MIN_POSITIVE);
        let chosen = scored
            .iter()
            .take(POLISH_STARTS)
            .map(|(_, start)| {
                let p = polish(space, &value, start, scale);
                if separated(&p, &taken) {
                    p
                } else {
                    (*start).clone()
                }
            })
            .max_by(|a, b| value(a).total_cmp(&value(b)))
            .expect("at least one candidate");
        if let Acquisition::ExpectedImprovement(r) = method {
            best = best.max(believed.score(ScoreOf::Total(r), &chosen).mean);
        }
        if step + 1 < k {
            believed = believed.believe(&chosen)?;
        }
        taken.push(chosen.clone());
        out.push(chosen);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::doe::Dimension;
    use crate::core::gp::GpSettings;
    use crate::core::score::Objectives;
    use crate::core::study::{Evaluated, SurrogateMode, fit_surrogates};

    #[test]
    fn expected_improvement_matches_its_closed_form_at_tabulated_points() {
        // EI(μ - f* = 0, σ = 1) = φ(0) = 0.398942280; EI(1, 1) = Φ(1) + φ(1) =
        // 0.841344746 + 0.241970725 = 1.083315471; EI(-1, 1) = -Φ(-1) + φ(1) =
        // -0.158655254 + 0.241970725 = 0.083315471 (standard normal table, Abramowitz & Stegun
        // 26.2); the Φ fit is good to 1.2e-7, hence the 1e-6 bound.
        let ei = |gain: f64, sd: f64| expected_improvement(Prediction { mean: gain, sd }, 0.0);
        assert!((ei(0.0, 1.0) - 0.398_942_280).abs() < 1e-6);
        assert!((ei(1.0, 1.0) - 1.083_315_471).abs() < 1e-6);
        assert!((ei(-1.0, 1.0) - 0.083_315_471).abs() < 1e-6);
        // Scaling: EI(aμ, aσ) = a EI(μ, σ).
        assert!((ei(0.5, 2.0) - 2.0 * ei(0.25, 1.0)).abs() < 1e-12);
        // No uncertainty: the plain improvement.
        assert_eq!(ei(0.3, 0.0), 0.3);
        assert_eq!(ei(-0.3, 0.0), 0.0);
    }

    /// Surrogates of h = sin(πu), c = u on u in [0, 1] from `xs`.
    fn one_dim(xs: &[f64]) -> Surrogates {
        one_dim_subject_to(xs, Vec::new())
    }

    /// The same, subject to constraints on the responses `[h, c]`.
    fn one_dim_subject_to(
        xs: &[f64],
        constraints: Vec<crate::core::score::Constraint>,
    ) -> Surrogates {
        let unit_x: Vec<Vec<f64>> = xs.iter().map(|x| vec![*x]).collect();
        let ev = Evaluated {
            index: (0..xs.len()).collect(),
            responses: xs
                .iter()
                .map(|x| vec![(std::f64::consts::PI * x).sin(), *x])
                .collect(),
            unit_x,
        };
        let obj = Objectives::maximising("h", "c", &["h", "c"]).with_constraints(constraints);
        fit_surrogates(&ev, &obj, &GpSettings::default(), SurrogateMode::PerScore).unwrap()
    }

    fn line() -> Space {
        Space::new(vec![Dimension::linear("u", 0.0, 1.0)]).unwrap()
    }

    #[test]
    fn max_variance_fills_the_widest_gaps_and_believing_a_point_moves_the_next() {
        // Samples at 0, 0.1, 0.2, 0.6, 1: the widest gaps are (0.6, 1) and (0.2, 0.6), both
        // 0.4 wide, so a stationary process is most uncertain near 0.8 and 0.4 (the
        // variance between two samples peaks near their middle). Believing the first choice
        // must send the second into the other gap.
        let xs = [0.0, 0.1, 0.2, 0.6, 1.0];
        let sur = one_dim(&xs);
        let existing: Vec<Vec<f64>> = xs.iter().map(|x| vec![*x]).collect();
        let batch =
            acquire_batch(&sur, &line(), &existing, Acquisition::MaxVariance, 2, 7).unwrap();
        let mut got: Vec<f64> = batch.iter().map(|p| p[0]).collect();
        got.sort_by(f64::total_cmp);
        assert!((got[0] - 0.4).abs() < 0.08, "{got:?}");
        assert!((got[1] - 0.8).abs() < 0.08, "{got:?}");
    }

    #[test]
    fn constrained_expected_improvement_stays_on_the_feasible_side_of_a_bound() {
        // As below, but subject to c = u <= 0.3: the best sample (0.4, total 0.88) and the
        // unconstrained EI optimum near u* = 0.52 are infeasible (the linear response c is
        // predicted almost exactly, so P(feasible) there is ~0). The best feasible total is the
        // sample at 0.15, and the total rises with u up to u*, so the first point must fall
        // between that sample and the bound.
        let xs = [0.0, 0.15, 0.4, 0.7, 0.9, 1.0];
        let sur = one_dim_subject_to(
            &xs,
            vec![crate::core::score::Constraint {
                response: 1,
                bound: 0.3,
                upper: true,
                confidence: 0.5,
            }],
        );
        let r = Ratio {
            handling: 0.8,
            comfort: 0.2,
        };
        // The best total counts only the feasible samples (0 and 0.15).
        let all = one_dim(&xs).best_total(r);
        assert!(sur.best_total(r) < all, "{} vs {all}", sur.best_total(r));
        let existing: Vec<Vec<f64>> = xs.iter().map(|x| vec![*x]).collect();
        let batch = acquire_batch(
            &sur,
            &line(),
            &existing,
            Acquisition::ExpectedImprovement(r),
            1,
            3,
        )
        .unwrap();
        let u = batch[0][0];
        assert!(u > 0.15 && u < 0.31, "first constrained EI point {u}");
        assert!(sur.probability_feasible(&[u]) > 0.5);
    }

    #[test]
    fn expected_improvement_goes_to_the_predicted_optimum_first() {
        // h = sin(πu), c = u, both normalised over the samples (h to its sample range
        // R ≈ 0.95, c to [0, 1]): the 0.8:0.2 total 0.8 sin(πu)/R + 0.2 u has its maximum
        // where 0.8π cos(πu)/R = -0.2, i.e. u* ≈ 0.52, between the samples at 0.4 and 0.7,
        // where the surrogates' mean beats both; EI must put its first point in that gap.
        let xs = [0.0, 0.15, 0.4, 0.7, 0.9, 1.0];
        let sur = one_dim(&xs);
        let existing: Vec<Vec<f64>> = xs.iter().map(|x| vec![*x]).collect();
        let r = Ratio {
            handling: 0.8,
            comfort: 0.2,
        };
        let batch = acquire_batch(
            &sur,
            &line(),
            &existing,
            Acquisition::ExpectedImprovement(r),
            3,
            3,
        )
        .unwrap();
        assert!(
            batch[0][0] > 0.4 && batch[0][0] < 0.7,
            "first EI point {batch:?}"
        );
        for (i, p) in batch.iter().enumerate() {
            assert!(separated(p, &existing), "{p:?} repeats a sample");
            assert!(separated(p, &batch[..i]), "{p:?} repeats a choice");
        }
    }

    #[test]
    fn discrete_levels_are_respected_and_a_small_space_runs_out() {
        // Two knobs of 3 positions: 9 settings, 5 of them sampled; 4 remain untried.
        let space = Space::new(vec![
            Dimension::levels("a", vec![1.0, 2.0, 3.0]),
            Dimension::levels("b", vec![10.0, 20.0, 30.0]),
        ])
        .unwrap();
        let real = [
            [1.0, 10.0],
            [1.0, 30.0],
            [2.0, 20.0],
            [3.0, 10.0],
            [3.0, 30.0],
        ];
        let existing: Vec<Vec<f64>> = real.iter().map(|r| space.to_unit(r)).collect();
        let ev = Evaluated {
            index: (0..5).collect(),
            responses: real
                .iter()
                .map(|r| vec![r[0] + r[1] / 10.0, r[0]])
                .collect(),
            unit_x: existing.clone(),
        };
        let obj = Objectives::maximising("h", "c", &["h", "c"]);
        let sur =
            fit_surrogates(&ev, &obj, &GpSettings::default(), SurrogateMode::PerScore).unwrap();
        let batch = acquire_batch(&sur, &space, &existing, Acquisition::MaxVariance, 4, 1).unwrap();
        let mut settings: Vec<Vec<f64>> = batch.iter().map(|u| space.to_real(u)).collect();
        settings.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(
            settings,
            vec![
                vec![1.0, 20.0],
                vec![2.0, 10.0],
                vec![2.0, 30.0],
                vec![3.0, 20.0]
            ]
        );
        for u in &batch {
            assert_eq!(space.snap(u), *u, "a unit point off its level's centre");
        }
        assert_eq!(
            acquire_batch(&sur, &space, &existing, Acquisition::MaxVariance, 5, 1),
            Err(AcquireError::Exhausted { found: 4, asked: 5 })
        );
    }

    #[test]
    fn space_filling_takes_free_strata_and_snaps_levels() {
        let space = line();
        let existing: Vec<Vec<f64>> = (0..4).map(|i| vec![(i as f64 + 0.5) / 4.0]).collect();
        // n + k = 8 strata of 1/8: the existing points occupy strata 1, 3, 5, 7; the new ones
        // must take 0, 2, 4, 6 (extend_design's guarantee).
        let new = space_filling(&space, &existing, 4, 11);
        let mut strata: Vec<usize> = new.iter().map(|u| (u[0] * 8.0) as usize).collect();
        strata.sort();
        assert_eq!(strata, vec![0, 2, 4, 6]);
    }
}
