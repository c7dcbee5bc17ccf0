//! The strut's reduced pressure law and its force, the quarter car under a road step and over a
//! road profile, and the displacement bench (paper 004).

use super::{
    ATMOSPHERIC_PA, Design, END_STOP_N_PER_M, GRAVITY_M_PER_S2, LoadCase, MAX_PROFILE_STEPS,
    VAPOUR_PA, Vehicle,
};
use crate::core::sim::analysis;
use crate::core::sim::error::SimError;
use crate::core::sim::integrate::{Method, integrate_observed_rates};
use crate::core::sim::road::{RoadProfile, Side};
use std::f64::consts::PI;

/// The strut at one static load: geometry, the static state and the reduced pressure law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strut {
    /// Bore area A1.
    pub bore_area_m2: f64,
    /// Rod area A_r = A1 - A2.
    pub rod_area_m2: f64,
    /// Annulus area A2.
    pub annulus_area_m2: f64,
    /// Static absolute pressure p_s.
    pub static_pressure_pa: f64,
    /// Static gas volume V_s.
    pub static_gas_volume_m3: f64,
    /// Static compression from full extension x_s.
    pub static_compression_m: f64,
    /// Series volume compliance c = V10/K + 7.8 δ V_s.
    pub oil_compliance_m3_per_pa: f64,
    /// Polytropic index γ.
    pub gamma: f64,
    /// Stroke.
    pub stroke_m: f64,
    /// Extension (rebound) flow term n C A_z.
    pub rebound_flow_area_m2: f64,
    /// Compression flow term n (C A_z + C A_d).
    pub compression_flow_area_m2: f64,
    /// Oil density.
    pub rho_kg_per_m3: f64,
    /// Friction data (F_j, F_d, v_s, v_r, c).
    pub friction: [f64; 5],
}

impl Strut {
    /// The strut carrying `load_n` statically (the rod load, i.e. m g of the sprung mass).
    pub fn new(v: &Vehicle, d: &Design, load_n: f64) -> Result<Self, SimError> {
        let a1 = PI / 4.0 * v.cylinder_bore_m.powi(2);
        let ar = PI / 4.0 * v.rod_diameter_m.powi(2);
        if ar >= a1 {
            return Err(SimError::OutOfRange {
                name: "rod_diameter_m".into(),
                value: v.rod_diameter_m,
                min: 0.0,
                max: v.cylinder_bore_m,
            });
        }
        let a2 = a1 - ar;
        let p_s = ATMOSPHERIC_PA + load_n / ar;
        let p_pre = ATMOSPHERIC_PA + d.precharge_pressure_pa;
        if p_pre >= p_s {
            // The charge lifts the load: the strut sits on its extension stop.
            return Err(SimError::OutOfRange {
                name: "precharge_pressure_pa".into(),
                value: d.precharge_pressure_pa,
                min: 0.0,
                max: p_s - ATMOSPHERIC_PA,
            });
        }
        let v_s = d.accumulator_volume_m3 * p_pre / p_s;
        let oil_volume = a1 * v.cylinder_stroke_m;
        let c = oil_volume / v.oil_bulk_modulus_pa + 7.8 * v.gas_solubility_per_pa * v_s;
        let x_s = (d.accumulator_volume_m3 - v_s + c * (p_s - p_pre)) / ar;
        if x_s >= v.cylinder_stroke_m {
            return Err(SimError::OutOfRange {
                name: "accumulator_volume_m3".into(),
                value: d.accumulator_volume_m3,
                min: d.accumulator_volume_m3 * x_s / v.cylinder_stroke_m,
                max: f64::INFINITY,
            });
        }
        let n = d.number_of_holes.round().max(1.0);
        let az = PI / 4.0 * d.damping_hole_diameter_m.powi(2);
        let ad = PI / 4.0 * v.check_valve_diameter_m.powi(2);
        let cf = v.flow_coefficient;
        Ok(Self {
            bore_area_m2: a1,
            rod_area_m2: ar,
            annulus_area_m2: a2,
            static_pressure_pa: p_s,
            static_gas_volume_m3: v_s,
            static_compression_m: x_s,
            oil_compliance_m3_per_pa: c,
            gamma: v.polytropic_index,
            stroke_m: v.cylinder_stroke_m,
            rebound_flow_area_m2: n * cf * az,
            compression_flow_area_m2: n * cf * (az + ad),
            rho_kg_per_m3: v.oil_density_kg_per_m3,
            friction: [
                v.static_friction_n,
                v.kinetic_friction_n,
                v.friction_transition_speed_m_per_s,
                v.friction_regularisation_speed_m_per_s,
                v.viscous_friction_n_s_per_m,
            ],
        })
    }

