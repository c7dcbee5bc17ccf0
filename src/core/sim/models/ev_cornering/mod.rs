//! `ev-cornering`: the Formula-style electric car of paper 003 on a radius-5 m circle.
//!
//! Five decoupled linear equations of the paper's section 2.1/2.2.3, driven by a cosine
//! accelerate / cruise / decelerate speed profile:
//!
//! ```text
//! pitch   I_yy θ'' = m a_x h - (k_f a² + k_r b²) θ - (c_f a² + c_r b²) θ'
//! roll    I_xx φ'' = m a_yr h - (k_f t_f² + k_r t_r²) φ - (c_f t_f² + c_r t_r²) φ'
//! heave   m z''    = m a_yr h / t_f - (c_f + c_r) z' - (k_f + k_r) z
//! lateral m y''    = m v²/R - (c_f + c_r) y' - (k_f + k_r) y
//! yaw     I_z r'   = m v²/L tan(δ) h - (c_f a² + c_r b²) r,   δ = atan(L/R), L = a + b
//! with a_x = dv/dt and a_yr = v²/R + (1/R) dv/dt (written as in the paper).
//! ```
//!
//! Solved exactly on the output grid ([`exact_responses`]: every motion is linear and every load
//! a sum of harmonics of the profile, see `core::sim::linear`); the paper used MATLAB's ode45
//! with a 1 ms output step. RK4 at the same step ([`rk4_responses`], converged to ~1e-10) is the
//! reference the tests hold it to.
//! Every assumption the paper leaves open is listed in `docs/models/ev-cornering.md`.

use crate::core::score::{Objectives, Sense, Term};
use crate::core::sim::error::SimError;
use crate::core::sim::inputs::{parameters, responses, vehicle_data};
use crate::core::sim::integrate::{Method, integrate};
use crate::core::sim::linear::{BASIS, Lti2, Mat2, basis, dot, mul, rotate};
use crate::core::sim::registry::{
    Model, ModelInfo, ScenarioInfo, ScenarioRun, check_inputs, check_run, check_step_count,
};
use crate::core::sim::signal::{RmsTime, rms_time};

parameters! {
    /// Suspension design parameters (per axle, as the paper's equations use them).
    pub struct Suspension {
        /// front spring stiffness k_f (paper: 18-35 N/mm)
        front_spring_stiffness_n_per_m: "N/m",
            bounds [18_000.0, 35_000.0], nominal 26_500.0, allowed [1_000.0, 500_000.0];
        /// rear spring stiffness k_r (paper: 18-35 N/mm)
        rear_spring_stiffness_n_per_m: "N/m",
            bounds [18_000.0, 35_000.0], nominal 26_500.0, allowed [1_000.0, 500_000.0];
        /// front equivalent damping c_f (paper: 1.5-2.5 N s/mm)
        front_damping_n_s_per_m: "N s/m",
            bounds [1_500.0, 2_500.0], nominal 2_000.0, allowed [10.0, 50_000.0];
        /// rear equivalent damping c_r (paper: 1.5-2.5 N s/mm)
        rear_damping_n_s_per_m: "N s/m",
            bounds [1_500.0, 2_500.0], nominal 2_000.0, allowed [10.0, 50_000.0];
    }
}

vehicle_data! {
    /// Vehicle data (paper 003 Table 1, plus the yaw inertia it lacks) and the run's profile
    /// (section 2.2.2).
    pub struct Vehicle {
        /// sprung mass m_s (Table 1)
        sprung_mass_kg: "kg", default 243.0, allowed [1.0, 100_000.0];
        /// pitch moment of inertia I_yy (Table 1)
        pitch_inertia_kg_m2: "kg m^2", default 105.0, allowed [0.1, 1e6];
        /// roll moment of inertia I_xx (Table 1)
        roll_inertia_kg_m2: "kg m^2", default 65.0, allowed [0.1, 1e6];
        /// yaw moment of inertia I_z (not in the paper; estimate from shared/reference physics.md 5.2)
        yaw_inertia_kg_m2: "kg m^2", default 140.0, allowed [0.1, 1e6];
        /// CG to front axle a (Table 1)
        cg_to_front_axle_m: "m", default 0.61, allowed [0.01, 10.0];
        /// CG to rear axle b (Table 1)
        cg_to_rear_axle_m: "m", default 0.50, allowed [0.01, 10.0];
        /// half track width t_f = t_r (Table 1)
        half_track_m: "m", default 0.55, allowed [0.01, 5.0];
        /// CG height h_cg (Table 1)
        cg_height_m: "m", default 0.25, allowed [0.0, 5.0];
        /// radius of the circular track (section 2.2.2)
        track_radius_m: "m", default 5.0, allowed [0.5, 10_000.0];
        /// cruise speed (section 2.2.2)
        cruise_speed_m_per_s: "m/s", default 3.5, allowed [0.0, 100.0];
        /// end of the cosine acceleration phase (section 2.2.2)
        accel_end_s: "s", default 3.0, allowed [0.01, 600.0];
        /// end of the constant-speed phase (section 2.2.2)
        cruise_end_s: "s", default 7.0, allowed [0.01, 600.0];
        /// end of the deceleration phase and of the run (section 2.2.2)
        duration_s: "s", default 10.0, allowed [0.02, 600.0];
        /// RK4 step and output step (section 2.2.2: 1 ms)
        time_step_s: "s", default 0.001, allowed [1e-5, 0.01];
    }
}

