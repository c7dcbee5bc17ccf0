//! Exact discretisation of small linear time-invariant systems under harmonic forcing.
//!
//! A system `x' = A x + b u(t)` with two states (a damped oscillator, or a first-order lag with
//! a dummy second state) driven by `u(τ) = c · basis(ω, τ)`, where the basis is
//! `[1, cos ωτ, sin ωτ, cos 2ωτ, sin 2ωτ]`, has the closed-form solution
//!
//! ```text
//! x(τ) = x_p(τ) + e^{Aτ} (x(0) - x_p(0)),     x_p(τ) = P · basis(ω, τ)
//! ```
//!
//! with the particular solution's coefficients `P` from the frequency response
//! (`x_p = -A⁻¹ b c₀` for the constant, `Re[(iνI - A)⁻¹ b (c_cos - i c_sin) e^{iντ}]` for each
//! harmonic ν = ω, 2ω) and `e^{Aτ}` from the Cayley-Hamilton form of a 2x2 exponential. On a
//! uniform grid the homogeneous part advances by one 2x2 product per step and the basis by a
//! rotation, so a 10 000-step run costs a few hundred thousand flops and carries no truncation
//! error, only rounding.

use nalgebra::Complex;

/// Number of basis functions: a constant and two harmonics.
pub const BASIS: usize = 5;

/// `[1, cos ωτ, sin ωτ, cos 2ωτ, sin 2ωτ]`.
pub fn basis(omega_rad_per_s: f64, tau_s: f64) -> [f64; BASIS] {
    let (s1, c1) = (omega_rad_per_s * tau_s).sin_cos();
    [1.0, c1, s1, c1 * c1 - s1 * s1, 2.0 * s1 * c1]
}

/// Advances a basis vector by the rotation `(cos ωh, sin ωh)` of one step (the second harmonic
/// follows from the first by the double-angle formulas, so it cannot drift apart from it).
pub fn rotate(b: &mut [f64; BASIS], rotation: (f64, f64)) {
    let (c, s) = rotation;
    let (c1, s1) = (b[1] * c - b[2] * s, b[2] * c + b[1] * s);
    *b = [1.0, c1, s1, c1 * c1 - s1 * s1, 2.0 * s1 * c1];
}

/// `d basis / dτ` as a linear map of the basis, applied to coefficients `c`: the coefficients
/// of `c · basis'`.
pub fn derivative(omega_rad_per_s: f64, c: &[f64; BASIS]) -> [f64; BASIS] {
    let w = omega_rad_per_s;
    // d/dτ (c1 cos + c2 sin + c3 cos2 + c4 sin2) = c1 (-w sin) + c2 (w cos) + ...
    [0.0, w * c[2], -w * c[1], 2.0 * w * c[4], -2.0 * w * c[3]]
}

/// Dot product of basis coefficients with basis values.
pub fn dot(c: &[f64; BASIS], b: &[f64; BASIS]) -> f64 {
    c[0] * b[0] + c[1] * b[1] + c[2] * b[2] + c[3] * b[3] + c[4] * b[4]
}

/// A 2x2 matrix, row-major.
pub type Mat2 = [[f64; 2]; 2];

/// `x' = A x + b u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lti2 {
    /// State matrix.
    pub a: Mat2,
    /// Input vector.
    pub b: [f64; 2],
}

impl Lti2 {
    /// `m x'' + c x' + k x = u`: states `(x, x')`.
    pub fn oscillator(mass: f64, damping: f64, stiffness: f64) -> Self {
        Self {
            a: [[0.0, 1.0], [-stiffness / mass, -damping / mass]],
            b: [0.0, 1.0 / mass],
        }
    }

    /// `i r' + c r = u` in the first state; the second state is a dummy that stays at zero
    /// (its decay rate is that of the first, so the matrix is diagonal with a double
    /// eigenvalue, which [`Lti2::exp`] handles).
    pub fn lag(inertia: f64, damping: f64) -> Self {
        let rate = -damping / inertia;
        Self {
            a: [[rate, 0.0], [0.0, rate]],
            b: [1.0 / inertia, 0.0],
        }
    }

