//! `x^κ` for an exponent κ fixed per run (a gas law's polytropic index), within round-off of
//! `powf` at a fraction of its cost.
//!
//! `x = 2^e m` with `m` in [1, 2); `m` is taken to its nearest node `c_k = 1 + k/N` (N = 256,
//! exact in binary), so `x^κ = (2^e)^κ c_k^κ (1 + ε)^κ` with `1 + ε = m / c_k`, `|ε| ≤ 1/(2N)`.
//! The first two factors are tabulated by `powf` when the table is built; the last is the
//! binomial series `Σ C(κ, n) ε^n` to `n = 6`, whose first omitted term is below
//! `|C(κ, 7)| (1/512)^7 < 1e-19` for κ in [0, 2]. Rounding: `ε = m·(1/c_k) - 1` carries the two
//! roundings of `1/c_k` and of the product (the subtraction is exact, the product being within
//! 1/512 of 1), which the series turns into κ times that relative error; the series' own
//! evaluation, the two tabulated factors (`powf` is within 1 ulp) and the two products add
//! an ulp each: at most about 8 ulp (9e-16 relative) in all, against `powf`'s 1.
//!
//! `x` outside [2^-8, 2^8), zero, negative, subnormal or not finite goes to `powf`.

/// log2 of the number of mantissa nodes.
const NODE_BITS: u32 = 8;
/// Mantissa nodes per octave.
const NODES: usize = 1 << NODE_BITS;
/// Binomial coefficients `C(κ, n)` kept, n = 1..=SERIES_ORDER.
const SERIES_ORDER: usize = 6;
/// Octaves tabulated: `x` in [2^MIN_OCTAVE, 2^(MAX_OCTAVE + 1)).
const MIN_OCTAVE: i32 = -8;
const MAX_OCTAVE: i32 = 7;
/// The bits of an f64's mantissa, and the exponent bits of 1.0.
const MANTISSA_BITS: u64 = (1 << 52) - 1;
const ONE_EXPONENT_BITS: u64 = 0x3ff << 52;

/// `x^κ` for one κ: see the module's comment for the method and its error.
#[derive(Debug, Clone, PartialEq)]
pub struct Polytrope {
    exponent: f64,
    /// `(1/c_k, c_k^κ)` for the nodes `c_k = 1 + k/N`, k = 0..=N.
    nodes: Vec<(f64, f64)>,
    /// `(2^e)^κ` for e in MIN_OCTAVE..=MAX_OCTAVE.
    octaves: Vec<f64>,
    /// `C(κ, n)` for n = SERIES_ORDER down to 1 (Horner's order).
    series: [f64; SERIES_ORDER],
}

impl Polytrope {
    /// The tables for exponent `kappa` (N + 1 + 16 calls of `powf`).
    pub fn new(kappa: f64) -> Self {
        let nodes = (0..=NODES)
            .map(|k| {
                let c = 1.0 + k as f64 / NODES as f64;
                (1.0 / c, c.powf(kappa))
            })
            .collect();
        let octaves = (MIN_OCTAVE..=MAX_OCTAVE)
            .map(|e| 2f64.powi(e).powf(kappa))
            .collect();
        let mut binomial = [0.0; SERIES_ORDER];
        let mut c = 1.0;
        for (n, b) in binomial.iter_mut().enumerate() {
            c *= (kappa - n as f64) / (n + 1) as f64;
            *b = c;
        }
        binomial.reverse();
        Self {
            exponent: kappa,
            nodes,
            octaves,
            series: binomial,
        }
    }

    /// The exponent κ.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// `x^κ`, within 1e-15 relative of `x.powf(κ)` (exactly 1 at `x = 1`).
    pub fn pow(&self, x: f64) -> f64 {
        let bits = x.to_bits();
        // The sign bit sits above the exponent: a negative x reads as an octave far above
        // MAX_OCTAVE, zero and subnormals as -1023, infinities and NaN as 1024.
        let octave = (bits >> 52) as i32 - 1023;
        if !(MIN_OCTAVE..=MAX_OCTAVE).contains(&octave) {
            return x.powf(self.exponent);
        }
        let m = f64::from_bits((bits & MANTISSA_BITS) | ONE_EXPONENT_BITS);
        // The nearest node: (m - 1) N is exact, in [0, N).
        let k = ((m - 1.0) * NODES as f64 + 0.5) as usize;
        let (inverse, node_pow) = self.nodes[k];
        let eps = m * inverse - 1.0;
        let mut s = self.series[0];
        for &c in &self.series[1..] {
            s = s * eps + c;
        }
        self.octaves[(octave - MIN_OCTAVE) as usize] * node_pow * (1.0 + eps * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The module's error bound (about 8 ulp), rounded up.
    const REL_TOL: f64 = 1e-15;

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
            node in 0usize..=256,
            offset in prop_oneof![Just(0.0), Just(0.5), Just(-0.5), -0.5f64..0.5],
        ) {
            // The nodes themselves, halfway between two (|ε| largest) and anywhere near one.
            let m = (1.0 + (node as f64 + offset) / 256.0).clamp(1.0, 2.0 - f64::EPSILON);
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
