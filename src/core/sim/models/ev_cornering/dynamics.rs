//! Dynamics of the EV on the circle: the speed profile and its loads, the five linear motions,
//! their exact solution on the output grid ([`exact_responses`]) and the RK4 reference
//! ([`rk4_responses`]).

use super::{Responses, Suspension, Vehicle};
use crate::core::sim::error::SimError;
use crate::core::sim::integrate::{Method, integrate};
use crate::core::sim::linear::{BASIS, Lti2, Mat2, basis, dot, mul, rotate};
use crate::core::sim::signal::{RmsTime, rms_time};


/// Speed and longitudinal acceleration at time `t_s` of the cosine profile.
pub fn speed_profile(v: &Vehicle, t_s: f64) -> (f64, f64) {
    use std::f64::consts::PI;
    let vc = v.cruise_speed_m_per_s;
    if t_s <= 0.0 {
        (0.0, 0.0)
    } else if t_s < v.accel_end_s {
        let w = PI / v.accel_end_s;
        (
            0.5 * vc * (1.0 - (w * t_s).cos()),
            0.5 * vc * w * (w * t_s).sin(),
        )
    } else if t_s <= v.cruise_end_s {
        (vc, 0.0)
    } else if t_s < v.duration_s {
        let w = PI / (v.duration_s - v.cruise_end_s);
        let tau = t_s - v.cruise_end_s;
        (
            0.5 * vc * (1.0 + (w * tau).cos()),
            -0.5 * vc * w * (w * tau).sin(),
        )
    } else {
        (0.0, 0.0)
    }
}

/// External loads at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    /// Pitch moment `M_θ`.
    pub pitch_moment_n_m: f64,
    /// Roll moment `M_φ`.
    pub roll_moment_n_m: f64,
    /// Heave force `F_z`.
    pub heave_force_n: f64,
    /// Lateral force `F_y`.
    pub lateral_force_n: f64,
    /// Yaw moment `M_yaw`.
    pub yaw_moment_n_m: f64,
}

/// The paper's loads from the speed profile on the circle.
pub fn cornering_loads(v: &Vehicle, t_s: f64) -> Loads {
    let (speed, accel) = speed_profile(v, t_s);
    let m = v.sprung_mass_kg;
    let h = v.cg_height_m;
    let r = v.track_radius_m;
    let wheelbase = v.cg_to_front_axle_m + v.cg_to_rear_axle_m;
    let steer = (wheelbase / r).atan();
    // Paper 003, roll and heave sections: a_y = v²/R + (1/R) dv/dt, as written.
    let a_y_roll = speed * speed / r + accel / r;
    Loads {
        pitch_moment_n_m: m * accel * h,
        roll_moment_n_m: m * a_y_roll * h,
        heave_force_n: m * a_y_roll * h / v.half_track_m,
        lateral_force_n: m * speed * speed / r,
        yaw_moment_n_m: m * speed * speed / wheelbase * steer.tan() * h,
    }
}

/// State indices.
pub(super) const THETA: usize = 0;
pub(super) const PHI: usize = 2;
pub(super) const Z: usize = 4;
pub(super) const Y: usize = 6;
pub(super) const R: usize = 8;
/// Number of states.
pub const STATES: usize = 9;

/// Time histories of one run, sampled every `time_step_s` from 0 to the end.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Sample times.
    pub time_s: Vec<f64>,
    /// Pitch angle θ.
    pub pitch_rad: Vec<f64>,
    /// Pitch acceleration θ''.
    pub pitch_acc_rad_per_s2: Vec<f64>,
    /// Roll angle φ.
    pub roll_rad: Vec<f64>,
    /// Roll acceleration φ''.
    pub roll_acc_rad_per_s2: Vec<f64>,
    /// Heave displacement z.
    pub heave_m: Vec<f64>,
    /// Heave acceleration z''.
    pub heave_acc_m_per_s2: Vec<f64>,
    /// Lateral sway acceleration y''.
    pub lateral_acc_m_per_s2: Vec<f64>,
    /// Yaw rate r.
    pub yaw_rate_rad_per_s: Vec<f64>,
}

