//! `quarter-car-hp`: the single-chamber hydro-pneumatic strut of a 90 t mining truck (paper 004)
//! on a quarter-car, and the same strut on the paper's displacement test bench. Scenarios:
//! `road-step` (the paper's), `sine-displacement` (its bench) and `road-profile` (not in the
//! paper: the quarter car at a constant speed over a road profile given by the user,
//! z_r(t) = P(x_0 + v t) − P(x_0) with P linear between the points, see [`ProfileDrive`]).
//!
//! Strut (x = compression from the static position, ẋ > 0 compressing; pressures absolute):
//!
//! ```text
//! A1 = π D²/4 (bore), A_r = π d²/4 (rod), A2 = A1 - A_r (annulus, chamber II)
//! static (isothermal charge):  p_s = p_atm + m g / A_r,   V_s = V_acc p_pre/p_s,
//!                              x_s = (V_acc - V_s + c (p_s - p_pre)) / A_r            (eq. 12)
//! gas (adiabatic, eqs. 8-10):  p1 = p_s (V_s / V_g)^γ,  V_g = V_s - A_r x + c (p1 - p_s),
//!                              c = V10/K + 7.8 δ V_s   (oil compression, dissolved gas)
//! orifices (eqs. 4, 7):        Q = A2 ẋ (chamber II incompressible: the stiffness removed),
//!                              Δp = p1 - p2 = ρ Q|Q| / (2 n² (C A_z + C A_d [Q > 0])²),
//!                              p2 ≥ p_vap (cavitation)
//! friction (eq. 2):            F_f = F_j (1 - r) tanh(ẋ/v_r) + F_d r sign(ẋ) + c_v ẋ, r = min(|ẋ|, v_s)/v_s
//!                              (= [1 - (F_j - F_d)/F_j · r] F_j sign(ẋ); F_j = 0: continuous at ẋ = 0)
//! rod force (eq. 3):           F = p1 A1 - p2 A2 - p_atm A_r + F_f + F_stop(x)
//! stiffness (eq. 15):          k = dF_k/dx = A_r² / (V_g/(γ p1) + c)
//! quarter car:                 m_s z̈_s = F - m_s g,
//!                              m_u z̈_u = -F + max(0, k_t (z_r - z_u) + c_t (ż_r - ż_u) + F_t0) - m_u g,
//!                              x = z_u - z_s (from static)
//! ```
//!
//! The paper's AMESim model integrates the compressible chambers; the annulus pressure then
//! relaxes with a rate `(K/V2)·dQ/dΔp` that grows without bound as Δp → 0 (the orifice
//! conductance is infinite there), which makes the strut stiff. This module uses the paper's own
//! reduced form instead (eq. 7 with the annulus incompressible, eq. 10's oil compression of
//! chamber I in series with the gas, solved by Newton for p1 at each evaluation), leaving four
//! smooth mechanical states that fixed-step RK4 at the paper's 1 ms step integrates (its error
//! on halving the step is checked in the tests). The tests also integrate the full
//! compressible-annulus model with a 10 µs RK4 step and show the reduced form's rod force
//! agrees with it. Every assumption is listed in `docs/models/quarter-car-hp.md`.


pub mod dynamics;
pub mod scenarios;
#[cfg(test)]
mod tests;

pub use dynamics::*;
pub use scenarios::*;

use crate::core::score::{Objectives, Sense, Term};
use crate::core::sim::error::SimError;
use crate::core::sim::inputs::{parameters, vehicle_data};
use crate::core::sim::states::{Side, StateRange};
use crate::core::sim::registry::{
    Model, ModelInfo, ResponseInfo, ScenarioInfo, ScenarioRun, Trace, check_inputs,
    check_run,
};
use scenarios::{ROAD_PROFILE, ROAD_STEP, SINE_DISPLACEMENT};

/// Standard gravity.
pub const GRAVITY_M_PER_S2: f64 = 9.80665;
/// Atmospheric pressure (absolute), added to the paper's gauge pressures for the gas law.
pub const ATMOSPHERIC_PA: f64 = 101_325.0;
/// Vapour (cavitation) pressure floor of chamber II, absolute.
pub const VAPOUR_PA: f64 = 1_000.0;
/// Default road-step height (the paper gives none; 20 mm puts the full-load peak accelerations
/// at 1.97-2.09 m/s², Table 5's 1.74-1.99).
pub const DEFAULT_STEP_M: f64 = 0.02;
/// Default rise time of the road step (the paper gives none; see `docs/models/quarter-car-hp.md`).
pub const DEFAULT_RISE_S: f64 = 0.0;
/// The default road step.
pub const DEFAULT_STEP: RoadStep = RoadStep {
    height_m: DEFAULT_STEP_M,
    rise_time_s: DEFAULT_RISE_S,
};
/// Stiffness of the end stops beyond the stroke (an assumption: the paper has none).
pub const END_STOP_N_PER_M: f64 = 5.0e6;

