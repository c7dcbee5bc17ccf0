//! The fitting phase: turns stored samples into surrogates, recommendations and a front, and
//! their stored JSON form (the shapes `openapi.yaml` documents).

use serde_json::Value;

use super::bodies;
use super::job::RunError;
use super::spec::{JobSpec, MIN_SAMPLES, RatioSpec, min_fit_samples};
use crate::core::gp::{
    Gp, GpSettings, Hyperparameters, MeanFunction, ModelSelection, Noise, SELECTION_CRITERION,
    SensitivityDesign, SensitivitySettings, sensitivity_with,
};
use crate::core::names::Named;
use crate::core::score::ResolvedObjectives;
use crate::core::study::{
    self, Evaluated, FrontSource, Process, Ratio, Recommendation, Scalarisation, SurrogateMode,
    Surrogates, Target,
};
use crate::store::{Db, FitResults, RatioBody};

/// What every score is measured in.
pub const SCORE_UNIT: &str = "dimensionless: weighted sum of responses min-max normalised over the job's evaluated samples (1 = best sample on every term)";
/// Initial nugget for deterministic simulations, relative to the process variance.
pub const SIMULATION_NUGGET: f64 = crate::core::gp::fit::DEFAULT_JITTER;
/// Nugget for measured (noisy) data of external jobs, relative to the process variance: the
/// largest the fit allows, so the process smooths rather than interpolates the measurements.
pub const MEASUREMENT_NUGGET: f64 = crate::core::gp::fit::MAX_NUGGET;
/// LOO Q2 below which a surrogate is flagged as not supported by its data.
pub const MIN_SUPPORTED_Q2: f64 = 0.5;
/// Relative spread (range over the largest magnitude) below which training values are
/// considered constant.
pub const MIN_RELATIVE_SPREAD: f64 = 1e-6;

fn load(db: &Db, id: i64, spec: &JobSpec) -> Result<(Evaluated, ResolvedObjectives), RunError> {
    let declared = spec.responses();
    let names: Vec<&str> = declared.iter().map(|r| r.name.as_str()).collect();
    let mut ev = Evaluated {
        index: Vec::new(),
        unit_x: Vec::new(),
        responses: Vec::new(),
    };
    for s in db.samples(id, Some("done"))? {
        let Some(row) = response_row(&names, &s) else {
            continue;
        };
        ev.index.push(s.index as usize);
        ev.unit_x.push(s.unit);
        ev.responses.push(row);
    }
    // Built-in jobs keep the historical minimum of three; external ones also need one more
    // sample than parameters before they are fitted.
    let min = if spec.is_external() {
        min_fit_samples(spec.parameters.len())
    } else {
        MIN_SAMPLES as usize
    };
    if ev.index.len() < min {
        return Err(RunError::NotReady(format!(
            "only {} samples were evaluated successfully; surrogates over {} parameters need at least {min}",
            ev.index.len(),
            spec.parameters.len()
        )));
    }
    Ok((ev, resolved_objectives(spec, &names)?))
}

/// A sample's raw responses in the order of `names`; `None` when one is missing.
pub(crate) fn response_row(names: &[&str], s: &crate::store::SampleRow) -> Option<Vec<f64>> {
    names
        .iter()
        .map(|n| s.responses.iter().find(|r| r.name == *n).map(|r| r.value))
        .collect()
}

/// The job's objectives and constraints against its responses `names` (in the fit's order).
pub(crate) fn resolved_objectives(
    spec: &JobSpec,
    names: &[&str],
) -> Result<ResolvedObjectives, RunError> {
    let constraints = spec
        .core_constraints(names)
        .map_err(|r| RunError::BadSpec(format!("unknown constrained response {r}")))?;
    Ok(spec
        .objectives()
        .resolve(names)
        .map_err(|r| RunError::BadSpec(format!("unknown response {r}")))?
        .with_constraints(constraints))
}

/// Runs the built-in model at a point, for verification; external jobs cannot be run, and
/// simulator commands are not (see [`COMMAND_VERIFICATION_NOTE`]).
fn evaluator(spec: &JobSpec) -> Option<impl Fn(&[f64]) -> Option<Vec<f64>> + '_> {
    (!spec.is_external() && !spec.is_command()).then_some(move |p: &[f64]| spec.evaluate(p).ok())
}