/// Derivatives of the state under `loads`.
fn rhs(v: &Vehicle, s: &Suspension, loads: &Loads, y: &[f64], dy: &mut [f64]) {
    let (a, b, t) = (v.cg_to_front_axle_m, v.cg_to_rear_axle_m, v.half_track_m);
    let (kf, kr) = (
        s.front_spring_stiffness_n_per_m,
        s.rear_spring_stiffness_n_per_m,
    );
    let (cf, cr) = (s.front_damping_n_s_per_m, s.rear_damping_n_s_per_m);
    let m = v.sprung_mass_kg;
    dy[THETA] = y[THETA + 1];
    dy[THETA + 1] = (loads.pitch_moment_n_m
        - (kf * a * a + kr * b * b) * y[THETA]
        - (cf * a * a + cr * b * b) * y[THETA + 1])
        / v.pitch_inertia_kg_m2;
    dy[PHI] = y[PHI + 1];
    dy[PHI + 1] =
        (loads.roll_moment_n_m - (kf + kr) * t * t * y[PHI] - (cf + cr) * t * t * y[PHI + 1])
            / v.roll_inertia_kg_m2;
    dy[Z] = y[Z + 1];
    dy[Z + 1] = (loads.heave_force_n - (cf + cr) * y[Z + 1] - (kf + kr) * y[Z]) / m;
    dy[Y] = y[Y + 1];
    dy[Y + 1] = (loads.lateral_force_n - (cf + cr) * y[Y + 1] - (kf + kr) * y[Y]) / m;
    dy[R] = (loads.yaw_moment_n_m - (cf * a * a + cr * b * b) * y[R]) / v.yaw_inertia_kg_m2;
}

/// Integrates from `initial` under `loads(t)` by RK4 with the vehicle's time step as step and
/// output step, up to the last grid point not after the duration.
pub fn simulate<L>(
    v: &Vehicle,
    s: &Suspension,
    loads: L,
    initial: [f64; STATES],
) -> Result<Trajectory, SimError>
where
    L: Fn(f64) -> Loads,
{
    let dt = v.time_step_s;
    let f = |t: f64, y: &[f64], dy: &mut [f64]| rhs(v, s, &loads(t), y, dy);
    let traj = integrate(
        &Method::Rk4 { step_s: dt },
        f,
        0.0,
        &initial,
        v.duration_s,
        dt,
    )?;
    let mut tr = Trajectory::default();
    let mut dy = [0.0; STATES];
    for (i, &t) in traj.times_s.iter().enumerate() {
        let y = traj.state(i);
        f(t, y, &mut dy);
        tr.time_s.push(t);
        tr.pitch_rad.push(y[THETA]);
        tr.pitch_acc_rad_per_s2.push(dy[THETA + 1]);
        tr.roll_rad.push(y[PHI]);
        tr.roll_acc_rad_per_s2.push(dy[PHI + 1]);
        tr.heave_m.push(y[Z]);
        tr.heave_acc_m_per_s2.push(dy[Z + 1]);
        tr.lateral_acc_m_per_s2.push(dy[Y + 1]);
        tr.yaw_rate_rad_per_s.push(y[R]);
    }
    Ok(tr)
}

/// The seven responses of one run, in the registry's order, by the exact discretisation of
/// [`exact_responses`].
pub fn responses(v: &Vehicle, s: &Suspension) -> Result<Responses, SimError> {
    exact_responses(v, s)
}

/// The seven responses from an RK4 trajectory ([`simulate`]) at the vehicle's time step: the
/// reference the exact discretisation is tested against.
pub fn rk4_responses(v: &Vehicle, s: &Suspension) -> Result<Responses, SimError> {
    let tr = simulate(v, s, |t| cornering_loads(v, t), [0.0; STATES])?;
    let dt = v.time_step_s;
    let steer = ((v.cg_to_front_axle_m + v.cg_to_rear_axle_m) / v.track_radius_m).atan();
    let gain: Vec<f64> = tr.yaw_rate_rad_per_s.iter().map(|r| r / steer).collect();
    Ok(Responses::from_array([
        rms_time(&tr.pitch_rad, dt),
        rms_time(&tr.pitch_acc_rad_per_s2, dt),
        rms_time(&tr.roll_rad, dt),
        rms_time(&tr.roll_acc_rad_per_s2, dt),
        rms_time(&tr.heave_acc_m_per_s2, dt),
        rms_time(&tr.lateral_acc_m_per_s2, dt),
        rms_time(&gain, dt),
    ]))
}