    /// Chamber I (gas) pressure at compression `x_m` from static: eqs. 9-10 solved by Newton
    /// from `guess_pa`. `None` when the gas would be squeezed to nothing.
    pub fn gas_pressure_pa(&self, x_m: f64, guess_pa: f64) -> Option<f64> {
        let (ps, vs, c, g) = (
            self.static_pressure_pa,
            self.static_gas_volume_m3,
            self.oil_compliance_m3_per_pa,
            self.gamma,
        );
        // h(p) = V_s (p_s/p)^{1/γ} - (V_s - A_r x + c (p - p_s)), decreasing and convex in p,
        // so Newton from the left of the root (or any point) converges monotonically after one step.
        let base = vs - self.rod_area_m2 * x_m;
        let mut p = if guess_pa.is_finite() && guess_pa > 0.0 {
            guess_pa
        } else {
            ps
        };
        for _ in 0..50 {
            let vg = vs * (ps / p).powf(1.0 / g);
            let h = vg - base - c * (p - ps);
            let dh = -vg / (g * p) - c;
            let next = p - h / dh;
            let next = if next <= 0.0 { 0.5 * p } else { next };
            // Newton converges quadratically here: after a step δ the error is about
            // (1 + 1/γ)/2 · δ²/p, so a step under 1e-7 p leaves under 1e-14 p (a 1e-12 test on
            // the step cost one more power per call for nothing).
            if (next - p).abs() <= 1e-7 * p {
                return Some(next);
            }
            p = next;
        }
        (p.is_finite() && p > 0.0).then_some(p)
    }

    /// Gas-spring stiffness dF_k/dx at compression `x_m` (eq. 15 in closed form).
    pub fn gas_stiffness_n_per_m(&self, x_m: f64) -> f64 {
        let p = self
            .gas_pressure_pa(x_m, self.static_pressure_pa)
            .unwrap_or(f64::NAN);
        let vg = self.static_gas_volume_m3 * (self.static_pressure_pa / p).powf(1.0 / self.gamma);
        self.rod_area_m2.powi(2) / (vg / (self.gamma * p) + self.oil_compliance_m3_per_pa)
    }

    /// Orifice pressure drop p1 - p2 for the flow `q` from chamber I to II (eqs. 4, 7).
    pub fn orifice_drop_pa(&self, q_m3_per_s: f64) -> f64 {
        let area = if q_m3_per_s > 0.0 {
            self.compression_flow_area_m2
        } else {
            self.rebound_flow_area_m2
        };
        self.rho_kg_per_m3 * q_m3_per_s * q_m3_per_s.abs() / (2.0 * area * area)
    }

    /// Flow through the orifices for a drop `dp` (inverse of [`Self::orifice_drop_pa`]).
    pub fn orifice_flow_m3_per_s(&self, dp_pa: f64) -> f64 {
        let area = if dp_pa > 0.0 {
            self.compression_flow_area_m2
        } else {
            self.rebound_flow_area_m2
        };
        dp_pa.signum() * area * (2.0 * dp_pa.abs() / self.rho_kg_per_m3).sqrt()
    }

