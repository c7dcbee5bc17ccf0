//! `his-full-car`: a four-wheel full car (bounce, roll, pitch, four wheel hops, lateral and yaw)
//! with a roll-resistant hydraulically interconnected suspension (papers 001 and 002).
//!
//! Wheels `i = 0..4` are front-left, front-right, rear-left, rear-right (paper 001's cylinders
//! 1-4). Corner positions `x_i = (a, a, -b, -b)` (forward), `y_i = (t/2, -t/2, t/2, -t/2)` (left).
//! Body: bounce `z`, roll `φ` (left side up, positive), pitch `θ` (nose up, positive); corner
//! height `z_bi = z + y_i φ + x_i θ`; strut compression `s_i = z_wi - z_bi`. All forces are
//! deviations from the static equilibrium at design ride height (the springs' preload carries
//! whatever the HIS's static pressure does not).
//!
//! ```text
//! strut force on the body   F_i = k_i s_i + c_i ṡ_i + F_arb,i + F_his,i
//! body                      m_s z̈  = Σ F_i
//!                           I_x φ̈  = Σ F_i y_i + m_s a_y Δh + m_s g Δh φ      (paper 001 eq. 10, I_x about the roll axis)
//!                           I_y θ̈  = Σ F_i x_i                                  (constant speed: no a_x term)
//! wheels                    m_w z̈_wi = -F_i + F_t,i,  F_t,i = max(k_t (z_ri - z_wi) + c_t (ż_ri - ż_wi), -F_z0,i)
//! lateral (constant u)      m (v̇_y + u r) = Σ F_y,i,  I_z ṙ = a (F_y0 + F_y1) - b (F_y2 + F_y3)
//!                           α_f = δ - (v_y + a r)/u,  α_r = -(v_y - b r)/u,  F_y = C_α α (linear tyre)
//! anti-roll bar (per axle)  F_arb,L = k_arb (s_L - s_R),  F_arb,R = -F_arb,L
//! HIS (paper 001 eqs. 23-43, roll-resistant layout)
//!   chamber outflows        Q_T,i = A_T ṡ_i,  Q_B,i = -A_B ṡ_i
//!   circuit a: T0 B1 T2 B3; circuit b: B0 T1 B2 T3                         (eqs. 39-40)
//!   circuit flow            Q_c = Σ outflows of its chambers  = d/dt D_c(s)
//!   line volume             C_L dP_L,c/dt = Q_c - Q_acc,c,  C_L = V_L/β   (oil between cylinder and accumulator valves)
//!   accumulator valve       Q_acc,c = (P_L,c - p_c)/R_acc,c,  dV_acc,c/dt = Q_acc,c
//!   gas                     p_c = P_s (V_s / (V_s - V_acc,c))^n,  V_s = V_0 (p_0/P_s)^(1/n)   (eq. 30 integrated)
//!   incompressible (V_L = 0) V_acc,c = D_c(s),  P_L,c = p_c + R_acc,c Q_c  (algebraic)
//!   chamber pressure        P_T,i = P_L,c(T,i) + R_cyl,i Q_T,i             (eqs. 31-38, linear valves)
//!   force                   F_his,i = A_T (P_T,i - P_s) - A_B (P_B,i - P_s)  (eqs. 23-26)
//!   valves                  R(o) = R_100 / o²  (linearised orifice: R ∝ 1/area², area ∝ opening o)
//! ```
//!
//! The line oil is compressible (default 1 L at 0.5 GPa per circuit): four hydraulic states
//! (line pressures, accumulator volumes). At those values the model is not stiff and runs on
//! DP54; a stiff bulk modulus or small line volume switches to the Rosenbrock `Stiff` method
//! (`Car::method`). Every assumption, the vehicle data, the integrator measurements and the
//! validation table are in `docs/models/his-full-car.md`.

// Wheel-indexed loops run over several parallel per-wheel arrays (positions, rates, masses);
// an index reads closer to the equations than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod dynamics;
pub mod scenarios;
#[cfg(test)]
mod tests;

pub use dynamics::*;
pub use scenarios::*;

