//! Response analysis: modal frequency and damping (from a free decay or from a Jacobian),
//! settling times and overshoot of step responses.

use nalgebra::{Complex, DMatrix, DVector};
use std::f64::consts::PI;

/// A vibration mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// Damped frequency f_d = ω_d / 2π (0 for a real, non-oscillating mode).
    pub damped_frequency_hz: f64,
    /// Undamped natural frequency f_n = ω_n / 2π (for a real mode: |λ| / 2π).
    pub natural_frequency_hz: f64,
    /// Damping ratio ζ (1 for a decaying real mode, -1 for a growing one).
    pub damping_ratio: f64,
}

/// A local maximum of a sampled signal, refined by a parabola through it and its neighbours.
fn refined_peak(times_s: &[f64], y: &[f64], i: usize) -> (f64, f64) {
    let (y0, y1, y2) = (y[i - 1], y[i], y[i + 1]);
    let denom = y0 - 2.0 * y1 + y2;
    let h_left = times_s[i] - times_s[i - 1];
    let h_right = times_s[i + 1] - times_s[i];
    // The parabola formula assumes equal spacing; fall back to the sample otherwise.
    if denom >= 0.0 || (h_left - h_right).abs() > 1e-9 * h_left.abs().max(h_right.abs()) {
        return (times_s[i], y1);
    }
    let p = 0.5 * (y0 - y2) / denom;
    let p = p.clamp(-0.5, 0.5);
    (times_s[i] + p * h_left, y1 - 0.25 * (y0 - y2) * p)
}

/// Positive peaks of `y - about`: samples above `about` that exceed their left neighbour and
/// are not below their right one (parabolically refined).
fn positive_peaks(times_s: &[f64], y: &[f64], about: f64) -> Vec<(f64, f64)> {
    let n = times_s.len().min(y.len());
    let d: Vec<f64> = y[..n].iter().map(|v| v - about).collect();
    (1..n.saturating_sub(1))
        .filter(|&i| d[i] > 0.0 && d[i] > d[i - 1] && d[i] >= d[i + 1])
        .map(|i| refined_peak(times_s, &d, i))
        .collect()
}

/// Logarithmic decrement over successive peaks of y about `about` (its equilibrium): paper 001 eqs. 50-51,
/// δ = ln(x1/x_{n+1})/n, ζ = δ/√(4π²+δ²); f_d from peak spacing. None when fewer than two peaks (overdamped).
///
/// Uses the positive peaks (those above `about`), each refined by a parabola through the
/// sample and its neighbours, so a coarse grid does not bias the amplitude; x1 is the first
/// and x_{n+1} the last of them, so noise on single peaks averages out. f_d = n / (t_{n+1} - t_1),
/// f_n = f_d / √(1 - ζ²). Exact for a single viscously damped mode; with several modes, filter
/// first (physics.md §6). None also when the peaks do not decay (ζ ≤ 0 is returned as Some,
/// negative for growth).
pub fn log_decrement(times_s: &[f64], y: &[f64], about: f64) -> Option<Mode> {
    decrement_of_peaks(&positive_peaks(times_s, y, about))
}

/// Where [`log_decrement_with`] looks for peaks and which it keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecrementOptions {
    /// Only samples at or after this time are searched (e.g. the end of an input ramp).
    pub from_s: f64,
    /// Use the peaks on the side of the first extremum after `from_s` (troughs when the first
    /// swing is below `about`); false: the positive peaks, as [`log_decrement`].
    pub follow_first_extremum: bool,
    /// Keep at most this many peaks, the first ones (None: all).
    pub max_peaks: Option<usize>,
    /// The series ends at the first peak below this fraction of the first (numerical noise
    /// of a decayed response); 0 keeps every peak.
    pub min_peak_fraction: f64,
}

impl Default for DecrementOptions {
    /// The behaviour of [`log_decrement`]: every positive peak of the whole series.
    fn default() -> Self {
        Self {
            from_s: f64::NEG_INFINITY,
            follow_first_extremum: false,
            max_peaks: None,
            min_peak_fraction: 0.0,
        }
    }
}