responses! {
    /// The seven responses of one run on the circle.
    pub struct Responses {
        /// RMS of the pitch angle θ over the run
        pitch_angle_rms: "rad";
        /// RMS of the pitch angular acceleration θ''
        pitch_acceleration_rms: "rad/s^2";
        /// RMS of the roll angle φ
        roll_angle_rms: "rad";
        /// RMS of the roll angular acceleration φ''
        roll_acceleration_rms: "rad/s^2";
        /// RMS of the heave acceleration z''
        heave_acceleration_rms: "m/s^2";
        /// RMS of the lateral sway acceleration y''
        lateral_acceleration_rms: "m/s^2";
        /// RMS of the yaw-rate gain r/δ (yaw rate over the constant road-wheel angle δ = atan(L/R))
        yaw_rate_gain_rms: "1/s";
    }
}

impl Responses {
    /// From the seven values in the catalogue's order, as the solvers accumulate them.
    fn from_array(r: [f64; 7]) -> Self {
        let [
            pitch_angle_rms,
            pitch_acceleration_rms,
            roll_angle_rms,
            roll_acceleration_rms,
            heave_acceleration_rms,
            lateral_acceleration_rms,
            yaw_rate_gain_rms,
        ] = r;
        Self {
            pitch_angle_rms,
            pitch_acceleration_rms,
            roll_angle_rms,
            roll_acceleration_rms,
            heave_acceleration_rms,
            lateral_acceleration_rms,
            yaw_rate_gain_rms,
        }
    }
}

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
const THETA: usize = 0;
const PHI: usize = 2;
const Z: usize = 4;
const Y: usize = 6;
const R: usize = 8;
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

/// The model as the registry serves it.
#[derive(Debug)]
pub struct EvCornering {
    info: ModelInfo,
}

impl Default for EvCornering {
    fn default() -> Self {
        Self::new()
    }
}

/// The default vehicle: paper 003 Table 1 and section 2.2.2.
pub const PAPER_VEHICLE: Vehicle = Vehicle::DEFAULT;

impl EvCornering {
    /// Builds the catalogue entry.
    pub fn new() -> Self {
        let info = ModelInfo {
            name: "ev-cornering",
            title: "Formula-style EV on a 5 m circle: linear pitch, roll, heave, lateral and yaw (paper 003)",
            source: "003_54723dc39de33e00: Optimization of EV Suspension Parameters Using Data-Driven Surrogate Modeling",
            parameters: Suspension::catalogue(),
            vehicle: Vehicle::catalogue(),
            scenarios: vec![ScenarioInfo {
                name: "circle",
                description: "accelerate, cruise and decelerate on the circle of radius track_radius_m (paper 003 section 2.2.3); the scenario's data are in the vehicle list",
                settings: Vec::new(),
                responses: Responses::catalogue(),
                default_objectives: paper_objectives(),
            }],
        };
        Self { info }
    }
}