use crate::core::score::{Objectives, Sense, Term};
use crate::core::sim::error::SimError;
use crate::core::sim::inputs::{choice, parameters, vehicle_data};
use crate::core::sim::states::{Side, StateRange};
use crate::core::sim::registry::{
    Model, ModelInfo, ResponseInfo, ScenarioInfo, ScenarioRun,
    Trace, check_inputs, check_run,
};

choice! {
    /// Which roll-control system the car has (the `configuration` setting).
    pub enum Configuration {
        /// The roll-resistant HIS, no anti-roll bars.
        His = "his",
        /// Conventional anti-roll bars, no HIS.
        AntiRollBar = "anti-roll-bar",
        /// Springs and dampers only (paper 002's 0-bar HIS).
        None = "none",
    }
}

choice! {
    /// How the oil behaves at low pressure (the `oil` setting).
    pub enum Oil {
        /// Cavitates at [`CAVITATION_PRESSURE_PA`]: lines and chambers stand at that floor while
        /// vapour fills what the flows cannot.
        Cavitating = "cavitating",
        /// Goes into tension below it, as paper 001's linear valves have it (pressures below zero
        /// absolute are states that cannot exist; such samples carry the `cavitation` warning).
        Tension = "tension",
    }
}

parameters! {
    /// Design parameters.
    pub struct Design {
        /// valve opening as a fraction of fully open (paper 001: 60-100 %); coefficient R = R_100/opening²
        front_cylinder_valve_opening_fraction: "1",
            bounds [0.6, 1.0], nominal 1.0, allowed [0.05, 1.0];
        /// valve opening as a fraction of fully open (paper 001: 60-100 %); coefficient R = R_100/opening²
        rear_cylinder_valve_opening_fraction: "1",
            bounds [0.6, 1.0], nominal 1.0, allowed [0.05, 1.0];
        /// valve opening as a fraction of fully open (paper 001: 60-100 %); coefficient R = R_100/opening²
        accumulator_a_valve_opening_fraction: "1",
            bounds [0.6, 1.0], nominal 1.0, allowed [0.05, 1.0];
        /// valve opening as a fraction of fully open (paper 001: 60-100 %); coefficient R = R_100/opening²
        accumulator_b_valve_opening_fraction: "1",
            bounds [0.6, 1.0], nominal 1.0, allowed [0.05, 1.0];
        /// gas precharge of both accumulators, absolute (paper 001: 50-500 kPa; paper 002: 40 bar); at most the scenario's static circuit pressure
        accumulator_precharge_pa: "Pa",
            bounds [50_000.0, 500_000.0], nominal 500_000.0, allowed [10_000.0, 2.0e7];
        /// front spring wheel rate (estimate: 1.1-1.2 Hz bounce for the SUV)
        front_spring_stiffness_n_per_m: "N/m",
            bounds [20_000.0, 40_000.0], nominal 28_000.0, allowed [1_000.0, 500_000.0];
        /// rear spring wheel rate (estimate)
        rear_spring_stiffness_n_per_m: "N/m",
            bounds [20_000.0, 40_000.0], nominal 30_000.0, allowed [1_000.0, 500_000.0];
        /// front damper coefficient (estimate: bounce ζ ≈ 0.17, paper 001 Table 1 conventional)
        front_damping_n_s_per_m: "N s/m",
            bounds [1_000.0, 3_000.0], nominal 1_500.0, allowed [10.0, 50_000.0];
        /// rear damper coefficient (estimate)
        rear_damping_n_s_per_m: "N s/m",
            bounds [1_000.0, 3_000.0], nominal 1_500.0, allowed [10.0, 50_000.0];
    }
}

