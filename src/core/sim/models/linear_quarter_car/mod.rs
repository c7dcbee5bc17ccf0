//! `linear-quarter-car`: a body on a linear spring and damper over a rigid wheel, driven over a
//! road step. The smallest complete model, and the template for a new one (ARCHITECTURE.md,
//! "Adding a model"): its inputs and responses are declared once as typed structs
//! ([`crate::core::sim::inputs`]), its dynamics go through `integrate::integrate`, and its
//! tests hold the integrated run to the analytic step response ([`analytic_body_position_m`]).
//!
//! ```text
//! body    m x'' = -k (x - y) - c (x' - y'),   road y(t) = h for t > 0 (a step at t = 0)
//! ```
//!
//! The step's `c y'` term is an impulse: it starts the body at `x(0+) = 0`, `x'(0+) = c h / m`.
//! With `ω = sqrt(k/m)`, `ζ = c / (2 sqrt(k m))` and `e = x - h`, `e'' + 2ζω e' + ω² e = 0`.

use crate::core::score::{Objectives, Sense, Term};
use crate::core::sim::error::SimError;
use crate::core::sim::inputs::{parameters, responses, vehicle_data};
use crate::core::sim::integrate::{Method, integrate};
use crate::core::sim::registry::{
    Model, ModelInfo, ScenarioInfo, ScenarioRun, Trace, check_inputs, check_run, check_step_count,
};
use crate::core::sim::signal::rms_time;

#[cfg(test)]
mod tests;

parameters! {
    /// The suspension: what a job varies.
    pub struct Suspension {
        /// spring stiffness k between body and wheel
        spring_stiffness_n_per_m: "N/m",
            bounds [10_000.0, 40_000.0], nominal 25_000.0, allowed [100.0, 1e7];
        /// viscous damping c between body and wheel
        damping_n_s_per_m: "N s/m",
            bounds [500.0, 4_000.0], nominal 2_000.0, allowed [0.0, 1e6];
    }
}

vehicle_data! {
    /// The body and the run.
    pub struct Vehicle {
        /// quarter of the sprung mass carried by the corner
        sprung_mass_kg: "kg", default 300.0, allowed [1.0, 100_000.0];
        /// height of the road step under the wheel
        step_height_m: "m", default 0.05, allowed [-0.5, 0.5];
        /// length of the run after the step
        duration_s: "s", default 3.0, allowed [0.01, 600.0];
        /// RK4 step and output step
        time_step_s: "s", default 0.001, allowed [1e-5, 0.01];
    }
}

responses! {
    /// What one run over the step returns.
    pub struct Responses {
        /// highest body position above the step's height (overshoot; 0 when the body never passes it)
        body_overshoot_m: "m";
        /// RMS of the body's vertical acceleration over the run
        body_acceleration_rms_m_per_s2: "m/s^2";
        /// largest |x - y|, the suspension's travel from static
        suspension_travel_max_m: "m";
    }
}

/// The model as the registry serves it.
#[derive(Debug)]
pub struct LinearQuarterCar {
    info: ModelInfo,
}

impl Default for LinearQuarterCar {
    fn default() -> Self {
        Self::new()
    }
}

impl LinearQuarterCar {
    /// Builds the catalogue entry from the declarations above.
    pub fn new() -> Self {
        let term = |response: &str| Term {
            response: response.into(),
            weight: 1.0,
            sense: Sense::Minimize,
        };
        Self {
            info: ModelInfo {
                name: "linear-quarter-car",
                title: "Linear quarter car over a road step, with its analytic solution (the template model)",
                source: "textbook: a base-excited single-degree-of-freedom oscillator (no paper)",
                parameters: Suspension::catalogue(),
                vehicle: Vehicle::catalogue(),
                scenarios: vec![ScenarioInfo {
                    name: "road-step",
                    description: "the wheel meets a step of step_height_m at t = 0; the body follows",
                    settings: Vec::new(),
                    responses: Responses::catalogue(),
                    default_objectives: Objectives {
                        handling: vec![term("body_overshoot_m")],
                        comfort: vec![term("body_acceleration_rms_m_per_s2")],
                    },
                }],
            },
        }
    }
}

