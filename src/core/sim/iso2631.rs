//! ISO 2631-1 frequency weightings and whole-body vibration metrics.
//!
//! The weightings are the transfer functions of ISO 2631-1:1997 Annex A (identical in ISO 8041):
//! with `s = jω`, `ω_i = 2π f_i` and `Q1 = Q2 = 1/√2`,
//!
//! - band-limit high-pass `Hh = 1/(1 + √2 ω1/s + (ω1/s)²)`
//! - band-limit low-pass `Hl = 1/(1 + √2 s/ω2 + (s/ω2)²)`
//! - acceleration-velocity transition `Ht = (1 + s/ω3)/(1 + s/(Q4 ω4) + (s/ω4)²)`
//! - upward step `Hs = (1 + s/(Q5 ω5) + (s/ω5)²)/(1 + s/(Q6 ω6) + (s/ω6)²) · (ω5/ω6)²`
//!
//! and `W = K·Hh·Hl·Ht·Hs`, a factor being 1 where its frequency is infinite. The paper-faithful
//! option [`Weighting::WkZuoNayfeh`] is the third-order fit of seed 000 eq. 7 (Zuo and Nayfeh
//! 2003), `(80.03 s² + 989.0 s + 0.02108)/(s³ + 78.92 s² + 2412 s + 5614)`, within ±1.6 dB of
//! `Wk` over 0.5-80 Hz but far too high below 0.4 Hz (it lacks the band-limiting high-pass).
//!
//! [`WeightingFilter`] discretises each analogue second-order section by the bilinear
//! transform, pre-warped at that section's own characteristic frequency (ω1 for `Hh`, ω2 for
//! `Hl`, ω4 for `Ht`, √(ω5 ω6) for `Hs`; for Zuo-Nayfeh the natural frequency of its complex
//! pole pair and the corner of its real pole), so every corner lands exactly where the analogue
//! one is and the remaining error is the bilinear frequency warping away from those points. At
//! 1 kHz that error is below 0.15 dB up to 80 Hz (0.19 dB for Zuo-Nayfeh); the lowest accepted
//! rate ([`Weighting::min_sample_rate_hz`], 400 Hz for the 100 Hz weightings) keeps it below
//! 1 dB up to 0.8·f2.
//!
//! Metrics ([`ride_metrics`]) follow ISO 2631-1 §6: weighted rms, VDV, MTVV by the *linear*
//! running rms over τ = 1 s (ISO 2631-1 eq. 2), crest factor and peak.

use super::error::SimError;
use nalgebra::Complex;
use std::f64::consts::{PI, SQRT_2};

/// An ISO 2631-1 frequency weighting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Weighting {
    /// Vertical (z) on the seat and feet, health and comfort.
    Wk,
    /// Horizontal (x, y) on the seat.
    Wd,
    /// Fore-aft (x) on the seat-back.
    Wc,
    /// Rotational (roll, pitch, yaw) on the seat; input in rad/s².
    We,
    /// Vertical on the head of a recumbent person.
    Wj,
    /// Motion sickness, vertical, 0.1-0.5 Hz.
    Wf,
    /// The third-order rational fit of `Wk` by Zuo and Nayfeh (seed 000 eq. 7).
    WkZuoNayfeh,
}

impl Weighting {
    /// Every weighting, in declaration order.
    pub const ALL: [Weighting; 7] = [
        Weighting::Wk,
        Weighting::Wd,
        Weighting::Wc,
        Weighting::We,
        Weighting::Wj,
        Weighting::Wf,
        Weighting::WkZuoNayfeh,
    ];

    /// The name used in requests and reports: `Wk`, `Wd`, `Wc`, `We`, `Wj`, `Wf`,
    /// `Wk_zuo_nayfeh`.
    pub fn name(self) -> &'static str {
        match self {
            Weighting::Wk => "Wk",
            Weighting::Wd => "Wd",
            Weighting::Wc => "Wc",
            Weighting::We => "We",
            Weighting::Wj => "Wj",
            Weighting::Wf => "Wf",
            Weighting::WkZuoNayfeh => "Wk_zuo_nayfeh",
        }
    }

    /// The weighting of a [`name`](Self::name), ignoring case and reading `-` as `_`.
    pub fn from_name(s: &str) -> Option<Self> {
        let wanted = s.trim().replace('-', "_");
        Self::ALL
            .into_iter()
            .find(|w| w.name().eq_ignore_ascii_case(&wanted))
    }

    /// The upper corner of the weighting's band (Hz): `f2` of Annex A, and 100 Hz for the
    /// Zuo-Nayfeh fit (the band of the `Wk` it approximates).
    pub fn band_upper_hz(self) -> f64 {
        match self {
            Weighting::WkZuoNayfeh => 100.0,
            w => annex_a(w).map_or(100.0, |p| p.f2),
        }
    }

    /// The lowest sample rate [`WeightingFilter::new`] accepts: `4 × f2` for the Annex A
    /// weightings (400 Hz for all but `Wf`, 2.52 Hz for `Wf`), which keeps the bilinear warping
    /// error below 1 dB up to 0.8·f2 (80 Hz); 500 Hz for Zuo-Nayfeh, whose pre-warp points
    /// (0.40 and 7.5 Hz) lie far below 80 Hz, so its warping error there is larger (-0.77 dB at
    /// 500 Hz, -1.26 dB at 400 Hz).
    pub fn min_sample_rate_hz(self) -> f64 {
        match self {
            Weighting::WkZuoNayfeh => 500.0,
            w => 4.0 * w.band_upper_hz(),
        }
    }
}

