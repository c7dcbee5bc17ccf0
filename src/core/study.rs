//! The study pipeline after the samples are in: scores, surrogates, weighted-sum
//! recommendations with verification, and the Pareto front (paper 003 sections 2.2.4-3.2).

use crate::core::doe::{LhsCriterion, LhsSettings, Space, latin_hypercube};
use crate::core::gp::{Gp, GpError, GpSettings, Hyperparameters, Prediction};
use crate::core::optim::{
    BoundedResult, LbfgsbSettings, LineSearch, minimize_lbfgsb, non_dominated,
};
use crate::core::score::{Affine, Constraint, Normalisation, ResolvedObjectives};
use rayon::prelude::*;

/// A handling:comfort weight pair, summing to 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ratio {
    /// Handling weight.
    pub handling: f64,
    /// Comfort weight.
    pub comfort: f64,
}

/// The paper's nine ratios, 0.1:0.9 to 0.9:0.1.
pub fn paper_ratios() -> Vec<Ratio> {
    (1..=9)
        .map(|i| Ratio {
            handling: i as f64 / 10.0,
            comfort: 1.0 - i as f64 / 10.0,
        })
        .collect()
}

/// Evaluated samples of a job: unit-box inputs and raw responses.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated {
    /// Sample indices in the job's plan.
    pub index: Vec<usize>,
    /// Unit-box inputs, (n, d).
    pub unit_x: Vec<Vec<f64>>,
    /// Raw responses, (n, responses).
    pub responses: Vec<Vec<f64>>,
}

crate::core::names::name_table! {
    /// What the Gaussian processes of a study are fitted to.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum SurrogateMode: "surrogate mode" {
        /// One process per score, trained on the samples' scores (the paper's way, the default).
        PerScore = "per_score",
        /// One process per raw response the objectives use; each score is computed from the
        /// predicted responses with the samples' normalisation.
        PerResponse = "per_response",
    }
}

/// What one process predicts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// The handling score.
    Handling,
    /// The comfort score.
    Comfort,
    /// A raw response, by index into the model's responses.
    Response(usize),
}

/// One fitted process and what it predicts.
#[derive(Debug, Clone)]
pub struct Process {
    /// Its target.
    pub target: Target,
    /// The process.
    pub gp: Gp,
}

/// The fitted surrogates with the normalisation their training scores used. Each score is an
/// affine function of the processes (the identity per score; the objectives' weighted,
/// normalised terms per response), so means, gradients, variances and covariances of the
/// scores follow exactly from the processes', taken as independent.
#[derive(Debug, Clone)]
pub struct Surrogates {
    /// What the processes are fitted to.
    pub mode: SurrogateMode,
    /// The processes: `[handling, comfort]` per score, one per used response otherwise.
    pub processes: Vec<Process>,
    /// Min-max normalisation of the raw responses over the samples.
    pub normalisation: Normalisation,
    /// Training scores `(handling, comfort)` per sample.
    pub scores: Vec<(f64, f64)>,
    /// Each score as an affine map of the process outputs.
    maps: (Affine, Affine),
    /// Whether each sample meets every constraint, as measured.
    feasible: Vec<bool>,
    /// Each constraint with the index of the process of its response, the scale its
    /// violation is measured in (the response's span over the samples) and the number of
    /// posterior sd its mean must keep from the bound (`Φ⁻¹(confidence)`).
    constraints: Vec<(Constraint, usize, f64, f64)>,
}

/// A constrained response predicted at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintPrediction {
    /// The constraint.
    pub constraint: Constraint,
    /// Posterior mean and sd of the response, in its unit.
    pub value: Prediction,
    /// Predicted margin `bound - mean` (upper) or `mean - bound` (lower): positive when it holds.
    pub margin: f64,
    /// Posterior probability that the constraint holds, `Φ(margin / sd)`.
    pub probability_feasible: f64,
    /// The margin left at the required confidence, `margin - Φ⁻¹(confidence)·sd`: the
    /// recommendation meets the constraint on the surrogate when it is not negative.
    pub margin_at_confidence: f64,
}

/// How far (relative to a response's span over the samples) the surrogate mean may cross a
/// bound and still count as feasible: the last penalty weight leaves violations of order
/// 1/(2·[`PENALTY_WEIGHTS`] last) in these units, far below this.
pub const CONSTRAINT_TOLERANCE: f64 = 1e-4;

/// Quadratic-penalty weights on the squared relative violation, applied in turn, each
/// optimisation warm-started from the previous optimum (a penalty continuation: the first is
/// mild enough to keep the landscape smooth, the last pins the point to the boundary).
pub const PENALTY_WEIGHTS: [f64; 3] = [1e1, 1e3, 1e5];

fn constraint_processes(
    obj: &ResolvedObjectives,
    targets: &[Target],
    normalisation: &Normalisation,
) -> Vec<(Constraint, usize, f64, f64)> {
    obj.constraints()
        .iter()
        .map(|c| {
            let k = targets
                .iter()
                .position(|t| *t == Target::Response(c.response))
                .expect("every constrained response has a process");
            let span = normalisation.max[c.response] - normalisation.min[c.response];
            let scale = if span > 0.0 {
                span
            } else {
                c.bound.abs().max(1e-12)
            };
            (*c, k, scale, normal_quantile(c.confidence))
        })
        .collect()
}

/// Normalisation over the samples and each sample's `(handling, comfort)`.
fn training_scores(
    ev: &Evaluated,
    obj: &ResolvedObjectives,
) -> Result<(Normalisation, Vec<(f64, f64)>), GpError> {
    let normalisation = Normalisation::from_samples(&ev.responses)
        .ok_or(GpError::TooFewPoints { min: 3, got: 0 })?;
    let scores = ev
        .responses
        .iter()
        .map(|r| obj.scores(&normalisation, r))
        .collect();
    Ok((normalisation, scores))
}

/// The processes a mode fits, in the order [`fit_surrogates`] returns (and
/// [`rebuild_surrogates`] expects) them.
/// A constrained response gets its own process unless the objectives already model it.
pub fn process_targets(mode: SurrogateMode, obj: &ResolvedObjectives) -> Vec<Target> {
    let mut list: Vec<Target> = match mode {
        SurrogateMode::PerScore => vec![Target::Handling, Target::Comfort],
        SurrogateMode::PerResponse => obj
            .responses_used()
            .into_iter()
            .map(Target::Response)
            .collect(),
    };
    for c in obj.constraints() {
        let t = Target::Response(c.response);
        if !list.contains(&t) {
            list.push(t);
        }
    }
    list
}

impl Target {
    /// What this target's process is trained on: the samples' scores or raw responses.
    pub fn training_values(self, ev: &Evaluated, scores: &[(f64, f64)]) -> Vec<f64> {
        match self {
            Target::Handling => scores.iter().map(|s| s.0).collect(),
            Target::Comfort => scores.iter().map(|s| s.1).collect(),
            Target::Response(k) => ev.responses.iter().map(|r| r[k]).collect(),
        }
    }
}

/// The targets of a mode with their training values, and each score as an affine map of the
/// process outputs (process indices, not response indices).
#[allow(clippy::type_complexity)]
fn targets(
    mode: SurrogateMode,
    ev: &Evaluated,
    obj: &ResolvedObjectives,
    normalisation: &Normalisation,
    scores: &[(f64, f64)],
) -> (Vec<(Target, Vec<f64>)>, (Affine, Affine)) {
    let list = process_targets(mode, obj);
    let maps = match mode {
        SurrogateMode::PerScore => {
            let one = |k| Affine {
                offset: 0.0,
                terms: vec![(k, 1.0)],
            };
            (one(0), one(1))
        }
        SurrogateMode::PerResponse => {
            let (h, c) = obj.affine(normalisation);
            let reindex = |a: Affine| Affine {
                offset: a.offset,
                terms: a
                    .terms
                    .into_iter()
                    .map(|(k, coef)| {
                        let i = list.iter().position(|t| *t == Target::Response(k));
                        (i.expect("every term's response has a process"), coef)
                    })
                    .collect(),
            };
            (reindex(h), reindex(c))
        }
    };
    let with_values = list
        .into_iter()
        .map(|t| (t, t.training_values(ev, scores)))
        .collect();
    (with_values, maps)
}