/// Why recommendations of a simulator-command job carry no verification run.
pub const COMMAND_VERIFICATION_NOTE: &str = "simulator command: sprung does not run the command at recommended settings (each run may take up to the configured timeout, and recommendations for new ratios are computed while an HTTP request waits); run the recommended setting with the simulator before trusting it (baseline and improvement are null for the same reason)";

/// The one place that chooses the Gaussian-process settings of a job.
///
/// Built-in models are deterministic simulations: a tiny nugget, so the process interpolates.
/// External jobs are measurements and noisy: they estimate a noise variance by maximum
/// likelihood by default (`JobSpec::noise`), and a job that asks for fixed noise on measured
/// data gets the larger `MEASUREMENT_NUGGET`.
pub fn gp_settings(spec: &JobSpec) -> GpSettings {
    GpSettings {
        kernel: spec.kernel(),
        choose: spec.model_choice(),
        starts: spec.starts as usize,
        seed: spec.seed ^ 0x5eed_5eed,
        nugget: if spec.is_external() {
            MEASUREMENT_NUGGET
        } else {
            SIMULATION_NUGGET
        },
        max_iter: 200,
        noise: spec.noise(),
        mean: spec.mean_function(),
    }
}

/// The automatic model choice as stored and served: the criterion, the chosen model and the
/// runner-up with their criterion values, and every candidate tried.
pub fn selection_json(sel: &ModelSelection) -> Value {
    bodies::to_json(&model_selection(sel))
}

fn model_selection(sel: &ModelSelection) -> bodies::ModelSelection {
    let one = |c: &crate::core::gp::CandidateScore| bodies::ModelCandidate {
        kernel: c.kernel.name(),
        mean_function: c.mean.name(),
        loo_log_predictive_density: c.loo_log_density,
        log_marginal_likelihood: c.log_marginal_likelihood,
        gain_over_reference: c.gain_over_reference,
        gain_standard_error: c.gain_standard_error,
        cv_gain_over_reference: c.cv_gain_over_reference,
        cv_gain_standard_error: c.cv_gain_standard_error,
        cv_standardised_rms: c.cv_standardised_rms,
    };
    let best = &sel.candidates[sel.best_by_criterion];
    bodies::ModelSelection {
        criterion: SELECTION_CRITERION,
        criterion_description: "mean leave-one-out log predictive density per training point, of the standardised outputs, with the hyperparameters re-estimated without each point up to 40 points and in closed form above; higher is better",
        chosen: one(&sel.candidates[sel.chosen]),
        runner_up: sel.runner_up.map(|i| one(&sel.candidates[i])),
        candidates: sel.candidates.iter().map(one).collect(),
        selected_on_samples: sel.selected_on_samples,
        guard: bodies::SelectionGuard {
            rule: crate::core::gp::SELECTION_GUARD,
            description: "a riskier candidate than the reference (the first candidate), that is a smoother kernel, a product form of another smoothness or a linear mean, replaces it only when its gain in LOO log predictive density over it (mean of the paired per-point differences) exceeds threshold_standard_errors standard errors of that mean (a one-sided paired t test at 5 %), and the same holds for the held-out log densities of a cross-validation with cv_folds folds in which both models are refitted without each fold, with held-out standardised residuals of rms at most cv_rms_limit (or the reference's, if larger); a rougher kernel (Matérn 3/2) needs only a positive gain in that cross-validation, and the other form of the reference's kernel (the product Matérn 5/2 beside Matérn 5/2) a gain there of more than one standard error",
            threshold_standard_errors: sel.guard_threshold,
            reference: sel.reference.map(|i| one(&sel.candidates[i])),
            best_by_criterion: one(best),
            gain: best.gain_over_reference,
            standard_error: best.gain_standard_error,
            decided: sel.chosen != sel.best_by_criterion,
            kept_reference: sel.guard_kept_reference,
            refitted_loo: sel.refitted_loo,
            refitted_cv: sel.refitted_cv,
            cv_folds: crate::core::gp::GUARD_CV_FOLDS,
            cv_rms_limit: crate::core::gp::GUARD_CV_RMS_LIMIT,
        },
    }
}

