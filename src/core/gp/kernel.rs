//! Stationary kernels with one length scale per input, unit variance (the process variance is
//! profiled out of the likelihood, see `fit`).

/// Correlation function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// Matern 5/2: `(1 + √5 r + 5r²/3) exp(-√5 r)`.
    Matern52,
    /// Matern 3/2: `(1 + √3 r) exp(-√3 r)`.
    Matern32,
    /// Squared exponential: `exp(-r²/2)`.
    SquaredExponential,
}

const SQRT5: f64 = 2.236_067_977_499_79;
const SQRT3: f64 = 1.732_050_807_568_877_2;

impl Kernel {
    /// Stable name used in requests and storage.
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Matern52 => "matern52",
            Kernel::Matern32 => "matern32",
            Kernel::SquaredExponential => "se",
        }
    }

    /// Parses [`Kernel::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "matern52" => Some(Kernel::Matern52),
            "matern32" => Some(Kernel::Matern32),
            "se" => Some(Kernel::SquaredExponential),
            _ => None,
        }
    }

    /// Correlation at scaled distance `r`.
    pub fn corr(self, r: f64) -> f64 {
        match self {
            Kernel::Matern52 => (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * (-SQRT5 * r).exp(),
            Kernel::Matern32 => (1.0 + SQRT3 * r) * (-SQRT3 * r).exp(),
            Kernel::SquaredExponential => (-0.5 * r * r).exp(),
        }
    }

    /// `(1/r) dk/dr`, finite at `r = 0`; the building block of every derivative:
    /// `dk/d(log l_k) = -(1/r dk/dr) * d_k²/l_k²` and `dk/dx_k = (1/r dk/dr) * d_k/l_k²`.
    pub fn dcorr_over_r(self, r: f64) -> f64 {
        match self {
            Kernel::Matern52 => -5.0 / 3.0 * (1.0 + SQRT5 * r) * (-SQRT5 * r).exp(),
            Kernel::Matern32 => -3.0 * (-SQRT3 * r).exp(),
            Kernel::SquaredExponential => -(-0.5 * r * r).exp(),
        }
    }

    /// [`Kernel::corr`] and [`Kernel::dcorr_over_r`] together, sharing the exponential.
    pub fn corr_and_dcorr_over_r(self, r: f64) -> (f64, f64) {
        match self {
            Kernel::Matern52 => {
                let e = (-SQRT5 * r).exp();
                (
                    (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * e,
                    -5.0 / 3.0 * (1.0 + SQRT5 * r) * e,
                )
            }
            Kernel::Matern32 => {
                let e = (-SQRT3 * r).exp();
                ((1.0 + SQRT3 * r) * e, -3.0 * e)
            }
            Kernel::SquaredExponential => {
                let e = (-0.5 * r * r).exp();
                (e, -e)
            }
        }
    }

    /// Scaled distance between `a` and `b` with length scales `l`.
    pub fn scaled_distance(a: &[f64], b: &[f64], l: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(l)
            .map(|((x, y), s)| ((x - y) / s).powi(2))
            .sum::<f64>()
            .sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_helper_matches_central_differences() {
        for k in [
            Kernel::Matern52,
            Kernel::Matern32,
            Kernel::SquaredExponential,
        ] {
            for r in [0.05, 0.4, 1.3, 3.0] {
                let h = 1e-6;
                let fd = (k.corr(r + h) - k.corr(r - h)) / (2.0 * h);
                // Central differences of smooth functions at h = 1e-6: error ~1e-10.
                assert!((fd - k.dcorr_over_r(r) * r).abs() < 1e-8, "{k:?} r={r}");
            }
            assert!((k.corr(0.0) - 1.0).abs() < 1e-15);
            for r in [0.0, 0.7, 2.5] {
                assert_eq!(k.corr_and_dcorr_over_r(r), (k.corr(r), k.dcorr_over_r(r)));
            }
        }
    }
}
