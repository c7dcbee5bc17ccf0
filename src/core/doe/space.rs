//! The design space: named dimensions with bounds, mapped to and from the unit box.
//!
//! Designs live in the unit box `[0, 1]^d`. Each dimension maps its unit coordinate `u` to real
//! units by its [`Scale`]:
//! - `Linear`: `low + u (high - low)`;
//! - `Log`: `low (high / low)^u`, for a quantity that spans decades (a stiffness, an orifice
//!   area), so that equal steps in `u` are equal ratios;
//! - `Integer` and `Levels`: `L` allowed values (the integers `low..=high`, or a given list, such
//!   as a damper's knob positions), each owning the `1/L` of the unit interval
//!   `[j/L, (j+1)/L)`. A unit coordinate maps to the level whose interval holds it, and a level
//!   maps back to the centre of its interval, so `to_unit(to_real(u))` ([`Space::snap`]) moves
//!   `u` to the nearest level centre.
//!
//! Parameters held fixed are not dimensions: the job keeps them out of the space.

/// How a dimension's unit coordinate maps to real units.
#[derive(Debug, Clone, PartialEq)]
pub enum Scale {
    /// Uniform between the bounds.
    Linear,
    /// Uniform in the logarithm between the bounds (both positive).
    Log,
    /// The integers from `low` to `high` inclusive (both whole numbers).
    Integer,
    /// The given values, strictly increasing; `low` and `high` are the first and last.
    Levels(Vec<f64>),
}

impl Scale {
    /// Stable name used in requests and responses.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    /// Which kind of scale it is.
    pub fn kind(&self) -> ScaleKind {
        match self {
            Scale::Linear => ScaleKind::Linear,
            Scale::Log => ScaleKind::Log,
            Scale::Integer => ScaleKind::Integer,
            Scale::Levels(_) => ScaleKind::Levels,
        }
    }
}

crate::core::names::name_table! {
    /// A [`Scale`] without its levels: what requests and stored jobs name.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    pub enum ScaleKind: "scale" {
        /// [`Scale::Linear`].
        #[default]
        Linear = "linear",
        /// [`Scale::Log`].
        Log = "log",
        /// [`Scale::Integer`].
        Integer = "integer",
        /// [`Scale::Levels`].
        Levels = "levels",
    }
}

/// One design dimension, in the model's SI unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Dimension {
    /// Parameter name, e.g. `front_spring_stiffness_n_per_m`.
    pub name: String,
    /// Lower bound in real units.
    pub low: f64,
    /// Upper bound in real units (strictly above `low`).
    pub high: f64,
    /// Mapping from the unit interval.
    pub scale: Scale,
}

impl Dimension {
    /// A linear dimension between two bounds.
    pub fn linear(name: impl Into<String>, low: f64, high: f64) -> Self {
        Self {
            name: name.into(),
            low,
            high,
            scale: Scale::Linear,
        }
    }

    /// A dimension taking one of the given values (at least two, strictly increasing).
    pub fn levels(name: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            low: values.first().copied().unwrap_or(f64::NAN),
            high: values.last().copied().unwrap_or(f64::NAN),
            scale: Scale::Levels(values),
        }
    }

    /// Number of allowed values of a discrete dimension; `None` for a continuous one.
    pub fn level_count(&self) -> Option<usize> {
        match &self.scale {
            Scale::Linear | Scale::Log => None,
            Scale::Integer => Some((self.high - self.low).round() as usize + 1),
            Scale::Levels(v) => Some(v.len()),
        }
    }

    /// Unit coordinate to real units.
    pub fn to_real(&self, u: f64) -> f64 {
        match &self.scale {
            Scale::Linear => self.low + u * (self.high - self.low),
            Scale::Log => self.low * (self.high / self.low).powf(u),
            Scale::Integer => self.low + self.level_index(u) as f64,
            Scale::Levels(v) => v[self.level_index(u)],
        }
    }

    /// Real units to the unit coordinate (not clamped for continuous dimensions; a discrete
    /// value maps to the centre of the nearest level's interval).
    pub fn to_unit(&self, x: f64) -> f64 {
        match &self.scale {
            Scale::Linear => (x - self.low) / (self.high - self.low),
            Scale::Log => (x / self.low).ln() / (self.high / self.low).ln(),
            Scale::Integer => {
                let l = self.level_count().unwrap_or(1);
                let j = (x - self.low).round().clamp(0.0, (l - 1) as f64);
                (j + 0.5) / l as f64
            }
            Scale::Levels(v) => {
                let j = v
                    .iter()
                    .enumerate()
                    .min_by(|a, b| (a.1 - x).abs().total_cmp(&(b.1 - x).abs()))
                    .map_or(0, |(j, _)| j);
                (j as f64 + 0.5) / v.len() as f64
            }
        }
    }

    fn level_index(&self, u: f64) -> usize {
        let l = self.level_count().unwrap_or(1);
        ((u * l as f64).floor().max(0.0) as usize).min(l - 1)
    }
}