/// A process's stored name (a score's or a response's), whether it is a score, and its unit.
fn target_label(spec: &JobSpec, target: Target) -> (String, &'static str, String) {
    match target {
        Target::Handling => ("handling".into(), "score", SCORE_UNIT.into()),
        Target::Comfort => ("comfort".into(), "score", SCORE_UNIT.into()),
        Target::Response(k) => {
            let r = &spec.responses()[k];
            (r.name.clone(), "response", r.unit.clone())
        }
    }
}

fn surrogate_json(
    spec: &JobSpec,
    process: &Process,
    ev: &Evaluated,
    observed: &[f64],
    design: &SensitivityDesign,
) -> Value {
    let gp = &process.gp;
    let (objective, kind, unit) = target_label(spec, process.target);
    let d = gp.diagnostics();
    let loo = gp.loo();
    let warnings = support_warnings(spec.parameters.len(), observed, d.loo_q2);
    let body = bodies::Surrogate {
        objective,
        target: kind,
        surrogate_mode: spec.surrogate_mode().name(),
        kernel: gp.kernel().name(),
        model_selection: gp.selection().map(model_selection),
        variance_calibration: gp.selection().map(|sel| bodies::VarianceCalibration {
            method: "refitted_cross_validation",
            cv_folds: crate::core::gp::GUARD_CV_FOLDS,
            cv_standardised_rms: sel.calibration.cv_standardised_rms,
            variance_factor: sel.calibration.variance_factor,
        }),
        mean_function: gp.mean_function().name(),
        mean_function_description: match gp.mean_function() {
            MeanFunction::Constant => "constant, estimated by generalised least squares",
            MeanFunction::Linear => {
                "linear in the unit-box inputs, estimated by generalised least squares"
            }
        },
        mean_coefficients: gp.mean_coefficients(),
        noise: gp.noise().name(),
        noise_variance: gp.noise_variance(),
        noise_variance_unit: format!("({unit})²"),
        n_samples: d.n_samples,
        inputs: spec.parameters.iter().map(|p| p.name.clone()).collect(),
        length_scales_unit_box: gp.length_scales().to_vec(),
        nugget: gp.nugget(),
        nugget_raised_from: gp.nugget_raised_from(),
        process_variance: gp.process_variance(),
        mean_constant: gp.mean_constant(),
        output_unit: unit,
        sensitivity: sensitivity_of(spec, gp, design),
        diagnostics: bodies::Diagnostics {
            loo_q2: d.loo_q2,
            loo_rmse: d.loo_rmse,
            loo_max_abs_error: d.loo_max_abs_error,
            loo_coverage_95: d.loo_coverage_95,
            variance_adequacy: d.variance_adequacy,
            log_marginal_likelihood: d.log_marginal_likelihood,
            supported: warnings.is_empty(),
            warnings,
            loo: ev
                .index
                .iter()
                .zip(&loo)
                .zip(observed)
                .zip(&d.loo_standardised_residuals)
                .map(|(((i, (e, sd)), y), z)| bodies::LooPoint {
                    sample_index: *i,
                    observed: *y,
                    predicted: y - e,
                    sd: *sd,
                    standardised_residual: *z,
                })
                .collect(),
        },
    };
    bodies::to_json(&body)
}

/// What the served indices are, in one sentence.
pub const SENSITIVITY_METHOD: &str = "variance-based (Sobol) indices of the surrogate's posterior mean over the parameter box, each parameter uniform on its unit-box coordinate (over its levels when discrete) and independent: first order by Saltelli's 2010 pick-freeze estimator, total by Jansen's; sd = the surrogate's uncertainty (the same estimators over joint posterior sample paths) and the Monte Carlo error (a bootstrap over the base rows) combined; main effects = the posterior mean of the process averaged over the other parameters with one held at each grid value, band = ±1.96 posterior sd of that average";

/// The sensitivity analysis's designs for a job's processes of `n` training points (seeded
/// from the job's seed, so a refit gives the same numbers; the same for all its surrogates).
fn sensitivity_design(spec: &JobSpec, n: usize) -> SensitivityDesign {
    let space = spec.space();
    let levels: Vec<Option<usize>> = space.dims().iter().map(|d| d.level_count()).collect();
    SensitivityDesign::new(
        spec.parameters.len(),
        n,
        &levels,
        &SensitivitySettings {
            seed: spec.seed ^ 0x50b0_1000,
            ..SensitivitySettings::default()
        },
    )
}