parameters! {
    /// The design parameters (paper 004 section 4 varies the hole; the rest are the strut's
    /// charge), in the catalogue's order.
    pub struct Design {
        /// damping-hole diameter d_z (paper: 4.5-6.7 mm, Table 1 5.3 mm)
        damping_hole_diameter_m: "m",
            bounds [0.0045, 0.0067], nominal 0.0053, allowed [0.001, 0.02];
        /// accumulator gas volume at precharge (Table 1: 8 L)
        accumulator_volume_m3: "m^3",
            bounds [0.006, 0.01], nominal 0.008, allowed [0.001, 0.05];
        /// accumulator precharge, gauge (Table 1: 1.8 MPa); below the no-load static pressure
        /// 2.46 MPa
        precharge_pressure_pa: "Pa",
            bounds [1500000.0, 2200000.0], nominal 1800000.0, allowed [100000.0, 20000000.0];
        /// number of damping holes, each with a check valve (Table 1: 2); rounded to a whole
        /// number
        number_of_holes: "1",
            bounds [1.0, 4.0], nominal 2.0, allowed [1.0, 8.0];
    }
}

vehicle_data! {
    /// Strut and quarter-car data (Table 1 and the estimates of physics.md §5.3-5.4), in the
    /// catalogue's order.
    pub struct Vehicle {
        /// 1/4 front sprung mass, no load (Table 1)
        no_load_sprung_mass_kg: "kg", default 4430.0, allowed [1.0, 1000000.0];
        /// 1/4 front sprung mass, full load (Table 1)
        full_load_sprung_mass_kg: "kg", default 9430.0, allowed [1.0, 1000000.0];
        /// unsprung mass: wheel, tyre, hub, cylinder (not in the paper; estimate)
        unsprung_mass_kg: "kg", default 1500.0, allowed [1.0, 100000.0];
        /// tyre radial stiffness (not in the paper; physics.md 5.3: 1.2-2.5 MN/m)
        tyre_stiffness_n_per_m: "N/m", default 1800000.0, allowed [1000.0, 1000000000.0];
        /// tyre damping (physics.md 5.3: zeta 0.05 on the unsprung mass)
        tyre_damping_n_s_per_m: "N s/m", default 5200.0, allowed [0.0, 10000000.0];
        /// cylinder bore (Table 1: 180 mm)
        cylinder_bore_m: "m", default 0.18, allowed [0.01, 1.0];
        /// rod diameter (Table 1: 150 mm)
        rod_diameter_m: "m", default 0.15, allowed [0.005, 1.0];
        /// cylinder stroke (Table 1: 800 mm)
        cylinder_stroke_m: "m", default 0.8, allowed [0.01, 5.0];
        /// oil density (Table 1)
        oil_density_kg_per_m3: "kg/m^3", default 850.0, allowed [500.0, 1500.0];
        /// oil bulk modulus K (Table 1: 1000 MPa)
        oil_bulk_modulus_pa: "Pa", default 1000000000.0, allowed [10000000.0, 100000000000.0];
        /// flow coefficient of holes and check valves (Table 1)
        flow_coefficient: "1", default 0.62, allowed [0.1, 1.0];
        /// flow diameter of each check valve (not in the paper; assumed = Table 1's hole)
        check_valve_diameter_m: "m", default 0.0053, allowed [0.0, 0.05];
        /// kinetic friction F_d (Table 1)
        kinetic_friction_n: "N", default 1800.0, allowed [0.0, 1000000.0];
        /// static friction F_j of eq. 2 (not in the paper; 0: friction continuous through zero
        /// speed)
        static_friction_n: "N", default 0.0, allowed [0.0, 1000000.0];
        /// speed v_s of eq. 2 at which kinetic friction is reached (not in the paper; 0.1 m/s
        /// fits Table 5's setting times)
        friction_transition_speed_m_per_s: "m/s", default 0.1, allowed [1e-05, 10.0];
        /// speed below which the static friction's sign(x') is linear (numerical
        /// regularisation)
        friction_regularisation_speed_m_per_s: "m/s", default 0.005, allowed [0.0001, 1.0];
        /// viscous coefficient c of eq. 2 (not in the paper; 0)
        viscous_friction_n_s_per_m: "N s/m", default 0.0, allowed [0.0, 10000000.0];
        /// polytropic index of the dynamic gas process (paper: adiabatic 1.4)
        polytropic_index: "1", default 1.4, allowed [1.0, 1.67];
        /// gas solubility delta of eq. 8 (not in the paper; 0)
        gas_solubility_per_pa: "1/Pa", default 0.0, allowed [0.0, 1e-06];
        /// output step (paper: 1 ms), and RK4's step over a road profile (the road step integrates
        /// adaptively, DP54, onto this grid)
        time_step_s: "s", default 0.001, allowed [1e-05, 0.002];
        /// simulated time after the step
        duration_s: "s", default 10.0, allowed [0.5, 60.0];
    }
}