/// Paper 003 section 2.2.4: handling 0.4 G_yaw + 0.35 (1 - φ) + 0.25 (1 - a_y),
/// comfort 0.45 (1 - a_z) + 0.30 (1 - θ'') + 0.25 (1 - φ'').
pub fn paper_objectives() -> Objectives {
    let t = |response: &str, weight, sense| Term {
        response: response.into(),
        weight,
        sense,
    };
    Objectives {
        handling: vec![
            t("yaw_rate_gain_rms", 0.40, Sense::Maximize),
            t("roll_angle_rms", 0.35, Sense::Minimize),
            t("lateral_acceleration_rms", 0.25, Sense::Minimize),
        ],
        comfort: vec![
            t("heave_acceleration_rms", 0.45, Sense::Minimize),
            t("pitch_acceleration_rms", 0.30, Sense::Minimize),
            t("roll_acceleration_rms", 0.25, Sense::Minimize),
        ],
    }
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

impl Model for EvCornering {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn simulate(
        &self,
        run: &ScenarioRun,
        params: &[f64],
        vehicle: &[f64],
    ) -> Result<Vec<f64>, SimError> {
        check_run(&self.info, run)?;
        check_inputs(&self.info, params, vehicle)?;
        let v = Vehicle::from_slice(vehicle)?;
        let phase_order = |name: &str, value, min, max| {
            if value > min && value < max {
                Ok(())
            } else {
                Err(SimError::OutOfRange {
                    name: name.into(),
                    value,
                    min,
                    max,
                })
            }
        };
        phase_order("cruise_end_s", v.cruise_end_s, v.accel_end_s, v.duration_s)?;
        check_step_count(v.duration_s, v.time_step_s, 0.01)?;
        let s = Suspension::from_slice(params)?;
        Ok(responses(&v, &s)?.to_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The centre of the paper's box.
    const NOMINAL: Suspension = Suspension::NOMINAL;

    #[test]
    fn the_catalogue_and_the_decoded_structs_agree_name_by_name() {
        let m = EvCornering::new();
        let info = m.info();
        let p: Vec<&str> = info.parameters.iter().map(|p| p.name).collect();
        let d: Vec<&str> = info.vehicle.iter().map(|v| v.name).collect();
        let r: Vec<&str> = info.scenarios[0].responses.iter().map(|r| r.name).collect();
        assert_eq!(p, Suspension::NAMES);
        assert_eq!(d, Vehicle::NAMES);
        assert_eq!(r, Responses::NAMES);
        // Every objective term reads a response the scenario returns.
        for t in paper_objectives()
            .handling
            .iter()
            .chain(&paper_objectives().comfort)
        {
            assert!(
                Responses::NAMES.contains(&t.response.as_str()),
                "{}",
                t.response
            );
        }
        // The catalogue's defaults decode to the paper's vehicle, and a run's vector in the
        // catalogue's order returns the responses in theirs.
        let defaults: Vec<f64> = info.vehicle.iter().map(|v| v.default).collect();
        assert_eq!(Vehicle::from_slice(&defaults).unwrap(), PAPER_VEHICLE);
        assert_eq!(PAPER_VEHICLE.sprung_mass_kg, 243.0, "paper 003 Table 1");
        let nominal: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
        let served = m.evaluate(&nominal, &defaults).unwrap();
        assert_eq!(
            served,
            responses(&PAPER_VEHICLE, &NOMINAL).unwrap().to_vec()
        );
    }

    #[test]
    fn steady_roll_under_constant_lateral_acceleration_equals_the_closed_form() {
        // φ_ss = m a_y h / ((k_f + k_r) t²): the static balance of the roll equation.
        let v = Vehicle {
            duration_s: 20.0,
            ..PAPER_VEHICLE
        };
        let a_y = 2.45;
        let m = v.sprung_mass_kg * a_y * v.cg_height_m;
        let tr = simulate(
            &v,
            &NOMINAL,
            |_| Loads {
                roll_moment_n_m: m,
                ..Loads::default()
            },
            [0.0; STATES],
        )
        .unwrap();
        let expected = m
            / ((NOMINAL.front_spring_stiffness_n_per_m + NOMINAL.rear_spring_stiffness_n_per_m)
                * v.half_track_m.powi(2));
        let last = *tr.roll_rad.last().unwrap();
        // Roll decays with ζω ≈ 17 1/s, so after 20 s the transient is below 1e-100 of it;
        // what is left is RK4 round-off, far under 1e-9 relative.
        assert!(
            ((last - expected) / expected).abs() < 1e-9,
            "{last} vs {expected}"
        );
    }

    #[test]
    fn free_heave_decay_matches_the_damped_oscillator() {
        // z(0) = 1 cm, no load: z(t) = z0 e^{-ζωt}(cos ω_d t + ζω/ω_d sin ω_d t).
        let v = Vehicle {
            duration_s: 2.0,
            ..PAPER_VEHICLE
        };
        let s = Suspension {
            front_damping_n_s_per_m: 300.0,
            rear_damping_n_s_per_m: 300.0,
            ..NOMINAL
        };
        let mut init = [0.0; STATES];
        init[Z] = 0.01;
        let tr = simulate(&v, &s, |_| Loads::default(), init).unwrap();
        let k = s.front_spring_stiffness_n_per_m + s.rear_spring_stiffness_n_per_m;
        let c = s.front_damping_n_s_per_m + s.rear_damping_n_s_per_m;
        let wn = (k / v.sprung_mass_kg).sqrt();
        let zeta = c / (2.0 * (k * v.sprung_mass_kg).sqrt());
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let max_err = tr
            .time_s
            .iter()
            .zip(&tr.heave_m)
            .map(|(&t, &z)| {
                let exact = 0.01
                    * (-zeta * wn * t).exp()
                    * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
                (z - exact).abs()
            })
            .fold(0.0, f64::max);
        // RK4 local error ~ (ω dt)^5/120 per step with ω dt ≈ 0.015: ~1e-11 of z0 per step.
        assert!(max_err < 1e-10, "max error {max_err}");
        // Frequency and damping ratio recovered from successive peaks (logarithmic decrement).
        let peaks: Vec<(f64, f64)> = (1..tr.heave_m.len() - 1)
            .filter(|&i| tr.heave_m[i] > tr.heave_m[i - 1] && tr.heave_m[i] >= tr.heave_m[i + 1])
            .map(|i| (tr.time_s[i], tr.heave_m[i]))
            .collect();
        let (t1, z1) = peaks[0];
        let (t2, z2) = peaks[1];
        let delta = (z1 / z2).ln();
        let zeta_est = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
        let wd_est = 2.0 * std::f64::consts::PI / (t2 - t1);
        // Peak times are quantised to dt = 1 ms on a 0.4 s period: 0.5 % on the frequency.
        assert!((wd_est / wd - 1.0).abs() < 5e-3, "ω_d {wd_est} vs {wd}");
        assert!(
            (zeta_est / zeta - 1.0).abs() < 1e-2,
            "ζ {zeta_est} vs {zeta}"
        );
    }

    #[test]
    fn halving_the_time_step_changes_the_responses_as_a_fourth_order_method_predicts() {
        let run = |dt: f64| {
            rk4_responses(
                &Vehicle {
                    time_step_s: dt,
                    ..PAPER_VEHICLE
                },
                &NOMINAL,
            )
            .unwrap()
        };
        let (r1, r2, r4) = (run(2e-3).to_vec(), run(1e-3).to_vec(), run(5e-4).to_vec());
        for (k, name) in Responses::NAMES.iter().enumerate() {
            let d1 = (r1[k] - r2[k]).abs();
            let d2 = (r2[k] - r4[k]).abs();
            let rel = d2 / r4[k].abs();
            // At the paper's 1 ms step the change on halving is tiny...
            assert!(rel < 1e-6, "{name}: relative change {rel}");
            // ...and shrinks at least 8x per halving (16x is the leading-order RK4/Simpson rate;
            // round-off dominates once the difference is near 1e-13, so that case passes).
            assert!(
                d2 < 1e-13 * r4[k].abs() || d1 / d2 > 8.0,
                "{name}: {d1} then {d2}"
            );
        }
    }

    /// Corners and centre of the paper's box, and a soft, lightly damped setting outside it.
    const SETTINGS: [Suspension; 4] = [
        NOMINAL,
        Suspension {
            front_spring_stiffness_n_per_m: 35_000.0,
            rear_spring_stiffness_n_per_m: 18_000.0,
            front_damping_n_s_per_m: 1_500.0,
            rear_damping_n_s_per_m: 2_500.0,
        },
        Suspension {
            front_spring_stiffness_n_per_m: 18_000.0,
            rear_spring_stiffness_n_per_m: 35_000.0,
            front_damping_n_s_per_m: 2_500.0,
            rear_damping_n_s_per_m: 1_500.0,
        },
        Suspension {
            front_spring_stiffness_n_per_m: 5_000.0,
            rear_spring_stiffness_n_per_m: 5_000.0,
            front_damping_n_s_per_m: 50.0,
            rear_damping_n_s_per_m: 50.0,
        },
    ];

    fn assert_close(got: &Responses, want: &Responses, rel: f64, what: &str) {
        for name in Responses::NAMES {
            let (g, w) = (got.get(name).unwrap(), want.get(name).unwrap());
            let err = ((g - w) / w).abs();
            assert!(err < rel, "{what}: {name}: {g} vs {w} ({err:e})");
        }
    }

    #[test]
    fn the_exact_discretisation_agrees_with_a_tenth_of_a_millisecond_rk4_reference() {
        // Issue 15: the paper's 1 ms output grid solved exactly against RK4 at 0.1 ms (its own
        // grid, so the RMS quadratures differ too): within 1e-6 relative on every response.
        let fine = Vehicle {
            time_step_s: 1e-4,
            ..PAPER_VEHICLE
        };
        for s in SETTINGS {
            let exact = responses(&PAPER_VEHICLE, &s).unwrap();
            let reference = rk4_responses(&fine, &s).unwrap();
            assert_close(&exact, &reference, 1e-6, "1 ms exact vs 0.1 ms RK4");
            // On the same 1 ms grid only RK4's own error remains (~1e-10, see the halving test).
            let rk4 = rk4_responses(&PAPER_VEHICLE, &s).unwrap();
            assert_close(&exact, &rk4, 1e-8, "1 ms exact vs 1 ms RK4");
        }
    }

    #[test]
    fn phase_changes_between_output_points_are_met_at_their_times() {
        // Profile phases ending off the 1 ms output grid: the exact solution crosses them
        // mid-step. The 0.05 ms RK4 reference has them on its grid; its every 20th point is the
        // 1 ms grid, so both RMS quadratures see the same samples and only the integration
        // differs (RK4 at 0.05 ms: below 1e-12).
        let coarse = Vehicle {
            accel_end_s: 2.99965,
            cruise_end_s: 6.00035,
            duration_s: 9.0,
            ..PAPER_VEHICLE
        };
        let fine = Vehicle {
            time_step_s: 5e-5,
            ..coarse
        };
        let tr = simulate(
            &fine,
            &NOMINAL,
            |t| cornering_loads(&fine, t),
            [0.0; STATES],
        )
        .unwrap();
        let dt = coarse.time_step_s;
        let rms = |x: &[f64]| rms_time(&x.iter().step_by(20).copied().collect::<Vec<_>>(), dt);
        let steer =
            ((coarse.cg_to_front_axle_m + coarse.cg_to_rear_axle_m) / coarse.track_radius_m).atan();
        let reference = Responses {
            pitch_angle_rms: rms(&tr.pitch_rad),
            pitch_acceleration_rms: rms(&tr.pitch_acc_rad_per_s2),
            roll_angle_rms: rms(&tr.roll_rad),
            roll_acceleration_rms: rms(&tr.roll_acc_rad_per_s2),
            heave_acceleration_rms: rms(&tr.heave_acc_m_per_s2),
            lateral_acceleration_rms: rms(&tr.lateral_acc_m_per_s2),
            yaw_rate_gain_rms: rms(&tr.yaw_rate_rad_per_s) / steer,
        };
        assert_close(
            &responses(&coarse, &NOMINAL).unwrap(),
            &reference,
            1e-9,
            "off-grid phases",
        );
    }

    #[test]
    fn stiffer_springs_reduce_roll_and_lower_damping_raises_yaw_rate_gain() {
        // Paper 003 section 3.1.1: stiffness lowers roll; lower damping gives higher yaw gain.
        let base = responses(&PAPER_VEHICLE, &NOMINAL).unwrap();
        let stiff = responses(
            &PAPER_VEHICLE,
            &Suspension {
                front_spring_stiffness_n_per_m: 35_000.0,
                rear_spring_stiffness_n_per_m: 35_000.0,
                ..NOMINAL
            },
        )
        .unwrap();
        let soft_damped = responses(
            &PAPER_VEHICLE,
            &Suspension {
                front_damping_n_s_per_m: 1_500.0,
                rear_damping_n_s_per_m: 1_500.0,
                ..NOMINAL
            },
        )
        .unwrap();
        assert!(stiff.roll_angle_rms < base.roll_angle_rms);
        assert!(soft_damped.yaw_rate_gain_rms > base.yaw_rate_gain_rms);
    }

    #[test]
    fn the_model_rejects_inputs_outside_their_ranges() {
        let m = EvCornering::new();
        let veh: Vec<f64> = m.info.vehicle.iter().map(|d| d.default).collect();
        assert!(matches!(
            m.evaluate(&[-1.0, 2e4, 2e3, 2e3], &veh),
            Err(SimError::OutOfRange { .. })
        ));
        assert!(matches!(
            m.evaluate(&[2e4, 2e4, 2e3], &veh),
            Err(SimError::Arity { .. })
        ));
        let mut bad = veh.clone();
        bad[11] = 2.0; // cruise ends before acceleration ends
        assert!(matches!(
            m.evaluate(&[2e4, 2e4, 2e3, 2e3], &bad),
            Err(SimError::OutOfRange { .. })
        ));
        assert_eq!(m.evaluate(&[2e4, 2e4, 2e3, 2e3], &veh).unwrap().len(), 7);
    }
}