    /// Friction force of eq. 2, opposing the compression speed `xd` (positive resists compression).
    ///
    /// Eq. 2 expanded: `[1 - (F_j - F_d)/F_j · r] F_j = F_j (1 - r) + F_d r`, r = min(|ẋ|, v_s)/v_s:
    /// the straight line from F_j at rest to F_d at v_s (the same law, and defined for F_j = 0).
    /// The kinetic part `F_d r sign(ẋ)` is continuous through zero speed (a viscous band of
    /// slope F_d/v_s); only the static part's sign needs regularising, by tanh(ẋ/v_r).
    pub fn friction_n(&self, xd: f64) -> f64 {
        let [fj, fd, vs, vr, cv] = self.friction;
        let r = if vs > 0.0 {
            (xd.abs() / vs).min(1.0)
        } else {
            1.0
        };
        let sign = if fj == 0.0 {
            // No static friction (the default): its sign term is multiplied by 0.
            0.0
        } else if vr > 0.0 {
            (xd / vr).tanh()
        } else {
            xd.signum()
        };
        fj * (1.0 - r) * sign + fd * r * xd.signum() + cv * xd
    }

    /// End-stop force beyond full extension or full compression (pushes back into the stroke).
    pub fn end_stop_n(&self, x_m: f64) -> f64 {
        let travel = self.static_compression_m + x_m;
        if travel < 0.0 {
            END_STOP_N_PER_M * travel
        } else if travel > self.stroke_m {
            END_STOP_N_PER_M * (travel - self.stroke_m)
        } else {
            0.0
        }
    }

    /// Static rod force (the load carried): (p_s - p_atm) A_r.
    pub fn static_force_n(&self) -> f64 {
        (self.static_pressure_pa - ATMOSPHERIC_PA) * self.rod_area_m2
    }

    /// Rod force at compression `x_m` and speed `xd` with the reduced (incompressible-annulus)
    /// law; `p1_guess` carries the last gas pressure for Newton. Returns (force, p1).
    pub fn rod_force_n(&self, x_m: f64, xd: f64, p1_guess: f64) -> Option<(f64, f64)> {
        let p1 = self.gas_pressure_pa(x_m, p1_guess)?;
        let q = self.annulus_area_m2 * xd;
        let p2 = (p1 - self.orifice_drop_pa(q)).max(VAPOUR_PA);
        let f =
            p1 * self.bore_area_m2 - p2 * self.annulus_area_m2 - ATMOSPHERIC_PA * self.rod_area_m2
                + self.friction_n(xd)
                + self.end_stop_n(x_m);
        Some((f, p1))
    }
}

/// Time histories of a road-step run on the output grid `k·time_step_s`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepRun {
    /// Sample times.
    pub times_s: Vec<f64>,
    /// Sprung-mass vertical speed (from static).
    pub sprung_speed_m_per_s: Vec<f64>,
    /// Sprung-mass vertical acceleration.
    pub sprung_acceleration_m_per_s2: Vec<f64>,
    /// Strut compression from static.
    pub compression_m: Vec<f64>,
    /// Rod force minus its static value.
    pub rod_force_n: Vec<f64>,
    /// Unsprung-mass vertical displacement (from static).
    pub unsprung_displacement_m: Vec<f64>,
    /// Unsprung-mass vertical speed.
    pub unsprung_speed_m_per_s: Vec<f64>,
    /// The strut's static state.
    pub strut: Option<Strut>,
}

/// State: z_s, ż_s, z_u, ż_u (from static equilibrium).
pub const STATES: usize = 4;

/// A road elevation step under the tyre: `height_m` reached over `rise_time_s` along a
/// half-cosine, z_r = h (1 - cos(π t/τ))/2 for 0 ≤ t < τ; τ = 0 is the ideal step, whose
/// impulse on the tyre damper is dropped (ż_r = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadStep {
    /// Final road elevation.
    pub height_m: f64,
    /// Time to reach it (0: ideal step).
    pub rise_time_s: f64,
}