/// Default vehicle: Table 1 and the estimates named in [`Vehicle`]'s fields.
pub const PAPER_VEHICLE: Vehicle = Vehicle::DEFAULT;

/// Table 1's charge and hole.
pub const PAPER_DESIGN: Design = Design::NOMINAL;

/// The model as the registry serves it.
#[derive(Debug)]
pub struct QuarterCarHp {
    info: ModelInfo,
}

impl Default for QuarterCarHp {
    fn default() -> Self {
        Self::new()
    }
}

const INDEX_NAMES: [&str; 5] = [
    "comprehensive_index_b30_c70",
    "comprehensive_index_b40_c60",
    "comprehensive_index_b50_c50",
    "comprehensive_index_b60_c40",
    "comprehensive_index_b70_c30",
];

const INDEX_DESCRIPTIONS: [&str; 5] = [
    "eq. 17 with Table 3 weights B = 0.3 (setting time), C = 0.7 (peak acceleration), each normalised by its mean over the paper's five holes of this load case run with the sample's other parameters",
    "eq. 17 with B = 0.4, C = 0.6 (normalised as comprehensive_index_b30_c70)",
    "eq. 17 with B = 0.5, C = 0.5 (normalised as comprehensive_index_b30_c70)",
    "eq. 17 with B = 0.6, C = 0.4 (normalised as comprehensive_index_b30_c70)",
    "eq. 17 with B = 0.7, C = 0.3 (normalised as comprehensive_index_b30_c70)",
];