vehicle_data! {
    /// Vehicle data (estimates for a Ford Territory-class SUV; sources in the doc).
    pub struct Vehicle {
        /// sprung mass (estimate: 2004 Ford Territory, paper 002's car, ~1980 kg kerb)
        sprung_mass_kg: "kg", default 1800.0, allowed [50.0, 50_000.0];
        /// sprung roll inertia about the roll axis (estimate: 1.4 Hz conventional roll, paper 001 Table 1)
        roll_inertia_kg_m2: "kg m^2", default 750.0, allowed [1.0, 1e6];
        /// sprung pitch inertia (estimate: radius of gyration 1.25 m)
        pitch_inertia_kg_m2: "kg m^2", default 2800.0, allowed [1.0, 1e6];
        /// yaw inertia (estimate: radius of gyration 1.29 m)
        yaw_inertia_kg_m2: "kg m^2", default 3300.0, allowed [1.0, 1e6];
        /// CG to front axle (estimate; wheelbase 2.857 m as physics.md 3.3 for the Territory)
        cg_to_front_axle_m: "m", default 1.30, allowed [0.1, 10.0];
        /// CG to rear axle (estimate)
        cg_to_rear_axle_m: "m", default 1.557, allowed [0.1, 10.0];
        /// track width, front = rear (estimate)
        track_m: "m", default 1.56, allowed [0.3, 5.0];
        /// sprung CG height above the roll axis Δh (estimate: SUV CG 0.70 m, roll centres ~0.15 m)
        cg_above_roll_axis_m: "m", default 0.55, allowed [0.0, 3.0];
        /// unsprung mass per front wheel (estimate)
        front_unsprung_mass_kg: "kg", default 45.0, allowed [1.0, 2_000.0];
        /// unsprung mass per rear wheel (estimate)
        rear_unsprung_mass_kg: "kg", default 45.0, allowed [1.0, 2_000.0];
        /// tyre vertical stiffness (physics.md 4.1: Chrono sedan PAC2002 Cz)
        tyre_stiffness_n_per_m: "N/m", default 281_000.0, allowed [1e4, 1e7];
        /// tyre vertical damping (estimate, small)
        tyre_damping_n_s_per_m: "N s/m", default 200.0, allowed [0.0, 1e5];
        /// cornering stiffness per front tyre (physics.md 4.1/4.3: 15-18 Fz; lowered front for understeer)
        front_cornering_stiffness_n_per_rad: "N/rad", default 80_000.0, allowed [1e3, 1e6];
        /// cornering stiffness per rear tyre (estimate, as the front)
        rear_cornering_stiffness_n_per_rad: "N/rad", default 95_000.0, allowed [1e3, 1e6];
        /// front anti-roll bar rate on the left-right compression difference (estimate: bars double the roll stiffness)
        front_anti_roll_bar_n_per_m: "N/m", default 20_000.0, allowed [0.0, 1e6];
        /// rear anti-roll bar rate (estimate)
        rear_anti_roll_bar_n_per_m: "N/m", default 10_000.0, allowed [0.0, 1e6];
        /// HIS cylinder full-bore area A_T (estimate: 30 mm bore)
        cylinder_bore_area_m2: "m^2", default 7.07e-4, allowed [1e-6, 0.1];
        /// HIS cylinder annulus area A_B (estimate: 16 mm rod)
        cylinder_annulus_area_m2: "m^2", default 5.06e-4, allowed [1e-6, 0.1];
        /// linear coefficient R_100 of a fully open cylinder valve (estimate: ~300 N s/m per strut)
        cylinder_valve_coefficient_pa_s_per_m3: "Pa s/m^3", default 4.0e8, allowed [0.0, 1e12];
        /// linear coefficient R_100 of a fully open accumulator valve (estimate)
        accumulator_valve_coefficient_pa_s_per_m3: "Pa s/m^3", default 2.0e9, allowed [0.0, 1e12];
        /// accumulator gas volume at precharge V_0 (estimate: 0.5 L)
        accumulator_volume_m3: "m^3", default 5.0e-4, allowed [1e-6, 0.1];
        /// gas polytropic index n (physics.md 5.4: 1.4 adiabatic nitrogen)
        polytropic_index: "1", default 1.4, allowed [1.0, 1.7];
        /// output (sample) step and the integrator's largest step
        time_step_s: "s", default 1.0e-3, allowed [1e-5, 2e-3];
        /// oil volume per circuit between the cylinder valves and the accumulator valve (estimate: hoses and manifold, 1 L); 0 makes the fluid incompressible
        line_volume_m3: "m^3", default 1.0e-3, allowed [0.0, 0.1];
        /// effective bulk modulus of the line volume (physics.md 5.4: 1.4-1.8 GPa pure oil, 0.7-1.2 GPa with air; hoses lower it, estimate 0.5 GPa)
        oil_bulk_modulus_pa: "Pa", default 5.0e8, allowed [1e7, 1e12];
    }
}