impl RoadStep {
    /// A flat road (no step).
    pub const FLAT: Self = Self {
        height_m: 0.0,
        rise_time_s: 0.0,
    };

    /// Road elevation and its rate at time `t_s` after the step starts.
    pub fn at(&self, t_s: f64) -> (f64, f64) {
        let tau = self.rise_time_s;
        if tau <= 0.0 || t_s >= tau {
            (self.height_m, 0.0)
        } else if t_s <= 0.0 {
            (0.0, 0.0)
        } else {
            let phase = PI * t_s / tau;
            (
                0.5 * self.height_m * (1.0 - phase.cos()),
                0.5 * self.height_m * PI / tau * phase.sin(),
            )
        }
    }
}

/// The road step's integrator, on the `time_step_s` output grid: DP54. After the step (or its
/// half-cosine rise, from t = 0) the road is constant and the strut rings down for seconds, where
/// the error control takes steps of several milliseconds; it shortens them at the switches of the
/// right-hand side (check valves, the friction band's corner). At these tolerances it agrees
/// with RK4 at 0.1 ms to 1e-6 relative on every response, where RK4 at the paper's 1 ms is 2e-5
/// off, with a third of RK4's evaluations (docs/models/quarter-car-hp.md, Integrator).
pub const ROAD_STEP_METHOD: Method = Method::DormandPrince54 {
    rtol: 1e-8,
    atol: 1e-11,
    max_step_s: 0.05,
};

/// Quarter car at static equilibrium under a road step at t = 0 ([`ROAD_STEP_METHOD`]).
pub fn road_step(
    v: &Vehicle,
    d: &Design,
    load: LoadCase,
    step: RoadStep,
) -> Result<StepRun, SimError> {
    quarter_car(v, d, load, step, [0.0; STATES], &ROAD_STEP_METHOD)
}

/// Quarter car from `initial` = (z_s, ż_s, z_u, ż_u) relative to static equilibrium, with the
/// road following `step` from t = 0, integrated by `method`.
pub fn quarter_car(
    v: &Vehicle,
    d: &Design,
    load: LoadCase,
    step: RoadStep,
    initial: [f64; STATES],
    method: &Method,
) -> Result<StepRun, SimError> {
    let mut run = StepRun::default();
    let strut = quarter_car_on(
        v,
        d,
        load,
        |t| step.at(t),
        initial,
        method,
        v.duration_s,
        |s| {
            run.times_s.push(s.t_s);
            run.sprung_speed_m_per_s.push(s.state[1]);
            run.sprung_acceleration_m_per_s2
                .push(s.sprung_acceleration_m_per_s2);
            run.compression_m.push(s.state[2] - s.state[0]);
            run.rod_force_n.push(s.rod_force_n);
            run.unsprung_displacement_m.push(s.state[2]);
            run.unsprung_speed_m_per_s.push(s.state[3]);
        },
    )?;
    run.strut = Some(strut);
    Ok(run)
}

/// One output sample of a quarter-car run (every `time_step_s`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time from the start.
    pub t_s: f64,
    /// z_s, ż_s, z_u, ż_u from static equilibrium.
    pub state: [f64; STATES],
    /// Sprung-mass vertical acceleration z̈_s.
    pub sprung_acceleration_m_per_s2: f64,
    /// Rod force minus its static value.
    pub rod_force_n: f64,
    /// Tyre force on the ground (absolute; 0 when the wheel has lifted off).
    pub tyre_force_n: f64,
    /// Road elevation under the tyre (from its value at t = 0).
    pub road_m: f64,
}