/// Scores every sample and fits the processes of `mode` (per score is the paper's way).
pub fn fit_surrogates(
    ev: &Evaluated,
    obj: &ResolvedObjectives,
    settings: &GpSettings,
    mode: SurrogateMode,
) -> Result<Surrogates, GpError> {
    let (normalisation, scores) = training_scores(ev, obj)?;
    let (targets, maps) = targets(mode, ev, obj, &normalisation, &scores);
    let constraints = constraint_processes(
        obj,
        &targets.iter().map(|t| t.0).collect::<Vec<_>>(),
        &normalisation,
    );
    // The targets' fits are independent: in parallel on the caller's rayon pool, in order.
    let processes = targets
        .into_par_iter()
        .enumerate()
        .map(|(i, (target, y))| {
            let gp = Gp::fit(
                &ev.unit_x,
                &y,
                &GpSettings {
                    seed: settings.seed.wrapping_add(i as u64),
                    ..*settings
                },
            )?;
            Ok(Process { target, gp })
        })
        .collect::<Result<_, GpError>>()?;
    Ok(Surrogates {
        mode,
        processes,
        normalisation,
        scores,
        maps,
        feasible: ev.responses.iter().map(|r| obj.feasible(r)).collect(),
        constraints,
    })
}

/// Rebuilds stored surrogates from each process's hyperparameters, in the order
/// [`fit_surrogates`] returns the processes.
pub fn rebuild_surrogates(
    ev: &Evaluated,
    obj: &ResolvedObjectives,
    mode: SurrogateMode,
    hyper: &[Hyperparameters],
) -> Result<Surrogates, GpError> {
    let (normalisation, scores) = training_scores(ev, obj)?;
    let (targets, maps) = targets(mode, ev, obj, &normalisation, &scores);
    let constraints = constraint_processes(
        obj,
        &targets.iter().map(|t| t.0).collect::<Vec<_>>(),
        &normalisation,
    );
    if targets.len() != hyper.len() {
        return Err(GpError::InvalidData(format!(
            "{} stored processes for {} targets",
            hyper.len(),
            targets.len()
        )));
    }
    let processes = targets
        .into_iter()
        .zip(hyper)
        .map(|((target, y), h)| {
            Ok(Process {
                target,
                gp: Gp::from_hyperparameters(&ev.unit_x, &y, h)?,
            })
        })
        .collect::<Result<_, GpError>>()?;
    Ok(Surrogates {
        mode,
        processes,
        normalisation,
        scores,
        maps,
        feasible: ev.responses.iter().map(|r| obj.feasible(r)).collect(),
        constraints,
    })
}

/// Which score, or a weighted total of both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScoreOf {
    /// The handling score.
    Handling,
    /// The comfort score.
    Comfort,
    /// `w_h handling + w_c comfort`.
    Total(Ratio),
}

crate::core::names::name_table! {
    /// How a ratio turns the two scores into one objective.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Scalarisation: "recommendation method" {
        /// `w_h h + w_c c` (the paper's); reaches only the convex hull of the front.
        WeightedSum = "weighted_sum",
        /// Augmented Tchebycheff distance to the utopia point; reaches concave stretches too.
        Tchebycheff = "tchebycheff",
        /// Augmented achievement scalarisation (Wierzbicki's reference-point method): the same
        /// weighted max-distance, measured from an aspiration point the user gives (default: the
        /// nominal point's predicted scores). An attainable aspiration gives a point that
        /// dominates it; an unattainable one, the front point nearest it in the weighted sense.
        Achievement = "achievement",
    }
}

/// Distance of the utopia point beyond each score's surrogate maximum (scores are O(1)).
pub const UTOPIA_MARGIN: f64 = 1e-3;
/// Sharpness of the smoothed max in the Tchebycheff scalarisation: its error is at most
/// ln 2 / 2000 ≈ 3.5e-4 in score units, well below the surrogates' standard deviations.
pub const TCHEBYCHEFF_SHARPNESS: f64 = 2000.0;
/// Augmentation ρ of the Tchebycheff scalarisation, which keeps weakly dominated points out.
pub const TCHEBYCHEFF_AUGMENTATION: f64 = 1e-3;

/// The augmented Tchebycheff / achievement distance of the weighted shortfalls `a = w_h (z_h -
/// h)` and `b = w_c (z_c - c)`: `max(a, b) + ρ (a + b)`, with the max smoothed by a log-sum-exp
/// of sharpness τ ([`TCHEBYCHEFF_SHARPNESS`]; error at most ln 2 / τ) and ρ =
/// [`TCHEBYCHEFF_AUGMENTATION`]. Returns the value and its partial derivatives in `a` and `b`.
pub(crate) fn smoothed_tchebycheff(a: f64, b: f64) -> (f64, f64, f64) {
    let m = a.max(b);
    let (ea, eb) = (
        (TCHEBYCHEFF_SHARPNESS * (a - m)).exp(),
        (TCHEBYCHEFF_SHARPNESS * (b - m)).exp(),
    );
    let v = m + (ea + eb).ln() / TCHEBYCHEFF_SHARPNESS + TCHEBYCHEFF_AUGMENTATION * (a + b);
    (
        v,
        ea / (ea + eb) + TCHEBYCHEFF_AUGMENTATION,
        eb / (ea + eb) + TCHEBYCHEFF_AUGMENTATION,
    )
}

/// Predicted scores at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictedScores {
    /// Handling.
    pub handling: Prediction,
    /// Comfort.
    pub comfort: Prediction,
    /// Weighted total; its sd treats the two processes as independent.
    pub total: Prediction,
}