/// Annex A parameters of one weighting; `f64::INFINITY` where a factor is absent.
#[derive(Debug, Clone, Copy)]
struct AnnexA {
    f1: f64,
    f2: f64,
    f3: f64,
    f4: f64,
    q4: f64,
    f5: f64,
    q5: f64,
    f6: f64,
    q6: f64,
    k: f64,
}

/// The Annex A parameters (physics.json `iso2631_1_weighting_parameters`), `None` for the
/// Zuo-Nayfeh fit.
fn annex_a(w: Weighting) -> Option<AnnexA> {
    let inf = f64::INFINITY;
    let p = |f1, f2, f3, f4, q4, f5, q5, f6, q6| AnnexA {
        f1,
        f2,
        f3,
        f4,
        q4,
        f5,
        q5,
        f6,
        q6,
        k: 1.0,
    };
    Some(match w {
        Weighting::Wk => p(0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),
        Weighting::Wd => p(0.4, 100.0, 2.0, 2.0, 0.63, inf, 1.0, inf, 1.0),
        Weighting::Wc => p(0.4, 100.0, 8.0, 8.0, 0.63, inf, 1.0, inf, 1.0),
        Weighting::We => p(0.4, 100.0, 1.0, 1.0, 0.63, inf, 1.0, inf, 1.0),
        Weighting::Wj => p(0.4, 100.0, inf, inf, 1.0, 3.75, 0.91, 5.32, 0.91),
        Weighting::Wf => p(0.08, 0.63, inf, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80),
        Weighting::WkZuoNayfeh => return None,
    })
}

/// An analogue section `(b0 + b1 s + b2 s²)/(a0 + a1 s + a2 s²)` with the angular frequency
/// (rad/s) at which its bilinear transform is pre-warped. First-order sections have
/// `a2 = b2 = 0`.
#[derive(Debug, Clone, Copy)]
struct AnalogSection {
    b: [f64; 3],
    a: [f64; 3],
    prewarp_rad_s: f64,
}

impl AnalogSection {
    fn response(&self, s: Complex<f64>) -> Complex<f64> {
        let num = self.b[0] + s * (self.b[1] + s * self.b[2]);
        let den = self.a[0] + s * (self.a[1] + s * self.a[2]);
        num / den
    }
}

/// The analogue sections of a weighting, the gain `K` folded into the first one.
fn analog_sections(w: Weighting) -> Vec<AnalogSection> {
    let Some(p) = annex_a(w) else {
        return zuo_nayfeh_sections();
    };
    let om = |f: f64| 2.0 * PI * f;
    let (w1, w2) = (om(p.f1), om(p.f2));
    let mut out = vec![
        // Hh = s²/(s² + √2 ω1 s + ω1²)
        AnalogSection {
            b: [0.0, 0.0, p.k],
            a: [w1 * w1, SQRT_2 * w1, 1.0],
            prewarp_rad_s: w1,
        },
        // Hl = 1/(1 + √2 s/ω2 + s²/ω2²)
        AnalogSection {
            b: [1.0, 0.0, 0.0],
            a: [1.0, SQRT_2 / w2, 1.0 / (w2 * w2)],
            prewarp_rad_s: w2,
        },
    ];
    if p.f4.is_finite() {
        let (w3, w4) = (om(p.f3), om(p.f4));
        // 1/ω3 = 0 when f3 is infinite (Wf): the numerator is 1.
        out.push(AnalogSection {
            b: [1.0, 1.0 / w3, 0.0],
            a: [1.0, 1.0 / (p.q4 * w4), 1.0 / (w4 * w4)],
            prewarp_rad_s: w4,
        });
    }
    if p.f5.is_finite() && p.f6.is_finite() {
        let (w5, w6) = (om(p.f5), om(p.f6));
        let g = (w5 / w6).powi(2);
        out.push(AnalogSection {
            b: [g, g / (p.q5 * w5), g / (w5 * w5)],
            a: [1.0, 1.0 / (p.q6 * w6), 1.0 / (w6 * w6)],
            prewarp_rad_s: (w5 * w6).sqrt(),
        });
    }
    out
}

/// Zuo-Nayfeh numerator and denominator, ascending powers of s (seed 000 eq. 7).
const ZN_NUM: [f64; 3] = [0.02108, 989.0, 80.03];
const ZN_DEN: [f64; 4] = [5614.0, 2412.0, 78.92, 1.0];