/// The default vehicle (see the doc's data table).
pub const DEFAULT_VEHICLE: Vehicle = Vehicle::DEFAULT;

/// The paper-001 nominal design: all valves open, 500 kPa precharge.
pub const NOMINAL_DESIGN: Design = Design::NOMINAL;

/// The model as the registry serves it.
#[derive(Debug)]
pub struct HisFullCar {
    info: ModelInfo,
}

impl Default for HisFullCar {
    fn default() -> Self {
        Self::new()
    }
}

fn term(response: &str, weight: f64, sense: Sense) -> Term {
    Term {
        response: response.into(),
        weight,
        sense,
    }
}

impl HisFullCar {
    /// Builds the catalogue entry.
    pub fn new() -> Self {
        let parameters = Design::catalogue();
        let vehicle = Vehicle::catalogue();
        let r = |name, unit, description| ResponseInfo {
            name,
            unit,
            description,
        };
        let step_responses = vec![
            r(
                "roll_frequency_hz",
                "Hz",
                "roll damped frequency by peak spacing after the step (0 if overdamped)",
            ),
            r(
                "roll_damping_ratio",
                "1",
                "roll damping ratio by logarithmic decrement, paper 001 eqs. 50-51 (1 if overdamped)",
            ),
            r(
                "pitch_frequency_hz",
                "Hz",
                "pitch damped frequency by peak spacing",
            ),
            r(
                "pitch_damping_ratio",
                "1",
                "pitch damping ratio by logarithmic decrement",
            ),
            r(
                "bounce_frequency_hz",
                "Hz",
                "bounce damped frequency by peak spacing",
            ),
            r(
                "bounce_damping_ratio",
                "1",
                "bounce damping ratio by logarithmic decrement",
            ),
            r("max_roll_angle_rad", "rad", "peak |roll angle|"),
            r("max_pitch_angle_rad", "rad", "peak |pitch angle|"),
            r("max_bounce_m", "m", "peak |bounce|"),
            r(
                "max_circuit_pressure_pa",
                "Pa",
                "highest line pressure of the two circuits (static pressure without HIS)",
            ),
            r(
                "min_circuit_pressure_pa",
                "Pa",
                "lowest pressure in the circuits' lines and chambers (1 kPa, the cavitation floor, where the oil cavitated)",
            ),
            r(
                "roll_eigen_frequency_hz",
                "Hz",
                "cross-check: damped frequency of the linearised roll mode",
            ),
            r(
                "roll_eigen_damping_ratio",
                "1",
                "cross-check: damping ratio of the linearised roll mode",
            ),
            r(
                "pitch_eigen_frequency_hz",
                "Hz",
                "cross-check: linearised pitch mode frequency",
            ),
            r(
                "pitch_eigen_damping_ratio",
                "1",
                "cross-check: linearised pitch mode damping ratio",
            ),
            r(
                "bounce_eigen_frequency_hz",
                "Hz",
                "cross-check: linearised bounce mode frequency",
            ),
            r(
                "bounce_eigen_damping_ratio",
                "1",
                "cross-check: linearised bounce mode damping ratio",
            ),
        ];
        let bump_responses = vec![
            r("max_roll_angle_rad", "rad", "peak |roll angle|"),
            r("max_pitch_angle_rad", "rad", "peak |pitch angle|"),
            r("max_bounce_m", "m", "peak |bounce|"),
            r(
                "max_vertical_acceleration_m_per_s2",
                "m/s^2",
                "peak |body vertical acceleration| at the CG",
            ),
            r("max_circuit_pressure_pa", "Pa", "highest line pressure"),
            r(
                "min_circuit_pressure_pa",
                "Pa",
                "lowest pressure in the circuits' lines and chambers (1 kPa where the oil cavitated)",
            ),
        ];
        let slalom_responses = vec![
            r("max_roll_angle_rad", "rad", "peak |roll angle|"),
            r("rms_roll_angle_rad", "rad", "RMS roll angle over the run"),
            r(
                "max_lateral_acceleration_m_per_s2",
                "m/s^2",
                "peak |lateral acceleration|",
            ),
            r("max_yaw_rate_rad_per_s", "rad/s", "peak |yaw rate|"),
            r("max_circuit_pressure_pa", "Pa", "highest line pressure"),
            r(
                "min_circuit_pressure_pa",
                "Pa",
                "lowest pressure in the circuits' lines and chambers (1 kPa where the oil cavitated)",
            ),
            r(
                "max_circuit_pressure_difference_pa",
                "Pa",
                "peak |p_a - p_b|, the roll-resisting pressure",
            ),
        ];
        let scenarios = vec![
            ScenarioInfo {
                name: STEP,
                description: "paper 001 Tables 1-3: a step under the left-front tyre alone (rig input, 10 ms half-cosine rise); roll, pitch and bounce frequency and damping by logarithmic decrement about the new equilibrium, with the linearised modes as a cross-check",
                settings: StepSettings::catalogue(),
                responses: step_responses,
                default_objectives: Objectives {
                    handling: vec![
                        term("max_roll_angle_rad", 0.4, Sense::Minimize),
                        term("max_pitch_angle_rad", 0.3, Sense::Minimize),
                        term("roll_damping_ratio", 0.3, Sense::Maximize),
                    ],
                    comfort: vec![
                        term("max_bounce_m", 0.4, Sense::Minimize),
                        term("bounce_frequency_hz", 0.3, Sense::Minimize),
                        term("pitch_frequency_hz", 0.3, Sense::Minimize),
                    ],
                },
            },
            ScenarioInfo {
                name: BUMP,
                description: "paper 001 Figs. 6-8: a half-sine bump under the left wheels, front then rear a wheelbase later",
                settings: BumpSettings::catalogue(),
                responses: bump_responses,
                default_objectives: Objectives {
                    handling: vec![
                        term("max_roll_angle_rad", 0.6, Sense::Minimize),
                        term("max_pitch_angle_rad", 0.4, Sense::Minimize),
                    ],
                    comfort: vec![
                        term("max_vertical_acceleration_m_per_s2", 0.6, Sense::Minimize),
                        term("max_bounce_m", 0.4, Sense::Minimize),
                    ],
                },
            },
            ScenarioInfo {
                name: SLALOM,
                description: "paper 002: slalom through pylons at constant speed, path-derived open-loop steering (physics.md 3.3)",
                settings: SlalomSettings::catalogue(),
                responses: slalom_responses,
                default_objectives: Objectives {
                    handling: vec![
                        term("max_roll_angle_rad", 0.5, Sense::Minimize),
                        term("rms_roll_angle_rad", 0.3, Sense::Minimize),
                        term("max_yaw_rate_rad_per_s", 0.2, Sense::Maximize),
                    ],
                    comfort: vec![term(
                        "max_lateral_acceleration_m_per_s2",
                        1.0,
                        Sense::Minimize,
                    )],
                },
            },
        ];
        Self {
            info: ModelInfo {
                name: "his-full-car",
                title: "Full car with a roll-resistant hydraulically interconnected suspension (papers 001 and 002)",
                source: "001_0a7d11f0e45875b5: effects of HIS parameters on vehicle vibration (Damavandi et al. 2023); 002_94191b5a3db5632f: handling of an SUV fitted with a roll-resistant HIS",
                parameters,
                vehicle,
                scenarios,
            },
        }
    }
}