impl Surrogates {
    /// The affine map of a score over the processes.
    fn map(&self, of: ScoreOf) -> std::borrow::Cow<'_, Affine> {
        use std::borrow::Cow;
        let (h, c) = &self.maps;
        let scaled = |a: &Affine, w: f64| Affine {
            offset: w * a.offset,
            terms: a.terms.iter().map(|&(k, v)| (k, w * v)).collect(),
        };
        match of {
            ScoreOf::Handling => Cow::Borrowed(h),
            ScoreOf::Comfort => Cow::Borrowed(c),
            ScoreOf::Total(r) => {
                let mut out = scaled(h, r.handling);
                out.offset += r.comfort * c.offset;
                for &(k, v) in &c.terms {
                    match out.terms.iter_mut().find(|t| t.0 == k) {
                        Some(t) => t.1 += r.comfort * v,
                        None => out.terms.push((k, r.comfort * v)),
                    }
                }
                Cow::Owned(out)
            }
        }
    }

    /// Posterior mean and standard deviation of a score at a unit-box point.
    pub fn score(&self, of: ScoreOf, u: &[f64]) -> Prediction {
        let m = self.map(of);
        let (mut mean, mut var) = (m.offset, 0.0);
        for &(k, c) in &m.terms {
            let p = self.processes[k].gp.predict(u);
            mean += c * p.mean;
            var += (c * p.sd).powi(2);
        }
        Prediction {
            mean,
            sd: var.sqrt(),
        }
    }

    /// Posterior mean of a score and its gradient with respect to the unit-box coordinates.
    pub fn score_mean_and_gradient(&self, of: ScoreOf, u: &[f64]) -> (f64, Vec<f64>) {
        let m = self.map(of);
        let (mut mean, mut grad) = (m.offset, vec![0.0; u.len()]);
        for &(k, c) in &m.terms {
            mean += self.processes[k]
                .gp
                .add_weighted_mean_and_gradient(u, c, &mut grad);
        }
        (mean, grad)
    }

    /// Whether the job has constraints on responses.
    pub fn is_constrained(&self) -> bool {
        !self.constraints.is_empty()
    }

    /// Each constrained response predicted at a unit-box point.
    pub fn constraint_predictions(&self, u: &[f64]) -> Vec<ConstraintPrediction> {
        self.constraints
            .iter()
            .map(|&(c, k, _, z)| {
                let value = self.processes[k].gp.predict(u);
                let margin = c.margin(value.mean);
                let probability_feasible = if value.sd > 0.0 {
                    normal_cdf(margin / value.sd)
                } else if margin >= 0.0 {
                    1.0
                } else {
                    0.0
                };
                ConstraintPrediction {
                    constraint: c,
                    value,
                    margin,
                    probability_feasible,
                    margin_at_confidence: margin - z * value.sd,
                }
            })
            .collect()
    }

    /// Whether the surrogates meet every constraint at `u` with its confidence (the mean
    /// kept `Φ⁻¹(confidence)` sd inside the bound), within [`CONSTRAINT_TOLERANCE`] of each
    /// response's span.
    pub fn feasible_on_surrogate(&self, u: &[f64]) -> bool {
        self.constraints.iter().all(|&(c, k, scale, z)| {
            let p = self.processes[k].gp.predict(u);
            c.margin(p.mean) - z * p.sd >= -CONSTRAINT_TOLERANCE * scale
        })
    }

    /// `weight · Σ max(0, -(margin - z·sd)/scale)²` of the surrogates at `u` (`z` =
    /// `Φ⁻¹(confidence)`, 0 for a bound on the mean), with its gradient.
    fn penalty(&self, u: &[f64], weight: f64) -> (f64, Vec<f64>) {
        let (mut value, mut grad) = (0.0, vec![0.0; u.len()]);
        for &(c, k, scale, z) in &self.constraints {
            let (m, mut g) = self.processes[k].gp.mean_and_gradient(u);
            // d(-margin)/dm is +1 for an upper bound, -1 for a lower one.
            let sign = if c.upper { 1.0 } else { -1.0 };
            let mut shortfall = -c.margin(m);
            if z != 0.0 {
                let (sd, gs) = self.processes[k].gp.sd_and_gradient(u);
                shortfall += z * sd;
                // In the sign convention of the mean's gradient: z·∇sd·sign.
                for (gi, gsi) in g.iter_mut().zip(gs) {
                    *gi += sign * z * gsi;
                }
            }
            let violation = shortfall / scale;
            if violation > 0.0 {
                value += weight * violation * violation;
                for (gi, gv) in grad.iter_mut().zip(g) {
                    *gi += weight * 2.0 * violation * sign * gv / scale;
                }
            }
        }
        (value, grad)
    }

    /// Predicted scores at a unit-box point for a ratio.
    pub fn predict(&self, u: &[f64], ratio: Ratio) -> PredictedScores {
        PredictedScores {
            handling: self.score(ScoreOf::Handling, u),
            comfort: self.score(ScoreOf::Comfort, u),
            total: self.score(ScoreOf::Total(ratio), u),
        }
    }

    /// Maximises the weighted sum of the surrogate means over the unit box from several starts:
    /// the three best evaluated samples for this ratio and `extra_starts` Latin-hypercube points.
    pub fn maximise(
        &self,
        space: &Space,
        ratio: Ratio,
        train_x: &[Vec<f64>],
        extra_starts: usize,
        seed: u64,
    ) -> Vec<f64> {
        self.optimise(
            space,
            Scalarisation::WeightedSum,
            None,
            ratio,
            train_x,
            extra_starts,
            seed,
        )
    }

    /// The utopia point: each score's surrogate maximum over the box, plus [`UTOPIA_MARGIN`].
    pub fn ideal(&self, space: &Space, train_x: &[Vec<f64>], seed: u64) -> (f64, f64) {
        let h = self.maximise(
            space,
            Ratio {
                handling: 1.0,
                comfort: 0.0,
            },
            train_x,
            4,
            seed,
        );
        let c = self.maximise(
            space,
            Ratio {
                handling: 0.0,
                comfort: 1.0,
            },
            train_x,
            4,
            seed.wrapping_add(1),
        );
        (
            self.score(ScoreOf::Handling, &h).mean + UTOPIA_MARGIN,
            self.score(ScoreOf::Comfort, &c).mean + UTOPIA_MARGIN,
        )
    }

    /// Optimises a scalarisation of the two surrogate means over the unit box (multi-start
    /// SPG). Tchebycheff needs the utopia point and the achievement scalarisation the
    /// aspiration point, as `reference`. Discrete parameters are relaxed to
    /// the continuum, then rounded to their nearest level, improved by trying each
    /// discrete parameter's neighbouring levels, and the continuous parameters re-optimised
    /// with the levels held.
    #[allow(clippy::too_many_arguments)]
    pub fn optimise(
        &self,
        space: &Space,
        method: Scalarisation,
        reference: Option<(f64, f64)>,
        ratio: Ratio,
        train_x: &[Vec<f64>],
        extra_starts: usize,
        seed: u64,
    ) -> Vec<f64> {
        let mut starts = self.best_samples(ratio, train_x, 3);
        starts.extend(latin_hypercube(&LhsSettings {
            samples: extra_starts,
            dims: train_x[0].len(),
            criterion: LhsCriterion::Random,
            iterations: 0,
            seed,
        }));
        self.optimise_from(space, method, reference, ratio, &starts)
    }

    /// The `count` evaluated samples of highest total at `ratio` (those that meet the
    /// constraints first): the first starts of every optimisation.
    fn best_samples(&self, ratio: Ratio, train_x: &[Vec<f64>], count: usize) -> Vec<Vec<f64>> {
        let mut ranked: Vec<usize> = (0..train_x.len()).collect();
        let total = |i: usize| ratio.handling * self.scores[i].0 + ratio.comfort * self.scores[i].1;
        ranked.sort_by(|&a, &b| {
            self.feasible[b]
                .cmp(&self.feasible[a])
                .then(total(b).total_cmp(&total(a)))
        });
        ranked
            .iter()
            .take(count)
            .map(|&i| train_x[i].clone())
            .collect()
    }

    /// [`Surrogates::optimise`] from the given starts (at least one).
    pub fn optimise_from(
        &self,
        space: &Space,
        method: Scalarisation,
        reference: Option<(f64, f64)>,
        ratio: Ratio,
        starts: &[Vec<f64>],
    ) -> Vec<f64> {
        let optima = self.relaxed_optima(method, reference, ratio, starts);
        let relaxed = optima.first().map_or(&starts[0], |o| &o.1);
        self.to_levels(space, method, reference, ratio, relaxed)
    }

    /// The scalarised objective to minimise (the negated weighted sum, or the smoothed
    /// Tchebycheff / achievement distance from `reference`) with its gradient.
    fn scalarised(
        &self,
        method: Scalarisation,
        reference: Option<(f64, f64)>,
        ratio: Ratio,
    ) -> impl Fn(&[f64]) -> Option<(f64, Vec<f64>)> + Copy + '_ {
        let (zh, zc) = reference.unwrap_or((0.0, 0.0));
        move |u: &[f64]| {
            let (mh, gh) = self.score_mean_and_gradient(ScoreOf::Handling, u);
            let (mc, gc) = self.score_mean_and_gradient(ScoreOf::Comfort, u);
            match method {
                Scalarisation::WeightedSum => {
                    let v = -(ratio.handling * mh + ratio.comfort * mc);
                    Some((
                        v,
                        gh.iter()
                            .zip(&gc)
                            .map(|(a, b)| -(ratio.handling * a + ratio.comfort * b))
                            .collect(),
                    ))
                }
                Scalarisation::Tchebycheff | Scalarisation::Achievement => {
                    let (v, pa, pb) =
                        smoothed_tchebycheff(ratio.handling * (zh - mh), ratio.comfort * (zc - mc));
                    Some((
                        v,
                        gh.iter()
                            .zip(&gc)
                            .map(|(x, y)| -(pa * ratio.handling * x + pb * ratio.comfort * y))
                            .collect(),
                    ))
                }
            }
        }
    }

    /// The scalarisation with the constraints' penalty of `weight` added (none without
    /// constraints).
    fn penalised(
        &self,
        method: Scalarisation,
        reference: Option<(f64, f64)>,
        ratio: Ratio,
        weight: f64,
    ) -> impl Fn(&[f64]) -> Option<(f64, Vec<f64>)> + Copy + '_ {
        let objective = self.scalarised(method, reference, ratio);
        move |u: &[f64]| {
            let (v, g) = objective(u)?;
            if !self.is_constrained() {
                return Some((v, g));
            }
            let (pv, pg) = self.penalty(u, weight);
            Some((v + pv, g.iter().zip(pg).map(|(a, b)| a + b).collect()))
        }
    }

    /// Each start's local optimum over the unit box with the discrete parameters relaxed to
    /// the continuum, with its objective value (penalised when constrained: a penalty
    /// continuation, warm-started weight by weight), best first; a start whose optimisation
    /// fails is left out.
    fn relaxed_optima(
        &self,
        method: Scalarisation,
        reference: Option<(f64, f64)>,
        ratio: Ratio,
        starts: &[Vec<f64>],
    ) -> Vec<(f64, Vec<f64>)> {
        let d = starts[0].len();
        let (lo, hi) = (vec![0.0; d], vec![1.0; d]);
        let weights: &[f64] = if self.is_constrained() {
            &PENALTY_WEIGHTS
        } else {
            &[0.0]
        };
        let mut optima: Vec<(f64, Vec<f64>)> = starts
            .iter()
            .filter_map(|s| {
                let mut found = None;
                let mut x = s.clone();
                for &w in weights {
                    let r =
                        local_minimum(self.penalised(method, reference, ratio, w), &x, &lo, &hi)?;
                    x = r.x.clone();
                    found = Some(r);
                }
                found.map(|r| (r.value, r.x))
            })
            .collect();
        optima.sort_by(|a, b| a.0.total_cmp(&b.0));
        optima
    }

    /// A relaxed optimum with its discrete parameters rounded to levels (nearest level,
    /// neighbouring levels tried, continuous parameters re-optimised with the levels held);
    /// unchanged when every parameter is continuous.
    fn to_levels(
        &self,
        space: &Space,
        method: Scalarisation,
        reference: Option<(f64, f64)>,
        ratio: Ratio,
        relaxed: &[f64],
    ) -> Vec<f64> {
        if !space.has_levels() {
            return relaxed.to_vec();
        }
        let last = if self.is_constrained() {
            *PENALTY_WEIGHTS.last().expect("weights")
        } else {
            0.0
        };
        let f = self.penalised(method, reference, ratio, last);
        round_to_levels(
            space,
            relaxed,
            |u| f(u).map_or(f64::INFINITY, |v| v.0),
            |u, lo, hi| local_minimum(f, u, lo, hi).map(|r| r.x),
        )
    }
}

