//! Min-max normalisation of raw responses and the weighted handling and comfort scores
//! (paper 003, section 2.2.4).

crate::core::names::name_table! {
    /// Whether a larger response is better.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Sense: "sense" {
        /// Larger is better: the term is `w * norm(x)`.
        Maximize = "maximize",
        /// Smaller is better: the term is `w * (1 - norm(x))`.
        Minimize = "minimize",
    }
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
    /// Handling maximises response `handling` and comfort response `comfort` (weight 1
    /// each), resolved against `names`: the fixture of the core's tests.
    #[cfg(test)]
    pub(crate) fn maximising(handling: &str, comfort: &str, names: &[&str]) -> ResolvedObjectives {
        let t = |r: &str| {
            vec![Term {
                response: r.into(),
                weight: 1.0,
                sense: Sense::Maximize,
            }]
        };
        Objectives {
            handling: t(handling),
            comfort: t(comfort),
        }
        .resolve(names)
        .unwrap()
    }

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
            constraints: Vec::new(),
        })
    }
}

/// Objectives with response indices.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedObjectives {
    handling: Vec<(usize, f64, Sense)>,
    comfort: Vec<(usize, f64, Sense)>,
    constraints: Vec<Constraint>,
}

/// A bound on one raw response that a recommendation must respect (paper 000: maximum roll
/// angle of 8 or 4 degrees).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constraint {
    /// Index of the response.
    pub response: usize,
    /// The bound, in the response's unit.
    pub bound: f64,
    /// Whether the response must stay at or below (`true`) or at or above the bound.
    pub upper: bool,
    /// Posterior probability with which a recommendation must meet the bound, in
    /// [0.5, 1): 0.5 bounds the surrogate mean, 0.95 the mean plus 1.645 sd (upper bound).
    pub confidence: f64,
}

impl Constraint {
    /// Signed margin of a response value: positive when the constraint holds.
    pub fn margin(&self, value: f64) -> f64 {
        if self.upper {
            self.bound - value
        } else {
            value - self.bound
        }
    }
}

/// `offset + Σ coef · x[index]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Affine {
    /// Constant part.
    pub offset: f64,
    /// `(index, coefficient)` pairs, each index once.
    pub terms: Vec<(usize, f64)>,
}

impl Affine {
    /// The value at `x`.
    pub fn apply(&self, x: &[f64]) -> f64 {
        self.offset + self.terms.iter().map(|&(k, c)| c * x[k]).sum::<f64>()
    }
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
    /// The same objectives subject to `constraints`.
    pub fn with_constraints(mut self, constraints: Vec<Constraint>) -> Self {
        self.constraints = constraints;
        self
    }

    /// The constraints on responses.
    pub fn constraints(&self) -> &[Constraint] {
        &self.constraints
    }

    /// Whether a row of raw responses meets every constraint.
    pub fn feasible(&self, row: &[f64]) -> bool {
        self.constraints
            .iter()
            .all(|c| c.margin(row[c.response]) >= 0.0)
    }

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

    /// Each score as an affine function `offset + Σ coef_k x_k` of the raw responses under a
    /// normalisation: `(handling, comfort)`, each `(offset, [(response index, coef)])`. A
    /// response that does not vary contributes its constant `0.5 w` to the offset.
    pub fn affine(&self, norm: &Normalisation) -> (Affine, Affine) {
        let map = |terms: &[(usize, f64, Sense)]| {
            let mut out = Affine {
                offset: 0.0,
                terms: Vec::new(),
            };
            for &(k, w, sense) in terms {
                let span = norm.max[k] - norm.min[k];
                if span <= 0.0 {
                    out.offset += 0.5 * w;
                    continue;
                }
                let (offset, coef) = match sense {
                    Sense::Maximize => (-w * norm.min[k] / span, w / span),
                    Sense::Minimize => (w + w * norm.min[k] / span, -w / span),
                };
                out.offset += offset;
                match out.terms.iter_mut().find(|t| t.0 == k) {
                    Some(t) => t.1 += coef,
                    None => out.terms.push((k, coef)),
                }
            }
            out
        };
        (map(&self.handling), map(&self.comfort))
    }

    /// The responses the scores use, in first-use order (handling terms first).
    pub fn responses_used(&self) -> Vec<usize> {
        let mut out: Vec<usize> = Vec::new();
        for &(k, _, _) in self.handling.iter().chain(&self.comfort) {
            if !out.contains(&k) {
                out.push(k);
            }
        }
        out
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

    proptest::proptest! {
        #[test]
        fn affine_form_reproduces_the_scores(
            rows in proptest::collection::vec(proptest::collection::vec(-1e3f64..1e3, 3), 2..10),
            w in proptest::collection::vec(0.0f64..5.0, 4),
            probe in proptest::collection::vec(-2e3f64..2e3, 3),
        ) {
            let term = |r: &str, w: f64, sense| Term { response: r.into(), weight: w, sense };
            let obj = Objectives {
                handling: vec![term("a", w[0], Sense::Maximize), term("b", w[1], Sense::Minimize)],
                comfort: vec![term("b", w[2], Sense::Maximize), term("c", w[3], Sense::Minimize)],
            }
            .resolve(&["a", "b", "c"])
            .unwrap();
            let mut rows = rows;
            // A constant third response exercises the 0.5-weight branch: it scores 0.5 w
            // whatever its value, in both forms.
            for r in rows.iter_mut() {
                r[2] = 7.0;
            }
            let norm = Normalisation::from_samples(&rows).unwrap();
            let (h, c) = obj.affine(&norm);
            // Rounding: the affine form adds terms as large as |offset| and |coef x|.
            let tol = |a: &Affine, x: &[f64]| {
                1e-12 * (1.0 + a.offset.abs() + a.terms.iter().map(|&(k, c)| (c * x[k]).abs()).sum::<f64>())
            };
            for x in rows.iter().chain([&probe]) {
                let (sh, sc) = obj.scores(&norm, x);
                proptest::prop_assert!((h.apply(x) - sh).abs() <= tol(&h, x));
                proptest::prop_assert!((c.apply(x) - sc).abs() <= tol(&c, x));
            }
            proptest::prop_assert_eq!(obj.responses_used(), vec![0, 1, 2]);
        }
    }
}