/// The quarter-car integration by `method` on the output grid `v.time_step_s` over
/// `duration_s` from `initial`, the road elevation and its rate `(z_r, ż_r)` given by `road(t)`
/// (relative to the static state), each output sample handed to `observe`. Returns the strut's
/// static state.
#[allow(clippy::too_many_arguments)]
pub fn quarter_car_on(
    v: &Vehicle,
    d: &Design,
    load: LoadCase,
    road: impl Fn(f64) -> (f64, f64),
    initial: [f64; STATES],
    method: &Method,
    duration_s: f64,
    mut observe: impl FnMut(&Sample),
) -> Result<Strut, SimError> {
    let ms = load.sprung_mass_kg(v);
    let mu = v.unsprung_mass_kg;
    let strut = Strut::new(v, d, ms * GRAVITY_M_PER_S2)?;
    let f0 = strut.static_force_n();
    let tyre_static = (ms + mu) * GRAVITY_M_PER_S2;
    let p1 = std::cell::Cell::new(strut.static_pressure_pa);
    let failed = std::cell::Cell::new(false);
    let tyre_force = |zr: f64, zr_dot: f64, y: &[f64]| {
        (v.tyre_stiffness_n_per_m * (zr - y[2])
            + v.tyre_damping_n_s_per_m * (zr_dot - y[3])
            + tyre_static)
            .max(0.0)
    };
    let rhs = |t: f64, y: &[f64], dy: &mut [f64]| {
        let (zr, zr_dot) = road(t);
        let x = y[2] - y[0];
        let xd = y[3] - y[1];
        let f = match strut.rod_force_n(x, xd, p1.get()) {
            Some((f, p)) => {
                p1.set(p);
                f
            }
            None => {
                failed.set(true);
                f0
            }
        };
        let tyre = tyre_force(zr, zr_dot, y);
        dy[0] = y[1];
        dy[1] = (f - f0) / ms;
        dy[2] = y[3];
        dy[3] = (-f + tyre - mu * GRAVITY_M_PER_S2) / mu;
    };
    let dt = v.time_step_s;
    let steps = (duration_s / dt).round() as usize;
    integrate_observed_rates(
        method,
        rhs,
        0.0,
        &initial,
        steps as f64 * dt,
        dt,
        |t, y, dy| {
            if y.iter().any(|s| !s.is_finite()) || failed.get() {
                return Err(SimError::Diverged { t_s: t });
            }
            let (zr, zr_dot) = road(t);
            let mut state = [0.0; STATES];
            state.copy_from_slice(y);
            observe(&Sample {
                t_s: t,
                state,
                sprung_acceleration_m_per_s2: dy[1],
                // dy[1] = (f - f0) / m_s: the rod force the step's own evaluation found.
                rod_force_n: ms * dy[1],
                tyre_force_n: tyre_force(zr, zr_dot, y),
                road_m: zr,
            });
            Ok(())
        },
    )?;
    Ok(strut)
}

/// Step-run metrics: setting time, peak |z̈_s|, Wk-weighted rms of z̈_s.
///
/// The setting time is paper 004's (section 4.1): the time from the peak sprung speed until
/// the speed has fallen by 90 % of it for good (the shared
/// [`analysis::settling_time_peak_decay`]); a run that has not settled by its end reports its
/// whole duration.
pub fn step_metrics(run: &StepRun, dt_s: f64) -> Result<[f64; 3], SimError> {
    let settle = analysis::settling_time_peak_decay(&run.times_s, &run.sprung_speed_m_per_s, 0.9)
        .unwrap_or(*run.times_s.last().unwrap_or(&0.0));
    let peak = run
        .sprung_acceleration_m_per_s2
        .iter()
        .fold(0.0f64, |m, a| m.max(a.abs()));
    let weighted = acceleration_rms(&run.sprung_acceleration_m_per_s2, dt_s)?;
    Ok([settle, peak, weighted])
}