/// The Zuo-Nayfeh fit as a biquad (its numerator over the complex pole pair) times a
/// first-order section (its real pole), found by Newton's method and deflation.
fn zuo_nayfeh_sections() -> Vec<AnalogSection> {
    let [c0, c1, c2, _] = ZN_DEN;
    let p = |s: f64| c0 + s * (c1 + s * (c2 + s));
    let dp = |s: f64| c1 + s * (2.0 * c2 + 3.0 * s);
    let mut r = -c0 / c1;
    for _ in 0..50 {
        r -= p(r) / dp(r);
    }
    // s³ + c2 s² + c1 s + c0 = (s - r)(s² + q1 s + q0)
    let q1 = c2 + r;
    let q0 = c1 + r * q1;
    vec![
        AnalogSection {
            b: ZN_NUM,
            a: [q0, q1, 1.0],
            prewarp_rad_s: q0.sqrt(),
        },
        AnalogSection {
            b: [1.0, 0.0, 0.0],
            a: [-r, 1.0, 0.0],
            prewarp_rad_s: -r,
        },
    ]
}

/// `|W(j 2π f)|` of the continuous-time weighting (analytic).
///
/// The Annex A weightings are the product of their sections; the Zuo-Nayfeh fit is evaluated
/// from its unfactored polynomials.
pub fn magnitude(w: Weighting, f_hz: f64) -> f64 {
    let s = Complex::new(0.0, 2.0 * PI * f_hz);
    if w == Weighting::WkZuoNayfeh {
        let num = ZN_NUM
            .iter()
            .rev()
            .fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c);
        let den = ZN_DEN
            .iter()
            .rev()
            .fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c);
        return (num / den).norm();
    }
    analog_sections(w)
        .iter()
        .fold(Complex::new(1.0, 0.0), |h, sec| h * sec.response(s))
        .norm()
}

/// One digital second-order section in transposed direct form II.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    s1: f64,
    s2: f64,
}

impl Biquad {
    /// The bilinear transform `s = c (1 - z⁻¹)/(1 + z⁻¹)`, `c = ω_p / tan(ω_p T/2)`, of an
    /// analogue section; first-order sections stay first order (no pole at z = -1).
    fn bilinear(sec: &AnalogSection, sample_rate_hz: f64) -> Self {
        let wp = sec.prewarp_rad_s;
        let c = wp / (wp / (2.0 * sample_rate_hz)).tan();
        let [b0, b1, b2] = sec.b;
        let [a0, a1, a2] = sec.a;
        let (nb, na) = if a2 == 0.0 && b2 == 0.0 {
            // Multiply by (1 + z⁻¹): b0 (1 + z⁻¹) + b1 c (1 - z⁻¹).
            (
                [b0 + b1 * c, b0 - b1 * c, 0.0],
                [a0 + a1 * c, a0 - a1 * c, 0.0],
            )
        } else {
            let c2 = c * c;
            (
                [
                    b0 + b1 * c + b2 * c2,
                    2.0 * (b0 - b2 * c2),
                    b0 - b1 * c + b2 * c2,
                ],
                [
                    a0 + a1 * c + a2 * c2,
                    2.0 * (a0 - a2 * c2),
                    a0 - a1 * c + a2 * c2,
                ],
            )
        };
        let n = na[0];
        Biquad {
            b0: nb[0] / n,
            b1: nb[1] / n,
            b2: nb[2] / n,
            a1: na[1] / n,
            a2: na[2] / n,
            s1: 0.0,
            s2: 0.0,
        }
    }

    #[inline]
    fn process(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.s1;
        self.s1 = self.b1 * x - self.a1 * y + self.s2;
        self.s2 = self.b2 * x - self.a2 * y;
        y
    }
}

/// A digital ISO 2631-1 weighting filter: the analogue sections discretised by the
/// pre-warped bilinear transform and run in cascade, starting at rest.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightingFilter {
    weighting: Weighting,
    sample_rate_hz: f64,
    sections: Vec<Biquad>,
}

impl WeightingFilter {
    /// The filter of `w` at `sample_rate_hz`.
    ///
    /// Refuses (as [`SimError::InvalidSettings`]) a rate that is not finite or below
    /// [`Weighting::min_sample_rate_hz`]: the band-limiting low-pass at `f2` needs the Nyquist
    /// frequency well above it, and below that rate the warping error exceeds 1 dB inside the
    /// band.
    pub fn new(w: Weighting, sample_rate_hz: f64) -> Result<Self, SimError> {
        let min = w.min_sample_rate_hz();
        if !(sample_rate_hz.is_finite() && sample_rate_hz >= min) {
            return Err(SimError::InvalidSettings {
                name: "sample_rate_hz".into(),
                reason: format!(
                    "{sample_rate_hz} Hz is too low for {}: its band reaches {} Hz and the \
                     digital filter needs at least {min} Hz, so that the bilinear warping error \
                     stays below 1 dB inside the band",
                    w.name(),
                    w.band_upper_hz()
                ),
            });
        }
        let sections = analog_sections(w)
            .iter()
            .map(|s| Biquad::bilinear(s, sample_rate_hz))
            .collect();
        Ok(Self {
            weighting: w,
            sample_rate_hz,
            sections,
        })
    }

    /// The weighting this filter applies.
    pub fn weighting(&self) -> Weighting {
        self.weighting
    }

