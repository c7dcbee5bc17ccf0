//! `x^κ` for an exponent κ fixed per run (a gas law's polytropic index), within round-off of
//! `powf` at a fraction of its cost.
//!
//! `x = 2^e m` with `m` in [1, 2); `m` is taken to its nearest node `c_k = 1 + k/N` (N = 1024,
//! exact in binary), so `x^κ = (2^e)^κ c_k^κ (1 + ε)^κ` with `1 + ε = m / c_k`, `|ε| ≤ 1/(2N)`.
//! The first two factors are tabulated by `powf` when the table is built; the last is the
//! binomial series `Σ C(κ, n) ε^n` to `n = 4`, whose first omitted term is below
//! `|C(κ, 5)| (1/2048)^5 < 1e-18` for κ in [0, 2] (a hundredth of an ulp). Rounding:
//! `ε = m·(1/c_k) - 1` carries the two roundings of `1/c_k` and of the product (the subtraction
//! is exact, the product being within 1/2048 of 1), which the series turns into κ times that
//! relative error; the series' own evaluation, the two tabulated factors (`powf` is within
//! 1 ulp) and the two products add an ulp each: about 8 roundings in all, each at most 2^-52
//! relative (an ulp at the bottom of a binade), so within 2e-15 of `powf` (1.3e-15 the largest
//! seen in 2e7 draws over the table's range, 6.7e-16 for x in [0.5, 1.5]). The series is
//! evaluated in Estrin's form (`1 + ε(a + ε² b)`), so its chain of dependent operations is four
//! long, not eight.
//!
//! `x` outside [2^-8, 2^8), zero, negative, subnormal or not finite goes to `powf`.

/// log2 of the number of mantissa nodes.
const NODE_BITS: u32 = 10;
/// Mantissa nodes per octave.
const NODES: usize = 1 << NODE_BITS;
/// The mantissa bits below a node's index.
const BELOW_NODE: u32 = 52 - NODE_BITS;
/// Octaves tabulated: `x` in [2^MIN_OCTAVE, 2^(MAX_OCTAVE + 1)).
const MIN_OCTAVE: i32 = -8;
const MAX_OCTAVE: i32 = 7;
const OCTAVES: usize = (MAX_OCTAVE - MIN_OCTAVE + 1) as usize;
/// The bits of an f64's mantissa, and the exponent bits of 1.0.
const MANTISSA_BITS: u64 = (1 << 52) - 1;
const ONE_EXPONENT_BITS: u64 = 0x3ff << 52;

/// `x^κ` for one κ: see the module's comment for the method and its error.
#[derive(Debug, Clone, PartialEq)]
pub struct Polytrope {
    exponent: f64,
    /// `(1/c_k, c_k^κ)` for the nodes `c_k = 1 + k/N`, k = 0..=N.
    nodes: Box<[(f64, f64); NODES + 1]>,
    /// `(2^e)^κ` for e in MIN_OCTAVE..=MAX_OCTAVE.
    octaves: [f64; OCTAVES],
    /// `C(κ, n)` for n = 1..=4.
    series: [f64; 4],
}

impl Polytrope {
    /// The tables for exponent `kappa` (N + 1 + 16 calls of `powf`).
    pub fn new(kappa: f64) -> Self {
        let mut nodes = Box::new([(0.0, 0.0); NODES + 1]);
        for (k, node) in nodes.iter_mut().enumerate() {
            let c = 1.0 + k as f64 / NODES as f64;
            *node = (1.0 / c, c.powf(kappa));
        }
        let octaves = std::array::from_fn(|i| 2f64.powi(MIN_OCTAVE + i as i32).powf(kappa));
        let mut series = [0.0; 4];
        let mut c = 1.0;
        for (n, b) in series.iter_mut().enumerate() {
            c *= (kappa - n as f64) / (n + 1) as f64;
            *b = c;
        }
        Self {
            exponent: kappa,
            nodes,
            octaves,
            series,
        }
    }

    /// The exponent κ.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// `x^κ`, within 2e-15 relative of `x.powf(κ)` (exactly 1 at `x = 1`).
    #[inline]
    pub fn pow(&self, x: f64) -> f64 {
        let bits = x.to_bits();
        // The sign bit sits above the exponent: a negative x reads as an octave far above
        // MAX_OCTAVE, zero and subnormals as -1023, infinities and NaN as 1024.
        let octave = (bits >> 52) as i32 - 1023;
        if !(MIN_OCTAVE..=MAX_OCTAVE).contains(&octave) {
            return x.powf(self.exponent);
        }
        let mantissa = bits & MANTISSA_BITS;
        let m = f64::from_bits(mantissa | ONE_EXPONENT_BITS);
        // The nearest node, halves rounded up: in 0..=N.
        let k = ((mantissa + (1 << (BELOW_NODE - 1))) >> BELOW_NODE) as usize;
        let (inverse, node_pow) = self.nodes[k.min(NODES)];
        let eps = m * inverse - 1.0;
        let [c1, c2, c3, c4] = self.series;
        let series = 1.0 + eps * ((c1 + eps * c2) + (eps * eps) * (c3 + eps * c4));
        self.octaves[(octave - MIN_OCTAVE) as usize % OCTAVES] * node_pow * series
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The module's error bound: about 8 roundings of at most 2^-52 relative each.
    const REL_TOL: f64 = 2e-15;

    proptest! {
        #[test]
        fn pow_is_powf_to_round_off(
            kappa in 1.0f64..1.67,
            log2_x in -9.0f64..9.0,
        ) {
            let x = log2_x.exp2();
            let p = Polytrope::new(kappa);
            let (fast, libm) = (p.pow(x), x.powf(kappa));
            prop_assert!((fast / libm - 1.0).abs() <= REL_TOL, "{x}^{kappa}: {fast} vs {libm}");
        }

        #[test]
        fn pow_is_powf_to_round_off_at_and_between_the_nodes(
            kappa in 0.0f64..2.0,
            octave in -8i32..8,
            node in 0usize..=1024,
            offset in prop_oneof![Just(0.0), Just(0.5), Just(-0.5), -0.5f64..0.5],
        ) {
            // The nodes themselves, halfway between two (|ε| largest) and anywhere near one.
            let m = (1.0 + (node as f64 + offset) / 1024.0).clamp(1.0, 2.0 - f64::EPSILON);
            let x = m * 2f64.powi(octave);
            let (fast, libm) = (Polytrope::new(kappa).pow(x), x.powf(kappa));
            prop_assert!((fast / libm - 1.0).abs() <= REL_TOL, "{x}^{kappa}: {fast} vs {libm}");
        }
    }

    #[test]
    fn one_is_exact_and_values_outside_the_table_are_powf_s() {
        let p = Polytrope::new(1.4);
        assert_eq!(p.pow(1.0), 1.0);
        assert_eq!(p.pow(2.0), 2f64.powf(1.4));
        for x in [0.0, -1.0, 1e-300, 1e-3, 300.0, 1e300, f64::INFINITY] {
            assert_eq!(p.pow(x).to_bits(), x.powf(1.4).to_bits(), "{x}");
        }
        assert!(p.pow(f64::NAN).is_nan());
    }
}
