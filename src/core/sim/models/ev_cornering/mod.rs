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

pub mod dynamics;
#[cfg(test)]
mod tests;

use crate::core::score::{Objectives, Sense, Term};
use crate::core::sim::error::SimError;
use crate::core::sim::inputs::{parameters, responses, vehicle_data};
use crate::core::sim::registry::{
    Model, ModelInfo, ScenarioInfo, ScenarioRun, check_inputs, check_run, check_step_count,
};
pub use dynamics::{
    Loads, STATES, Trajectory, cornering_loads, exact_responses, responses, rk4_responses,
    simulate, speed_profile,
};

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