/// One phase of the speed profile from `start_s`: `v²` and `dv/dt` as coefficients of
/// [`linear::basis`]`(omega, t - start_s)`.
#[derive(Debug, Clone, Copy)]
struct Phase {
    start_s: f64,
    omega_rad_per_s: f64,
    speed_sq: [f64; BASIS],
    accel: [f64; BASIS],
}

/// The cosine profile as four phases (accelerate, cruise, decelerate, standstill):
/// `v = V/2 (1 ∓ cos ωτ)` gives `v² = V²/4 (3/2 ∓ 2 cos ωτ + 1/2 cos 2ωτ)` and
/// `dv/dt = ±V/2 ω sin ωτ`, exactly the expressions of [`speed_profile`].
fn phases(v: &Vehicle) -> [Phase; 4] {
    use std::f64::consts::PI;
    let vc = v.cruise_speed_m_per_s;
    let v2 = vc * vc;
    let w1 = PI / v.accel_end_s;
    let w3 = PI / (v.duration_s - v.cruise_end_s);
    [
        Phase {
            start_s: 0.0,
            omega_rad_per_s: w1,
            speed_sq: [0.375 * v2, -0.5 * v2, 0.0, 0.125 * v2, 0.0],
            accel: [0.0, 0.0, 0.5 * vc * w1, 0.0, 0.0],
        },
        Phase {
            start_s: v.accel_end_s,
            omega_rad_per_s: 0.0,
            speed_sq: [v2, 0.0, 0.0, 0.0, 0.0],
            accel: [0.0; BASIS],
        },
        Phase {
            start_s: v.cruise_end_s,
            omega_rad_per_s: w3,
            speed_sq: [0.375 * v2, 0.5 * v2, 0.0, 0.125 * v2, 0.0],
            accel: [0.0, 0.0, -0.5 * vc * w3, 0.0, 0.0],
        },
        Phase {
            start_s: v.duration_s,
            omega_rad_per_s: 0.0,
            speed_sq: [0.0; BASIS],
            accel: [0.0; BASIS],
        },
    ]
}

/// The five motions (pitch, roll, heave, lateral, yaw) as linear systems, each with the
/// weights `(α, β)` of its load `α v² + β dv/dt` (see [`cornering_loads`]).
fn motions(v: &Vehicle, s: &Suspension) -> [(Lti2, f64, f64); 5] {
    let (a, b, t) = (v.cg_to_front_axle_m, v.cg_to_rear_axle_m, v.half_track_m);
    let (kf, kr) = (
        s.front_spring_stiffness_n_per_m,
        s.rear_spring_stiffness_n_per_m,
    );
    let (cf, cr) = (s.front_damping_n_s_per_m, s.rear_damping_n_s_per_m);
    let (m, h, r) = (v.sprung_mass_kg, v.cg_height_m, v.track_radius_m);
    let wheelbase = a + b;
    let steer = (wheelbase / r).atan();
    let pitch_c = cf * a * a + cr * b * b;
    [
        (
            Lti2::oscillator(v.pitch_inertia_kg_m2, pitch_c, kf * a * a + kr * b * b),
            0.0,
            m * h,
        ),
        (
            Lti2::oscillator(v.roll_inertia_kg_m2, (cf + cr) * t * t, (kf + kr) * t * t),
            m * h / r,
            m * h / r,
        ),
        (
            Lti2::oscillator(m, cf + cr, kf + kr),
            m * h / (r * t),
            m * h / (r * t),
        ),
        (Lti2::oscillator(m, cf + cr, kf + kr), m / r, 0.0),
        (
            Lti2::lag(v.yaw_inertia_kg_m2, pitch_c),
            m / wheelbase * steer.tan() * h,
            0.0,
        ),
    ]
}

/// A phase's closed-form solution of one motion: `x = P · basis + e^{Aτ} h`, and the
/// acceleration `x'[1] = Q · basis + (A h)[1]`.
struct Solution {
    p: [[f64; BASIS]; 2],
    q: [f64; BASIS],
    phi: Mat2,
}