/// A run's car and scenario, checked.
struct Setup {
    car: Car,
    scenario: Scenario,
}

impl HisFullCar {
    fn setup(&self, run: &ScenarioRun, params: &[f64], vehicle: &[f64]) -> Result<Setup, SimError> {
        check_run(&self.info, run)?;
        check_inputs(&self.info, params, vehicle)?;
        let design = Design::from_slice(params)?;
        let v = Vehicle::from_slice(vehicle)?;
        let scenario = Scenario::of(&self.info, run)?;
        let (configuration, ps, speed) = scenario.car_settings();
        if design.accumulator_precharge_pa > ps {
            return Err(SimError::OutOfRange {
                name: "accumulator_precharge_pa".into(),
                value: design.accumulator_precharge_pa,
                min: 10_000.0,
                max: ps,
            });
        }
        if v.cylinder_annulus_area_m2 >= v.cylinder_bore_area_m2 {
            return Err(SimError::OutOfRange {
                name: "cylinder_annulus_area_m2".into(),
                value: v.cylinder_annulus_area_m2,
                min: 1e-6,
                max: v.cylinder_bore_area_m2,
            });
        }
        Ok(Setup {
            car: Car::new(v, design, configuration, ps, speed).with_oil(scenario.oil()),
            scenario,
        })
    }
}