impl Surrogates {
    /// These surrogates with one more point `u` believed at each process's posterior mean
    /// there (kriging believer): the means are unchanged, the variances shrink around `u`.
    /// The normalisation and the score maps stay those of the evaluated samples.
    pub fn believe(&self, u: &[f64]) -> Result<Surrogates, GpError> {
        let processes = self
            .processes
            .iter()
            .map(|p| {
                let m = p.gp.predict(u).mean;
                Ok(Process {
                    target: p.target,
                    gp: p.gp.condition_on(u, m)?,
                })
            })
            .collect::<Result<_, GpError>>()?;
        Ok(Surrogates {
            mode: self.mode,
            processes,
            normalisation: self.normalisation.clone(),
            scores: self.scores.clone(),
            maps: self.maps.clone(),
            feasible: self.feasible.clone(),
            constraints: self.constraints.clone(),
        })
    }

    /// The best weighted total `w_h h + w_c c` among the training samples' scores: among the
    /// samples that meet the constraints as measured, or all of them when none does.
    pub fn best_total(&self, ratio: Ratio) -> f64 {
        self.candidate_samples()
            .map(|i| ratio.handling * self.scores[i].0 + ratio.comfort * self.scores[i].1)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The samples a "best sample" is chosen from: those that meet the constraints as
    /// measured, or all of them when none does.
    fn candidate_samples(&self) -> impl Iterator<Item = usize> + '_ {
        let any = self.feasible.contains(&true);
        (0..self.scores.len()).filter(move |&i| !any || self.feasible[i])
    }

    /// Probability under the surrogates that every constraint holds at `u` (the constraint
    /// processes taken as independent; 1 without constraints).
    pub fn probability_feasible(&self, u: &[f64]) -> f64 {
        self.constraint_predictions(u)
            .iter()
            .map(|c| c.probability_feasible)
            .product()
    }
}

/// Most rounds of the neighbouring-level search (each round tries two levels per discrete
/// parameter); it stops earlier as soon as a round improves nothing.
const LEVEL_SEARCH_ROUNDS: usize = 50;

/// One local optimisation of a scalarised surrogate objective over the box (or a level's
/// interval): quasi-Newton, stopped where the projected gradient is below 1e-9 (score units
/// per unit box) or the relative decrease below 1e-15.
fn local_minimum<F>(f: F, x0: &[f64], lo: &[f64], hi: &[f64]) -> Option<BoundedResult>
where
    F: FnMut(&[f64]) -> Option<(f64, Vec<f64>)>,
{
    minimize_lbfgsb(f, x0, lo, hi, &LOCAL_SEARCH)
}

/// The settings of [`local_minimum`].
pub(crate) const LOCAL_SEARCH: LbfgsbSettings = LbfgsbSettings {
    memory: 10,
    max_iter: 500,
    ftol: 1e-15,
    gtol: 1e-9,
    // The Tchebycheff objectives have a sharp ridge (their smoothed max): halving
    // stalled on it (docs/BENCHMARKS.md, 2026-12-18).
    line_search: LineSearch::Interpolating,
    restart_when_stalled: true,
    // A hundredth of the box: the continuations' starts are the neighbouring ratio's
    // optimum, and a unit first step jumped from it to another basin (the broken-front
    // test below).
    first_step: 0.01,
};

/// Rounds a relaxed optimum's discrete coordinates to levels: nearest level, then greedy
/// moves to a neighbouring level of one parameter while they lower `value`, then `polish`
/// re-optimises the continuous coordinates within bounds that pin the discrete ones.
fn round_to_levels(
    space: &Space,
    relaxed: &[f64],
    value: impl Fn(&[f64]) -> f64,
    polish: impl Fn(&[f64], &[f64], &[f64]) -> Option<Vec<f64>>,
) -> Vec<f64> {
    let mut u = space.snap(relaxed);
    let mut best = value(&u);
    for _ in 0..LEVEL_SEARCH_ROUNDS {
        let mut improved = false;
        for (k, dim) in space.dims().iter().enumerate() {
            let Some(l) = dim.level_count() else { continue };
            let step = 1.0 / l as f64;
            for cand in [u[k] - step, u[k] + step] {
                if !(0.0..=1.0).contains(&cand) {
                    continue;
                }
                let mut v = u.clone();
                v[k] = cand;
                let val = value(&v);
                if val < best {
                    (u, best, improved) = (v, val, true);
                }
            }
        }
        if !improved {
            break;
        }
    }
    let (mut lo, mut hi) = (vec![0.0; u.len()], vec![1.0; u.len()]);
    for (k, dim) in space.dims().iter().enumerate() {
        if dim.level_count().is_some() {
            (lo[k], hi[k]) = (u[k], u[k]);
        }
    }
    match polish(&u, &lo, &hi) {
        Some(p) if value(&p) <= best => p,
        _ => u,
    }
}

/// Inverse of the standard normal CDF, `Φ⁻¹(p)` (`-∞` at 0, `+∞` at 1): the number of sd a
/// constraint's mean keeps from its bound for confidence `p`.
pub fn normal_quantile(p: f64) -> f64 {
    // P. J. Acklam's rational approximation of the inverse normal CDF (relative error below
    // 1.15e-9 on (0, 1)): a central rational function on [0.02425, 0.97575], tail ones
    // in sqrt(-2 ln p) outside.
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const LOW: f64 = 0.024_25;
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Standard normal cumulative distribution, `Φ(z) = erfc(-z/√2)/2`, with erfc by the
/// Chebyshev fit of Numerical Recipes (3rd ed., §6.2.2, `erfccheb`-class accuracy: fractional
/// error below 1.2e-7 everywhere), ample for a probability reported to two decimals.
pub fn normal_cdf(z: f64) -> f64 {
    let x = -z / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * x.abs());
    let poly = -x * x - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc_abs = t * poly.exp();
    let erfc = if x >= 0.0 { erfc_abs } else { 2.0 - erfc_abs };
    0.5 * erfc
}

impl Surrogates {
    /// Probability under the surrogates that the weighted total at `u` exceeds the one at
    /// `baseline` (both unit-box points), using each process's posterior covariance between
    /// the two points; the processes are taken as independent.
    pub fn probability_better(&self, u: &[f64], baseline: &[f64], ratio: Ratio) -> f64 {
        let (mut mean, mut var) = (0.0, 0.0);
        for &(k, c) in &self.map(ScoreOf::Total(ratio)).terms {
            let gp = &self.processes[k].gp;
            let (a, b) = (gp.predict(u), gp.predict(baseline));
            mean += c * (a.mean - b.mean);
            var += c * c * (a.sd * a.sd + b.sd * b.sd - 2.0 * gp.covariance(u, baseline)).max(0.0);
        }
        if var <= 0.0 {
            return if mean > 0.0 {
                1.0
            } else if mean < 0.0 {
                0.0
            } else {
                0.5
            };
        }
        normal_cdf(mean / var.sqrt())
    }
}

/// A recommended setting for one ratio.
#[derive(Debug, Clone, PartialEq)]
pub struct Recommendation {
    /// The ratio.
    pub ratio: Ratio,
    /// The scalarisation that chose the point.
    pub method: Scalarisation,
    /// The utopia (Tchebycheff) or aspiration (achievement) point it measured from.
    pub reference: Option<(f64, f64)>,
    /// Recommended parameters in real units (the job's varied parameters, in order).
    pub params: Vec<f64>,
    /// Predicted scores.
    pub predicted: PredictedScores,
    /// The best evaluated sample for this ratio: its plan index and `(handling, comfort)`.
    pub best_sample: (usize, (f64, f64)),
    /// The simulator's scores at the recommended point, with the samples' normalisation.
    pub verified: Option<(f64, f64)>,
    /// Probability under the surrogates that the total beats the nominal point's.
    pub probability_better_than_baseline: f64,
    /// Each constraint at the recommended point: predicted, and the verification run's value.
    pub constraints: Vec<ConstraintOutcome>,
    /// Whether the surrogate means meet every constraint there (false when no point of the
    /// space does: then the point is the least infeasible one found).
    pub feasible_on_surrogate: bool,
}

/// A constraint at a recommended point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintOutcome {
    /// The surrogate's prediction of the constrained response.
    pub predicted: ConstraintPrediction,
    /// The verification run's value of the response, when there was one.
    pub verified_value: Option<f64>,
}

impl ConstraintOutcome {
    /// Whether the verification run broke the constraint (`None` without a run).
    pub fn verified_violated(&self) -> Option<bool> {
        self.verified_value
            .map(|v| self.predicted.constraint.margin(v) < 0.0)
    }
}