impl QuarterCarHp {
    /// Builds the catalogue entry.
    pub fn new() -> Self {
        let r = |name, unit, description| ResponseInfo {
            name,
            unit,
            description,
        };
        let mut step_responses = vec![
            r(
                "setting_time_s",
                "s",
                "paper 004 'setting time': time from the peak sprung speed until the speed stays below 10 % of that peak",
            ),
            r(
                "peak_vertical_acceleration_m_per_s2",
                "m/s^2",
                "peak |sprung vertical acceleration| after the step (paper: peak longitudinal acceleration)",
            ),
            r(
                "weighted_rms_vertical_acceleration_m_per_s2",
                "m/s^2",
                "ISO 2631-1 Wk-weighted rms of the sprung acceleration over the run",
            ),
        ];
        for (name, description) in INDEX_NAMES.iter().zip(INDEX_DESCRIPTIONS) {
            step_responses.push(r(name, "1", description));
        }
        step_responses.push(r(
            "max_strut_compression_m",
            "m",
            "largest strut compression from full extension during the run (stroke 0.8 m)",
        ));
        step_responses.push(r(
            "static_strut_compression_m",
            "m",
            "strut compression from full extension at static equilibrium (isothermal charge)",
        ));
        let t = |response: &str, weight, sense| Term {
            response: response.into(),
            weight,
            sense,
        };
        let info = ModelInfo {
            name: "quarter-car-hp",
            title: "Quarter of a 90 t mining truck on a single-chamber hydro-pneumatic strut (paper 004)",
            source: "004_0a3b78b1ee6c9a0d: Research on Damping Hole Optimization of Hydro-Pneumatic Suspension for Mining Trucks under Variable Load Conditions",
            parameters: Design::catalogue(),
            vehicle: Vehicle::catalogue(),
            scenarios: vec![
                ScenarioInfo {
                    name: ROAD_STEP,
                    description: "quarter car at static equilibrium, road elevation step at t = 0 (paper 004 section 4); setting time, peak and Wk-weighted rms acceleration, eq. 17 for the Table 3 weights",
                    settings: StepSettings::catalogue(),
                    responses: step_responses,
                    default_objectives: Objectives {
                        handling: vec![t("setting_time_s", 1.0, Sense::Minimize)],
                        comfort: vec![t(
                            "peak_vertical_acceleration_m_per_s2",
                            1.0,
                            Sense::Minimize,
                        )],
                    },
                },
                ScenarioInfo {
                    name: SINE_DISPLACEMENT,
                    description: "strut on the paper's bench: sinusoidal rod displacement of Table 2 about the static position; force-displacement loop of Fig. 6 (trace rod_force_vs_displacement)",
                    settings: SineSettings::catalogue(),
                    responses: vec![
                        r(
                            "max_rod_force_n",
                            "N",
                            "largest rod force relative to the static force over a cycle (Fig. 6)",
                        ),
                        r(
                            "min_rod_force_n",
                            "N",
                            "smallest rod force relative to the static force over a cycle",
                        ),
                        r(
                            "dissipated_energy_per_cycle_j",
                            "J",
                            "area of the force-displacement loop (energy dissipated per cycle)",
                        ),
                    ],
                    default_objectives: Objectives {
                        handling: vec![t("dissipated_energy_per_cycle_j", 1.0, Sense::Maximize)],
                        comfort: vec![t("max_rod_force_n", 1.0, Sense::Minimize)],
                    },
                },
                ScenarioInfo {
                    name: ROAD_PROFILE,
                    description: "quarter car at static equilibrium driven at a constant speed over a road profile given by the user (distance, height; linear between points, flat after the last); peak and Wk-weighted rms acceleration, strut travel, rod and tyre forces",
                    settings: ProfileSettings::catalogue(),
                    responses: vec![
                        r(
                            "peak_vertical_acceleration_m_per_s2",
                            "m/s^2",
                            "peak |sprung vertical acceleration| over the run",
                        ),
                        r(
                            "weighted_rms_vertical_acceleration_m_per_s2",
                            "m/s^2",
                            "ISO 2631-1 Wk-weighted rms of the sprung acceleration over the whole run (profile time plus tail)",
                        ),
                        r(
                            "max_suspension_travel_m",
                            "m",
                            "largest strut travel from the static position, compression or extension",
                        ),
                        r(
                            "max_strut_compression_m",
                            "m",
                            "largest strut compression from full extension (stroke 0.8 m)",
                        ),
                        r(
                            "min_strut_compression_m",
                            "m",
                            "smallest strut compression from full extension (below 0: on the extension stop)",
                        ),
                        r(
                            "max_rod_force_n",
                            "N",
                            "largest rod force relative to the static force",
                        ),
                        r(
                            "min_rod_force_n",
                            "N",
                            "smallest rod force relative to the static force",
                        ),
                        r(
                            "max_tyre_force_n",
                            "N",
                            "largest tyre force on the ground (static: (m_s + m_u) g)",
                        ),
                        r(
                            "min_tyre_force_n",
                            "N",
                            "smallest tyre force on the ground (0: the wheel lifted off)",
                        ),
                        r(
                            "rms_dynamic_tyre_force_n",
                            "N",
                            "rms over the run of the tyre force minus its static value (road holding)",
                        ),
                    ],
                    default_objectives: Objectives {
                        handling: vec![t("rms_dynamic_tyre_force_n", 1.0, Sense::Minimize)],
                        comfort: vec![t(
                            "weighted_rms_vertical_acceleration_m_per_s2",
                            1.0,
                            Sense::Minimize,
                        )],
                    },
                },
            ],
        };
        Self { info }
    }

    fn inputs(
        &self,
        run: &ScenarioRun,
        params: &[f64],
        vehicle: &[f64],
    ) -> Result<(Vehicle, Design), SimError> {
        check_run(&self.info, run)?;
        check_inputs(&self.info, params, vehicle)?;
        let v = Vehicle::from_slice(vehicle)?;
        let d = Design::from_slice(params)?;
        if v.rod_diameter_m >= v.cylinder_bore_m {
            return Err(SimError::OutOfRange {
                name: "rod_diameter_m".into(),
                value: v.rod_diameter_m,
                min: 0.0,
                max: v.cylinder_bore_m,
            });
        }
        Ok((v, d))
    }
}