/// [`log_decrement`] with the choices of [`DecrementOptions`]: a start time, the side of the
/// first extremum, the first few peaks only, a noise floor. Same definition (paper 001 eqs.
/// 50-51, parabolic peaks, x1 the first and x_{n+1} the last peak kept). None when fewer than
/// two peaks remain (overdamped) or no sample is at or after `from_s`.
pub fn log_decrement_with(
    times_s: &[f64],
    y: &[f64],
    about: f64,
    options: &DecrementOptions,
) -> Option<Mode> {
    let n = times_s.len().min(y.len());
    let start = times_s[..n].iter().position(|&t| t >= options.from_s)?;
    let (t, y) = (&times_s[start..n], &y[start..n]);
    let sign = if options.follow_first_extremum {
        // The first sample that is a strict local maximum or minimum of y.
        let i = (1..y.len().saturating_sub(1)).find(|&i| {
            (y[i] > y[i - 1] && y[i] >= y[i + 1]) || (y[i] < y[i - 1] && y[i] <= y[i + 1])
        })?;
        if y[i] > y[i - 1] { 1.0 } else { -1.0 }
    } else {
        1.0
    };
    let d: Vec<f64> = y.iter().map(|v| sign * (v - about)).collect();
    let mut peaks = positive_peaks(t, &d, 0.0);
    let first = peaks.first().map_or(0.0, |&(_, x)| x);
    if let Some(k) = peaks
        .iter()
        .position(|&(_, x)| x < options.min_peak_fraction * first)
    {
        peaks.truncate(k);
    }
    if let Some(m) = options.max_peaks {
        peaks.truncate(m);
    }
    decrement_of_peaks(&peaks)
}

/// δ, ζ and f_d from a decaying series of (time, positive amplitude) peaks.
fn decrement_of_peaks(peaks: &[(f64, f64)]) -> Option<Mode> {
    if peaks.len() < 2 {
        return None;
    }
    let (t1, x1) = peaks[0];
    let (tn, xn) = peaks[peaks.len() - 1];
    let n = (peaks.len() - 1) as f64;
    if tn <= t1 || x1 <= 0.0 || xn <= 0.0 {
        return None;
    }
    let delta = (x1 / xn).ln() / n;
    let zeta = delta / (4.0 * PI * PI + delta * delta).sqrt();
    let fd = n / (tn - t1);
    Some(Mode {
        damped_frequency_hz: fd,
        natural_frequency_hz: fd / (1.0 - zeta * zeta).sqrt(),
        damping_ratio: zeta,
    })
}

/// Usual settling time: the time after which |y - y_final| stays within band_fraction·|y_final - y_initial|.
///
/// `y_initial` is `y[0]`, and the time is measured from `times_s[0]` (the step's instant, as in
/// MATLAB `stepinfo`, whose current definition this is; physics.md §6). The crossing into the band is
/// linearly interpolated between samples. Some(0) when the signal never leaves the band; None
/// when it is outside the band at the last sample (not settled), or the input is empty.
pub fn settling_time_band(
    times_s: &[f64],
    y: &[f64],
    y_final: f64,
    band_fraction: f64,
) -> Option<f64> {
    let n = times_s.len().min(y.len());
    if n == 0 || band_fraction.is_nan() || band_fraction <= 0.0 {
        return None;
    }
    let band = band_fraction * (y_final - y[0]).abs();
    let dev: Vec<f64> = y[..n].iter().map(|v| (v - y_final).abs()).collect();
    last_exit(times_s, &dev, band, 0).map(|t| t - times_s[0])
}

/// The time after which `dev` stays at or below `level`, searched from index `from`: the
/// interpolated crossing after the last sample above it. None if the last sample is above.
fn last_exit(times_s: &[f64], dev: &[f64], level: f64, from: usize) -> Option<f64> {
    let n = dev.len();
    if dev[n - 1] > level {
        return None;
    }
    match (from..n).rev().find(|&i| dev[i] > level) {
        None => Some(times_s[from]),
        Some(i) => {
            let (a, b) = (dev[i], dev[i + 1]);
            let frac = if a > b { (a - level) / (a - b) } else { 1.0 };
            Some(times_s[i] + frac * (times_s[i + 1] - times_s[i]))
        }
    }
}