    /// The sample rate it was built for (Hz).
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Filters one sample.
    pub fn process(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.process(v))
    }

    /// Returns the filter to rest (all states zero).
    pub fn reset(&mut self) {
        for s in &mut self.sections {
            s.s1 = 0.0;
            s.s2 = 0.0;
        }
    }

    /// The digital filter's gain at `f_hz`, `|H(e^{j 2π f/fs})|` (for checks and plots).
    pub fn digital_magnitude(&self, f_hz: f64) -> f64 {
        let z_inv = Complex::from_polar(1.0, -2.0 * PI * f_hz / self.sample_rate_hz);
        self.sections
            .iter()
            .fold(Complex::new(1.0, 0.0), |h, s| {
                let num = s.b0 + z_inv * (s.b1 + z_inv * s.b2);
                let den = 1.0 + z_inv * (s.a1 + z_inv * s.a2);
                h * num / den
            })
            .norm()
    }
}

/// The weighted signal of `x` sampled every `dt_s` (filter starts at rest).
pub fn weighted(w: Weighting, x: &[f64], dt_s: f64) -> Result<Vec<f64>, SimError> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(SimError::InvalidSettings {
            name: "dt_s".into(),
            reason: format!("the time step must be finite and positive, got {dt_s}"),
        });
    }
    let mut f = WeightingFilter::new(w, 1.0 / dt_s)?;
    Ok(x.iter().map(|&v| f.process(v)).collect())
}

/// ISO 2631-1 metrics of a weighted signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RideMetrics {
    /// Weighted rms `aw = [1/T ∫ a² dt]^½` (m/s², or rad/s² for `We`).
    pub rms: f64,
    /// Vibration dose value `[∫ a⁴ dt]^¼` (m/s^1.75).
    pub vdv_m_per_s1_75: f64,
    /// Maximum transient vibration value: the largest linear running rms over τ = 1 s.
    pub mtvv: f64,
    /// `peak / rms` (0 for a zero signal).
    pub crest_factor: f64,
    /// `max |a|`.
    pub peak: f64,
}

/// Integration time of the running rms behind MTVV (ISO 2631-1 §6.3.1: τ = 1 s).
pub const MTVV_TAU_S: f64 = 1.0;

/// Metrics of an already weighted signal sampled every `dt_s` from `t = 0`.
///
/// - `rms` and VDV integrate `a²` and `a⁴` over `T = (n-1) dt` by composite Simpson's rule
///   (a trapezoid closing an odd interval count), as [`super::signal::rms_time`] does.
/// - MTVV is the maximum of the **linear** running rms `[1/τ ∫_{t0-τ}^{t0} a² dt]^½`
///   (ISO 2631-1 eq. 2), τ = 1 s, each window the mean of `a²` over the `round(τ/dt)` latest
///   samples, at every `t0 ≥ τ`; a record shorter than τ gives the rms of the whole record.
///   The exponential form (eq. 3) is [`mtvv_exponential`].
/// - crest factor `= peak/rms` (0 when rms is 0), peak `= max |a|`.
///
/// An empty signal gives all zeros.
pub fn ride_metrics(weighted: &[f64], dt_s: f64) -> RideMetrics {
    let n = weighted.len();
    if n == 0 {
        return RideMetrics {
            rms: 0.0,
            vdv_m_per_s1_75: 0.0,
            mtvv: 0.0,
            crest_factor: 0.0,
            peak: 0.0,
        };
    }
    let rms = super::signal::rms_time(weighted, dt_s);
    let vdv = if n == 1 {
        0.0
    } else {
        let a4: Vec<f64> = weighted.iter().map(|a| a.powi(4)).collect();
        simpson(&a4, dt_s).max(0.0).powf(0.25)
    };
    let peak = weighted.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    let crest_factor = if rms > 0.0 { peak / rms } else { 0.0 };
    RideMetrics {
        rms,
        vdv_m_per_s1_75: vdv,
        mtvv: mtvv_linear(weighted, dt_s, MTVV_TAU_S),
        crest_factor,
        peak,
    }
}

/// Composite Simpson integral of samples at `0, dt, ...` (trapezoid on a last odd interval).
fn simpson(y: &[f64], dt_s: f64) -> f64 {
    let n = y.len();
    if n < 2 {
        return 0.0;
    }
    let intervals = n - 1;
    let even = intervals - intervals % 2;
    let mut integral = 0.0;
    if even > 0 {
        let mut s = y[0] + y[even];
        for (i, v) in y.iter().enumerate().take(even).skip(1) {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * v;
        }
        integral += s * dt_s / 3.0;
    }
    if even < intervals {
        integral += 0.5 * dt_s * (y[even] + y[even + 1]);
    }
    integral
}

/// Maximum of the linear running rms over windows of `round(tau/dt)` samples.
fn mtvv_linear(a: &[f64], dt_s: f64, tau_s: f64) -> f64 {
    let w = ((tau_s / dt_s).round() as usize).max(1);
    if a.len() < w {
        return super::signal::rms_time(a, dt_s);
    }
    // Running sum of a², recomputed exactly every `w` steps so rounding cannot accumulate.
    let mut sum: f64 = a[..w].iter().map(|v| v * v).sum();
    let mut best = sum;
    for i in w..a.len() {
        if i % w == 0 {
            sum = a[i + 1 - w..=i].iter().map(|v| v * v).sum();
        } else {
            sum += a[i] * a[i] - a[i - w] * a[i - w];
        }
        best = best.max(sum);
    }
    (best.max(0.0) / w as f64).sqrt()
}

