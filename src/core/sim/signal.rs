//! Signal metrics on uniformly sampled time series.

/// Root mean square over time, `sqrt(1/T * integral of x^2 dt)`, by composite Simpson's rule.
///
/// `x` holds samples at `t = 0, dt, ..., (len-1) dt`. Simpson's rule is fourth-order accurate,
/// like the RK4 integrator, so metrics converge as fast as the trajectories do. An odd number
/// of intervals closes with one trapezoid on the last interval; a single sample returns |x|.
pub fn rms_time(x: &[f64], dt_s: f64) -> f64 {
    let mut acc = RmsTime::<1>::new(x.len(), dt_s);
    for &v in x {
        acc.push([v]);
    }
    acc.values()[0]
}

/// [`rms_time`] of `N` series sampled together, pushed one instant at a time: for a run that
/// knows its sample count but need not store the series. Each push only adds the squares to
/// the sum of its index's parity; the Simpson weights (1, 4, 2, ..., 4, 1, and the closing
/// trapezoid of an odd interval count) are applied once, in [`RmsTime::values`].
#[derive(Debug, Clone, Copy)]
pub struct RmsTime<const N: usize> {
    n: usize,
    dt_s: f64,
    next: usize,
    /// Sums of squares over even and odd indices.
    sums: [[f64; N]; 2],
    first: [f64; N],
    /// Squares of the last two samples pushed (`[second to last, last]`).
    last: [[f64; N]; 2],
}

impl<const N: usize> RmsTime<N> {
    /// An accumulator for `n` instants `dt_s` apart.
    pub fn new(n: usize, dt_s: f64) -> Self {
        Self {
            n,
            dt_s,
            next: 0,
            sums: [[0.0; N]; 2],
            first: [0.0; N],
            last: [[0.0; N]; 2],
        }
    }

    /// Adds the next instant's samples (instants beyond the `n` announced are ignored).
    pub fn push(&mut self, v: [f64; N]) {
        if self.next >= self.n {
            return;
        }
        let sq = v.map(|x| x * x);
        if self.next == 0 {
            self.first = sq;
        }
        let parity = self.next & 1;
        for (s, q) in self.sums[parity].iter_mut().zip(&sq) {
            *s += q;
        }
        self.last = [self.last[1], sq];
        self.next += 1;
    }

    /// The RMS of each series (all `n` instants are expected).
    pub fn values(&self) -> [f64; N] {
        let n = self.n;
        let dt = self.dt_s;
        std::array::from_fn(|j| {
            if n <= 1 {
                return self.first[j].sqrt();
            }
            let intervals = n - 1;
            let (even_sum, odd_sum) = (self.sums[0][j], self.sums[1][j]);
            let (x_prev, x_last) = (self.last[0][j], self.last[1][j]);
            let integral = if intervals.is_multiple_of(2) {
                // Simpson over all: x0 + 4 Σodd + 2 Σeven interior + x_n.
                (4.0 * odd_sum + 2.0 * even_sum - self.first[j] - x_last) * dt / 3.0
            } else if intervals == 1 {
                0.5 * dt * (self.first[j] + x_last)
            } else {
                // Simpson up to the second to last sample (even index), which leaves the last
                // (odd) sample out of the odd sum, then one trapezoid.
                (4.0 * (odd_sum - x_last) + 2.0 * even_sum - self.first[j] - x_prev) * dt / 3.0
                    + 0.5 * dt * (x_prev + x_last)
            };
            (integral / (intervals as f64 * dt)).sqrt()
        })
    }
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
    fn pushing_samples_one_at_a_time_gives_the_same_rms_for_odd_and_even_counts() {
        for n in [2, 3, 4, 7, 10, 11] {
            let x: Vec<f64> = (0..n)
                .map(|i| (0.7 * i as f64).sin() + 0.1 * i as f64)
                .collect();
            // Direct Simpson (+ trapezoid on an odd last interval), written out independently.
            let dt = 0.01;
            let even = (n - 1) - (n - 1) % 2;
            let mut s = 0.0;
            if even > 0 {
                s += (x[0] * x[0] + x[even] * x[even]) * dt / 3.0;
                for (i, xi) in x.iter().enumerate().take(even).skip(1) {
                    s += if i % 2 == 1 { 4.0 } else { 2.0 } * xi * xi * dt / 3.0;
                }
            }
            if even < n - 1 {
                s += 0.5 * dt * (x[even] * x[even] + x[even + 1] * x[even + 1]);
            }
            let want = (s / ((n - 1) as f64 * dt)).sqrt();
            assert!((rms_time(&x, dt) - want).abs() < 1e-14, "n = {n}");
        }
    }

    #[test]
    fn rms_of_a_constant_is_its_magnitude_for_odd_and_even_lengths() {
        for n in [2, 3, 10, 11] {
            assert!((rms_time(&vec![-2.5; n], 0.01) - 2.5).abs() < 1e-12);
        }
    }
}