/// Why a space could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SpaceError {
    /// A bound is NaN or infinite.
    #[error("bounds of {name} must be finite")]
    NonFinite {
        /// Dimension name.
        name: String,
    },
    /// `low >= high`.
    #[error("lower bound of {name} ({low}) must be below its upper bound ({high})")]
    Reversed {
        /// Dimension name.
        name: String,
        /// Given lower bound.
        low: f64,
        /// Given upper bound.
        high: f64,
    },
    /// A scale's own condition does not hold (log of a non-positive bound, fractional integer
    /// bounds, levels not strictly increasing).
    #[error("{name}: {reason}")]
    BadScale {
        /// Dimension name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// No dimension at all.
    #[error("the design space needs at least one dimension")]
    Empty,
}

/// Most levels a discrete dimension may have (an integer range wider than this is better
/// treated as continuous).
pub const MAX_LEVELS: usize = 10_000;

/// A box in real units; designs live in the unit box `[0, 1]^d` and map here.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    dims: Vec<Dimension>,
}

impl Space {
    /// Validates every dimension.
    pub fn new(dims: Vec<Dimension>) -> Result<Self, SpaceError> {
        if dims.is_empty() {
            return Err(SpaceError::Empty);
        }
        for d in &dims {
            let bad = |reason: String| SpaceError::BadScale {
                name: d.name.clone(),
                reason,
            };
            if let Scale::Levels(v) = &d.scale {
                if v.len() < 2 || v.len() > MAX_LEVELS {
                    return Err(bad(format!(
                        "give between 2 and {MAX_LEVELS} levels, got {}",
                        v.len()
                    )));
                }
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(SpaceError::NonFinite {
                        name: d.name.clone(),
                    });
                }
                if v.windows(2).any(|w| w[0] >= w[1]) {
                    return Err(bad("levels must be strictly increasing".into()));
                }
                if d.low != v[0] || d.high != v[v.len() - 1] {
                    return Err(bad("low and high must be the first and last level".into()));
                }
            }
            if !d.low.is_finite() || !d.high.is_finite() {
                return Err(SpaceError::NonFinite {
                    name: d.name.clone(),
                });
            }
            if d.low >= d.high {
                return Err(SpaceError::Reversed {
                    name: d.name.clone(),
                    low: d.low,
                    high: d.high,
                });
            }
            match d.scale {
                Scale::Log if d.low <= 0.0 => {
                    return Err(bad(format!(
                        "a log scale needs positive bounds, got low = {}",
                        d.low
                    )));
                }
                Scale::Integer if d.low.fract() != 0.0 || d.high.fract() != 0.0 => {
                    return Err(bad(format!(
                        "an integer scale needs whole-number bounds, got {} and {}",
                        d.low, d.high
                    )));
                }
                Scale::Integer if d.high - d.low >= MAX_LEVELS as f64 => {
                    return Err(bad(format!(
                        "an integer scale may have at most {MAX_LEVELS} levels"
                    )));
                }
                _ => {}
            }
        }
        Ok(Self { dims })
    }

    /// The dimensions in order.
    pub fn dims(&self) -> &[Dimension] {
        &self.dims
    }

    /// Number of dimensions.
    pub fn len(&self) -> usize {
        self.dims.len()
    }

    /// Always false: a space has at least one dimension.
    pub fn is_empty(&self) -> bool {
        self.dims.is_empty()
    }

    /// Whether any dimension is discrete.
    pub fn has_levels(&self) -> bool {
        self.dims.iter().any(|d| d.level_count().is_some())
    }

    /// Unit-box coordinates to real units.
    pub fn to_real(&self, unit: &[f64]) -> Vec<f64> {
        unit.iter()
            .zip(&self.dims)
            .map(|(u, d)| d.to_real(*u))
            .collect()
    }

    /// Real units to unit-box coordinates (not clamped for continuous dimensions).
    pub fn to_unit(&self, real: &[f64]) -> Vec<f64> {
        real.iter()
            .zip(&self.dims)
            .map(|(x, d)| d.to_unit(*x))
            .collect()
    }

    /// Moves each discrete coordinate to the centre of its level's interval, the unit point of
    /// the setting actually used; continuous coordinates are returned unchanged.
    pub fn snap(&self, unit: &[f64]) -> Vec<f64> {
        unit.iter()
            .zip(&self.dims)
            .map(|(u, d)| match d.level_count() {
                None => *u,
                Some(_) => d.to_unit(d.to_real(*u)),
            })
            .collect()
    }

    /// Prepares a Latin-hypercube design of `n` points for this space: each discrete
    /// coordinate moves to the centre of its stratum `(i + 0.5) / n` before it is snapped to a
    /// level. Stratum centres `L/n` apart fall in distinct levels when `n <= L`, and spread the
    /// points over the levels as evenly as possible (each level `floor(n/L)` or `ceil(n/L)`
    /// times) when `n > L`; random positions within strata would not guarantee either.
    pub fn plan_points(&self, design: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        let n = design.len() as f64;
        design
            .into_iter()
            .map(|p| {
                let centred: Vec<f64> = p
                    .iter()
                    .zip(&self.dims)
                    .map(|(u, d)| match d.level_count() {
                        None => *u,
                        Some(_) => ((u * n).floor().min(n - 1.0) + 0.5) / n,
                    })
                    .collect();
                self.snap(&centred)
            })
            .collect()
    }

    /// The nominal point in real units (the paper's baseline): the middle of each range, the
    /// geometric middle on a log scale, and the level at the unit interval's centre for a
    /// discrete dimension (the upper of the two middle levels when their number is even).
    pub fn centre(&self) -> Vec<f64> {
        self.dims.iter().map(|d| d.to_real(0.5)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn reversed_and_non_finite_bounds_are_rejected() {
        let d = |lo, hi| Dimension::linear("k", lo, hi);
        assert!(matches!(
            Space::new(vec![d(2.0, 1.0)]),
            Err(SpaceError::Reversed { .. })
        ));
        assert!(matches!(
            Space::new(vec![d(1.0, 1.0)]),
            Err(SpaceError::Reversed { .. })
        ));
        assert!(matches!(
            Space::new(vec![d(f64::NAN, 1.0)]),
            Err(SpaceError::NonFinite { .. })
        ));
        assert!(matches!(Space::new(vec![]), Err(SpaceError::Empty)));
    }

    #[test]
    fn scales_with_unmet_conditions_are_rejected() {
        let with = |scale, lo, hi| {
            Space::new(vec![Dimension {
                name: "k".into(),
                low: lo,
                high: hi,
                scale,
            }])
        };
        assert!(matches!(
            with(Scale::Log, 0.0, 1.0),
            Err(SpaceError::BadScale { .. })
        ));
        assert!(matches!(
            with(Scale::Integer, 1.0, 2.5),
            Err(SpaceError::BadScale { .. })
        ));
        let lv = |v: Vec<f64>| Space::new(vec![Dimension::levels("k", v)]);
        assert!(matches!(lv(vec![1.0]), Err(SpaceError::BadScale { .. })));
        assert!(matches!(
            lv(vec![1.0, 3.0, 2.0]),
            Err(SpaceError::BadScale { .. })
        ));
        assert!(lv(vec![1.0, 2.0, 4.0]).is_ok());
    }

    #[test]
    fn unit_and_real_coordinates_round_trip() {
        let s = Space::new(vec![Dimension::linear("k", 18_000.0, 35_000.0)]).unwrap();
        assert_eq!(s.to_real(&[0.5]), vec![26_500.0]);
        let back = s.to_unit(&s.to_real(&[0.3]));
        assert!((back[0] - 0.3).abs() < 1e-12);
    }

    #[test]
    fn log_scale_maps_equal_steps_to_equal_ratios() {
        let d = Dimension {
            name: "k".into(),
            low: 1e3,
            high: 1e5,
            scale: Scale::Log,
        };
        // Two decades: u = 0.5 is the geometric middle 1e4, u = 0.25 is 10^3.5.
        assert!((d.to_real(0.5) - 1e4).abs() < 1e-8);
        assert!((d.to_real(0.25) - 10f64.powf(3.5)).abs() < 1e-8);
        assert!((d.to_unit(1e4) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn knob_indices_map_to_their_levels_and_back_to_level_centres() {
        // Paper 003's compression knob: indices 1..=12, each owning 1/12 of the unit interval.
        let d = Dimension {
            name: "knob".into(),
            low: 1.0,
            high: 12.0,
            scale: Scale::Integer,
        };
        assert_eq!(d.level_count(), Some(12));
        assert_eq!(d.to_real(0.0), 1.0);
        assert_eq!(d.to_real(0.999_999), 12.0);
        assert_eq!(d.to_real(1.0), 12.0);
        assert_eq!(d.to_real(1.0 / 12.0 + 1e-9), 2.0);
        assert!((d.to_unit(1.0) - 0.5 / 12.0).abs() < 1e-12);
        assert!((d.to_unit(12.0) - 11.5 / 12.0).abs() < 1e-12);
    }

    proptest! {
        #[test]
        fn every_planned_value_is_a_level_and_levels_are_balanced(
            n in 2usize..60, l in 2usize..30, seed in any::<u64>()
        ) {
            let levels: Vec<f64> = (0..l).map(|j| 10.0 + 2.5 * j as f64).collect();
            let space = Space::new(vec![
                Dimension::levels("a", levels.clone()),
                Dimension::linear("b", 0.0, 1.0),
            ]).unwrap();
            let design = crate::core::doe::latin_hypercube(&crate::core::doe::LhsSettings {
                samples: n,
                dims: 2,
                criterion: crate::core::doe::LhsCriterion::Random,
                iterations: 0,
                seed,
            });
            let continuous: Vec<f64> = design.iter().map(|p| p[1]).collect();
            let planned = space.plan_points(design);
            let mut count = vec![0usize; l];
            for (p, c) in planned.iter().zip(&continuous) {
                let x = space.to_real(p);
                let j = levels.iter().position(|v| *v == x[0]);
                prop_assert!(j.is_some(), "{} is not a level", x[0]);
                count[j.unwrap()] += 1;
                // The unit point stored is the level's centre; continuous inputs are untouched.
                prop_assert!((p[0] - (j.unwrap() as f64 + 0.5) / l as f64).abs() < 1e-12);
                prop_assert_eq!(p[1], *c);
            }
            let (lo, hi) = (n / l, n.div_ceil(l));
            prop_assert!(count.iter().all(|&c| c >= lo && c <= hi), "{count:?}");
        }

        #[test]
        fn snapping_is_idempotent_and_stays_in_the_unit_box(u in 0.0f64..=1.0, l in 2usize..40) {
            let d = Dimension { name: "k".into(), low: 0.0, high: (l - 1) as f64, scale: Scale::Integer };
            let space = Space::new(vec![d]).unwrap();
            let s = space.snap(&[u]);
            prop_assert!(s[0] > 0.0 && s[0] < 1.0);
            prop_assert_eq!(space.snap(&s), s.clone());
            prop_assert!((s[0] - u).abs() <= 0.5 / l as f64 + 1e-12);
        }
    }
}
