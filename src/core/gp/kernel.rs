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

/// `e^x`, within one unit in the last place of the correctly rounded value for
/// `-708 ≤ x ≤ 709` (the kernels need `x ≤ 0`); 0 below, where `e^x` is subnormal, `+inf`
/// above (early: `e^x` overflows only at 709.78), NaN for NaN,
/// written without branches or calls so that loops over it vectorise (see
/// [`super::linalg::vectorised`]). Cody and Waite's reduction `x = k ln 2 + r`, `|r| ≤ ln 2 / 2`
/// (`k` rounded by the 1.5·2⁵² shift, `ln 2` in two parts so that `k ln2_hi` is exact), `e^r`
/// by its Taylor polynomial to degree 13 (truncation below `0.35^14/14! ≈ 4e-18`), and `2^k`
/// put into the exponent bits. Plain arithmetic, no fused multiply-add: the same bits on every
/// machine, whatever the vector width.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // fdlibm's split of ln 2: the high part has 32 trailing zero bits.
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 2⁵² + 2⁵¹: adding it rounds to an integer, kept in the low bits of the sum.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    const LOW: f64 = -708.0;
    const HIGH: f64 = 709.0;
    let xc = x.clamp(LOW, HIGH);
    let t = xc * LOG2E + SHIFT;
    let k = t - SHIFT;
    let r = xc - k * LN2_HI - k * LN2_LO;
    let mut p = 1.0 / 6_227_020_800.0;
    for c in [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + c;
    }
    // The low 12 bits of t's bits are k mod 2¹²; with the bias they are the exponent field of
    // 2^k for -1022 ≤ k ≤ 1023, which the clamp keeps k within.
    let v = p * f64::from_bits(t.to_bits().wrapping_add(1023) << 52);
    if x < LOW {
        0.0
    } else if x > HIGH {
        f64::INFINITY
    } else if x.is_nan() {
        x
    } else {
        v
    }
}

// Each correlation with the exponential as a parameter: one point at a time the kernels use
// libm's `exp` (table-driven, 17 against our 39 ns a call when each waits on the last), slices
// of points use [`exp`], which vectorises (docs/BENCHMARKS.md, 2026-12-18).

