//! Stationary kernels with one length scale per input, unit variance (the process variance is
//! profiled out of the likelihood, see `fit`).

crate::core::names::name_table! {
    /// Correlation function.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Kernel: "kernel" {
        /// Matern 5/2: `(1 + √5 r + 5r²/3) exp(-√5 r)`.
        Matern52 = "matern52",
        /// Matern 3/2: `(1 + √3 r) exp(-√3 r)`.
        Matern32 = "matern32",
        /// Squared exponential: `exp(-r²/2)`.
        SquaredExponential = "se",
        /// Tensor product of one-dimensional Matern 5/2 correlations, `Π_k g(|d_k|/l_k)` with
        /// `g(s) = (1 + √5 s + 5s²/3) exp(-√5 s)` (the form of SMT and egobox).
        Matern52Product = "matern52_product",
        /// Tensor product of one-dimensional Matern 3/2 correlations, `Π_k (1 + √3 s_k) exp(-√3 s_k)`.
        Matern32Product = "matern32_product",
    }
}

const SQRT5: f64 = 2.236_067_977_499_79;
const SQRT3: f64 = 1.732_050_807_568_877_2;

impl Kernel {
    /// Whether the correlation is a product over inputs rather than a function of the scaled
    /// Euclidean distance; the isotropic methods ([`Kernel::corr`], [`Kernel::dcorr_over_r`])
    /// then give the one-dimensional factor `g(s)`.
    pub fn is_product(self) -> bool {
        matches!(self, Kernel::Matern52Product | Kernel::Matern32Product)
    }

    /// Correlation between two points already divided by the length scales.
    #[inline]
    pub fn corr_scaled(self, a: &[f64], b: &[f64]) -> f64 {
        match self {
            Kernel::Matern52Product | Kernel::Matern32Product => {
                self.product_corr(a.iter().zip(b).map(|(x, y)| x - y))
            }
            _ => self.corr(dist(a, b)),
        }
    }

    /// Correlation between `a` and `b` with length scales `l`.
    pub fn corr_between(self, a: &[f64], b: &[f64], l: &[f64]) -> f64 {
        match self {
            Kernel::Matern52Product | Kernel::Matern32Product => {
                self.product_corr(a.iter().zip(b).zip(l).map(|((x, y), s)| (x - y) / s))
            }
            _ => self.corr(Kernel::scaled_distance(a, b, l)),
        }
    }

    /// Product-kernel correlation at scaled differences `s_k`: the polynomial factors times one
    /// exponential of `Σ|s_k|`. Each factor is at most `exp(c |s_k|)`, so the polynomial product
    /// stays finite while the exponent is below ~700; beyond, the factors are multiplied
    /// one by one.
    pub(super) fn product_corr(self, s: impl Iterator<Item = f64> + Clone) -> f64 {
        let c = if self == Kernel::Matern52Product {
            SQRT5
        } else {
            SQRT3
        };
        let (mut poly, mut sum) = (1.0, 0.0);
        for v in s.clone() {
            let a = v.abs();
            poly *= self.factor_poly(a);
            sum += a;
        }
        if c * sum < 700.0 {
            poly * (-c * sum).exp()
        } else {
            s.map(|v| self.corr(v.abs())).product()
        }
    }

    #[inline]
    fn factor_poly(self, a: f64) -> f64 {
        if self == Kernel::Matern52Product {
            1.0 + SQRT5 * a + 5.0 / 3.0 * a * a
        } else {
            1.0 + SQRT3 * a
        }
    }

    /// For a product kernel, `g'(s)/g(s)` of the one-dimensional factor at a signed scaled
    /// difference `s` (odd in `s`, continuous at 0): `∂k/∂s_k = k · g'/g`, so
    /// `∂k/∂log l_k = -k s_k g'/g` and `∂k/∂x_k = k (g'/g) / l_k`. Zero for isotropic kernels.
    #[inline]
    pub fn factor_dlog(self, s: f64) -> f64 {
        let a = s.abs();
        match self {
            Kernel::Matern52Product => {
                -5.0 / 3.0 * s * (1.0 + SQRT5 * a) / (1.0 + SQRT5 * a + 5.0 / 3.0 * a * a)
            }
            Kernel::Matern32Product => -3.0 * s / (1.0 + SQRT3 * a),
            _ => 0.0,
        }
    }