    /// `e^{A t}` by Cayley-Hamilton: with `p = tr A / 2` and `μ² = p² - det A`,
    /// `e^{At} = e^{pt} (cosh(μt) I + sinh(μt)/μ (A - pI))`; `μ²` may be negative (cos, sin) or
    /// near zero (series).
    pub fn exp(&self, t_s: f64) -> Mat2 {
        let [[a11, a12], [a21, a22]] = self.a;
        let p = 0.5 * (a11 + a22);
        let mu2 = p * p - (a11 * a22 - a12 * a21);
        let x = mu2 * t_s * t_s;
        let (ch, sh_over_mu) = if x.abs() < 1e-6 {
            // Series to x²: the next terms are below 1e-18 relative.
            (
                1.0 + x / 2.0 + x * x / 24.0,
                t_s * (1.0 + x / 6.0 + x * x / 120.0),
            )
        } else if mu2 > 0.0 {
            let mu = mu2.sqrt();
            ((mu * t_s).cosh(), (mu * t_s).sinh() / mu)
        } else {
            let w = (-mu2).sqrt();
            ((w * t_s).cos(), (w * t_s).sin() / w)
        };
        let e = (p * t_s).exp();
        [
            [e * (ch + sh_over_mu * (a11 - p)), e * sh_over_mu * a12],
            [e * sh_over_mu * a21, e * (ch + sh_over_mu * (a22 - p))],
        ]
    }

    /// Coefficients `P` (row per state) of the particular solution `x_p = P · basis(ω, τ)` under
    /// `u = c · basis(ω, τ)`. `A` must have no eigenvalue at 0, `iω` or `2iω` (true of every
    /// damped system).
    pub fn particular(&self, omega_rad_per_s: f64, c: &[f64; BASIS]) -> [[f64; BASIS]; 2] {
        let mut p = [[0.0; BASIS]; 2];
        // Constant: 0 = A x + b c0.
        let [[a11, a12], [a21, a22]] = self.a;
        let det = a11 * a22 - a12 * a21;
        let (r0, r1) = (-self.b[0] * c[0], -self.b[1] * c[0]);
        p[0][0] = (a22 * r0 - a12 * r1) / det;
        p[1][0] = (a11 * r1 - a21 * r0) / det;
        // Harmonics: u = Re[(c_cos - i c_sin) e^{iντ}], x_p = Re[X e^{iντ}] with
        // (iν I - A) X = b (c_cos - i c_sin); Re[X e^{iντ}] = Re X cos ντ - Im X sin ντ.
        for (k, nu) in [(1, omega_rad_per_s), (3, 2.0 * omega_rad_per_s)] {
            let u = Complex::new(c[k], -c[k + 1]);
            if u == Complex::new(0.0, 0.0) {
                continue;
            }
            let i_nu = Complex::new(0.0, nu);
            let (m11, m12, m21, m22) = (
                i_nu - a11,
                Complex::from(-a12),
                Complex::from(-a21),
                i_nu - a22,
            );
            let d = m11 * m22 - m12 * m21;
            let (r0, r1) = (u * self.b[0], u * self.b[1]);
            let x0 = (m22 * r0 - m12 * r1) / d;
            let x1 = (m11 * r1 - m21 * r0) / d;
            for (row, x) in [(0, x0), (1, x1)] {
                p[row][k] = x.re;
                p[row][k + 1] = -x.im;
            }
        }
        p
    }
}