/// The states' valid ranges: `tyre_lift_off` when the smallest tyre force is 0 (the tyre left
/// the road), and `strut_at_stop` when the strut went past its stroke onto the compression stop
/// or below full extension onto the extension stop (the end stops are an assumption: the paper
/// has none, so responses from there on rest on [`END_STOP_N_PER_M`]). The stroke is the
/// sample's (the paper's when its vehicle data do not decode).
const STATE_RANGES: [StateRange; 3] = [
    StateRange {
        warning: "tyre_lift_off",
        response: "min_tyre_force_n",
        side: Side::Above,
        limit: |_| 0.0,
        message: |_, _| {
            "the tyre force fell to 0 N: the wheel left the road, so for that time the tyre \
             neither holds the road nor carries load"
                .into()
        },
    },
    StateRange {
        warning: "strut_at_stop",
        response: "max_strut_compression_m",
        side: Side::AtMost,
        limit: |vehicle| {
            Vehicle::from_slice(vehicle)
                .map_or(PAPER_VEHICLE.cylinder_stroke_m, |v| v.cylinder_stroke_m)
        },
        message: |x, stroke_m| {
            format!(
                "the strut compressed {:.1} mm, past its {:.0} mm stroke onto the compression \
                 stop (an assumed {:.0} MN/m spring)",
                x * 1e3,
                stroke_m * 1e3,
                END_STOP_N_PER_M / 1e6
            )
        },
    },
    StateRange {
        warning: "strut_at_stop",
        response: "min_strut_compression_m",
        side: Side::AtLeast,
        limit: |_| 0.0,
        message: |x, _| {
            format!(
                "the strut extended {:.1} mm beyond full extension onto the extension stop \
                 (an assumed {:.0} MN/m spring)",
                -x * 1e3,
                END_STOP_N_PER_M / 1e6
            )
        },
    },
];

impl Model for QuarterCarHp {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn state_ranges(&self) -> &[StateRange] {
        &STATE_RANGES
    }

    fn simulate(
        &self,
        run: &ScenarioRun,
        params: &[f64],
        vehicle: &[f64],
    ) -> Result<Vec<f64>, SimError> {
        let (v, d) = self.inputs(run, params, vehicle)?;
        match Scenario::of(&self.info, run)? {
            Scenario::RoadStep(s) => road_step_responses(&v, &d, s.load_case, s.step()),
            Scenario::SineDisplacement(s) => {
                let (a, f) = s.signal.amplitude_and_frequency();
                let (x, force) = bench_loop(&v, &d, s.load_case, a, f, 2)?;
                Ok(loop_metrics(&x, &force).to_vec())
            }
            Scenario::RoadProfile(s) => road_profile_responses(&v, &d, s.load_case, &s.drive()?),
        }
    }

    fn traces(
        &self,
        run: &ScenarioRun,
        params: &[f64],
        vehicle: &[f64],
    ) -> Result<Vec<Trace>, SimError> {
        let (v, d) = self.inputs(run, params, vehicle)?;
        match Scenario::of(&self.info, run)? {
            Scenario::RoadStep(s) => {
                let r = road_step(&v, &d, s.load_case, s.step())?;
                Ok(vec![
                    Trace {
                        name: "sprung_speed".into(),
                        x_label: "time [s]".into(),
                        y_label: "sprung vertical speed [m/s]".into(),
                        x: r.times_s.clone(),
                        y: r.sprung_speed_m_per_s,
                    },
                    Trace {
                        name: "sprung_acceleration".into(),
                        x_label: "time [s]".into(),
                        y_label: "sprung vertical acceleration [m/s^2]".into(),
                        x: r.times_s,
                        y: r.sprung_acceleration_m_per_s2,
                    },
                ])
            }
            Scenario::RoadProfile(s) => {
                let drive = s.drive()?;
                let r = road_profile(&v, &d, s.load_case, &drive)?;
                let times_s: Vec<f64> = (0..r.sprung_acceleration_m_per_s2.len())
                    .map(|i| i as f64 * v.time_step_s)
                    .collect();
                let road_m = times_s.iter().map(|&t| drive.at(t).0).collect();
                Ok(vec![
                    Trace {
                        name: "sprung_acceleration".into(),
                        x_label: "time [s]".into(),
                        y_label: "sprung vertical acceleration [m/s^2]".into(),
                        x: times_s.clone(),
                        y: r.sprung_acceleration_m_per_s2,
                    },
                    Trace {
                        name: "road_elevation".into(),
                        x_label: "time [s]".into(),
                        y_label: "road height under the tyre, from the first point [m]".into(),
                        x: times_s,
                        y: road_m,
                    },
                ])
            }
            Scenario::SineDisplacement(s) => {
                let (a, f) = s.signal.amplitude_and_frequency();
                let (x, y) = bench_loop(&v, &d, s.load_case, a, f, 2)?;
                Ok(vec![Trace {
                    name: "rod_force_vs_displacement".into(),
                    x_label: "rod displacement from static [m]".into(),
                    y_label: "rod force relative to static [N]".into(),
                    x,
                    y,
                }])
            }
        }
    }
}