/// Sobol indices and main effects of a process over the job's parameter box, on the job's
/// [`sensitivity_design`], as stored and served: the shape the job page plots
/// (`ui/js/pages/job.js`, `drawSensitivity`).
fn sensitivity_of(spec: &JobSpec, gp: &Gp, design: &SensitivityDesign) -> bodies::Sensitivity {
    let space = spec.space();
    let s = sensitivity_with(gp, design);
    bodies::Sensitivity {
        method: SENSITIVITY_METHOD,
        inputs: spec.parameters.iter().map(|p| p.name.clone()).collect(),
        first_order: s.first_order,
        first_order_sd: s.first_order_sd,
        total: s.total,
        total_sd: s.total_sd,
        variance: s.variance,
        base_rows: s.base_rows,
        main_effects: s
            .main_effects
            .iter()
            .zip(space.dims())
            .zip(&spec.parameters)
            .map(|((m, dim), p)| bodies::MainEffect {
                input: p.name.clone(),
                unit: p.unit.clone(),
                x: m.x.iter().map(|u| dim.to_real(*u)).collect(),
                x_unit_box: m.x.clone(),
                mean: m.mean.clone(),
                lo: m.lo.clone(),
                hi: m.hi.clone(),
            })
            .collect(),
    }
}

/// Why the data may not support a fit: too few samples for the parameters, training values that
/// barely vary, or a leave-one-out Q2 below [`MIN_SUPPORTED_Q2`]. Empty when none applies.
pub fn support_warnings(parameters: usize, observed: &[f64], loo_q2: f64) -> Vec<String> {
    let mut out = Vec::new();
    let n = observed.len();
    let enough = 2 * parameters + 1;
    if n < enough {
        out.push(format!(
            "too few samples: {n} for {parameters} parameters; at least {enough} (2 per parameter + 1) are needed before the surrogate can be trusted"
        ));
    }
    let (lo, hi) = observed
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
            (a.min(y), b.max(y))
        });
    let scale = lo.abs().max(hi.abs());
    if n > 0 && (hi - lo) <= MIN_RELATIVE_SPREAD * scale.max(f64::MIN_POSITIVE) {
        out.push(format!(
            "the training values barely vary (from {lo} to {hi}): the samples cannot tell the settings apart"
        ));
    }
    if loo_q2.is_nan() || loo_q2 < MIN_SUPPORTED_Q2 {
        out.push(format!(
            "leave-one-out Q2 is {loo_q2:.3}, below {MIN_SUPPORTED_Q2}: the surrogate predicts left-out samples poorly"
        ));
    }
    out
}

fn parameter_values(spec: &JobSpec, values: &[f64]) -> Vec<bodies::ParameterValue> {
    spec.parameters
        .iter()
        .zip(values)
        .map(|(p, v)| bodies::ParameterValue {
            name: p.name.clone(),
            value: *v,
            unit: p.unit.clone(),
        })
        .collect()
}

fn pct(new: f64, old: f64) -> Option<f64> {
    (old.abs() > 0.0).then(|| 100.0 * (new - old) / old.abs())
}

/// Scores of the nominal point (the paper's baseline: the middle of each range).
fn baseline(
    spec: &JobSpec,
    sur: &Surrogates,
    obj: &ResolvedObjectives,
) -> Option<(Vec<f64>, (f64, f64))> {
    if spec.is_external() || spec.is_command() {
        return None;
    }
    let centre = spec.space().centre();
    let responses = spec.evaluate(&centre).ok()?;
    Some((centre, study::verified_scores(sur, obj, &responses)))
}

/// Each constraint at a recommendation: bound, predicted value with its sd and margin, the
/// probability it holds, and what the verification run measured.
fn constraints_at(spec: &JobSpec, r: &Recommendation) -> Vec<bodies::ConstraintAtPoint> {
    let responses = spec.responses();
    r.constraints
        .iter()
        .map(|c| {
            let p = c.predicted;
            let name = &responses[p.constraint.response];
            bodies::ConstraintAtPoint {
                response: name.name.clone(),
                unit: name.unit.clone(),
                bound: if p.constraint.upper { "max" } else { "min" },
                value: p.constraint.bound,
                predicted: prediction(p.value),
                predicted_margin: p.margin,
                probability_satisfied: p.probability_feasible,
                confidence: p.constraint.confidence,
                margin_at_confidence: p.margin_at_confidence,
                verified_value: c.verified_value,
                verified_violated: c.verified_violated(),
            }
        })
        .collect()
}

