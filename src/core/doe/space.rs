//! The design space: named continuous dimensions with bounds, mapped to and from the unit box.

/// One continuous design dimension, in the model's SI unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Dimension {
    /// Parameter name, e.g. `front_spring_stiffness_n_per_m`.
    pub name: String,
    /// Lower bound in real units.
    pub low: f64,
    /// Upper bound in real units (strictly above `low`).
    pub high: f64,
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
    /// No dimension at all.
    #[error("the design space needs at least one dimension")]
    Empty,
}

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

    /// Unit-box coordinates to real units.
    pub fn to_real(&self, unit: &[f64]) -> Vec<f64> {
        unit.iter()
            .zip(&self.dims)
            .map(|(u, d)| d.low + u * (d.high - d.low))
            .collect()
    }

    /// Real units to unit-box coordinates (not clamped).
    pub fn to_unit(&self, real: &[f64]) -> Vec<f64> {
        real.iter()
            .zip(&self.dims)
            .map(|(x, d)| (x - d.low) / (d.high - d.low))
            .collect()
    }

    /// The centre of the box in real units (the paper's baseline).
    pub fn centre(&self) -> Vec<f64> {
        self.dims.iter().map(|d| 0.5 * (d.low + d.high)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reversed_and_non_finite_bounds_are_rejected() {
        let d = |lo, hi| Dimension {
            name: "k".into(),
            low: lo,
            high: hi,
        };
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
    fn unit_and_real_coordinates_round_trip() {
        let s = Space::new(vec![Dimension {
            name: "k".into(),
            low: 18_000.0,
            high: 35_000.0,
        }])
        .unwrap();
        assert_eq!(s.to_real(&[0.5]), vec![26_500.0]);
        let back = s.to_unit(&s.to_real(&[0.3]));
        assert!((back[0] - 0.3).abs() < 1e-12);
    }
}