/// The responses of [`rk4_responses`], solved exactly instead of stepped: every motion is a
/// linear system driven by sums of `1, cos ωτ, sin ωτ, cos 2ωτ, sin 2ωτ` in each phase of the
/// speed profile, so each is a particular solution in that basis plus a decaying homogeneous
/// part that advances by one 2x2 product per output step (`linear.rs`). Phase changes between
/// grid points are met exactly at their times. No truncation error: only rounding (about
/// 1e-13 over a run), against RK4's 1e-10 at 1 ms.
pub fn exact_responses(v: &Vehicle, s: &Suspension) -> Result<Responses, SimError> {
    let dt = v.time_step_s;
    let n_out = (v.duration_s / dt + 1e-9).floor() as usize + 1;
    let motions = motions(v, s);
    let phases = phases(v);
    let solve = |ph: &Phase| -> [Solution; 5] {
        std::array::from_fn(|j| {
            let (sys, alpha, beta) = motions[j];
            let c: [f64; BASIS] =
                std::array::from_fn(|i| alpha * ph.speed_sq[i] + beta * ph.accel[i]);
            let p = sys.particular(ph.omega_rad_per_s, &c);
            // Q = row 1 of (A P + b c).
            let q = std::array::from_fn(|i| {
                sys.a[1][0] * p[0][i] + sys.a[1][1] * p[1][i] + sys.b[1] * c[i]
            });
            Solution {
                p,
                q,
                phi: sys.exp(dt),
            }
        })
    };
    let xp = |sol: &Solution, b: &[f64; BASIS]| [dot(&sol.p[0], b), dot(&sol.p[1], b)];
    let mut k = 0;
    let mut sols = solve(&phases[0]);
    let mut rotation = rotation_of(&phases[0], dt);
    let mut b = basis(phases[0].omega_rad_per_s, 0.0);
    // Homogeneous parts at time t_ref: x(0) = 0.
    let mut h: [[f64; 2]; 5] = std::array::from_fn(|j| {
        let x = xp(&sols[j], &b);
        [-x[0], -x[1]]
    });
    let mut t_ref = 0.0;
    let mut on_grid = true;
    let mut rms = RmsTime::<8>::new(n_out, dt);
    let mut i = 0;
    while i < n_out {
        // One output point in full generality: phase changes before it, a first step of
        // fractional length after one.
        let t = i as f64 * dt;
        while k + 1 < phases.len() && t >= phases[k + 1].start_s {
            // The state at the phase change, then the next phase's homogeneous part there.
            let tb = phases[k + 1].start_s;
            let bb = basis(phases[k].omega_rad_per_s, tb - phases[k].start_s);
            let x: [[f64; 2]; 5] = std::array::from_fn(|j| {
                let hp = mul(&motions[j].0.exp(tb - t_ref), h[j]);
                let p = xp(&sols[j], &bb);
                [p[0] + hp[0], p[1] + hp[1]]
            });
            k += 1;
            sols = solve(&phases[k]);
            rotation = rotation_of(&phases[k], dt);
            let b0 = basis(phases[k].omega_rad_per_s, 0.0);
            h = std::array::from_fn(|j| {
                let p = xp(&sols[j], &b0);
                [x[j][0] - p[0], x[j][1] - p[1]]
            });
            t_ref = tb;
            on_grid = false;
        }
        if i > 0 {
            let tau = t - phases[k].start_s;
            let phi: [Mat2; 5] = if on_grid {
                std::array::from_fn(|j| sols[j].phi)
            } else {
                std::array::from_fn(|j| motions[j].0.exp(t - t_ref))
            };
            for j in 0..5 {
                h[j] = mul(&phi[j], h[j]);
            }
            b = basis(phases[k].omega_rad_per_s, tau);
            on_grid = true;
        }
        let fast = Fast::new(&sols, &motions);
        rms.push(fast.outputs(&b, &h));
        i += 1;
        // Then every further point of this phase by one regular step each.
        let end = match phases.get(k + 1) {
            Some(next) => first_at_or_after(next.start_s, dt).clamp(i, n_out),
            None => n_out,
        };
        let start_s = phases[k].start_s;
        let omega = phases[k].omega_rad_per_s;
        for idx in i..end {
            fast.step(&mut h);
            // Re-anchor the rotated basis now and then so rounding cannot accumulate.
            if idx % 512 == 0 {
                b = basis(omega, idx as f64 * dt - start_s);
            } else {
                rotate(&mut b, rotation);
            }
            rms.push(fast.outputs(&b, &h));
        }
        if end > i {
            t_ref = (end - 1) as f64 * dt;
        } else {
            t_ref = t;
        }
        i = end;
    }
    let steer = ((v.cg_to_front_axle_m + v.cg_to_rear_axle_m) / v.track_radius_m).atan();
    let all = rms.values();
    let mut out: [f64; 7] = std::array::from_fn(|j| all[j]);
    out[6] /= steer;
    if out.iter().any(|x| !x.is_finite()) {
        return Err(SimError::Diverged { t_s: v.duration_s });
    }
    Ok(Responses::from_array(out))
}