/// ISO 2631-1 Wk-weighted rms over the run (the shared `iso2631` filter, starting at rest).
pub(super) fn acceleration_rms(a: &[f64], dt_s: f64) -> Result<f64, SimError> {
    let w = crate::core::sim::iso2631::weighted(crate::core::sim::iso2631::Weighting::Wk, a, dt_s)?;
    Ok(crate::core::sim::signal::rms_time(&w, dt_s))
}

/// A drive at constant speed over a road profile given by the user (`road-profile`).
///
/// The tyre starts on the profile's first point at t = 0, with the truck at rest in static
/// equilibrium there; z_r(t) = P(x_0 + v t) - P(x_0), P the piecewise-linear profile
/// ([`RoadProfile::Table`], held flat beyond its last point), and the tyre damper's road rate
/// ż_r = P'(x_0 + v t) · v, the derivative of the linear interpolation (piecewise constant,
/// the slope of the segment ahead at a node), so ∫ ż_r dt = z_r exactly. The elevation offset
/// P(x_0) changes nothing: the equations see z_r only through z_r - z_u.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileDrive {
    road: RoadProfile,
    start_m: f64,
    end_m: f64,
    start_elevation_m: f64,
    speed_m_per_s: f64,
    tail_s: f64,
}

impl ProfileDrive {
    /// The drive over the curve (`x_m` strictly increasing, checked) at `speed_m_per_s` (> 0),
    /// simulated until `tail_s` (≥ 0) after the last point.
    pub fn new(
        x_m: &[f64],
        z_m: &[f64],
        speed_m_per_s: f64,
        tail_s: f64,
    ) -> Result<Self, SimError> {
        let road = RoadProfile::table(x_m.to_vec(), z_m.to_vec())?;
        if !(speed_m_per_s.is_finite() && speed_m_per_s > 0.0) {
            return Err(SimError::OutOfRange {
                name: "speed_m_per_s".into(),
                value: speed_m_per_s,
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
            });
        }
        if !(tail_s.is_finite() && tail_s >= 0.0) {
            return Err(SimError::OutOfRange {
                name: "settling_tail_s".into(),
                value: tail_s,
                min: 0.0,
                max: f64::MAX,
            });
        }
        Ok(Self {
            road,
            start_m: x_m[0],
            end_m: x_m[x_m.len() - 1],
            start_elevation_m: z_m[0],
            speed_m_per_s,
            tail_s,
        })
    }

    /// Simulated time: the profile's length covered at the speed, plus the tail.
    pub fn duration_s(&self) -> f64 {
        (self.end_m - self.start_m) / self.speed_m_per_s + self.tail_s
    }

    /// Road elevation (from the first point's) and its rate under the tyre at `t_s`.
    pub fn at(&self, t_s: f64) -> (f64, f64) {
        let x = self.start_m + self.speed_m_per_s * t_s;
        (
            self.road.elevation_m(Side::Left, x) - self.start_elevation_m,
            self.road
                .velocity_m_per_s(Side::Left, x, self.speed_m_per_s),
        )
    }
}

/// A `road-profile` run: the histories its responses need and the extremes of the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileRun {
    /// Sprung vertical acceleration on the output grid `k·time_step_s`.
    pub sprung_acceleration_m_per_s2: Vec<f64>,
    /// Tyre force minus its static value (m_s + m_u) g.
    pub dynamic_tyre_force_n: Vec<f64>,
    /// Smallest and largest strut compression from static.
    pub compression_range_m: (f64, f64),
    /// Smallest and largest rod force relative to static.
    pub rod_force_range_n: (f64, f64),
    /// Smallest and largest tyre force (absolute).
    pub tyre_force_range_n: (f64, f64),
    /// The strut's static state.
    pub strut: Strut,
}