fn prediction(x: crate::core::gp::Prediction) -> bodies::Prediction {
    bodies::Prediction {
        mean: x.mean,
        sd: x.sd,
    }
}

fn recommendation_json(
    spec: &JobSpec,
    r: &Recommendation,
    base: &Option<(Vec<f64>, (f64, f64))>,
    n_samples: usize,
) -> Value {
    let total = |s: (f64, f64)| r.ratio.handling * s.0 + r.ratio.comfort * s.1;
    let scores = |s: (f64, f64)| bodies::Scores {
        handling: s.0,
        comfort: s.1,
        total: total(s),
    };
    let baseline = base.as_ref().map(|(x, s)| bodies::Baseline {
        parameters: parameter_values(spec, x),
        handling: s.0,
        comfort: s.1,
        total: total(*s),
    });
    let improvement = base.as_ref().map(|(_, s)| {
        let b = total(*s);
        bodies::Improvement {
            predicted_total_percent: pct(r.predicted.total.mean, b),
            verified_total_percent: r.verified.and_then(|v| pct(total(v), b)),
            verified_handling_percent: r.verified.and_then(|v| pct(v.0, s.0)),
            verified_comfort_percent: r.verified.and_then(|v| pct(v.1, s.1)),
        }
    });
    let body = bodies::Recommendation {
        ratio: bodies::Ratio {
            handling: r.ratio.handling,
            comfort: r.ratio.comfort,
        },
        method: r.method.name(),
        method_description: match r.method {
            Scalarisation::WeightedSum => {
                "weighted sum of the surrogate means, maximised by multi-start spectral projected gradient within the bounds"
            }
            Scalarisation::Tchebycheff => {
                "augmented Tchebycheff distance of the surrogate means to the utopia point, minimised by multi-start spectral projected gradient within the bounds"
            }
            Scalarisation::Achievement => {
                "augmented achievement scalarisation: weighted max-distance of the surrogate means to the aspiration point (reference_point), minimised by multi-start spectral projected gradient within the bounds; an attainable aspiration gives a point that dominates it"
            }
        },
        reference_point: r.reference.map(bodies::ScorePair::from),
        surrogate_mode: spec.surrogate_mode().name(),
        surrogate_mode_description: match spec.surrogate_mode() {
            SurrogateMode::PerScore => {
                "one process per score, trained on the samples' scores (the paper's way)"
            }
            SurrogateMode::PerResponse => {
                "one process per response; scores computed from the predicted responses with the samples' normalisation, processes taken as independent"
            }
        },
        parameters: parameter_values(spec, &r.params),
        predicted: bodies::PredictedScores {
            handling: prediction(r.predicted.handling),
            comfort: prediction(r.predicted.comfort),
            total: prediction(r.predicted.total),
        },
        best_sample: bodies::BestSample {
            sample_index: r.best_sample.0,
            handling: r.best_sample.1.0,
            comfort: r.best_sample.1.1,
            total: total(r.best_sample.1),
        },
        verification: r.verified.map(scores),
        verification_note: if spec.is_external() {
            Some(
                "external model: sprung cannot run the recommended setting; measure it on your car or simulator before trusting it (baseline and improvement are null for the same reason)",
            )
        } else if spec.is_command() {
            Some(COMMAND_VERIFICATION_NOTE)
        } else {
            None
        },
        n_samples,
        probability_better_than_baseline: r.probability_better_than_baseline,
        constraints: constraints_at(spec, r),
        feasible_on_surrogate: r.feasible_on_surrogate,
        baseline,
        improvement_over_baseline: improvement,
        score_unit: SCORE_UNIT,
    };
    bodies::to_json(&body)
}

/// Fits the surrogates and computes recommendations and the front for a job whose samples are
/// in, on `threads` threads (the job's workers: the analysis's independent parts run in
/// parallel, and its results do not depend on the number of threads).
pub fn fit_and_recommend(
    db: &Db,
    id: i64,
    spec: &JobSpec,
    threads: usize,
) -> Result<FitResults, RunError> {
    let (ev, obj) = load(db, id, spec)?;
    on_threads(threads, || {
        let sur = study::fit_surrogates(&ev, &obj, &gp_settings(spec), spec.surrogate_mode())
            .map_err(|e| RunError::NotReady(format!("surrogate fit failed: {e}")))?;
        Ok(assemble(spec, &ev, &obj, &sur, &spec.ratios(), true))
    })
}