/// The first grid index `i` with `i·dt ≥ t_s`.
fn first_at_or_after(t_s: f64, dt_s: f64) -> usize {
    let mut i = (t_s / dt_s).ceil().max(0.0) as usize;
    while i > 0 && (i - 1) as f64 * dt_s >= t_s {
        i -= 1;
    }
    while (i as f64) * dt_s < t_s {
        i += 1;
    }
    i
}

/// One phase's regular step and outputs, laid out for the inner loop: the four oscillators'
/// transition matrices entry by entry (so the compiler can pair them in SIMD lanes), and the
/// seven outputs' particular parts as one (basis, output) table.
struct Fast {
    phi: [[f64; 4]; 4],
    yaw_phi: f64,
    /// `(A h)[1]` coefficients of each oscillator: `a[1][0]`, `a[1][1]`.
    acc: [[f64; 4]; 2],
    /// Output `o` of the particular solution is `Σ_b table[b][o] basis[b]`.
    table: [[f64; 8]; BASIS],
}

impl Fast {
    fn new(sols: &[Solution; 5], motions: &[(Lti2, f64, f64); 5]) -> Self {
        let phi = std::array::from_fn(|e| std::array::from_fn(|m| sols[m].phi[e / 2][e % 2]));
        let acc = std::array::from_fn(|c| std::array::from_fn(|m| motions[m].0.a[1][c]));
        // Outputs: pitch θ, θ'', roll φ, φ'', heave z'', lateral y'', yaw r.
        let table = std::array::from_fn(|b| {
            [
                sols[0].p[0][b],
                sols[0].q[b],
                sols[1].p[0][b],
                sols[1].q[b],
                sols[2].q[b],
                sols[3].q[b],
                sols[4].p[0][b],
                0.0,
            ]
        });
        Self {
            phi,
            yaw_phi: sols[4].phi[0][0],
            acc,
            table,
        }
    }

    /// `h ← e^{A dt} h` for every motion.
    fn step(&self, h: &mut [[f64; 2]; 5]) {
        for (m, hm) in h.iter_mut().take(4).enumerate() {
            let (x, v) = (hm[0], hm[1]);
            *hm = [
                self.phi[0][m] * x + self.phi[1][m] * v,
                self.phi[2][m] * x + self.phi[3][m] * v,
            ];
        }
        h[4][0] *= self.yaw_phi;
    }

    /// The seven outputs (and a zero pad) at basis `b` and homogeneous parts `h`.
    fn outputs(&self, b: &[f64; BASIS], h: &[[f64; 2]; 5]) -> [f64; 8] {
        let mut o = [0.0; 8];
        for (row, &bv) in self.table.iter().zip(b) {
            for (oj, r) in o.iter_mut().zip(row) {
                *oj += r * bv;
            }
        }
        let acc = |m: usize| self.acc[0][m] * h[m][0] + self.acc[1][m] * h[m][1];
        o[0] += h[0][0];
        o[1] += acc(0);
        o[2] += h[1][0];
        o[3] += acc(1);
        o[4] += acc(2);
        o[5] += acc(3);
        o[6] += h[4][0];
        o
    }
}

/// `(cos ωh, sin ωh)`: one output step's rotation of a phase's basis.
fn rotation_of(ph: &Phase, dt_s: f64) -> (f64, f64) {
    let (s, c) = (ph.omega_rad_per_s * dt_s).sin_cos();
    (c, s)
}