/// Scores of one run with the samples' normalisation.
pub fn verified_scores(
    sur: &Surrogates,
    obj: &ResolvedObjectives,
    responses: &[f64],
) -> (f64, f64) {
    obj.scores(&sur.normalisation, responses)
}

/// Runs the simulator at a real-unit point, returning its raw responses (`None` on failure).
pub type Evaluator<'a> = &'a dyn Fn(&[f64]) -> Option<Vec<f64>>;

/// How recommendations are computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecommendOptions {
    /// Seed of the optimiser starts.
    pub seed: u64,
    /// Scalarisation of the two scores.
    pub method: Scalarisation,
    /// Aspiration `(handling, comfort)` of the achievement scalarisation; `None` takes the
    /// nominal point's predicted scores.
    pub reference: Option<(f64, f64)>,
}

/// Builds the recommendation for each ratio. `evaluate` runs the simulator at a real-unit
/// point (returning raw responses) when the model is built in; `None` skips verification.
pub fn recommend(
    sur: &Surrogates,
    obj: &ResolvedObjectives,
    space: &Space,
    ev: &Evaluated,
    ratios: &[Ratio],
    how: RecommendOptions,
    evaluate: Option<Evaluator<'_>>,
) -> Vec<Recommendation> {
    let RecommendOptions {
        seed,
        method,
        reference,
    } = how;
    let baseline = space.to_unit(&space.centre());
    let reference = match method {
        Scalarisation::WeightedSum => None,
        Scalarisation::Tchebycheff => Some(sur.ideal(space, &ev.unit_x, seed.wrapping_add(500))),
        Scalarisation::Achievement => Some(reference.unwrap_or_else(|| {
            (
                sur.score(ScoreOf::Handling, &baseline).mean,
                sur.score(ScoreOf::Comfort, &baseline).mean,
            )
        })),
    };
    ratios
        .iter()
        .enumerate()
        .map(|(k, &ratio)| {
            let u = sur.optimise(
                space,
                method,
                reference,
                ratio,
                &ev.unit_x,
                8,
                seed.wrapping_add(k as u64),
            );
            let params = space.to_real(&u);
            let (bi, bs) = sur
                .candidate_samples()
                .map(|i| (i, sur.scores[i]))
                .max_by(|a, b| {
                    let ta = ratio.handling * a.1.0 + ratio.comfort * a.1.1;
                    let tb = ratio.handling * b.1.0 + ratio.comfort * b.1.1;
                    ta.total_cmp(&tb)
                })
                .expect("at least one sample");
            let raw = evaluate.and_then(|f| f(&params));
            let verified = raw.as_ref().map(|r| verified_scores(sur, obj, r));
            let constraints = sur
                .constraint_predictions(&u)
                .into_iter()
                .map(|predicted| ConstraintOutcome {
                    predicted,
                    verified_value: raw.as_ref().map(|r| r[predicted.constraint.response]),
                })
                .collect();
            // The nominal point (the paper's baseline): the centre of each range.
            let probability_better_than_baseline = sur.probability_better(&u, &baseline, ratio);
            Recommendation {
                ratio,
                method,
                reference,
                params,
                predicted: sur.predict(&u, ratio),
                best_sample: (ev.index[bi], bs),
                verified,
                probability_better_than_baseline,
                constraints,
                feasible_on_surrogate: sur.feasible_on_surrogate(&u),
            }
        })
        .collect()
}

/// Where a front point comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrontSource {
    /// An evaluated sample.
    Evaluated,
    /// A surrogate optimum from the ratio sweep.
    Predicted,
}

/// One point of the Pareto front.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontPoint {
    /// Evaluated or predicted.
    pub source: FrontSource,
    /// Plan index for evaluated points.
    pub sample_index: Option<usize>,
    /// Handling weight whose optimum this is, for predicted points.
    pub ratio_handling: Option<f64>,
    /// The scalarisation that found a predicted point.
    pub method: Option<Scalarisation>,
    /// Parameters in real units.
    pub params: Vec<f64>,
    /// Handling score (predicted mean for predicted points).
    pub handling: f64,
    /// Comfort score.
    pub comfort: f64,
}

/// Number of ratios in the dense sweep that traces the surrogate front.
pub const FRONT_SWEEP_RATIOS: usize = 51;

/// Random starts, beside the three best samples, of the first ratio of each front sweep.
pub const FRONT_FIRST_EXTRA_STARTS: usize = 4;

/// A stretch of the surrogate front between two adjacent sweep ratios that the weighted sum
/// jumps over: Tchebycheff finds non-dominated points there below the chord joining the two
/// weighted-sum optima, which no weighted sum can reach.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedSumGap {
    /// Handling weights of the two adjacent weighted-sum optima.
    pub ratio_handling: (f64, f64),
    /// Their `(handling, comfort)`.
    pub ends: ((f64, f64), (f64, f64)),
    /// Non-dominated Tchebycheff points strictly between them and below their chord.
    pub unsupported_points: usize,
}

/// The front of a job: points and the weighted sum's gaps.
#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    /// Evaluated and predicted non-dominated points.
    pub points: Vec<FrontPoint>,
    /// Stretches the weighted sum cannot reach.
    pub weighted_sum_gaps: Vec<WeightedSumGap>,
}

/// How far below the chord a point must lie to count as unreachable (score units; the
/// smoothed Tchebycheff optimum is accurate to about 4e-4).
pub const CHORD_TOLERANCE: f64 = 2e-3;