/// Body position `x` and velocity `x'` over time, on the output grid.
fn trajectory(v: &Vehicle, s: &Suspension) -> Result<(Vec<f64>, Vec<f64>), SimError> {
    let (m, k, c, h) = (
        v.sprung_mass_kg,
        s.spring_stiffness_n_per_m,
        s.damping_n_s_per_m,
        v.step_height_m,
    );
    let rhs = |_t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = y[1];
        dy[1] = (-k * (y[0] - h) - c * y[1]) / m;
    };
    let dt = v.time_step_s;
    let tr = integrate(
        &Method::Rk4 { step_s: dt },
        rhs,
        0.0,
        &[0.0, c * h / m],
        v.duration_s,
        dt,
    )?;
    Ok((tr.component(0), tr.component(1)))
}

/// The responses of one run.
pub fn responses(v: &Vehicle, s: &Suspension) -> Result<Responses, SimError> {
    let (x, xd) = trajectory(v, s)?;
    let (m, k, c, h) = (
        v.sprung_mass_kg,
        s.spring_stiffness_n_per_m,
        s.damping_n_s_per_m,
        v.step_height_m,
    );
    let acc: Vec<f64> = x
        .iter()
        .zip(&xd)
        .map(|(x, xd)| (-k * (x - h) - c * xd) / m)
        .collect();
    // Overshoot past the step in its own direction (a step down overshoots below).
    let beyond = x
        .iter()
        .map(|x| (x - h) * h.signum())
        .fold(0.0_f64, f64::max);
    Ok(Responses {
        body_overshoot_m: beyond,
        body_acceleration_rms_m_per_s2: rms_time(&acc, v.time_step_s),
        suspension_travel_max_m: x.iter().map(|x| (x - h).abs()).fold(0.0, f64::max),
    })
}

/// The exact body position at `t_s > 0` after the step (`ζ < 1`, `ζ = 1` or `ζ > 1`).
pub fn analytic_body_position_m(v: &Vehicle, s: &Suspension, t_s: f64) -> f64 {
    let (m, k, c, h) = (
        v.sprung_mass_kg,
        s.spring_stiffness_n_per_m,
        s.damping_n_s_per_m,
        v.step_height_m,
    );
    let w = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    // e = x - h with e(0) = -h and e'(0) = c h / m = 2ζω h.
    let (e0, ed0) = (-h, 2.0 * zeta * w * h);
    let e = if zeta < 1.0 {
        let wd = w * (1.0 - zeta * zeta).sqrt();
        (-zeta * w * t_s).exp()
            * (e0 * (wd * t_s).cos() + (ed0 + zeta * w * e0) / wd * (wd * t_s).sin())
    } else if zeta == 1.0 {
        (-w * t_s).exp() * (e0 + (ed0 + w * e0) * t_s)
    } else {
        let r = w * (zeta * zeta - 1.0).sqrt();
        let (r1, r2) = (-zeta * w + r, -zeta * w - r);
        let b = (ed0 - r1 * e0) / (r2 - r1);
        (e0 - b) * (r1 * t_s).exp() + b * (r2 * t_s).exp()
    };
    h + e
}

impl Model for LinearQuarterCar {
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
        let (v, s) = (Vehicle::from_slice(vehicle)?, Suspension::from_slice(params)?);
        check_step_count(v.duration_s, v.time_step_s, 0.01)?;
        Ok(responses(&v, &s)?.to_vec())
    }

    fn traces(
        &self,
        run: &ScenarioRun,
        params: &[f64],
        vehicle: &[f64],
    ) -> Result<Vec<Trace>, SimError> {
        self.simulate(run, params, vehicle)?;
        let (v, s) = (Vehicle::from_slice(vehicle)?, Suspension::from_slice(params)?);
        let (x, _) = trajectory(&v, &s)?;
        Ok(vec![Trace {
            name: "body_position".into(),
            x_label: "time [s]".into(),
            y_label: "body position [m]".into(),
            x: (0..x.len()).map(|i| i as f64 * v.time_step_s).collect(),
            y: x,
        }])
    }
}