/// Paper 004's "setting time": read its definition in /work/shared/seeds/004_*.txt (physics.md §6 reads it as the
/// time for the piston speed to fall by 90 % from its peak after the step); implement it literally and document.
///
/// Paper 004 (§4.1): "Setting time, T_i, is defined as the duration necessary for the piston
/// speed to decrease by 90% from the peak speed following suspension excitation". Implemented
/// as: find the peak |speed| (the excitation is the series' start); the setting time is the
/// duration from that peak until |speed| falls to (1 - `fraction`)·|peak| **for good** (the
/// interpolated crossing after the last sample above that level; `fraction` = 0.9 for the paper).
/// "For good" rather than the first crossing: an oscillating speed passes through zero a
/// quarter period after its peak whatever the damping, which could not give the paper's 2.4-4.3 s
/// (Tables 4-5) nor its trend (less damping, longer setting time); the last exit does both.
/// None when the speed is still above the level at the end, the peak is zero, or `fraction`
/// is outside (0, 1).
pub fn settling_time_peak_decay(times_s: &[f64], speed: &[f64], fraction: f64) -> Option<f64> {
    let n = times_s.len().min(speed.len());
    if n == 0 || !(fraction > 0.0 && fraction < 1.0) {
        return None;
    }
    let mag: Vec<f64> = speed[..n].iter().map(|v| v.abs()).collect();
    let (i_peak, peak) =
        mag.iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |acc, (i, v)| {
                    if v > acc.1 { (i, v) } else { acc }
                },
            );
    if !(peak > 0.0 && peak.is_finite()) {
        return None;
    }
    let level = (1.0 - fraction) * peak;
    last_exit(times_s, &mag, level, i_peak).map(|t| t - times_s[i_peak])
}

/// Largest excursion beyond `y_final` in the step's direction, as a fraction of the step
/// `|y_final - y_initial|`; 0 when there is none or the step is zero.
pub fn overshoot_fraction(y: &[f64], y_initial: f64, y_final: f64) -> f64 {
    let step = y_final - y_initial;
    if step == 0.0 || !step.is_finite() {
        return 0.0;
    }
    let beyond = y
        .iter()
        .map(|v| (v - y_final) * step.signum())
        .fold(0.0, f64::max);
    beyond / step.abs()
}

/// Modes of a linear(ised) system x' = A x from A's eigenvalues (nalgebra Schur / complex eigenvalues): one per complex pair, plus real ones as overdamped.
///
/// A complex pair λ = -ζω_n ± iω_d gives f_n = |λ|/2π, f_d = |Im λ|/2π, ζ = -Re λ/|λ|. A real
/// eigenvalue gives f_d = 0, f_n = |λ|/2π and ζ = 1 (decaying) or -1 (growing). Zero
/// eigenvalues (free coordinates such as a heading that nothing restores, |λ| below 1e-9 of the
/// largest) are left out. Sorted by natural frequency. Empty if A is not square or not finite.
pub fn modes_from_jacobian(a: &DMatrix<f64>) -> Vec<Mode> {
    if a.nrows() != a.ncols() || a.nrows() == 0 || a.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    let eig = a.clone().complex_eigenvalues();
    let scale = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let mut modes: Vec<Mode> = eig
        .iter()
        .filter(|l| l.norm() > 1e-9 * scale && l.norm() > 0.0)
        // One of each conjugate pair: keep Im > 0; real ones have |Im| tiny.
        .filter(|l| l.im > 1e-9 * l.norm() || l.im.abs() <= 1e-9 * l.norm())
        .map(|l| {
            let mag = l.norm();
            if l.im.abs() <= 1e-9 * mag {
                Mode {
                    damped_frequency_hz: 0.0,
                    natural_frequency_hz: mag / (2.0 * PI),
                    damping_ratio: if l.re < 0.0 { 1.0 } else { -1.0 },
                }
            } else {
                Mode {
                    damped_frequency_hz: l.im / (2.0 * PI),
                    natural_frequency_hz: mag / (2.0 * PI),
                    damping_ratio: -l.re / mag,
                }
            }
        })
        .collect();
    modes.sort_by(|x, y| x.natural_frequency_hz.total_cmp(&y.natural_frequency_hz));
    modes
}

/// The oscillatory eigenpairs of `a`: each eigenvalue with a positive imaginary part (one of
/// each conjugate pair) and an eigenvector of it, the right singular vector of `a - λI` with the
/// smallest singular value (its null vector, found without inverse iteration). For classifying
/// modes by their shapes, e.g. by kinetic-energy shares. Empty if `a` is not square or not
/// finite.
pub fn oscillatory_eigenpairs(a: &DMatrix<f64>) -> Vec<(Complex<f64>, DVector<Complex<f64>>)> {
    let n = a.nrows();
    if n != a.ncols() || n == 0 || a.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    let ac = a.map(|x| Complex::new(x, 0.0));
    let mut pairs = Vec::new();
    for lambda in a.complex_eigenvalues().iter() {
        if lambda.im <= 1e-9 {
            continue;
        }
        let shifted = &ac - DMatrix::<Complex<f64>>::identity(n, n) * *lambda;
        let svd = shifted.svd(false, true);
        let Some(vt) = svd.v_t else { continue };
        let smallest = (0..svd.singular_values.len())
            .min_by(|&x, &y| svd.singular_values[x].total_cmp(&svd.singular_values[y]))
            .unwrap_or(0);
        // The rows of Vᴴ are the conjugated right singular vectors.
        pairs.push((*lambda, vt.row(smallest).adjoint()));
    }
    pairs
}