/// `m v`.
pub fn mul(m: &Mat2, v: [f64; 2]) -> [f64; 2] {
    [
        m[0][0] * v[0] + m[0][1] * v[1],
        m[1][0] * v[0] + m[1][1] * v[1],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::sim::integrate::{Method, integrate};

    /// RK4 with 20 000 steps through `integrate::integrate` (the models' one integration
    /// path): an independent check of the closed forms.
    fn rk4_reference(
        sys: &Lti2,
        omega: f64,
        c: &[f64; BASIS],
        x0: [f64; 2],
        t_end: f64,
    ) -> [f64; 2] {
        let rhs = |t: f64, x: &[f64], dx: &mut [f64]| {
            let u = dot(c, &basis(omega, t));
            let ax = mul(&sys.a, [x[0], x[1]]);
            dx[0] = ax[0] + sys.b[0] * u;
            dx[1] = ax[1] + sys.b[1] * u;
        };
        let method = Method::Rk4 {
            step_s: t_end / 20_000.0,
        };
        let tr = integrate(&method, rhs, 0.0, &x0, t_end, t_end).unwrap();
        let end = tr.states.len() - 2;
        [tr.states[end], tr.states[end + 1]]
    }

    fn closed_form(sys: &Lti2, omega: f64, c: &[f64; BASIS], x0: [f64; 2], t: f64) -> [f64; 2] {
        let p = sys.particular(omega, c);
        let xp = |t| {
            let b = basis(omega, t);
            [dot(&p[0], &b), dot(&p[1], &b)]
        };
        let (p0, pt) = (xp(0.0), xp(t));
        let h = mul(&sys.exp(t), [x0[0] - p0[0], x0[1] - p0[1]]);
        [pt[0] + h[0], pt[1] + h[1]]
    }

    #[test]
    fn the_closed_form_matches_a_fine_rk4_solution_for_every_kind_of_eigenvalue() {
        // Underdamped, overdamped, critically damped (μ² = 0: the series branch) and a lag.
        let systems = [
            Lti2::oscillator(243.0, 4000.0, 53_000.0),
            Lti2::oscillator(1.0, 30.0, 10.0),
            Lti2::oscillator(1.0, 2.0, 1.0),
            Lti2::lag(140.0, 1650.0),
        ];
        let c = [0.7, -0.4, 0.25, 0.1, -0.3];
        for sys in systems {
            for omega in [0.0, 1.05, 7.0] {
                let got = closed_form(&sys, omega, &c, [0.01, -0.2], 2.0);
                let want = rk4_reference(&sys, omega, &c, [0.01, -0.2], 2.0);
                for j in 0..2 {
                    // RK4 at h = 1e-4 with |λ| h ≤ 0.03: its error is below 1e-12 here.
                    let scale = want[j].abs().max(1e-6);
                    assert!(
                        (got[j] - want[j]).abs() < 1e-9 * scale,
                        "{sys:?} ω {omega}: state {j} {} vs {}",
                        got[j],
                        want[j]
                    );
                }
            }
        }
    }

    #[test]
    fn the_particular_solution_satisfies_the_equation() {
        // x_p' = A x_p + b u at arbitrary times, with x_p' from the basis derivative.
        let sys = Lti2::oscillator(65.0, 1210.0, 16_000.0);
        let (omega, c) = (1.3, [2.0, 1.0, -0.5, 0.25, 0.75]);
        let p = sys.particular(omega, &c);
        let dp = [derivative(omega, &p[0]), derivative(omega, &p[1])];
        for t in [0.0, 0.37, 2.9] {
            let b = basis(omega, t);
            let x = [dot(&p[0], &b), dot(&p[1], &b)];
            let ax = mul(&sys.a, x);
            let u = dot(&c, &b);
            for j in 0..2 {
                let lhs = dot(&dp[j], &b);
                let rhs = ax[j] + sys.b[j] * u;
                assert!(
                    (lhs - rhs).abs() < 1e-12 * (1.0 + rhs.abs()),
                    "{lhs} vs {rhs}"
                );
            }
        }
    }

    #[test]
    fn a_rotated_basis_stays_on_the_directly_computed_one() {
        let (omega, h) = (std::f64::consts::PI / 3.0, 1e-3);
        let rot = ((omega * h).cos(), (omega * h).sin());
        let mut b = basis(omega, 0.0);
        for _ in 0..10_000 {
            rotate(&mut b, rot);
        }
        let want = basis(omega, 10.0);
        for j in 0..BASIS {
            // 10 000 rotations, each rounding at 1e-16: drift of order 1e-12.
            assert!(
                (b[j] - want[j]).abs() < 1e-11,
                "{j}: {} vs {}",
                b[j],
                want[j]
            );
        }
    }
}