/// `f` on a rayon pool of `threads` threads, so that its `rayon::join`s and parallel
/// iterators use as many cores as the job was given, not every core of the machine. A pool
/// that cannot be made (no thread available) leaves `f` on the calling thread and rayon's
/// global pool.
fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .thread_name(|i| format!("sprung-fit-{i}"))
        .build()
    {
        Ok(pool) => pool.install(f),
        Err(e) => {
            tracing::warn!(error = %e, "no thread pool for the fit; running on the caller's thread");
            f()
        }
    }
}

fn assemble(
    spec: &JobSpec,
    ev: &Evaluated,
    obj: &ResolvedObjectives,
    sur: &Surrogates,
    ratios: &[Ratio],
    with_front: bool,
) -> FitResults {
    // The recommendations and the front, and the surrogates' analyses, are independent: they
    // run in parallel on the caller's rayon pool (the job's workers, `on_threads`).
    let ((recommendations, front), surrogates) = rayon::join(
        || recommendations_and_front(spec, ev, obj, sur, ratios, with_front),
        || analysed_surrogates(spec, ev, sur, with_front),
    );
    FitResults {
        surrogates,
        recommendations,
        front,
    }
}

/// The recommendations for `ratios`, keyed by ratio, and the front when `with_front`.
fn recommendations_and_front(
    spec: &JobSpec,
    ev: &Evaluated,
    obj: &ResolvedObjectives,
    sur: &Surrogates,
    ratios: &[Ratio],
    with_front: bool,
) -> (Vec<RatioBody>, Value) {
    let space = spec.space();
    let eval = evaluator(spec);
    let eval_ref = eval.as_ref().map(|f| f as study::Evaluator<'_>);
    let recs = study::recommend(
        sur,
        obj,
        &space,
        ev,
        ratios,
        study::RecommendOptions {
            seed: spec.seed,
            method: spec.method(),
            reference: spec.reference_point.map(|r| (r.handling, r.comfort)),
        },
        eval_ref,
    );
    let base = baseline(spec, sur, obj);
    let recommendations = recs
        .iter()
        .map(|r| {
            (
                (r.ratio.handling, r.ratio.comfort),
                recommendation_json(spec, r, &base, ev.index.len()),
            )
        })
        .collect();
    let front = if with_front {
        let front = study::pareto_front(sur, &space, ev, spec.seed);
        bodies::to_json(&bodies::Front {
            score_unit: SCORE_UNIT,
            n_samples: ev.index.len(),
            sweep_ratios: study::FRONT_SWEEP_RATIOS,
            points: front
                .points
                .iter()
                .map(|p| bodies::FrontPoint {
                    source: if p.source == FrontSource::Evaluated {
                        "evaluated"
                    } else {
                        "predicted"
                    },
                    sample_index: p.sample_index,
                    ratio_handling: p.ratio_handling,
                    method: p.method.map(Scalarisation::name),
                    parameters: parameter_values(spec, &p.params),
                    handling: p.handling,
                    comfort: p.comfort,
                })
                .collect(),
            weighted_sum_gaps: front
                .weighted_sum_gaps
                .iter()
                .map(|g| bodies::WeightedSumGap {
                    ratio_handling_from: g.ratio_handling.0,
                    ratio_handling_to: g.ratio_handling.1,
                    from: g.ends.0.into(),
                    to: g.ends.1.into(),
                    unsupported_points: g.unsupported_points,
                    detail: "the weighted sum jumps between these two optima; the front between them is reachable only by the Tchebycheff scalarisation (recommendation_method: tchebycheff)",
                })
                .collect(),
        })
    } else {
        Value::Null
    };
    (recommendations, front)
}

/// Each stored surrogate's body with its sensitivity analysis (none unless `with_front`).
fn analysed_surrogates(
    spec: &JobSpec,
    ev: &Evaluated,
    sur: &Surrogates,
    with_front: bool,
) -> Vec<(String, String, i64, Value)> {
    use rayon::prelude::*;
    // Only a full fit stores surrogates; recommendations for more ratios (`with_front` false)
    // return only theirs, so they skip the sensitivity analysis.
    if !with_front {
        return Vec::new();
    }
    // One design per training size and input count, shared by the surrogates it fits.
    let mut designs: Vec<SensitivityDesign> = Vec::new();
    let design_of: Vec<usize> = sur
        .processes
        .iter()
        .map(|p| match designs.iter().position(|d| d.fits(&p.gp)) {
            Some(k) => k,
            None => {
                designs.push(sensitivity_design(spec, p.gp.n_samples()));
                designs.len() - 1
            }
        })
        .collect();
    sur.processes
        .par_iter()
        .zip(design_of)
        .map(|(p, k)| {
            (
                target_label(spec, p.target).0,
                p.gp.kernel().name().to_string(),
                ev.index.len() as i64,
                surrogate_json(
                    spec,
                    p,
                    ev,
                    &p.target.training_values(ev, &sur.scores),
                    &designs[k],
                ),
            )
        })
        .collect()
}

/// Recommendations for more ratios from the stored surrogates' hyperparameters.
pub fn recommend_from_stored(
    db: &Db,
    id: i64,
    spec: &JobSpec,
    ratios: &[RatioSpec],
) -> Result<Vec<RatioBody>, RunError> {
    let (ev, obj, sur) = stored_surrogates(db, id, spec)?;
    let ratios: Vec<Ratio> = ratios
        .iter()
        .map(|r| Ratio {
            handling: r.handling,
            comfort: r.comfort,
        })
        .collect();
    Ok(assemble(spec, &ev, &obj, &sur, &ratios, false).recommendations)
}

/// The option `key` of a stored surrogate body. A field absent from the body takes `before`,
/// the value of the sprung that stored it: fits stored before the mean and noise models existed
/// were constant and fixed, and before the kernel choice existed used the job's kernel. A name
/// this sprung does not know fails loudly, naming the job and the field, and never rebuilds
/// another process.
fn stored_name<T: Named>(
    body: &Value,
    key: &str,
    before: T,
    job_id: i64,
    surrogate: &str,
) -> Result<T, RunError> {
    match body.get(key) {
        None | Some(Value::Null) => Ok(before),
        Some(v) => v
            .as_str()
            .ok_or_else(|| format!("{v} is not a name"))
            .and_then(T::parse_name)
            .map_err(|why| RunError::StoredSpec {
                job_id,
                reason: format!("its stored {surrogate} surrogate's {key}: {why}"),
            }),
    }
}

/// The stored surrogates' hyperparameters rebuilt on the job's done samples (no
/// optimisation). `NotReady` when too few samples are done or no fit is stored.
pub fn stored_surrogates(
    db: &Db,
    id: i64,
    spec: &JobSpec,
) -> Result<(Evaluated, ResolvedObjectives, Surrogates), RunError> {
    let (ev, obj) = load(db, id, spec)?;
    let stored = db.surrogates(id)?;
    let job_kernel = spec.kernel();
    let hyper = |name: &str| -> Result<Hyperparameters, RunError> {
        let body = stored
            .iter()
            .find(|(o, _)| o == name)
            .map(|(_, b)| b)
            .ok_or_else(|| RunError::NotReady(format!("no stored {name} surrogate")))?;
        let l: Vec<f64> = serde_json::from_value(body["length_scales_unit_box"].clone())
            .map_err(|e| RunError::BadSpec(e.to_string()))?;
        let g = body["nugget"]
            .as_f64()
            .ok_or_else(|| RunError::BadSpec("stored nugget missing".into()))?;
        Ok(Hyperparameters {
            kernel: stored_name(body, "kernel", job_kernel, id, name)?,
            mean: stored_name(body, "mean_function", MeanFunction::Constant, id, name)?,
            length_scales: l,
            nugget: g,
            noise: stored_name(body, "noise", Noise::Fixed, id, name)?,
            // Fits stored before the calibration existed used the likelihood's variance.
            variance_factor: match body.pointer("/variance_calibration/variance_factor") {
                None | Some(Value::Null) => 1.0,
                Some(v) => v
                    .as_f64()
                    .filter(|f| f.is_finite() && *f > 0.0)
                    .ok_or_else(|| RunError::StoredSpec {
                        job_id: id,
                        reason: format!(
                            "its stored {name} surrogate's variance_factor {v} is not a positive number"
                        ),
                    })?,
            },
        })
    };
    let mode = spec.surrogate_mode();
    let hyper = study::process_targets(mode, &obj)
        .into_iter()
        .map(|t| hyper(&target_label(spec, t).0))
        .collect::<Result<Vec<_>, _>>()?;
    let sur = study::rebuild_surrogates(&ev, &obj, mode, &hyper)
        .map_err(|e| RunError::NotReady(format!("rebuilding the surrogates failed: {e}")))?;
    Ok((ev, obj, sur))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::gp::Kernel;
    use serde_json::json;

    #[test]
    fn a_stored_surrogates_option_reads_absent_as_before_and_unknown_as_an_error() {
        let body = json!({"kernel": "matern32", "noise": null, "mean_function": "cubic"});
        let k = stored_name(&body, "kernel", Kernel::Matern52, 7, "handling").unwrap();
        assert_eq!(k, Kernel::Matern32);
        let n = stored_name(&body, "noise", Noise::Fixed, 7, "handling").unwrap();
        assert_eq!(n, Noise::Fixed);
        let absent = stored_name(&json!({}), "noise", Noise::Fixed, 7, "handling").unwrap();
        assert_eq!(absent, Noise::Fixed);
        let e = stored_name(
            &body,
            "mean_function",
            MeanFunction::Constant,
            7,
            "handling",
        )
        .unwrap_err();
        let RunError::StoredSpec { job_id, reason } = e else {
            panic!("{e:?}");
        };
        assert_eq!(job_id, 7);
        assert!(reason.contains("handling surrogate's mean_function: 'cubic' is not one of"));
        assert!(
            reason.contains("constant") && reason.contains("linear"),
            "{reason}"
        );
        assert!(stored_name(&json!({"kernel": 3}), "kernel", Kernel::Matern52, 1, "x").is_err());
    }

    #[test]
    fn support_warnings_name_few_samples_flat_data_and_poor_q2() {
        let varied = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
        assert!(support_warnings(3, &varied, 0.9).is_empty());
        let w = support_warnings(3, &varied[..6], 0.9);
        assert_eq!(w.len(), 1);
        assert!(
            w[0].contains("too few samples: 6 for 3 parameters"),
            "{w:?}"
        );
        let flat = [2.0, 2.0 + 1e-9, 2.0, 2.0, 2.0, 2.0, 2.0];
        assert!(support_warnings(3, &flat, 0.9)[0].contains("barely vary"));
        assert!(support_warnings(3, &varied, 0.49)[0].contains("Q2 is 0.490"));
        assert_eq!(support_warnings(3, &varied, f64::NAN).len(), 1);
    }

    /// The analysis's parts run in parallel, but each is computed as on one thread: paper
    /// 003's job (examples/ev-cornering.json) stores the same surrogates, sensitivity,
    /// recommendations and front, to the bit, on one thread and on three.
    #[test]
    fn the_fit_is_the_same_on_one_thread_and_on_three() {
        let req: crate::runner::spec::JobRequest =
            serde_json::from_str(include_str!("../../examples/ev-cornering.json")).unwrap();
        let spec = req
            .validate(&crate::runner::spec::Limits::default(), || 0)
            .unwrap();
        let db = crate::store::in_memory().unwrap();
        let (job, _) =
            crate::runner::create_job(&db, &spec, crate::runner::Submission::default()).unwrap();
        let stop = std::sync::atomic::AtomicBool::new(false);
        crate::runner::execute_job(&db, job.id, 2, &stop, &|_, _| {}).unwrap();
        let one = fit_and_recommend(&db, job.id, &spec, 1).unwrap();
        let three = fit_and_recommend(&db, job.id, &spec, 3).unwrap();
        assert_eq!(one.surrogates.len(), 2);
        assert!(one.surrogates[0].3["sensitivity"]["first_order"].is_array());
        assert_eq!(one.surrogates, three.surrogates);
        assert_eq!(one.recommendations, three.recommendations);
        assert!(one.front["points"].as_array().is_some_and(|p| p.len() > 10));
        assert_eq!(one.front, three.front);
    }
}
