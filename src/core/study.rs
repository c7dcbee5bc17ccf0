//! The study pipeline after the samples are in: scores, surrogates, weighted-sum
//! recommendations with verification, and the Pareto front (paper 003 sections 2.2.4-3.2).

use crate::core::doe::{LhsCriterion, LhsSettings, Space, latin_hypercube};
use crate::core::gp::{Diagnostics, Gp, GpError, GpSettings, Kernel, Prediction};
use crate::core::optim::{minimize_box, non_dominated};
use crate::core::score::{Normalisation, ResolvedObjectives};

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

/// The two fitted surrogates with the normalisation their training scores used.
#[derive(Debug, Clone)]
pub struct Surrogates {
    /// Process for the handling score.
    pub handling: Gp,
    /// Process for the comfort score.
    pub comfort: Gp,
    /// Min-max normalisation of the raw responses over the samples.
    pub normalisation: Normalisation,
    /// Training scores `(handling, comfort)` per sample.
    pub scores: Vec<(f64, f64)>,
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

/// Scores every sample and fits one process per objective (the paper's way).
pub fn fit_surrogates(
    ev: &Evaluated,
    obj: &ResolvedObjectives,
    settings: &GpSettings,
) -> Result<Surrogates, GpError> {
    let (normalisation, scores) = training_scores(ev, obj)?;
    let (h, c): (Vec<f64>, Vec<f64>) = scores.iter().copied().unzip();
    let handling = Gp::fit(&ev.unit_x, &h, settings)?;
    let comfort = Gp::fit(
        &ev.unit_x,
        &c,
        &GpSettings {
            seed: settings.seed.wrapping_add(1),
            ..*settings
        },
    )?;
    Ok(Surrogates {
        handling,
        comfort,
        normalisation,
        scores,
    })
}

/// Rebuilds stored surrogates from their hyperparameters `(length scales, nugget)`.
pub fn rebuild_surrogates(
    ev: &Evaluated,
    obj: &ResolvedObjectives,
    kernel: Kernel,
    handling: (&[f64], f64),
    comfort: (&[f64], f64),
) -> Result<Surrogates, GpError> {
    let (normalisation, scores) = training_scores(ev, obj)?;
    let (h, c): (Vec<f64>, Vec<f64>) = scores.iter().copied().unzip();
    Ok(Surrogates {
        handling: Gp::with_hyperparameters(&ev.unit_x, &h, kernel, handling.0, handling.1)?,
        comfort: Gp::with_hyperparameters(&ev.unit_x, &c, kernel, comfort.0, comfort.1)?,
        normalisation,
        scores,
    })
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
    /// Predicted scores at a unit-box point for a ratio.
    pub fn predict(&self, u: &[f64], ratio: Ratio) -> PredictedScores {
        let h = self.handling.predict(u);
        let c = self.comfort.predict(u);
        PredictedScores {
            handling: h,
            comfort: c,
            total: Prediction {
                mean: ratio.handling * h.mean + ratio.comfort * c.mean,
                sd: ((ratio.handling * h.sd).powi(2) + (ratio.comfort * c.sd).powi(2)).sqrt(),
            },
        }
    }

    /// Maximises the weighted sum of the surrogate means over the unit box from several starts:
    /// the three best evaluated samples for this ratio and `extra_starts` Latin-hypercube points.
    pub fn maximise(
        &self,
        ratio: Ratio,
        train_x: &[Vec<f64>],
        extra_starts: usize,
        seed: u64,
    ) -> Vec<f64> {
        let d = train_x[0].len();
        let mut ranked: Vec<usize> = (0..train_x.len()).collect();
        let total = |i: usize| ratio.handling * self.scores[i].0 + ratio.comfort * self.scores[i].1;
        ranked.sort_by(|&a, &b| total(b).total_cmp(&total(a)));
        let mut starts: Vec<Vec<f64>> =
            ranked.iter().take(3).map(|&i| train_x[i].clone()).collect();
        starts.extend(latin_hypercube(&LhsSettings {
            samples: extra_starts,
            dims: d,
            criterion: LhsCriterion::Random,
            iterations: 0,
            seed,
        }));
        let f = |u: &[f64]| {
            let (mh, gh) = self.handling.mean_and_gradient(u);
            let (mc, gc) = self.comfort.mean_and_gradient(u);
            let v = -(ratio.handling * mh + ratio.comfort * mc);
            let g = gh
                .iter()
                .zip(&gc)
                .map(|(a, b)| -(ratio.handling * a + ratio.comfort * b))
                .collect();
            Some((v, g))
        };
        let (lo, hi) = (vec![0.0; d], vec![1.0; d]);
        starts
            .iter()
            .filter_map(|s| minimize_box(f, s, &lo, &hi, 500, 1e-9))
            .min_by(|a, b| a.value.total_cmp(&b.value))
            .map(|r| r.x)
            .unwrap_or_else(|| starts[0].clone())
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
    /// the two points; the two processes are taken as independent.
    pub fn probability_better(&self, u: &[f64], baseline: &[f64], ratio: Ratio) -> f64 {
        let diff = |gp: &Gp| {
            let (a, b) = (gp.predict(u), gp.predict(baseline));
            (
                a.mean - b.mean,
                (a.sd * a.sd + b.sd * b.sd - 2.0 * gp.covariance(u, baseline)).max(0.0),
            )
        };
        let (mh, vh) = diff(&self.handling);
        let (mc, vc) = diff(&self.comfort);
        let mean = ratio.handling * mh + ratio.comfort * mc;
        let var = ratio.handling.powi(2) * vh + ratio.comfort.powi(2) * vc;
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

/// Builds the recommendation for each ratio. `evaluate` runs the simulator at a real-unit
/// point (returning raw responses) when the model is built in; `None` skips verification.
pub fn recommend(
    sur: &Surrogates,
    obj: &ResolvedObjectives,
    space: &Space,
    ev: &Evaluated,
    ratios: &[Ratio],
    seed: u64,
    evaluate: Option<Evaluator<'_>>,
) -> Vec<Recommendation> {
    ratios
        .iter()
        .enumerate()
        .map(|(k, &ratio)| {
            let u = sur.maximise(ratio, &ev.unit_x, 8, seed.wrapping_add(k as u64));
            let params = space.to_real(&u);
            let (bi, bs) = (0..ev.unit_x.len())
                .map(|i| (i, sur.scores[i]))
                .max_by(|a, b| {
                    let ta = ratio.handling * a.1.0 + ratio.comfort * a.1.1;
                    let tb = ratio.handling * b.1.0 + ratio.comfort * b.1.1;
                    ta.total_cmp(&tb)
                })
                .expect("at least one sample");
            let verified = evaluate
                .and_then(|f| f(&params))
                .map(|r| verified_scores(sur, obj, &r));
            // The nominal point (the paper's baseline) is the centre of the unit box.
            let probability_better_than_baseline =
                sur.probability_better(&u, &vec![0.5; u.len()], ratio);
            Recommendation {
                ratio,
                params,
                predicted: sur.predict(&u, ratio),
                best_sample: (ev.index[bi], bs),
                verified,
                probability_better_than_baseline,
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
    /// Parameters in real units.
    pub params: Vec<f64>,
    /// Handling score (predicted mean for predicted points).
    pub handling: f64,
    /// Comfort score.
    pub comfort: f64,
}

/// Number of ratios in the dense sweep that traces the surrogate front.
pub const FRONT_SWEEP_RATIOS: usize = 51;

/// The non-dominated evaluated samples and the non-dominated surrogate optima of a dense
/// ratio sweep (handling weight 0, 0.02, ..., 1).
pub fn pareto_front(sur: &Surrogates, space: &Space, ev: &Evaluated, seed: u64) -> Vec<FrontPoint> {
    let mut out: Vec<FrontPoint> = non_dominated(&sur.scores)
        .into_iter()
        .map(|i| FrontPoint {
            source: FrontSource::Evaluated,
            sample_index: Some(ev.index[i]),
            ratio_handling: None,
            params: space.to_real(&ev.unit_x[i]),
            handling: sur.scores[i].0,
            comfort: sur.scores[i].1,
        })
        .collect();
    let sweep: Vec<(f64, Vec<f64>, (f64, f64))> = (0..FRONT_SWEEP_RATIOS)
        .map(|k| {
            let w = k as f64 / (FRONT_SWEEP_RATIOS - 1) as f64;
            let u = sur.maximise(
                Ratio {
                    handling: w,
                    comfort: 1.0 - w,
                },
                &ev.unit_x,
                4,
                seed.wrapping_add(1000 + k as u64),
            );
            let p = (sur.handling.predict(&u).mean, sur.comfort.predict(&u).mean);
            (w, u, p)
        })
        .collect();
    let pts: Vec<(f64, f64)> = sweep.iter().map(|s| s.2).collect();
    for i in non_dominated(&pts) {
        let (w, u, p) = &sweep[i];
        out.push(FrontPoint {
            source: FrontSource::Predicted,
            sample_index: None,
            ratio_handling: Some(*w),
            params: space.to_real(u),
            handling: p.0,
            comfort: p.1,
        });
    }
    out
}

/// The diagnostics of both surrogates.
pub fn diagnostics(sur: &Surrogates) -> (Diagnostics, Diagnostics) {
    (sur.handling.diagnostics(), sur.comfort.diagnostics())
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