/// The non-dominated evaluated samples, and the non-dominated surrogate optima of a dense
/// sweep of handling weights 0, 0.02, ..., 1 by both the weighted sum and Tchebycheff, with
/// the stretches of the front that the weighted sum jumps over.
pub fn pareto_front(sur: &Surrogates, space: &Space, ev: &Evaluated, seed: u64) -> Front {
    // Only samples that meet the constraints (as measured) can be on the front.
    let feasible: Vec<usize> = (0..sur.scores.len()).filter(|&i| sur.feasible[i]).collect();
    let feasible_scores: Vec<(f64, f64)> = feasible.iter().map(|&i| sur.scores[i]).collect();
    let mut out: Vec<FrontPoint> = non_dominated(&feasible_scores)
        .into_iter()
        .map(|j| feasible[j])
        .map(|i| FrontPoint {
            source: FrontSource::Evaluated,
            sample_index: Some(ev.index[i]),
            ratio_handling: None,
            method: None,
            params: space.to_real(&ev.unit_x[i]),
            handling: sur.scores[i].0,
            comfort: sur.scores[i].1,
        })
        .collect();
    let ideal = sur.ideal(space, &ev.unit_x, seed.wrapping_add(900));
    // Each sweep is a continuation (docs/BENCHMARKS.md, 2026-12-17 and 2026-12-18): every
    // ratio starts from the previous ratio's optimum, which moves little between neighbours,
    // and from guards against a jump to another basin; the first ratio from the best three
    // samples and FRONT_FIRST_EXTRA_STARTS random points.
    let first_starts = |ratio: Ratio| {
        let mut starts = sur.best_samples(ratio, &ev.unit_x, 3);
        starts.extend(latin_hypercube(&LhsSettings {
            samples: FRONT_FIRST_EXTRA_STARTS,
            dims: ev.unit_x[0].len(),
            criterion: LhsCriterion::Random,
            iterations: 0,
            seed: seed.wrapping_add(1000),
        }));
        starts
    };
    let sweep = |method: Scalarisation,
                 next: &dyn Fn(Ratio, Vec<f64>) -> Vec<f64>|
     -> Vec<(f64, Vec<f64>, (f64, f64))> {
        let mut previous: Option<Vec<f64>> = None;
        let mut out = Vec::with_capacity(FRONT_SWEEP_RATIOS);
        for k in 0..FRONT_SWEEP_RATIOS {
            let w = k as f64 / (FRONT_SWEEP_RATIOS - 1) as f64;
            let ratio = Ratio {
                handling: w,
                comfort: 1.0 - w,
            };
            let u = match previous.take() {
                None => sur.optimise_from(space, method, Some(ideal), ratio, &first_starts(ratio)),
                Some(p) => next(ratio, p),
            };
            previous = Some(u.clone());
            let p = (
                sur.score(ScoreOf::Handling, &u).mean,
                sur.score(ScoreOf::Comfort, &u).mean,
            );
            out.push((w, u, p));
        }
        // A sweep optimum the surrogates call infeasible (no feasible point) is left out.
        out.retain(|(_, u, _)| sur.feasible_on_surrogate(u));
        out
    };
    // The weighted sum's guards are the best three samples at each ratio, always run: its
    // optimisations take a few evaluations each.
    let ws = sweep(Scalarisation::WeightedSum, &|ratio, previous| {
        let mut starts = sur.best_samples(ratio, &ev.unit_x, 3);
        starts.push(previous);
        sur.optimise_from(
            space,
            Scalarisation::WeightedSum,
            Some(ideal),
            ratio,
            &starts,
        )
    });
    // Tchebycheff's optimisations from anywhere but the previous optimum take about a hundred
    // evaluations (they follow the ridge of the smoothed max), so its guards run only where
    // they are needed: the samples and the weighted sum's optima (feasible first) whose
    // Tchebycheff distance at the ratio is already below that of the optimum found from the
    // previous one, the three lowest of them. Where the front is connected, the previous
    // optimum's continuation is the optimum and no guard runs.
    let pool: Vec<(bool, (f64, f64), &[f64])> = (0..sur.scores.len())
        .map(|i| (sur.feasible[i], sur.scores[i], ev.unit_x[i].as_slice()))
        .chain(ws.iter().map(|(_, u, p)| (true, *p, u.as_slice())))
        .collect();
    let any_feasible = pool.iter().any(|c| c.0);
    let tch = sweep(Scalarisation::Tchebycheff, &|ratio, previous| {
        let method = Scalarisation::Tchebycheff;
        let distance = |(h, c): (f64, f64)| {
            (ratio.handling * (ideal.0 - h)).max(ratio.comfort * (ideal.1 - c))
        };
        let mut optima =
            sur.relaxed_optima(method, Some(ideal), ratio, std::slice::from_ref(&previous));
        let reached = optima.first().map_or(f64::INFINITY, |(_, u)| {
            distance((
                sur.score(ScoreOf::Handling, u).mean,
                sur.score(ScoreOf::Comfort, u).mean,
            ))
        });
        let mut guards: Vec<&(bool, (f64, f64), &[f64])> = pool
            .iter()
            .filter(|c| (c.0 || !any_feasible) && distance(c.1) < reached)
            .collect();
        guards.sort_by(|a, b| distance(a.1).total_cmp(&distance(b.1)));
        let guards: Vec<Vec<f64>> = guards.iter().take(3).map(|c| c.2.to_vec()).collect();
        if !guards.is_empty() {
            optima.extend(sur.relaxed_optima(method, Some(ideal), ratio, &guards));
            optima.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let relaxed = optima.first().map_or(&previous, |o| &o.1);
        sur.to_levels(space, method, Some(ideal), ratio, relaxed)
    });
    let all: Vec<(f64, f64)> = ws.iter().chain(&tch).map(|s| s.2).collect();
    let front = non_dominated(&all);
    for &i in &front {
        let (method, (w, u, p)) = if i < ws.len() {
            (Scalarisation::WeightedSum, &ws[i])
        } else {
            (Scalarisation::Tchebycheff, &tch[i - ws.len()])
        };
        out.push(FrontPoint {
            source: FrontSource::Predicted,
            sample_index: None,
            ratio_handling: Some(*w),
            method: Some(method),
            params: space.to_real(u),
            handling: p.0,
            comfort: p.1,
        });
    }
    let front_tch: Vec<(f64, f64)> = front
        .iter()
        .filter(|&&i| i >= ws.len())
        .map(|&i| all[i])
        .collect();
    let mut weighted_sum_gaps = Vec::new();
    for pair in ws.windows(2) {
        let (a, b) = (pair[0].2, pair[1].2);
        let (lo, hi) = if a.0 <= b.0 { (a, b) } else { (b, a) };
        if hi.0 - lo.0 <= CHORD_TOLERANCE {
            continue;
        }
        let below = front_tch
            .iter()
            .filter(|p| {
                p.0 > lo.0 + CHORD_TOLERANCE
                    && p.0 < hi.0 - CHORD_TOLERANCE
                    && p.1 < lo.1 + (hi.1 - lo.1) * (p.0 - lo.0) / (hi.0 - lo.0) - CHORD_TOLERANCE
            })
            .count();
        if below > 0 {
            weighted_sum_gaps.push(WeightedSumGap {
                ratio_handling: (pair[0].0, pair[1].0),
                ends: (a, b),
                unsupported_points: below,
            });
        }
    }
    Front {
        points: out,
        weighted_sum_gaps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Objectives that maximise responses `a` (handling) and `b` (comfort) of `[a, b, s]`,
    /// subject to one constraint on `s`.
    fn maximise_a_and_b_subject_to(c: Constraint) -> ResolvedObjectives {
        use crate::core::score::Objectives;
        Objectives::maximising("a", "b", &["a", "b", "s"]).with_constraints(vec![c])
    }

    #[test]
    fn normal_quantile_inverts_the_tabulated_normal_cdf() {
        // Φ⁻¹ at the points of any statistics table (Abramowitz & Stegun 26.2.23 ff.; values to
        // 7 decimals), below Acklam's 1.15e-9 relative error plus the 7-decimal rounding.
        for (p, z) in [
            (0.5, 0.0),
            (0.8, 0.841_621_2),
            (0.9, 1.281_551_6),
            (0.95, 1.644_853_6),
            (0.975, 1.959_964_0),
            (0.99, 2.326_347_9),
            (0.999, 3.090_232_3),
            (0.01, -2.326_347_9),
            (0.001, -3.090_232_3),
        ] {
            assert!(
                (normal_quantile(p) - z).abs() < 1e-6,
                "{p}: {}",
                normal_quantile(p)
            );
        }
        // A round trip through Φ across both tails and the centre, within Φ's own 1.2e-7.
        for i in 1..1000 {
            let p = i as f64 / 1000.0;
            let back = normal_cdf(normal_quantile(p));
            assert!((back - p).abs() < 3e-7, "{p}: {back}");
        }
        assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(normal_quantile(1.0), f64::INFINITY);
    }

    #[test]
    fn a_confident_constraint_keeps_its_sd_multiple_inside_the_bound_and_costs_objective() {
        // One parameter u; both scores maximise u, so without the constraint the optimum is
        // u = 1. The constraint s = u + 0.25 sin(6u) <= 0.5 is sampled only at 0, 0.35, 0.7
        // and 1, so the process is unsure between them. A bound on the mean puts the point
        // where the mean reaches 0.5 (probability about ½); at 0.95 the point must keep
        // 1.645 sd from it: probability at least 0.95, a smaller u and a lower total.
        use crate::core::doe::Dimension;
        let xs = [0.0, 0.35, 0.7, 1.0];
        let s = |u: f64| u + 0.25 * (6.0 * u).sin();
        let ev = Evaluated {
            index: (0..xs.len()).collect(),
            unit_x: xs.iter().map(|x| vec![*x]).collect(),
            responses: xs.iter().map(|&x| vec![x, x, s(x)]).collect(),
        };
        let space = Space::new(vec![Dimension::linear("u", 0.0, 1.0)]).unwrap();
        let ratio = Ratio {
            handling: 0.5,
            comfort: 0.5,
        };
        let solve = |confidence: f64| {
            let obj = maximise_a_and_b_subject_to(Constraint {
                response: 2,
                bound: 0.5,
                upper: true,
                confidence,
            });
            let sur = fit_surrogates(
                &ev,
                &obj,
                &GpSettings::default(),
                SurrogateMode::PerResponse,
            )
            .unwrap();
            let u = sur.optimise(
                &space,
                Scalarisation::WeightedSum,
                None,
                ratio,
                &ev.unit_x,
                4,
                3,
            );
            let p = sur.constraint_predictions(&u)[0];
            assert!(sur.feasible_on_surrogate(&u), "{confidence}: {u:?} {p:?}");
            (u[0], p, sur.predict(&u, ratio).total.mean)
        };
        let (u_mean, p_mean, total_mean) = solve(0.5);
        let (u_95, p_95, total_95) = solve(0.95);
        // The mean bound: on it (the 1e-4-of-span tolerance; span of s is about 1).
        assert!(p_mean.margin.abs() < 2e-3, "{p_mean:?}");
        assert!(
            (p_mean.probability_feasible - 0.5).abs() < 0.05,
            "{p_mean:?}"
        );
        // The process is unsure there, or the test would not test anything.
        assert!(p_mean.value.sd > 5e-3, "{p_mean:?}");
        // 0.95: mean + 1.645 sd on the bound, hence P >= 0.95 (within the tolerance).
        assert!(p_95.margin_at_confidence > -2e-3, "{p_95:?}");
        assert!(p_95.probability_feasible > 0.94, "{p_95:?}");
        assert!(
            (p_95.margin - 1.644_853_6 * p_95.value.sd - p_95.margin_at_confidence).abs() < 1e-9
        );
        // Confidence costs objective: a smaller u and a lower predicted total.
        assert!(u_95 < u_mean - 1e-3, "{u_95} vs {u_mean}");
        assert!(total_95 < total_mean, "{total_95} vs {total_mean}");
    }

    #[test]
    fn normal_cdf_matches_tabulated_values() {
        // Φ(0) = 0.5, Φ(1) = 0.841344746, Φ(1.96) = 0.975002105, Φ(-3) = 0.001349898
        // (standard normal table, e.g. Abramowitz & Stegun 26.2); the fit is good to 1.2e-7.
        for (z, p) in [
            (0.0, 0.5),
            (1.0, 0.841_344_746),
            (1.96, 0.975_002_105),
            (-3.0, 0.001_349_898),
        ] {
            assert!(
                (normal_cdf(z) - p).abs() < 2e-7,
                "Φ({z}) = {}",
                normal_cdf(z)
            );
        }
    }

    /// 15 evenly spaced samples of u in [0, 1] with the responses `[u, (1 - u)²]`.
    fn u_and_square_samples() -> Evaluated {
        let unit_x: Vec<Vec<f64>> = (0..15).map(|i| vec![i as f64 / 14.0]).collect();
        let responses = unit_x
            .iter()
            .map(|u| vec![u[0], (1.0 - u[0]).powi(2)])
            .collect();
        Evaluated {
            index: (0..15).collect(),
            unit_x,
            responses,
        }
    }

    /// Surrogates of h = u, c = (1 - u)² on u in [0, 1]: a front c = (1 - h)² that bows
    /// towards the origin, so a weighted sum reaches only its two ends.
    fn concave_front() -> (Surrogates, ResolvedObjectives, Space, Evaluated) {
        use crate::core::doe::Dimension;
        use crate::core::score::Objectives;
        let ev = u_and_square_samples();
        let obj = Objectives::maximising("h", "c", &["h", "c"]);
        let sur =
            fit_surrogates(&ev, &obj, &GpSettings::default(), SurrogateMode::PerScore).unwrap();
        let space = Space::new(vec![Dimension::linear("u", 0.0, 1.0)]).unwrap();
        (sur, obj, space, ev)
    }

    #[test]
    fn per_response_scores_follow_the_predicted_responses_and_their_correlation() {
        // Responses a = u and b = (1 - u)²; handling maximises a, comfort minimises a and
        // maximises b. At 0.5:0.5 the a-terms cancel: total = 0.25 + 0.25 b_norm, so the
        // total's sd is a quarter of b's normalised sd, not the independent-scores value.
        use crate::core::score::{Objectives, Sense, Term};
        let ev = u_and_square_samples();
        let t = |r: &str, w, sense| Term {
            response: r.into(),
            weight: w,
            sense,
        };
        let obj = Objectives {
            handling: vec![t("a", 0.5, Sense::Maximize)],
            comfort: vec![t("a", 0.5, Sense::Minimize), t("b", 0.5, Sense::Maximize)],
        }
        .resolve(&["a", "b"])
        .unwrap();
        let sur = fit_surrogates(
            &ev,
            &obj,
            &GpSettings::default(),
            SurrogateMode::PerResponse,
        )
        .unwrap();
        assert_eq!(sur.processes.len(), 2);
        assert_eq!(sur.processes[0].target, Target::Response(0));
        let u = [0.3];
        // True scores at u = 0.3 (a and b normalise over [0, 1] exactly): handling 0.15,
        // comfort 0.5 (1 - 0.3) + 0.5 * 0.49 = 0.595; the processes interpolate smooth
        // functions from 15 points, so 1e-3 is ample.
        let h = sur.score(ScoreOf::Handling, &u);
        let c = sur.score(ScoreOf::Comfort, &u);
        assert!((h.mean - 0.15).abs() < 1e-3, "{h:?}");
        assert!((c.mean - 0.595).abs() < 1e-3, "{c:?}");
        let half = Ratio {
            handling: 0.5,
            comfort: 0.5,
        };
        let total = sur.score(ScoreOf::Total(half), &u);
        assert!((total.mean - 0.5 * (h.mean + c.mean)).abs() < 1e-12);
        let b_sd = sur.processes[1].gp.predict(&u).sd;
        assert!(
            (total.sd - 0.25 * b_sd).abs() < 1e-12,
            "{total:?} vs {b_sd}"
        );
        // The per-score mode fits the scores themselves and predicts them as well.
        let per_score =
            fit_surrogates(&ev, &obj, &GpSettings::default(), SurrogateMode::PerScore).unwrap();
        assert!((per_score.score(ScoreOf::Comfort, &u).mean - 0.595).abs() < 1e-3);

        // Rebuilding from the stored hyperparameters reproduces every prediction, whatever
        // the mean and noise models.
        let settings = GpSettings {
            mean: crate::core::gp::MeanFunction::Linear,
            noise: crate::core::gp::Noise::Estimated,
            ..GpSettings::default()
        };
        for mode in [SurrogateMode::PerScore, SurrogateMode::PerResponse] {
            let fitted = fit_surrogates(&ev, &obj, &settings, mode).unwrap();
            let hyper: Vec<_> = fitted
                .processes
                .iter()
                .map(|p| p.gp.hyperparameters())
                .collect();
            let rebuilt = rebuild_surrogates(&ev, &obj, mode, &hyper).unwrap();
            for v in [0.05, 0.37, 0.81] {
                let (a, b) = (
                    fitted.score(ScoreOf::Total(half), &[v]),
                    rebuilt.score(ScoreOf::Total(half), &[v]),
                );
                assert!((a.mean - b.mean).abs() < 1e-12 && (a.sd - b.sd).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn a_constrained_recommendation_sits_on_the_bound_where_the_analytic_optimum_is() {
        // Responses a = u0, b = u1, s = u0 + u1 on a 5 x 5 grid of the unit square. Handling
        // maximises a, comfort maximises b; subject to s <= 1.2 the 0.8:0.2 weighted sum is
        // maximised at (1, 0.2) (the larger weight takes all of its budget), and subject to
        // s >= 0.5 the 0.2:0.8 sum stays at its unconstrained optimum (1, 1). The responses
        // are linear, so the processes reproduce them closely; 0.02 allows for the GP's
        // error between grid points and the penalty's residual violation.
        use crate::core::doe::Dimension;
        let unit_x: Vec<Vec<f64>> = (0..25)
            .map(|i| vec![(i % 5) as f64 / 4.0, (i / 5) as f64 / 4.0])
            .collect();
        let responses: Vec<Vec<f64>> = unit_x
            .iter()
            .map(|u| vec![u[0], u[1], u[0] + u[1]])
            .collect();
        let ev = Evaluated {
            index: (0..25).collect(),
            unit_x,
            responses,
        };
        let obj = maximise_a_and_b_subject_to(Constraint {
            response: 2,
            bound: 1.2,
            upper: true,
            confidence: 0.5,
        });
        let space = Space::new(vec![
            Dimension::linear("u0", 0.0, 1.0),
            Dimension::linear("u1", 0.0, 1.0),
        ])
        .unwrap();
        for mode in [SurrogateMode::PerScore, SurrogateMode::PerResponse] {
            let sur = fit_surrogates(&ev, &obj, &GpSettings::default(), mode).unwrap();
            assert!(sur.is_constrained());
            let simulate = |x: &[f64]| Some(vec![x[0], x[1], x[0] + x[1]]);
            let recs = recommend(
                &sur,
                &obj,
                &space,
                &ev,
                &[Ratio {
                    handling: 0.8,
                    comfort: 0.2,
                }],
                RecommendOptions {
                    seed: 7,
                    method: Scalarisation::WeightedSum,
                    reference: None,
                },
                Some(&simulate),
            );
            let r = &recs[0];
            assert!(
                (r.params[0] - 1.0).abs() < 0.02 && (r.params[1] - 0.2).abs() < 0.02,
                "{mode:?}: {:?}",
                r.params
            );
            let c = r.constraints[0];
            assert!(
                c.predicted.margin > -0.02 && c.predicted.margin < 0.02,
                "{c:?}"
            );
            assert!((c.verified_value.unwrap() - (r.params[0] + r.params[1])).abs() < 1e-12);
            // The best sample is the best feasible one: (1, 0) (total 0.8), not (1, 1).
            assert_eq!(r.best_sample.0, 4, "{:?}", r.best_sample);
            // Every front point meets the constraint: samples as measured, predicted points
            // on the surrogate within its tolerance.
            let front = pareto_front(&sur, &space, &ev, 3);
            assert!(
                front
                    .points
                    .iter()
                    .any(|p| p.source == FrontSource::Predicted)
            );
            for p in &front.points {
                assert!(p.params[0] + p.params[1] <= 1.2 + 0.02, "{p:?}");
            }
        }
        // A lower bound that the unconstrained optimum already meets changes nothing.
        let loose = maximise_a_and_b_subject_to(Constraint {
            response: 2,
            bound: 0.5,
            upper: false,
            confidence: 0.5,
        });
        let sur =
            fit_surrogates(&ev, &loose, &GpSettings::default(), SurrogateMode::PerScore).unwrap();
        let u = sur.optimise(
            &space,
            Scalarisation::WeightedSum,
            None,
            Ratio {
                handling: 0.2,
                comfort: 0.8,
            },
            &ev.unit_x,
            4,
            1,
        );
        assert!(u[0] > 0.98 && u[1] > 0.98, "{u:?}");
        let p = sur.constraint_predictions(&u)[0];
        assert!(p.margin > 1.4 && p.probability_feasible > 0.99, "{p:?}");
    }

    /// Surrogates of `responses(u) = [h, c]` from `n` evenly spaced samples of u in [0, 1], with
    /// both maximised.
    fn one_parameter_front(
        n: usize,
        responses: impl Fn(f64) -> [f64; 2],
    ) -> (Surrogates, Space, Evaluated) {
        use crate::core::doe::Dimension;
        use crate::core::score::Objectives;
        let unit_x: Vec<Vec<f64>> = (0..n).map(|i| vec![i as f64 / (n - 1) as f64]).collect();
        let responses = unit_x.iter().map(|u| responses(u[0]).to_vec()).collect();
        let ev = Evaluated {
            index: (0..n).collect(),
            unit_x,
            responses,
        };
        let obj = Objectives::maximising("h", "c", &["h", "c"]);
        let sur =
            fit_surrogates(&ev, &obj, &GpSettings::default(), SurrogateMode::PerScore).unwrap();
        let space = Space::new(vec![Dimension::linear("u", 0.0, 1.0)]).unwrap();
        (sur, space, ev)
    }

    /// Checks that the front of one-parameter surrogates holds, at every sweep ratio, a
    /// Tchebycheff point as close to the utopia point as the surrogates' best, and returns
    /// that best's parameter at each ratio.
    fn assert_the_front_holds_every_tchebycheff_optimum(
        sur: &Surrogates,
        space: &Space,
        ev: &Evaluated,
        seed: u64,
    ) -> Vec<f64> {
        let front = pareto_front(sur, space, ev, seed);
        // The reference: the surrogates' means on a grid of 10 001 points (spacing 1e-4; the
        // means' slopes are O(1), so the grid's best is within 1e-4 of the optimum).
        let ideal = sur.ideal(space, &ev.unit_x, seed.wrapping_add(900));
        let grid: Vec<(f64, f64)> = (0..=10_000)
            .map(|i| {
                let u = [i as f64 / 10_000.0];
                (
                    sur.score(ScoreOf::Handling, &u).mean,
                    sur.score(ScoreOf::Comfort, &u).mean,
                )
            })
            .collect();
        let mut optima = Vec::with_capacity(FRONT_SWEEP_RATIOS);
        for k in 0..FRONT_SWEEP_RATIOS {
            let w = k as f64 / (FRONT_SWEEP_RATIOS - 1) as f64;
            let distance = |(h, c): (f64, f64)| (w * (ideal.0 - h)).max((1.0 - w) * (ideal.1 - c));
            let (best_u, best) = grid
                .iter()
                .enumerate()
                .map(|(i, &p)| (i as f64 / 10_000.0, distance(p)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            optima.push(best_u);
            let found = front
                .points
                .iter()
                .filter(|p| p.method == Some(Scalarisation::Tchebycheff))
                .map(|p| distance((p.handling, p.comfort)))
                .fold(f64::INFINITY, f64::min);
            // The sweep optimises the log-sum-exp smoothing of the max, within ln 2 / 2000 =
            // 3.5e-4 of it, plus the augmentation's 1e-3 of the sum: 2e-3 covers both.
            assert!(
                found <= best + 2e-3,
                "ratio {w}: the front's Tchebycheff points' best distance {found} against {best} at u = {best_u}"
            );
        }
        optima
    }

    #[test]
    fn the_front_holds_the_tchebycheff_optimum_of_every_sweep_ratio_where_the_front_is_broken() {
        // h = u and c = 1 - u + 0.25 sin(4πu) on [0, 1]: c rises twice as h grows, so the
        // front is in pieces and the Tchebycheff optimum jumps from one to the next as the
        // ratio moves. The sweep must land on the global optimum at every ratio, neither
        // jumping early (a unit first step from the previous optimum did, at 0.82) nor
        // staying on a piece after the optimum has left it.
        let (sur, space, ev) = one_parameter_front(25, |u| {
            [u, 1.0 - u + 0.25 * (4.0 * std::f64::consts::PI * u).sin()]
        });
        let optima = assert_the_front_holds_every_tchebycheff_optimum(&sur, &space, &ev, 3);
        // The case tests what it says: the optimum does jump between pieces.
        assert!(
            optima.windows(2).any(|p| (p[1] - p[0]).abs() > 0.1),
            "the global optimum never jumped: {optima:?}"
        );
    }

    #[test]
    fn the_tchebycheff_sweep_leaves_a_basin_the_front_has_left_from_a_sample_in_the_new_one() {
        // h = (u - 0.6)² and c = (u - 0.35)² on [0, 1]: both fall as u leaves either end, so
        // each end is a basin of its own and the front is the two ends, u = 1 (comfort: c is
        // largest there) and u = 0 (handling). Normalised over the samples, u = 1 scores
        // about (0.44, 1) and u = 0 about (1, 0.29), so from the utopia point (1, 1) + 1e-3
        // the Tchebycheff distance is 0.557 w at u = 1 and 0.711 (1 - w) at u = 0: the
        // optimum is u = 1 up to w = 0.56 and u = 0 from 0.58. The sweep starts at u = 1
        // (w = 0) and its continuation never leaves it, since the projected gradient there
        // is zero for every w; only a guard, the sample at u = 0, whose distance is below the
        // continuation's from 0.58, reaches the other end. With the guards switched off (none
        // taken) the front stayed at u = 1 and the check failed at ratio 0.58, distance 0.3231
        // against 0.2988 at u = 0 (the broken-front test above still passed).
        let (sur, space, ev) = one_parameter_front(25, |u| [(u - 0.6).powi(2), (u - 0.35).powi(2)]);
        let optima = assert_the_front_holds_every_tchebycheff_optimum(&sur, &space, &ev, 3);
        // The case tests what it says: the optimum is at u = 1 at the first ratio and at
        // u = 0 at the last.
        assert!(
            optima[0] > 0.99 && optima[FRONT_SWEEP_RATIOS - 1] < 0.01,
            "{optima:?}"
        );
    }

    #[test]
    fn tchebycheff_reaches_a_concave_stretch_of_the_front_that_the_weighted_sum_cannot() {
        let (sur, obj, space, ev) = concave_front();
        let half = [Ratio {
            handling: 0.5,
            comfort: 0.5,
        }];
        let ws = recommend(
            &sur,
            &obj,
            &space,
            &ev,
            &half,
            RecommendOptions {
                seed: 1,
                method: Scalarisation::WeightedSum,
                reference: None,
            },
            None,
        );
        let tch = recommend(
            &sur,
            &obj,
            &space,
            &ev,
            &half,
            RecommendOptions {
                seed: 1,
                method: Scalarisation::Tchebycheff,
                reference: None,
            },
            None,
        );
        // The achievement scalarisation from the aspiration (0.6, 0.05) with equal weights
        // balances 0.6 - u = 0.05 - (1 - u)², i.e. u = (3 - √2.8)/2 ≈ 0.663, a point that
        // dominates the aspiration, where Tchebycheff from the utopia point stops at 0.382.
        let ach = recommend(
            &sur,
            &obj,
            &space,
            &ev,
            &half,
            RecommendOptions {
                seed: 1,
                method: Scalarisation::Achievement,
                reference: Some((0.6, 0.05)),
            },
            None,
        );
        let u_ach = ach[0].params[0];
        assert!((u_ach - 0.663).abs() < 0.03, "achievement at u = {u_ach}");
        assert!(ach[0].predicted.handling.mean >= 0.6 && ach[0].predicted.comfort.mean >= 0.05);
        assert_eq!(ach[0].reference, Some((0.6, 0.05)));
        let u_ws = ws[0].params[0];
        let u_tch = tch[0].params[0];
        // The weighted sum ends at a corner; Tchebycheff with equal weights balances
        // u = (1 - u)², i.e. u = (3 - √5)/2 ≈ 0.382 (up to the surrogate's error).
        assert!(!(0.05..=0.95).contains(&u_ws), "weighted sum at u = {u_ws}");
        assert!((u_tch - 0.382).abs() < 0.03, "Tchebycheff at u = {u_tch}");
        let front = pareto_front(&sur, &space, &ev, 1);
        assert!(
            !front.weighted_sum_gaps.is_empty(),
            "the gap between the corners is reported"
        );
        assert!(
            front
                .weighted_sum_gaps
                .iter()
                .all(|g| g.unsupported_points > 0)
        );
    }
}