/// Central-difference Jacobian of rhs at (t, y).
///
/// Step h_j = ε^(1/3)·max(|y_j|, 1), which balances truncation (∝ h²) against rounding (∝ ε/h):
/// relative accuracy about ε^(2/3) ≈ 4e-11 for smooth rhs. Shape (n, n): entry (i, j) = ∂f_i/∂y_j.
pub fn numeric_jacobian<F: FnMut(f64, &[f64], &mut [f64])>(
    mut rhs: F,
    t_s: f64,
    y: &[f64],
) -> DMatrix<f64> {
    let n = y.len();
    let mut jac = DMatrix::zeros(n, n);
    let mut yp = y.to_vec();
    let mut fp = vec![0.0; n];
    let mut fm = vec![0.0; n];
    let cbrt_eps = f64::EPSILON.cbrt();
    for j in 0..n {
        let h = cbrt_eps * y[j].abs().max(1.0);
        yp[j] = y[j] + h;
        let up = yp[j];
        rhs(t_s, &yp, &mut fp);
        yp[j] = y[j] - h;
        let down = yp[j];
        rhs(t_s, &yp, &mut fm);
        yp[j] = y[j];
        for i in 0..n {
            jac[(i, j)] = (fp[i] - fm[i]) / (up - down);
        }
    }
    jac
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oscillatory_eigenpairs_are_eigenvectors_of_each_upper_eigenvalue() {
        // Two uncoupled oscillators (ω = 2 and 5 rad/s, ζ = 0.1 and 0.3) and a real decay:
        // λ = -ζω ± iω√(1-ζ²) each, A v = λ v.
        let mut a = DMatrix::<f64>::zeros(5, 5);
        for (k, (w, z)) in [(2.0f64, 0.1f64), (5.0, 0.3)].into_iter().enumerate() {
            a[(2 * k, 2 * k + 1)] = 1.0;
            a[(2 * k + 1, 2 * k)] = -w * w;
            a[(2 * k + 1, 2 * k + 1)] = -2.0 * z * w;
        }
        a[(4, 4)] = -3.0;
        let pairs = oscillatory_eigenpairs(&a);
        assert_eq!(pairs.len(), 2);
        let ac = a.map(|x| Complex::new(x, 0.0));
        for (lambda, v) in &pairs {
            let residual = (&ac * v - v * *lambda).norm();
            assert!(residual < 1e-10 * v.norm(), "{lambda}: residual {residual}");
            let (w, z) = if lambda.im < 3.0 {
                (2.0, 0.1)
            } else {
                (5.0, 0.3)
            };
            assert!((lambda.re + z * w).abs() < 1e-12);
            assert!((lambda.im - w * (1.0f64 - z * z).sqrt()).abs() < 1e-12);
        }
    }

    /// Free decay of x'' + 2ζω x' + ω² x = 0 from x(0) = 1, x'(0) = 0, sampled at dt.
    fn free_decay(zeta: f64, fn_hz: f64, t_end: f64, dt: f64) -> (Vec<f64>, Vec<f64>) {
        let w = 2.0 * PI * fn_hz;
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let times: Vec<f64> = (0..=(t_end / dt).round() as usize)
            .map(|i| i as f64 * dt)
            .collect();
        let y = times
            .iter()
            .map(|&t| {
                (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin()) + 0.3
            })
            .collect();
        (times, y)
    }

    #[test]
    fn log_decrement_recovers_damping_and_frequency_of_an_analytic_oscillator() {
        for zeta in [0.05, 0.2, 0.5] {
            let (t, y) = free_decay(zeta, 1.5, 6.0, 1e-3);
            let m = log_decrement(&t, &y, 0.3).expect("oscillates");
            // Peaks of a damped free decay are exactly T_d apart with ratio e^(ζω T_d); the
            // parabolic refinement leaves ~1e-6 relative error at 1 ms sampling (~600 samples
            // per period): tolerance 1e-4.
            assert!(
                (m.damping_ratio - zeta).abs() < 1e-4 * zeta.max(0.1),
                "{zeta}: {m:?}"
            );
            assert!((m.natural_frequency_hz - 1.5).abs() < 1e-4 * 1.5, "{m:?}");
            let fd = 1.5 * (1.0 - zeta * zeta).sqrt();
            assert!((m.damped_frequency_hz - fd).abs() < 1e-4 * fd, "{m:?}");
        }
    }

    #[test]
    fn log_decrement_with_options_starts_late_follows_the_first_swing_and_keeps_few_peaks() {
        // An analytic decay mirrored about 0.3 (y = 0.3 - x(τ), τ = t - 0.7: troughs at τ = k T_d),
        // preceded by a large positive hump that must be skipped. From t = 1 s (τ = 0.3, just
        // after the crest at T_d/2 ≈ 0.25 s) the first extremum is a trough, so the troughs are
        // used, the first four. Their spacing and ratio are the analytic T_d and e^{ζω T_d}:
        // same 1e-4 tolerance as the plain decrement's test.
        let (zeta, fn_hz) = (0.1, 2.0);
        let (t, x) = free_decay(zeta, fn_hz, 8.0, 1e-3);
        let y: Vec<f64> = (0..t.len())
            .map(|i| {
                if t[i] < 0.7 {
                    0.3 + 5.0 * (PI * t[i] / 0.7).sin()
                } else {
                    0.3 - (x[i - 700] - 0.3)
                }
            })
            .collect();
        let options = DecrementOptions {
            from_s: 1.0,
            follow_first_extremum: true,
            max_peaks: Some(4),
            min_peak_fraction: 1e-4,
        };
        let m = log_decrement_with(&t, &y, 0.3, &options).expect("oscillates");
        assert!((m.damping_ratio - zeta).abs() < 1e-4 * 0.1, "{m:?}");
        let fd = fn_hz * (1.0 - zeta * zeta).sqrt();
        assert!((m.damped_frequency_hz - fd).abs() < 1e-4 * fd, "{m:?}");
        // Without the start time the hump's peak is the first positive one: ζ is off by > 5 %
        // (13 % here, the hump's ln(5/0.53) spread over every later period).
        let plain = log_decrement(&t, &y, 0.3).expect("peaks");
        assert!((plain.damping_ratio / zeta - 1.0).abs() > 0.05, "{plain:?}");
        // A noise floor above the second trough leaves one peak: no decrement.
        let floor = DecrementOptions {
            min_peak_fraction: 0.9,
            ..options
        };
        assert!(log_decrement_with(&t, &y, 0.3, &floor).is_none());
        // Defaults reproduce the plain decrement.
        let (t2, y2) = free_decay(0.2, 1.5, 6.0, 1e-3);
        assert_eq!(
            log_decrement_with(&t2, &y2, 0.3, &DecrementOptions::default()),
            log_decrement(&t2, &y2, 0.3)
        );
    }

    #[test]
    fn log_decrement_finds_no_mode_in_an_overdamped_decay() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 2.0 * (-t).exp() - (-2.0 * t).exp())
            .collect();
        assert!(log_decrement(&t, &y, 0.0).is_none());
    }

    #[test]
    fn eigenvalue_modes_match_the_oscillator() {
        for zeta in [0.05, 0.2, 0.5] {
            let w = 2.0 * PI * 1.5;
            let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * zeta * w]);
            let modes = modes_from_jacobian(&a);
            assert_eq!(modes.len(), 1, "{modes:?}");
            // Eigenvalues of a 2x2 are exact to rounding: 1e-10.
            assert!((modes[0].damping_ratio - zeta).abs() < 1e-10);
            assert!((modes[0].natural_frequency_hz - 1.5).abs() < 1e-10);
        }
        // Overdamped: eigenvalues -1 and -4 -> two real modes.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, -5.0]);
        let modes = modes_from_jacobian(&a);
        assert_eq!(modes.len(), 2);
        assert!((modes[0].natural_frequency_hz - 1.0 / (2.0 * PI)).abs() < 1e-10);
        assert!((modes[1].natural_frequency_hz - 4.0 / (2.0 * PI)).abs() < 1e-10);
        assert!(modes.iter().all(|m| m.damping_ratio == 1.0));
    }

    #[test]
    fn numeric_jacobian_of_a_nonlinear_rhs_matches_the_analytic_one() {
        let f = |_t: f64, y: &[f64], d: &mut [f64]| {
            d[0] = y[0] * y[1].sin();
            d[1] = y[0].powi(3) - 2.0 * y[1];
        };
        let y = [1.3, -0.7];
        let j = numeric_jacobian(f, 0.0, &y);
        let exact = [[y[1].sin(), y[0] * y[1].cos()], [3.0 * y[0] * y[0], -2.0]];
        for r in 0..2 {
            for c in 0..2 {
                // Central differences: error ~ ε^(2/3) ≈ 4e-11 times the third derivative.
                assert!((j[(r, c)] - exact[r][c]).abs() < 1e-8, "{r}{c}");
            }
        }
    }

    #[test]
    fn step_response_settles_at_the_exact_envelope_time_and_overshoots_as_theory() {
        // Unit step of x'' + 2ζω x' + ω² x = ω² u: x = 1 - e^(-ζωt)(cos ω_d t + ζω/ω_d sin ω_d t).
        for zeta in [0.05, 0.2, 0.5] {
            let fn_hz = 1.0;
            let (t, decay) = free_decay(zeta, fn_hz, 150.0, 1e-4);
            let y: Vec<f64> = decay.iter().map(|d| 1.0 - (d - 0.3)).collect();
            // Overshoot = exp(-ζπ/√(1-ζ²)) (first peak at t = π/ω_d).
            let expected = (-zeta * PI / (1.0 - zeta * zeta).sqrt()).exp();
            let os = overshoot_fraction(&y, 0.0, 1.0);
            assert!((os - expected).abs() < 1e-6, "{zeta}: {os} vs {expected}");
            // Settling: the error is e^(-ζωt)·√(1/(1-ζ²))·|cos(ω_d t - φ)|, so the exact 2 % time is the
            // last time that function reaches 0.02: search it on a fine grid independently.
            let ts = settling_time_band(&t, &y, 1.0, 0.02).unwrap();
            let w = 2.0 * PI * fn_hz;
            let env = |t: f64| (-zeta * w * t).exp() / (1.0 - zeta * zeta).sqrt();
            // The settling time lies where the envelope is ≥ 2 % (the error touches the envelope
            // only at its peaks) and within one half period of the envelope time.
            let t_env = (0.02 * (1.0 - zeta * zeta).sqrt()).ln() / (-zeta * w);
            let half_period = 0.5 / (fn_hz * (1.0 - zeta * zeta).sqrt());
            assert!(
                env(ts) >= 0.02 * (1.0 - 1e-6),
                "{zeta}: {ts} vs envelope {t_env}"
            );
            assert!(
                ts > t_env - half_period && ts <= t_env + 1e-9,
                "{zeta}: {ts} vs {t_env}"
            );
            // And by the samples: all after ts are inside the band, the one just before is not.
            let i = (ts / 1e-4).floor() as usize;
            assert!(y[i + 1..].iter().all(|v| (v - 1.0).abs() <= 0.02));
            assert!((y[i] - 1.0).abs() > 0.02 || (y[i - 1] - 1.0).abs() > 0.02);
        }
    }

    #[test]
    fn paper_004_setting_time_is_the_last_fall_below_ten_percent_of_the_peak_speed() {
        // A speed with a known answer: a ramp up to its 2 m/s peak at 0.1 s, then
        // v = 2 e^-(t - 0.1). It falls to 10 % of the peak for good at t - 0.1 = ln 10.
        let dt = 1e-3;
        let t: Vec<f64> = (0..=8000).map(|i| i as f64 * dt).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 0.1 {
                    20.0 * t
                } else {
                    2.0 * (-(t - 0.1)).exp()
                }
            })
            .collect();
        let ts = settling_time_peak_decay(&t, &v, 0.9).unwrap();
        // Linear interpolation of an exponential over 1 ms: error < dt²/8 · curvature ≈ 1e-7 s.
        assert!((ts - 10f64.ln()).abs() < 1e-5, "{ts}");
        // An oscillating speed: |v| = 2 e^-(t-0.1) |cos(2π(t-0.1))| crosses 0.2 first at ~0.25 s
        // after the peak, but stays below only after the envelope passes 0.2 (near ln 10).
        let v2: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 0.1 {
                    20.0 * t
                } else {
                    2.0 * (-(t - 0.1)).exp() * (2.0 * PI * (t - 0.1)).cos()
                }
            })
            .collect();
        let ts2 = settling_time_peak_decay(&t, &v2, 0.9).unwrap();
        assert!(ts2 > 10f64.ln() - 0.5 && ts2 < 10f64.ln(), "{ts2}");
        // Not settled by the end: None.
        assert!(settling_time_peak_decay(&t[..1000], &v[..1000], 0.9).is_none());
    }
}
