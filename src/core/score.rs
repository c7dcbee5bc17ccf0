//! Min-max normalisation of raw responses and the weighted handling and comfort scores
//! (paper 003, section 2.2.4).

/// Whether a larger response is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    /// Larger is better: the term is `w * norm(x)`.
    Maximize,
    /// Smaller is better: the term is `w * (1 - norm(x))`.
    Minimize,
}

/// One weighted term of a score.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// Response name.
    pub response: String,
    /// Weight.
    pub weight: f64,
    /// Sense.
    pub sense: Sense,
}

/// The two scores a study trades off.
#[derive(Debug, Clone, PartialEq)]
pub struct Objectives {
    /// Handling score terms.
    pub handling: Vec<Term>,
    /// Comfort score terms.
    pub comfort: Vec<Term>,
}

impl Objectives {
    /// Resolves response names to indices into `response_names`; `Err(name)` for an unknown one.
    pub fn resolve(&self, response_names: &[&str]) -> Result<ResolvedObjectives, String> {
        let resolve = |terms: &[Term]| -> Result<Vec<(usize, f64, Sense)>, String> {
            terms
                .iter()
                .map(|t| {
                    response_names
                        .iter()
                        .position(|n| *n == t.response)
                        .map(|i| (i, t.weight, t.sense))
                        .ok_or_else(|| t.response.clone())
                })
                .collect()
        };
        Ok(ResolvedObjectives {
            handling: resolve(&self.handling)?,
            comfort: resolve(&self.comfort)?,
        })
    }
}

/// Objectives with response indices.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedObjectives {
    handling: Vec<(usize, f64, Sense)>,
    comfort: Vec<(usize, f64, Sense)>,
}

/// Per-response minimum and maximum over a job's evaluated samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Normalisation {
    /// Minimum of each response.
    pub min: Vec<f64>,
    /// Maximum of each response.
    pub max: Vec<f64>,
}

impl Normalisation {
    /// From the rows of raw responses (one row per sample). `None` without rows.
    pub fn from_samples(rows: &[Vec<f64>]) -> Option<Self> {
        let first = rows.first()?;
        let mut min = first.clone();
        let mut max = first.clone();
        for row in rows {
            for (k, v) in row.iter().enumerate() {
                min[k] = min[k].min(*v);
                max[k] = max[k].max(*v);
            }
        }
        Some(Self { min, max })
    }

    /// `(x - min) / (max - min)`; a response that does not vary maps to 0.5. Points outside
    /// the samples' range map outside [0, 1], so a verified point can score above 1.
    pub fn normalise(&self, k: usize, x: f64) -> f64 {
        let span = self.max[k] - self.min[k];
        if span > 0.0 {
            (x - self.min[k]) / span
        } else {
            0.5
        }
    }
}

impl ResolvedObjectives {
    fn score(terms: &[(usize, f64, Sense)], norm: &Normalisation, row: &[f64]) -> f64 {
        terms
            .iter()
            .map(|&(k, w, sense)| {
                let n = norm.normalise(k, row[k]);
                w * match sense {
                    Sense::Maximize => n,
                    Sense::Minimize => 1.0 - n,
                }
            })
            .sum()
    }

    /// `(handling, comfort)` of one row of raw responses.
    pub fn scores(&self, norm: &Normalisation, row: &[f64]) -> (f64, f64) {
        (
            Self::score(&self.handling, norm, row),
            Self::score(&self.comfort, norm, row),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_follow_the_papers_weighted_formula() {
        let obj = Objectives {
            handling: vec![
                Term {
                    response: "a".into(),
                    weight: 0.4,
                    sense: Sense::Maximize,
                },
                Term {
                    response: "b".into(),
                    weight: 0.6,
                    sense: Sense::Minimize,
                },
            ],
            comfort: vec![Term {
                response: "b".into(),
                weight: 1.0,
                sense: Sense::Minimize,
            }],
        };
        let r = obj.resolve(&["a", "b"]).unwrap();
        let rows = vec![vec![0.0, 10.0], vec![2.0, 20.0], vec![1.0, 15.0]];
        let norm = Normalisation::from_samples(&rows).unwrap();
        // Row 3: a normalised 0.5, b normalised 0.5 -> 0.4*0.5 + 0.6*0.5 = 0.5; comfort 0.5.
        let (h, c) = r.scores(&norm, &rows[2]);
        assert!((h - 0.5).abs() < 1e-12 && (c - 0.5).abs() < 1e-12);
        // Best row on every term scores the sum of weights.
        assert!((r.scores(&norm, &[2.0, 10.0]).0 - 1.0).abs() < 1e-12);
        assert_eq!(obj.resolve(&["a"]), Err("b".to_string()));
    }
}