/// MTVV by the exponential running rms of ISO 2631-1 eq. 3, `aw(t) = [1/τ ∫ a²(ξ)
/// e^{(ξ-t)/τ} dξ]^½` (what instruments call "slow", τ = 1 s), integrated exactly for a
/// piecewise-constant `a²`; the maximum over `t ≥ tau_s` (the running value is still rising
/// before that), or at the end of a shorter record.
pub fn mtvv_exponential(a: &[f64], dt_s: f64, tau_s: f64) -> f64 {
    let decay = (-dt_s / tau_s).exp();
    let mut m = 0.0f64;
    let mut best = 0.0f64;
    let settle = (tau_s / dt_s).round() as usize;
    for (i, v) in a.iter().enumerate() {
        m = decay * m + (1.0 - decay) * v * v;
        if i + 1 >= settle || i + 1 == a.len() {
            best = best.max(m);
        }
    }
    best.sqrt()
}

/// Vibration total value `sqrt(Σ (k_i a_i)²)` from `(k, aw)` pairs (ISO 2631-1 eq. 10), e.g.
/// `[(1.4, awx), (1.4, awy), (1.0, awz)]` for health on the seat.
pub fn vibration_total_value(components: &[(f64, f64)]) -> f64 {
    components
        .iter()
        .map(|&(k, a)| (k * a).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nominal one-third-octave centres 0.5-80 Hz.
    const CENTRES_HZ: [f64; 23] = [
        0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0,
        25.0, 31.5, 40.0, 50.0, 63.0, 80.0,
    ];
    /// ISO 2631-1 Table 3 weighting factors ×1000 as printed in physics.md §1.2 (three
    /// significant digits, four for 1011 and 1008), at the nominal centres.
    const WK_X1000: [f64; 23] = [
        418.0, 459.0, 477.0, 482.0, 484.0, 494.0, 531.0, 631.0, 804.0, 967.0, 1039.0, 1054.0,
        1036.0, 988.0, 902.0, 768.0, 636.0, 513.0, 405.0, 314.0, 246.0, 186.0, 132.0,
    ];
    const WD_X1000: [f64; 23] = [
        853.0, 944.0, 992.0, 1011.0, 1008.0, 968.0, 890.0, 776.0, 642.0, 512.0, 409.0, 323.0,
        253.0, 202.0, 161.0, 125.0, 100.0, 80.0, 63.2, 49.4, 38.8, 29.5, 21.1,
    ];
    /// physics.json `iso2631_1_weighting_factors.table`, We and Wc columns (4 decimals).
    const WE: [f64; 23] = [
        0.8624, 0.9387, 0.9413, 0.8798, 0.7722, 0.6318, 0.5115, 0.409, 0.3231, 0.2531, 0.2017,
        0.1596, 0.1254, 0.1002, 0.0801, 0.0625, 0.05, 0.0399, 0.0316, 0.0247, 0.0194, 0.0148,
        0.0105,
    ];
    const WC: [f64; 23] = [
        0.8431, 0.9288, 0.9724, 0.991, 1.0002, 1.0066, 1.0117, 1.0171, 1.0225, 1.0238, 1.0128,
        0.9743, 0.8909, 0.7762, 0.6466, 0.5118, 0.4088, 0.3251, 0.256, 0.1992, 0.1561, 0.1185,
        0.0844,
    ];
    /// physics.json `ZuoNayfeh3_Wk` column (4 decimals), then its values outside the band.
    const ZN: [f64; 23] = [
        0.3577, 0.3935, 0.4283, 0.4612, 0.4982, 0.5489, 0.6082, 0.6841, 0.7811, 0.8953, 0.9983,
        1.0707, 1.074, 1.0037, 0.8854, 0.7361, 0.6077, 0.4952, 0.3975, 0.3151, 0.2531, 0.2014,
        0.1588,
    ];
    /// physics.json `outside_0.5_80Hz`: (f, Wk, Wd, ZuoNayfeh3_Wk).
    const OUTSIDE: [(f64, f64, f64, f64); 8] = [
        (0.1, 0.0312, 0.0624, 0.1076),
        (0.125, 0.0486, 0.0973, 0.1324),
        (0.16, 0.079, 0.1582, 0.1651),
        (0.2, 0.1212, 0.2431, 0.1992),
        (0.25, 0.1817, 0.3652, 0.2369),
        (0.315, 0.2629, 0.53, 0.278),
        (0.4, 0.3521, 0.7132, 0.3203),
        (100.0, 0.0887, 0.0141, 0.1272),
    ];

    /// One unit in the last printed digit of a Table 3 value ×1000.
    fn unit(v: f64) -> f64 {
        if v >= 100.0 { 1.0 } else { 0.1 }
    }

    #[test]
    fn wk_and_wd_magnitudes_reproduce_iso_table_3_to_the_printed_digit() {
        // The table is rounded to 3 significant digits. All but two entries are within half a
        // unit of |W| at the nominal centre; Wk 1.25 Hz (484.55 vs 484) and 16 Hz (768.70 vs
        // 768) are not (nor at the exact centres 10^(n/10): 484.65, 774.28), so the tolerance
        // is one unit of the last printed digit, and the count of half-unit misses is pinned.
        let mut beyond_half = Vec::new();
        for (i, &f) in CENTRES_HZ.iter().enumerate() {
            for (w, table) in [(Weighting::Wk, WK_X1000[i]), (Weighting::Wd, WD_X1000[i])] {
                let ours = 1000.0 * magnitude(w, f);
                let err = (ours - table).abs();
                assert!(
                    err <= unit(table),
                    "{} at {f} Hz: {ours} vs table {table}",
                    w.name()
                );
                if err > 0.5 * unit(table) {
                    beyond_half.push((w.name(), f));
                }
            }
        }
        assert_eq!(beyond_half, [("Wk", 1.25), ("Wk", 16.0)]);
    }

    #[test]
    fn we_wc_and_out_of_band_magnitudes_match_the_json_to_four_decimals() {
        // physics.json rounds to 4 decimals: half a unit is 5e-5.
        let tol = 5e-5 + 1e-12;
        for (i, &f) in CENTRES_HZ.iter().enumerate() {
            assert!(
                (magnitude(Weighting::We, f) - WE[i]).abs() <= tol,
                "We {f} Hz"
            );
            assert!(
                (magnitude(Weighting::Wc, f) - WC[i]).abs() <= tol,
                "Wc {f} Hz"
            );
        }
        for (f, wk, wd, _) in OUTSIDE {
            assert!((magnitude(Weighting::Wk, f) - wk).abs() <= tol, "Wk {f} Hz");
            assert!((magnitude(Weighting::Wd, f) - wd).abs() <= tol, "Wd {f} Hz");
        }
    }

    #[test]
    fn zuo_nayfeh_is_within_1_6_db_of_wk_over_the_band_and_over_weights_below_it() {
        let tol = 5e-5 + 1e-12;
        let mut worst_db = 0.0f64;
        for (i, &f) in CENTRES_HZ.iter().enumerate() {
            let zn = magnitude(Weighting::WkZuoNayfeh, f);
            assert!(
                (zn - ZN[i]).abs() <= tol,
                "Zuo-Nayfeh {f} Hz: {zn} vs {}",
                ZN[i]
            );
            let db = 20.0 * (zn / magnitude(Weighting::Wk, f)).log10();
            worst_db = worst_db.max(db.abs());
        }
        // physics.md §1.3: within ±1.6 dB over 0.5-80 Hz, the worst +1.58 dB at 80 Hz.
        assert!(worst_db <= 1.6 && worst_db > 1.5, "worst {worst_db} dB");
        for (f, _, _, zn) in OUTSIDE {
            assert!((magnitude(Weighting::WkZuoNayfeh, f) - zn).abs() <= tol);
        }
        // +10.8 dB at 0.1 Hz (physics.md §1.3).
        let db =
            20.0 * (magnitude(Weighting::WkZuoNayfeh, 0.1) / magnitude(Weighting::Wk, 0.1)).log10();
        // (10.75 dB here; the table's 4-decimal values give 20 log(0.1076/0.0312) = 10.75.)
        assert!((db - 10.8).abs() < 0.1, "{db} dB at 0.1 Hz");
    }

    /// Gain of the digital filter on a steady sinusoid: settle, then lock-in over a window of
    /// whole periods (at least 20 and at least `measure_s`).
    fn measured_gain(w: Weighting, fs: f64, f: f64, settle_s: f64, measure_s: f64) -> f64 {
        let mut filt = WeightingFilter::new(w, fs).unwrap();
        let omega = 2.0 * PI * f;
        let settle = (settle_s * fs).round() as usize;
        let periods = (measure_s * f).ceil().max(20.0);
        let n = (periods * fs / f).round() as usize;
        let (mut si, mut co) = (0.0, 0.0);
        for k in 0..settle + n {
            let t = k as f64 / fs;
            let y = filt.process((omega * t).sin());
            if k >= settle {
                si += y * (omega * t).sin();
                co += y * (omega * t).cos();
            }
        }
        2.0 * (si * si + co * co).sqrt() / n as f64
    }

    fn db(x: f64) -> f64 {
        20.0 * x.log10()
    }

    #[test]
    fn digital_filters_at_1_khz_follow_the_analogue_magnitude_within_0_15_db() {
        // Bilinear warping away from the pre-warp frequencies: at 1 kHz the largest
        // deviation over 0.5-80 Hz is -0.12 dB for the Annex A weightings (Wk, 80 Hz, from
        // the filter's own frequency response), bounded by 0.15 dB; -0.185 dB for
        // Zuo-Nayfeh (pre-warped at 0.40 and 7.5 Hz only), bounded by 0.2 dB. The sinusoid
        // measurement must equal the filter's z-domain response to 0.01 dB (finite window,
        // whole periods).
        for w in [
            Weighting::Wk,
            Weighting::Wd,
            Weighting::Wc,
            Weighting::We,
            Weighting::Wj,
            Weighting::WkZuoNayfeh,
        ] {
            let filt = WeightingFilter::new(w, 1000.0).unwrap();
            for &f in &CENTRES_HZ {
                let g = measured_gain(w, 1000.0, f, 10.0, 10.0);
                let analog = magnitude(w, f);
                let z = filt.digital_magnitude(f);
                let tol = if w == Weighting::WkZuoNayfeh {
                    0.2
                } else {
                    0.15
                };
                assert!(
                    (db(g) - db(analog)).abs() < tol,
                    "{} {f} Hz: measured {g}, analogue {analog}",
                    w.name()
                );
                assert!((db(g) - db(z)).abs() < 0.01, "{} {f} Hz", w.name());
            }
        }
    }

    #[test]
    fn digital_filters_at_the_lowest_rate_stay_within_1_db() {
        // At 4 × f2 = 400 Hz the warping error grows towards 80 Hz (-0.82 dB for Wk there;
        // -0.77 dB for Zuo-Nayfeh at its 500 Hz); the accepted-rate rule promises < 1 dB up
        // to 0.8·f2.
        for (w, rate) in [
            (Weighting::Wk, 400.0),
            (Weighting::Wd, 400.0),
            (Weighting::WkZuoNayfeh, 500.0),
        ] {
            let fs = w.min_sample_rate_hz();
            assert!((fs - rate).abs() < 1e-12);
            for &f in &CENTRES_HZ {
                let g = measured_gain(w, fs, f, 10.0, 10.0);
                assert!(
                    (db(g) - db(magnitude(w, f))).abs() < 1.0,
                    "{} {f} Hz at {fs} Hz",
                    w.name()
                );
            }
        }
        // Wf (f2 = 0.63 Hz) at 10 Hz over its 0.1-0.5 Hz band (slow poles: 60 s to settle).
        for f in [0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5] {
            let g = measured_gain(Weighting::Wf, 10.0, f, 60.0, 60.0);
            assert!(
                (db(g) - db(magnitude(Weighting::Wf, f))).abs() < 0.2,
                "Wf {f} Hz"
            );
        }
    }

    #[test]
    fn a_rate_below_four_times_the_band_is_refused_with_the_reason() {
        match WeightingFilter::new(Weighting::Wk, 399.0) {
            Err(SimError::InvalidSettings { name, reason }) => {
                assert_eq!(name, "sample_rate_hz");
                assert!(reason.contains("400"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        assert!(WeightingFilter::new(Weighting::Wk, f64::NAN).is_err());
        assert!(WeightingFilter::new(Weighting::Wf, 5.0).is_ok());
        assert!(weighted(Weighting::Wk, &[1.0], 0.0).is_err());
        assert!(weighted(Weighting::Wk, &[1.0], 1.0 / 200.0).is_err());
    }

    #[test]
    fn names_round_trip_and_reset_returns_the_filter_to_rest() {
        for w in Weighting::ALL {
            assert_eq!(Weighting::from_name(w.name()), Some(w));
            assert_eq!(Weighting::from_name(&w.name().to_uppercase()), Some(w));
        }
        assert_eq!(
            Weighting::from_name("wk-zuo-nayfeh"),
            Some(Weighting::WkZuoNayfeh)
        );
        assert_eq!(Weighting::from_name("Wx"), None);
        let x: Vec<f64> = (0..3000)
            .map(|k| ((k * 7919) % 101) as f64 - 50.0)
            .collect();
        let mut f = WeightingFilter::new(Weighting::Wk, 1000.0).unwrap();
        let first: Vec<f64> = x.iter().map(|&v| f.process(v)).collect();
        f.reset();
        let second: Vec<f64> = x.iter().map(|&v| f.process(v)).collect();
        assert_eq!(first, second);
        assert_eq!(weighted(Weighting::Wk, &x, 1e-3).unwrap(), first);
    }

    #[test]
    fn a_sine_has_crest_factor_root_two_and_vdv_a_times_three_t_over_eight_to_the_quarter() {
        let (a, f, t_total, dt) = (2.0, 2.0, 10.0f64, 1e-3f64);
        let n = (t_total / dt).round() as usize + 1;
        let x: Vec<f64> = (0..n)
            .map(|k| a * (2.0 * PI * f * k as f64 * dt).sin())
            .collect();
        let m = ride_metrics(&x, dt);
        let rel = |got: f64, want: f64| (got / want - 1.0).abs();
        // Simpson's rule on 10 000 intervals of a smooth periodic integrand: ~1e-12.
        assert!(rel(m.rms, a / 2f64.sqrt()) < 1e-9, "{m:?}");
        assert!(rel(m.crest_factor, 2f64.sqrt()) < 1e-9);
        assert!(rel(m.peak, a) < 1e-12);
        assert!(rel(m.vdv_m_per_s1_75, a * (3.0 * t_total / 8.0).powf(0.25)) < 1e-9);
        // physics.json sine_closed_forms: VDV/(aw T^¼) = 1.10668 (5 decimals).
        assert!((m.vdv_m_per_s1_75 / (m.rms * t_total.powf(0.25)) - 1.10668).abs() < 1e-5);
        // A steady sine with whole periods in every 1 s window: MTVV = aw.
        assert!(rel(m.mtvv, a / 2f64.sqrt()) < 1e-9);
        // The exponential running rms ripples at 2f by 1/√(1 + (4π f τ)²) ≈ 4 % of a²/2.
        assert!(rel(mtvv_exponential(&x, dt, 1.0), a / 2f64.sqrt()) < 0.03);
    }

    #[test]
    fn mtvv_of_a_short_burst_is_its_energy_spread_over_one_second() {
        // A 0.5 s burst of a 4 Hz sine (whole periods) in 10 s of silence: the linear 1 s
        // window holding the whole burst has mean square A²/2 · 0.5 s / 1 s, so MTVV = A/2.
        let (a, dt) = (3.0, 1e-3);
        let x: Vec<f64> = (0..10_001)
            .map(|k| {
                let t = k as f64 * dt;
                if (4.0..4.5).contains(&t) {
                    a * (2.0 * PI * 4.0 * (t - 4.0)).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let m = ride_metrics(&x, dt);
        assert!((m.mtvv / (a / 2.0) - 1.0).abs() < 1e-9, "{m:?}");
        // Exponential form on a constant burst c of d = 0.5 s: the running mean square
        // reaches c²(1 - e^{-d/τ}) exactly (piecewise-constant a², exact integration).
        let c = 2.0;
        let y: Vec<f64> = (0..5000)
            .map(|k| if (1000..1500).contains(&k) { c } else { 0.0 })
            .collect();
        let want = c * (1.0 - (-0.5f64).exp()).sqrt();
        assert!((mtvv_exponential(&y, dt, 1.0) / want - 1.0).abs() < 1e-9);
    }

    #[test]
    fn vibration_total_value_of_a_rotating_vector_is_its_magnitude() {
        // ax = A cos ωt, ay = A sin ωt: each axis has rms A/√2, |a| = A at all times, so the
        // root-sum-of-squares of the axes' rms is the rms of the vector, A.
        let (a, dt) = (1.3, 1e-3);
        let t: Vec<f64> = (0..=4000).map(|k| k as f64 * dt).collect();
        let ax: Vec<f64> = t.iter().map(|t| a * (2.0 * PI * 3.0 * t).cos()).collect();
        let ay: Vec<f64> = t.iter().map(|t| a * (2.0 * PI * 3.0 * t).sin()).collect();
        let (rx, ry) = (ride_metrics(&ax, dt).rms, ride_metrics(&ay, dt).rms);
        assert!((vibration_total_value(&[(1.0, rx), (1.0, ry)]) - a).abs() < 1e-9);
        // Health on the seat: kx = ky = 1.4, kz = 1 (physics.json multiplying factors).
        let v = vibration_total_value(&[(1.4, 0.3), (1.4, 0.4), (1.0, 1.0)]);
        assert!((v - (0.42f64.powi(2) + 0.56f64.powi(2) + 1.0).sqrt()).abs() < 1e-12);
        assert!(vibration_total_value(&[]).abs() < 1e-300);
    }

    /// The ISO 8041 sawtooth: ±1, ω = 100 rad/s, fs = 1 kHz, 60 s; bursts of `periods`
    /// periods at t = 1, 11, ..., 51 s, or continuous for 0.
    fn sawtooth(periods: usize) -> Vec<f64> {
        let fs = 1000.0;
        let f = 100.0 / (2.0 * PI);
        (0..60_000)
            .map(|k| {
                let t = k as f64 / fs;
                // Starts at 0 rising, so a burst of whole periods begins and ends at 0 (the
                // phase that reproduces Chrono's figures; starting at -1 gives 29 % more for
                // N = 1 through the step at the burst's edges).
                let saw = |tau: f64| 2.0 * (tau * f + 0.5).fract() - 1.0;
                if periods == 0 {
                    return saw(t);
                }
                let burst = periods as f64 / f;
                (0..6)
                    .map(|b| 1.0 + 10.0 * b as f64)
                    .find(|&s| t >= s && t < s + burst)
                    .map_or(0.0, |s| saw(t - s))
            })
            .collect()
    }

    #[test]
    fn iso_8041_sawtooth_bursts_give_the_chrono_rms_within_ten_percent() {
        // physics.json test_vectors.iso8041_sawtooth_burst_rms (Chrono's ±10 %). Measured:
        // Wk within 0.5 %, Wd within 2.1 % (N = 2: 0.00887 vs 0.00906); 3 % is asserted, the
        // 10 % of the source being far looser than the agreement.
        let ns = [1, 2, 4, 8, 16, 0];
        let wk = [0.0299, 0.0411, 0.0577, 0.0814, 0.115, 0.362];
        let wd = [0.00669, 0.00906, 0.0116, 0.0148, 0.0197, 0.059];
        for (i, &n) in ns.iter().enumerate() {
            let x = sawtooth(n);
            for (w, want) in [(Weighting::Wk, wk[i]), (Weighting::Wd, wd[i])] {
                let y = weighted(w, &x, 1e-3).unwrap();
                let got = ride_metrics(&y, 1e-3).rms;
                assert!(
                    (got / want - 1.0).abs() < 0.03,
                    "{} N = {n}: {got} vs {want}",
                    w.name()
                );
            }
        }
    }
}