#[inline(always)]
fn matern52(r: f64, e: impl Fn(f64) -> f64) -> f64 {
    (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * e(-SQRT5 * r)
}

#[inline(always)]
fn matern32(r: f64, e: impl Fn(f64) -> f64) -> f64 {
    (1.0 + SQRT3 * r) * e(-SQRT3 * r)
}

#[inline(always)]
fn squared_exponential(r: f64, e: impl Fn(f64) -> f64) -> f64 {
    e(-0.5 * r * r)
}

#[inline(always)]
fn matern52_and_dcorr_over_r(r: f64, e: impl Fn(f64) -> f64) -> (f64, f64) {
    let e = e(-SQRT5 * r);
    (
        (1.0 + SQRT5 * r + 5.0 / 3.0 * r * r) * e,
        -5.0 / 3.0 * (1.0 + SQRT5 * r) * e,
    )
}

#[inline(always)]
fn matern32_and_dcorr_over_r(r: f64, e: impl Fn(f64) -> f64) -> (f64, f64) {
    let e = e(-SQRT3 * r);
    ((1.0 + SQRT3 * r) * e, -3.0 * e)
}

#[inline(always)]
fn squared_exponential_and_dcorr_over_r(r: f64, e: impl Fn(f64) -> f64) -> (f64, f64) {
    let e = e(-0.5 * r * r);
    (e, -e)
}

impl Kernel {
    /// Whether the correlation is a product over inputs rather than a function of the scaled
    /// Euclidean distance; the isotropic methods ([`Kernel::corr`], [`Kernel::dcorr_over_r`])
    /// then give the one-dimensional factor `g(s)`.
    pub fn is_product(self) -> bool {
        matches!(self, Kernel::Matern52Product | Kernel::Matern32Product)
    }

    /// Correlation between two points already divided by the length scales.
    #[inline(always)]
    pub fn corr_scaled(self, a: &[f64], b: &[f64]) -> f64 {
        match self {
            Kernel::Matern52Product | Kernel::Matern32Product => {
                self.product_corr(a.iter().zip(b).map(|(x, y)| x - y))
            }
            _ => self.corr(dist(a, b)),
        }
    }

    /// Correlation between `a` and `b` with length scales `l`.
    #[inline(always)]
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
    #[inline(always)]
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

    /// For a product kernel, the rate `c` of its one-dimensional factor
    /// `g(a) = p(a) exp(-c a)` ([`Kernel::factor_poly`] is `p`): √5 or √3.
    #[inline(always)]
    pub(super) fn factor_rate(self) -> f64 {
        if self == Kernel::Matern52Product {
            SQRT5
        } else {
            SQRT3
        }
    }

    /// The polynomial `p(a)` of a product kernel's one-dimensional factor at `a = |s| ≥ 0`.
    #[inline(always)]
    pub(super) fn factor_poly(self, a: f64) -> f64 {
        if self == Kernel::Matern52Product {
            1.0 + SQRT5 * a + 5.0 / 3.0 * a * a
        } else {
            1.0 + SQRT3 * a
        }
    }

    /// For a product kernel, `g'(s)/g(s)` of the one-dimensional factor at a signed scaled
    /// difference `s` (odd in `s`, continuous at 0): `∂k/∂s_k = k · g'/g`, so
    /// `∂k/∂log l_k = -k s_k g'/g` and `∂k/∂x_k = k (g'/g) / l_k`. Zero for isotropic kernels.
    #[inline(always)]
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
    #[inline(always)]
    pub fn corr(self, r: f64) -> f64 {
        match self {
            Kernel::Matern52 | Kernel::Matern52Product => matern52(r, f64::exp),
            Kernel::Matern32 | Kernel::Matern32Product => matern32(r, f64::exp),
            Kernel::SquaredExponential => squared_exponential(r, f64::exp),
        }
    }

    /// [`Kernel::corr`] of the square roots of `squared` (squared scaled distances), in place:
    /// the same values, with the kernel chosen once for the whole slice, so that the loop
    /// vectorises inside [`super::linalg::vectorised`].
    #[inline(always)]
    pub fn corr_of_squared_in_place(self, squared: &mut [f64]) {
        match self {
            Kernel::Matern52 | Kernel::Matern52Product => squared
                .iter_mut()
                .for_each(|v| *v = matern52(v.sqrt(), exp)),
            Kernel::Matern32 | Kernel::Matern32Product => squared
                .iter_mut()
                .for_each(|v| *v = matern32(v.sqrt(), exp)),
            Kernel::SquaredExponential => squared
                .iter_mut()
                .for_each(|v| *v = squared_exponential(v.sqrt(), exp)),
        }
    }

    /// `(1/r) dk/dr`, finite at `r = 0`; the building block of every derivative:
    /// `dk/d(log l_k) = -(1/r dk/dr) * d_k²/l_k²` and `dk/dx_k = (1/r dk/dr) * d_k/l_k²`.
    #[inline(always)]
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
    #[inline(always)]
    pub fn corr_and_dcorr_over_r(self, r: f64) -> (f64, f64) {
        match self {
            Kernel::Matern52 | Kernel::Matern52Product => matern52_and_dcorr_over_r(r, f64::exp),
            Kernel::Matern32 | Kernel::Matern32Product => matern32_and_dcorr_over_r(r, f64::exp),
            Kernel::SquaredExponential => squared_exponential_and_dcorr_over_r(r, f64::exp),
        }
    }

    /// [`Kernel::corr_and_dcorr_over_r`] of the square roots of `squared`, into `corr` and
    /// `dcorr_over_r` (as long as `squared`), with the kernel chosen once for the slice.
    #[inline(always)]
    pub fn corr_and_dcorr_over_r_of_squared(
        self,
        squared: &[f64],
        corr: &mut [f64],
        dcorr_over_r: &mut [f64],
    ) {
        let pairs = squared.iter().zip(corr).zip(dcorr_over_r);
        match self {
            Kernel::Matern52 | Kernel::Matern52Product => {
                pairs.for_each(|((v, c), w)| (*c, *w) = matern52_and_dcorr_over_r(v.sqrt(), exp))
            }
            Kernel::Matern32 | Kernel::Matern32Product => {
                pairs.for_each(|((v, c), w)| (*c, *w) = matern32_and_dcorr_over_r(v.sqrt(), exp))
            }
            Kernel::SquaredExponential => pairs.for_each(|((v, c), w)| {
                (*c, *w) = squared_exponential_and_dcorr_over_r(v.sqrt(), exp)
            }),
        }
    }

    /// Squared scaled distance between `a` and `b` with length scales `l`.
    #[inline(always)]
    pub fn squared_scaled_distance(a: &[f64], b: &[f64], l: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(l)
            .map(|((x, y), s)| ((x - y) / s).powi(2))
            .sum::<f64>()
    }

    /// Scaled distance between `a` and `b` with length scales `l`.
    pub fn scaled_distance(a: &[f64], b: &[f64], l: &[f64]) -> f64 {
        Kernel::squared_scaled_distance(a, b, l).sqrt()
    }
}

/// Euclidean distance between two points already divided by the length scales.
#[inline(always)]
pub(super) fn dist(a: &[f64], b: &[f64]) -> f64 {
    squared_dist(a, b).sqrt()
}

/// [`dist`] squared.
#[inline(always)]
pub(super) fn squared_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exponential_is_within_one_ulp_of_libm_on_its_range() {
        // glibc's exp is correctly rounded in all but rare cases (its documented bound is
        // 0.502 ulp), so one ulp of it plus its half bounds ours; checked on a dense grid of
        // the kernels' range x ≤ 0, across the reduction's boundaries, and a little above 0.
        let mut worst = 0.0f64;
        let grid = (0..400_000).map(|i| -708.0 * (i as f64 / 400_000.0).powi(2));
        let boundaries = (-1021..=1021).flat_map(|k| {
            let x = k as f64 * std::f64::consts::LN_2 / 2.0;
            [x, x.next_up(), x.next_down()]
        });
        for x in grid
            .chain(boundaries)
            .filter(|x| (-708.0..=709.0).contains(x))
        {
            let (got, want) = (exp(x), x.exp());
            worst = worst.max((got - want).abs() / (want * f64::EPSILON));
        }
        assert!(worst <= 1.5, "worst {worst} ulp");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-709.0), 0.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(710.0), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
    }

    proptest::proptest! {
        #[test]
        fn the_exponential_is_within_one_ulp_of_libm_anywhere_in_its_range(x in -708.0f64..709.0) {
            let (got, want) = (exp(x), x.exp());
            proptest::prop_assert!((got - want).abs() <= 1.5 * want * f64::EPSILON, "{x}: {got} {want}");
        }
    }

    #[test]
    fn slices_of_correlations_agree_with_the_pointwise_ones() {
        // The slice forms use our exponential, the pointwise ones libm's: within the one ulp
        // of the exponential (and its half for libm's rounding), times the polynomial's.
        for k in Kernel::ALL {
            let r: Vec<f64> = (0..500).map(|i| i as f64 * 0.02).collect();
            let mut sq: Vec<f64> = r.iter().map(|v| v * v).collect();
            let (mut c, mut w) = (vec![0.0; r.len()], vec![0.0; r.len()]);
            k.corr_and_dcorr_over_r_of_squared(&sq, &mut c, &mut w);
            k.corr_of_squared_in_place(&mut sq);
            for (i, &ri) in r.iter().enumerate() {
                let r = (ri * ri).sqrt();
                let (want_c, want_w) = k.corr_and_dcorr_over_r(r);
                for (got, want) in [(sq[i], want_c), (c[i], want_c), (w[i], want_w)] {
                    assert!(
                        (got - want).abs() <= 4.0 * f64::EPSILON * want.abs(),
                        "{k:?} r={r}: {got} vs {want}"
                    );
                }
            }
        }
    }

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
