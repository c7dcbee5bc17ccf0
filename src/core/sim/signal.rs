//! Signal metrics on uniformly sampled time series.

/// Root mean square over time, `sqrt(1/T * integral of x^2 dt)`, by composite Simpson's rule.
///
/// `x` holds samples at `t = 0, dt, ..., (len-1) dt`. Simpson's rule is fourth-order accurate,
/// like the RK4 integrator, so metrics converge as fast as the trajectories do. An odd number
/// of intervals closes with one trapezoid on the last interval; a single sample returns |x|.
pub fn rms_time(x: &[f64], dt_s: f64) -> f64 {
    let n = x.len();
    if n == 0 {
        return 0.0;
    }
    if n == 1 {
        return x[0].abs();
    }
    let intervals = n - 1;
    let even = intervals - intervals % 2;
    let mut integral = 0.0;
    if even > 0 {
        let mut s = x[0].powi(2) + x[even].powi(2);
        for (i, v) in x.iter().enumerate().take(even).skip(1) {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * v * v;
        }
        integral += s * dt_s / 3.0;
    }
    if even < intervals {
        integral += 0.5 * dt_s * (x[even].powi(2) + x[even + 1].powi(2));
    }
    (integral / (intervals as f64 * dt_s)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_of_a_sine_over_whole_periods_is_amplitude_over_root_two() {
        let dt = 1e-3;
        let x: Vec<f64> = (0..=2000)
            .map(|i| 3.0 * (2.0 * std::f64::consts::PI * i as f64 * dt).sin())
            .collect();
        assert!((rms_time(&x, dt) - 3.0 / 2f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn rms_of_a_constant_is_its_magnitude_for_odd_and_even_lengths() {
        for n in [2, 3, 10, 11] {
            assert!((rms_time(&vec![-2.5; n], 0.01) - 2.5).abs() < 1e-12);
        }
    }
}