    /// Correlation at scaled distance `r` (for product kernels: the one-dimensional factor
    /// `g(r)`).
    pub fn corr(self, r: f64) -> f64 {
        match self {
            Kernel::Matern52 | Kernel::Matern52Product => {
                (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * (-SQRT5 * r).exp()
            }
            Kernel::Matern32 | Kernel::Matern32Product => (1.0 + SQRT3 * r) * (-SQRT3 * r).exp(),
            Kernel::SquaredExponential => (-0.5 * r * r).exp(),
        }
    }

    /// `(1/r) dk/dr`, finite at `r = 0`; the building block of every derivative:
    /// `dk/d(log l_k) = -(1/r dk/dr) * d_k²/l_k²` and `dk/dx_k = (1/r dk/dr) * d_k/l_k²`.
    pub fn dcorr_over_r(self, r: f64) -> f64 {
        match self {
            Kernel::Matern52 | Kernel::Matern52Product => {
                -5.0 / 3.0 * (1.0 + SQRT5 * r) * (-SQRT5 * r).exp()
            }
            Kernel::Matern32 | Kernel::Matern32Product => -3.0 * (-SQRT3 * r).exp(),
            Kernel::SquaredExponential => -(-0.5 * r * r).exp(),
        }
    }

    /// [`Kernel::corr`] and [`Kernel::dcorr_over_r`] together, sharing the exponential.
    pub fn corr_and_dcorr_over_r(self, r: f64) -> (f64, f64) {
        match self {
            Kernel::Matern52 | Kernel::Matern52Product => {
                let e = (-SQRT5 * r).exp();
                (
                    (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * e,
                    -5.0 / 3.0 * (1.0 + SQRT5 * r) * e,
                )
            }
            Kernel::Matern32 | Kernel::Matern32Product => {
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

/// Euclidean distance between two points already divided by the length scales.
#[inline]
pub(super) fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_helper_matches_central_differences() {
        for k in Kernel::ALL {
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

    #[test]
    fn product_kernels_are_products_of_the_one_dimensional_correlation() {
        for (prod, iso) in [
            (Kernel::Matern52Product, Kernel::Matern52),
            (Kernel::Matern32Product, Kernel::Matern32),
        ] {
            assert_eq!(Kernel::from_name(prod.name()), Some(prod));
            // In 1-D the product form is the isotropic form.
            for (a, b, l) in [(0.1, 0.7, 0.3), (0.9, 0.2, 1.5), (0.4, 0.4, 0.2)] {
                let r = Kernel::scaled_distance(&[a], &[b], &[l]);
                assert!((prod.corr_between(&[a], &[b], &[l]) - iso.corr(r)).abs() < 1e-15);
            }
            // In 2-D it is the product of the 1-D values, not the isotropic value.
            let (a, b, l) = ([0.1, 0.8], [0.6, 0.3], [0.4, 0.7]);
            let want = iso.corr(0.5 / 0.4) * iso.corr(0.5 / 0.7);
            let got = prod.corr_between(&a, &b, &l);
            assert!((got - want).abs() < 1e-15, "{prod:?}: {got} vs {want}");
            assert!((got - iso.corr(Kernel::scaled_distance(&a, &b, &l))).abs() > 1e-3);
            let (sa, sb) = ([a[0] / l[0], a[1] / l[1]], [b[0] / l[0], b[1] / l[1]]);
            assert!((prod.corr_scaled(&sa, &sb) - want).abs() < 1e-15);
            // Far apart in many inputs: the one-by-one path, no overflow.
            let far = prod.corr_between(&[0.0; 400], &[1.0; 400], &[0.001; 400]);
            assert_eq!(far, 0.0);
            // g'/g against central differences of log g, and continuous at 0.
            for s in [-1.7, -0.3, 0.05, 0.8, 2.4] {
                let h = 1e-6;
                let fd =
                    (prod.corr(f64::abs(s + h)).ln() - prod.corr(f64::abs(s - h)).ln()) / (2.0 * h);
                assert!((fd - prod.factor_dlog(s)).abs() < 1e-8, "{prod:?} s={s}");
            }
            assert!(prod.factor_dlog(1e-12).abs() < 1e-11);
        }
    }
}
