//! Fixed-step explicit Runge-Kutta integration.

/// One classical fourth-order Runge-Kutta step of `y' = f(t, y)` of size `dt_s`, in place.
///
/// `k` is scratch space of four vectors with `y`'s length, kept by the caller so that a
/// 10 000-step run allocates nothing per step.
pub fn rk4_step<F>(f: &F, t_s: f64, dt_s: f64, y: &mut [f64], k: &mut [Vec<f64>; 5])
where
    F: Fn(f64, &[f64], &mut [f64]),
{
    let n = y.len();
    let [k1, k2, k3, k4, tmp] = k;
    f(t_s, y, k1);
    for i in 0..n {
        tmp[i] = y[i] + 0.5 * dt_s * k1[i];
    }
    f(t_s + 0.5 * dt_s, tmp, k2);
    for i in 0..n {
        tmp[i] = y[i] + 0.5 * dt_s * k2[i];
    }
    f(t_s + 0.5 * dt_s, tmp, k3);
    for i in 0..n {
        tmp[i] = y[i] + dt_s * k3[i];
    }
    f(t_s + dt_s, tmp, k4);
    for i in 0..n {
        y[i] += dt_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// Scratch space for [`rk4_step`] on a state of `n` values.
pub fn rk4_scratch(n: usize) -> [Vec<f64>; 5] {
    std::array::from_fn(|_| vec![0.0; n])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_error_on_exponential_decay_falls_with_the_fourth_power_of_dt() {
        // y' = -y, y(0) = 1: exact y(1) = e^-1. Halving dt should cut the error ~16x.
        let err = |steps: usize| {
            let dt = 1.0 / steps as f64;
            let mut y = [1.0];
            let mut k = rk4_scratch(1);
            for i in 0..steps {
                rk4_step(
                    &|_, y: &[f64], d: &mut [f64]| d[0] = -y[0],
                    i as f64 * dt,
                    dt,
                    &mut y,
                    &mut k,
                );
            }
            (y[0] - (-1.0f64).exp()).abs()
        };
        let ratio = err(10) / err(20);
        // Leading-order ratio 2^4 = 16; higher-order terms move it by a few per cent at dt = 0.1.
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }
}