/// The oil's valid range: `cavitation` when the lowest pressure in the circuits reached
/// [`CAVITATION_PRESSURE_PA`]. With the floor, some line or chamber stood at it holding vapour;
/// with oil in tension (and in samples stored before the floor), it went below, onto states
/// that cannot exist.
const STATE_RANGES: [StateRange; 1] = [StateRange {
    warning: "cavitation",
    response: "min_circuit_pressure_pa",
    side: Side::Above,
    limit: |_| CAVITATION_PRESSURE_PA,
    message: cavitation_message,
}];

/// What the lowest pressure `p` at the cavitation floor `floor_pa` says.
fn cavitation_message(p: f64, floor_pa: f64) -> String {
    if p < floor_pa {
        format!(
            "the lowest circuit pressure is {:.0} kPa absolute, below the {:.0} kPa at \
             which oil cavitates: with oil in tension (paper 001's linear valves) this \
             sample's responses stand on a state that cannot exist",
            p / 1e3,
            floor_pa / 1e3
        )
    } else {
        format!(
            "the oil cavitated: some line or chamber stood at the {:.0} kPa floor holding \
             vapour until the valves refilled it (a lumped picture: no dissolved-air lag, \
             no collapse pressure peaks)",
            floor_pa / 1e3
        )
    }
}

impl Model for HisFullCar {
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
        let Setup { car, scenario } = self.setup(run, params, vehicle)?;
        match scenario {
            Scenario::LeftFrontStep(s) => step_responses(&car, s.step_height_m, s.duration_s),
            Scenario::HalfBump(s) => {
                bump_responses(&car, s.bump_height_m, s.bump_length_m, s.duration_s)
            }
            Scenario::Slalom(s) => slalom_responses(
                &car,
                s.pylon_spacing_m,
                s.path_amplitude_m,
                s.pylon_count(),
            ),
        }
    }

    fn traces(
        &self,
        run: &ScenarioRun,
        params: &[f64],
        vehicle: &[f64],
    ) -> Result<Vec<Trace>, SimError> {
        let Setup { car, scenario } = self.setup(run, params, vehicle)?;
        let sim = match scenario {
            Scenario::LeftFrontStep(s) => simulate(
                &car,
                left_front_step(s.step_height_m),
                [0.0; STATES],
                s.duration_s,
            )?,
            Scenario::HalfBump(s) => simulate(
                &car,
                left_half_bump(&car, s.bump_height_m, s.bump_length_m),
                [0.0; STATES],
                s.duration_s,
            )?,
            Scenario::Slalom(s) => {
                let pylons = s.pylon_count();
                simulate(
                    &car,
                    slalom(&car, s.pylon_spacing_m, s.path_amplitude_m, pylons)?,
                    [0.0; STATES],
                    slalom_duration_s(&car, s.pylon_spacing_m, pylons),
                )?
            }
        };
        let trace = |name: &str, y_label: &str, y: Vec<f64>| Trace {
            name: name.into(),
            x_label: "time [s]".into(),
            y_label: y_label.into(),
            x: sim.time_s.clone(),
            y,
        };
        Ok(vec![
            trace("roll_angle", "roll angle [rad]", sim.component(PHI)),
            trace("pitch_angle", "pitch angle [rad]", sim.component(THETA)),
            trace("bounce", "bounce [m]", sim.component(Z)),
            trace(
                "lateral_acceleration",
                "lateral acceleration [m/s^2]",
                sim.lateral_acc_m_per_s2.clone(),
            ),
            trace(
                "circuit_a_pressure",
                "line pressure a [Pa]",
                sim.line_pa.iter().map(|p| p[0]).collect(),
            ),
            trace(
                "circuit_b_pressure",
                "line pressure b [Pa]",
                sim.line_pa.iter().map(|p| p[1]).collect(),
            ),
        ])
    }
}