/// The quarter car driven over `drive` from rest at static equilibrium.
pub fn road_profile(
    v: &Vehicle,
    d: &Design,
    load: LoadCase,
    drive: &ProfileDrive,
) -> Result<ProfileRun, SimError> {
    let duration_s = drive.duration_s();
    let steps = duration_s / v.time_step_s;
    if steps > MAX_PROFILE_STEPS as f64 {
        return Err(SimError::InvalidSettings {
            name: "road_profile".into(),
            reason: format!(
                "covering the profile at {} m/s plus the {} s tail takes {duration_s} s, {steps:.0} \
                 steps of {} s; at most {MAX_PROFILE_STEPS}: raise the speed or shorten the \
                 profile or the tail",
                drive.speed_m_per_s, drive.tail_s, v.time_step_s
            ),
        });
    }
    let tyre_static = (load.sprung_mass_kg(v) + v.unsprung_mass_kg) * GRAVITY_M_PER_S2;
    let n = steps.round() as usize + 1;
    let mut accel = Vec::with_capacity(n);
    let mut tyre = Vec::with_capacity(n);
    let widen = |r: &mut (f64, f64), x: f64| *r = (r.0.min(x), r.1.max(x));
    let empty = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut compression, mut rod, mut tyre_range) = (empty, empty, empty);
    let strut = quarter_car_on(
        v,
        d,
        load,
        |t| drive.at(t),
        [0.0; STATES],
        // RK4 at the output step: the profile is linear between its points, a kink at each
        // one, which an adaptive step would have to find one by one.
        &Method::Rk4 {
            step_s: v.time_step_s,
        },
        duration_s,
        |s| {
            accel.push(s.sprung_acceleration_m_per_s2);
            tyre.push(s.tyre_force_n - tyre_static);
            widen(&mut compression, s.state[2] - s.state[0]);
            widen(&mut rod, s.rod_force_n);
            widen(&mut tyre_range, s.tyre_force_n);
        },
    )?;
    Ok(ProfileRun {
        sprung_acceleration_m_per_s2: accel,
        dynamic_tyre_force_n: tyre,
        compression_range_m: compression,
        rod_force_range_n: rod,
        tyre_force_range_n: tyre_range,
        strut,
    })
}


/// Rod force (minus static) and displacement over the last of `cycles` periods of
/// x = A sin(2π f t) imposed about the static position (the paper's bench, Fig. 6).
pub fn bench_loop(
    v: &Vehicle,
    d: &Design,
    load: LoadCase,
    amplitude_m: f64,
    frequency_hz: f64,
    cycles: usize,
) -> Result<(Vec<f64>, Vec<f64>), SimError> {
    let strut = Strut::new(v, d, load.sprung_mass_kg(v) * GRAVITY_M_PER_S2)?;
    let f0 = strut.static_force_n();
    let per_cycle = 1000usize;
    let w = 2.0 * PI * frequency_hz;
    let mut p1 = strut.static_pressure_pa;
    let mut xs = Vec::with_capacity(per_cycle + 1);
    let mut fs = Vec::with_capacity(per_cycle + 1);
    for i in 0..=per_cycle {
        let t = ((cycles.max(1) - 1) as f64 + i as f64 / per_cycle as f64) / frequency_hz;
        let x = amplitude_m * (w * t).sin();
        let xd = amplitude_m * w * (w * t).cos();
        let (f, p) = strut
            .rod_force_n(x, xd, p1)
            .ok_or(SimError::Diverged { t_s: t })?;
        p1 = p;
        xs.push(x);
        fs.push(f - f0);
    }
    Ok((xs, fs))
}

/// Loop metrics: max and min force (relative to static) and the energy dissipated per cycle ∮F dx.
pub fn loop_metrics(x: &[f64], f: &[f64]) -> [f64; 3] {
    let max = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = f.iter().copied().fold(f64::INFINITY, f64::min);
    let work: f64 = x
        .windows(2)
        .zip(f.windows(2))
        .map(|(xw, fw)| 0.5 * (fw[0] + fw[1]) * (xw[1] - xw[0]))
        .sum();
    [max, min, work]
}
