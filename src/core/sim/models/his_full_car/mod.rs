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

use nalgebra::DMatrix;

use crate::core::score::{Objectives, Sense, Term};
use crate::core::sim::analysis::{
    DecrementOptions, log_decrement_with, numeric_jacobian, oscillatory_eigenpairs,
};
use crate::core::sim::error::SimError;
use crate::core::sim::integrate::{Method, SolverStats, integrate};
use crate::core::sim::manoeuvre::Steering;
use crate::core::sim::inputs::{choice, parameters, settings, vehicle_data};
use crate::core::sim::registry::{
    Model, ModelInfo, ResponseInfo, ScenarioInfo, ScenarioRun, SettingKind,
    StateWarning, Trace, check_inputs, check_run,
};

const G_M_PER_S2: f64 = 9.81;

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

/// Position (0..7) and velocity (7..14) of bounce, roll, pitch, four wheels; then v_y, r.
const Z: usize = 0;
const PHI: usize = 1;
const THETA: usize = 2;
const W: usize = 3;
const NQ: usize = 7;
const VY: usize = 14;
const YAW: usize = 15;
/// Line pressure deviation `P_L,c - P_s` of circuits a and b, in MPa (scaled so that one
/// absolute tolerance suits every state: positions ~1e-2 m, pressures ~1 MPa).
const PL: usize = 16;
/// Oil volume that has entered accumulators a and b since the static state, in litres.
const VG: usize = 18;
/// Oil surplus of the eight chambers (top chambers of wheels 0..3, then bottom chambers), in
/// litres: minus the vapour volume a cavitating chamber holds, zero otherwise (see
/// [`CAVITATION_PRESSURE_PA`]). Vapour is negative so that the stiff method's forward-difference
/// Jacobian, perturbing a state upwards, never creates vapour at a state that has none.
const VC: usize = 20;
/// Number of states.
pub const STATES: usize = 28;
/// Scale of the line-pressure states.
const PRESSURE_UNIT_PA: f64 = 1.0e6;
/// Scale of the accumulator-volume states.
const VOLUME_UNIT_M3: f64 = 1.0e-3;
/// Smallest accumulator-valve coefficient with a compliant line: a fully open valve joins the
/// line and the gas into one node, which the separate states cannot represent; 1e5 Pa s/m³
/// drops 0.1 kPa at 1 L/s, nothing next to the cylinder valves' 4e8.
const MIN_ACCUMULATOR_VALVE_PA_S_PER_M3: f64 = 1.0e5;

/// The lowest absolute pressure oil holds: below it the oil cavitates (dissolved air and
/// vapour come out) instead of going into tension. Mineral oil's vapour pressure is of order
/// 10 Pa, and dissolved air comes out one to two orders of magnitude above it (Totten, Sun and
/// Bishop, ASME IMECE2000); 1 kPa sits in that span.
///
/// The circuits are floored at it. A line whose oil would fall below it stands at the floor and
/// the rest of the volume drawn from it is vapour: its pressure state keeps counting the oil it
/// holds, `C_L (P_raw - P_s)`, so the vapour is `C_L (floor - P_raw)` (incompressible: a vapour
/// state of its own). A chamber whose valve cannot feed its piston stands at the floor, its
/// valve passes `(floor - P_L)/R`, and the difference from the piston's flow is vapour (one state
/// per chamber, [`VC`]). Vapour stays at the floor until the flows have refilled it; only then
/// can the pressure rise. With all valves at 60 % a 10 cm step used to draw the lines to
/// -2.26 MPa; now they stand at the floor, and such samples carry a `cavitation` warning
/// ([`Model::state_warnings`]).
pub const CAVITATION_PRESSURE_PA: f64 = 1.0e3;

/// Chambers of each circuit: `(wheel, top?)`.
const CIRCUIT_A: [(usize, bool); 4] = [(0, true), (1, false), (2, true), (3, false)];
const CIRCUIT_B: [(usize, bool); 4] = [(0, false), (1, true), (2, false), (3, true)];

/// Inputs at one instant: road elevation and its rate under each wheel, road-wheel angle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Road elevation under wheel i.
    pub road_m: [f64; 4],
    /// Its time derivative.
    pub road_rate_m_per_s: [f64; 4],
    /// Front road-wheel steering angle.
    pub steer_rad: f64,
}

/// The assembled model of one car: geometry, rates and hydraulics.
#[derive(Debug, Clone, PartialEq)]
pub struct Car {
    /// Vehicle data.
    pub vehicle: Vehicle,
    /// Design.
    pub design: Design,
    /// Roll-control configuration.
    pub configuration: Configuration,
    /// Static circuit pressure P_s at design ride height.
    pub static_pressure_pa: f64,
    /// Forward speed u.
    pub speed_m_per_s: f64,
    x: [f64; 4],
    y: [f64; 4],
    k: [f64; 4],
    c: [f64; 4],
    m_w: [f64; 4],
    f_z0: [f64; 4],
    r_top: [f64; 4],
    r_bottom: [f64; 4],
    r_acc: [f64; 2],
    gas_volume_static_m3: f64,
    /// Line compliance V_L/β per circuit; 0 for the incompressible limit.
    line_compliance_m3_per_pa: f64,
    /// The lowest pressure the oil takes: [`CAVITATION_PRESSURE_PA`], or -inf for oil in
    /// tension ([`Oil::Tension`]).
    floor_pa: f64,
}

/// HIS state at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Hydraulics {
    /// Gas pressure of circuits a and b.
    pub gas_pa: [f64; 2],
    /// Line pressure (between the cylinder valves and the accumulator valve) of a and b.
    pub line_pa: [f64; 2],
    /// Strut force deviation on the body, per wheel.
    pub force_n: [f64; 4],
    /// Power dissipated in the valves.
    pub dissipation_w: f64,
    /// Pressure of the top and the bottom chamber of each wheel.
    pub chamber_pa: [[f64; 2]; 4],
    /// Vapour in each circuit (its line and its four chambers; zero unless it cavitates).
    pub vapour_m3: [f64; 2],
    /// Whether some line or chamber stands at [`CAVITATION_PRESSURE_PA`].
    pub cavitating: bool,
    /// Derivatives of the hydraulic states: line pressures in MPa/s (incompressible: the lines'
    /// oil surplus in L/s), accumulator volumes in L/s (zero when incompressible, where they are
    /// algebraic), and the chambers' oil surplus in L/s.
    pub state_rate: [f64; HYDRAULIC_STATES],
}

/// Hydraulic states: two lines, two accumulators, eight chambers.
const HYDRAULIC_STATES: usize = STATES - PL;

/// A chamber: its piston's outflow `q_piston`, its valve `r` and its oil surplus `surplus_m3`
/// (minus its vapour) beside a line at `line_pa`.
#[derive(Debug, Clone, Copy)]
struct Chamber {
    q_piston: f64,
    r: f64,
    surplus_m3: f64,
    /// The circuit's floor ([`Car::floor_pa`]).
    floor_pa: f64,
}

impl Chamber {
    /// Whether it stands at the floor with its line at `line_pa`: it holds vapour, or its valve
    /// would need a pressure below the floor to pass the piston's flow. A valve of zero
    /// resistance makes the chamber part of the line (which has its own floor).
    fn at_floor(&self, line_pa: f64) -> bool {
        self.r > 0.0
            && (self.surplus_m3 < 0.0 || line_pa + self.r * self.q_piston < self.floor_pa)
    }

    /// Its valve's outflow into the line at `line_pa` and its pressure.
    fn flow(&self, line_pa: f64) -> (f64, f64) {
        if self.at_floor(line_pa) {
            ((self.floor_pa - line_pa) / self.r, self.floor_pa)
        } else {
            (self.q_piston, line_pa + self.r * self.q_piston)
        }
    }
}

/// The line pressure of an incompressible circuit with gas at `gas_pa` behind a valve `r_acc`:
/// the root of `P - p_g - R_acc Q_c(P) = 0`, where the chambers' outflow `Q_c(P)` is piecewise
/// linear and non-increasing (a chamber at the floor passes `(floor - P)/R`), so the left side
/// increases strictly and the root is found exactly, segment by segment.
fn incompressible_line_pa(gas_pa: f64, r_acc: f64, chambers: &[Chamber]) -> f64 {
    let g = |p: f64| p - gas_pa - r_acc * chambers.iter().map(|c| c.flow(p).0).sum::<f64>();
    // Breakpoints: where a vapour-free chamber's valve reaches the floor.
    let mut cuts: Vec<f64> = chambers
        .iter()
        .filter(|c| c.r > 0.0 && c.surplus_m3 >= 0.0)
        .map(|c| c.floor_pa - c.r * c.q_piston)
        .collect();
    cuts.sort_by(f64::total_cmp);
    // The segment holding the root: below the first cut whose g is positive (g increases).
    let upper = cuts.iter().position(|&p| g(p) > 0.0);
    let (lo, hi) = match upper {
        Some(0) => (f64::NEG_INFINITY, cuts[0]),
        Some(k) => (cuts[k - 1], cuts[k]),
        None => (cuts.last().copied().unwrap_or(f64::NEG_INFINITY), f64::INFINITY),
    };
    // On the segment the chambers at the floor are fixed: g(P) = P (1 + R_acc Σ 1/R) - b.
    let probe = match (lo.is_finite(), hi.is_finite()) {
        (true, true) => 0.5 * (lo + hi),
        (true, false) => lo + 1.0,
        (false, true) => hi - 1.0,
        (false, false) => gas_pa,
    };
    let slope: f64 = 1.0
        + r_acc
            * chambers
                .iter()
                .filter(|c| c.at_floor(probe))
                .map(|c| 1.0 / c.r)
                .sum::<f64>();
    probe - g(probe) / slope
}

impl Car {
    /// Assembles a car; `static_pressure_pa` must not be below the precharge.
    pub fn new(
        vehicle: Vehicle,
        design: Design,
        configuration: Configuration,
        static_pressure_pa: f64,
        speed_m_per_s: f64,
    ) -> Self {
        let v = vehicle;
        let (a, b, t) = (v.cg_to_front_axle_m, v.cg_to_rear_axle_m, v.track_m);
        let l = a + b;
        let m_w = [
            v.front_unsprung_mass_kg,
            v.front_unsprung_mass_kg,
            v.rear_unsprung_mass_kg,
            v.rear_unsprung_mass_kg,
        ];
        let front = v.sprung_mass_kg * G_M_PER_S2 * b / l / 2.0;
        let rear = v.sprung_mass_kg * G_M_PER_S2 * a / l / 2.0;
        let f_z0 = [
            front + m_w[0] * G_M_PER_S2,
            front + m_w[1] * G_M_PER_S2,
            rear + m_w[2] * G_M_PER_S2,
            rear + m_w[3] * G_M_PER_S2,
        ];
        let d = design;
        let rc = |o: f64| v.cylinder_valve_coefficient_pa_s_per_m3 / (o * o);
        let r_front = rc(d.front_cylinder_valve_opening_fraction);
        let r_rear = rc(d.rear_cylinder_valve_opening_fraction);
        let ra = |o: f64| v.accumulator_valve_coefficient_pa_s_per_m3 / (o * o);
        let n = v.polytropic_index;
        Self {
            vehicle,
            design,
            configuration,
            static_pressure_pa,
            speed_m_per_s,
            x: [a, a, -b, -b],
            y: [t / 2.0, -t / 2.0, t / 2.0, -t / 2.0],
            k: [
                d.front_spring_stiffness_n_per_m,
                d.front_spring_stiffness_n_per_m,
                d.rear_spring_stiffness_n_per_m,
                d.rear_spring_stiffness_n_per_m,
            ],
            c: [
                d.front_damping_n_s_per_m,
                d.front_damping_n_s_per_m,
                d.rear_damping_n_s_per_m,
                d.rear_damping_n_s_per_m,
            ],
            m_w,
            f_z0,
            r_top: [r_front, r_front, r_rear, r_rear],
            r_bottom: [r_front, r_front, r_rear, r_rear],
            r_acc: [
                ra(d.accumulator_a_valve_opening_fraction),
                ra(d.accumulator_b_valve_opening_fraction),
            ],
            gas_volume_static_m3: v.accumulator_volume_m3
                * (d.accumulator_precharge_pa / static_pressure_pa).powf(1.0 / n),
            line_compliance_m3_per_pa: v.line_volume_m3 / v.oil_bulk_modulus_pa,
            floor_pa: CAVITATION_PRESSURE_PA,
        }
    }

    /// The same car with oil that cavitates at the floor or that goes into tension.
    pub fn with_oil(mut self, oil: Oil) -> Self {
        self.floor_pa = match oil {
            Oil::Cavitating => CAVITATION_PRESSURE_PA,
            Oil::Tension => f64::NEG_INFINITY,
        };
        self
    }

    /// Strut compressions and their rates.
    fn struts(&self, q: &[f64], v: &[f64]) -> ([f64; 4], [f64; 4]) {
        let mut s = [0.0; 4];
        let mut sd = [0.0; 4];
        for i in 0..4 {
            s[i] = q[W + i] - (q[Z] + self.y[i] * q[PHI] + self.x[i] * q[THETA]);
            sd[i] = v[W + i] - (v[Z] + self.y[i] * v[PHI] + self.x[i] * v[THETA]);
        }
        (s, sd)
    }

    /// Gas pressure of a circuit whose gas volume is `volume_m3` (adiabatic from the static point).
    fn gas_pressure(&self, volume_m3: f64) -> f64 {
        // A hard floor at 1 % of the static gas volume stands for the accumulator bottoming out.
        let vol = volume_m3.max(0.01 * self.gas_volume_static_m3);
        self.static_pressure_pa
            * (self.gas_volume_static_m3 / vol).powf(self.vehicle.polytropic_index)
    }

    /// Whether the line oil is compressible: a line compliance of at least 1e-6 of the gas's
    /// static compliance `C_g = V_s/(n P_s)`. Below that its effect on any response is ~1e-6
    /// while its time constant `R C_L` falls below ~1e-6 s, so the incompressible limit is
    /// used (the stiff method's interpolated output of so fast a node is the worse error).
    pub fn compressible(&self) -> bool {
        let gas =
            self.gas_volume_static_m3 / (self.vehicle.polytropic_index * self.static_pressure_pa);
        self.line_compliance_m3_per_pa >= 1e-6 * gas
    }

    /// Net outflow of each circuit's chambers into its line, and the volume they have displaced.
    fn circuit_flows(&self, s: &[f64; 4], sd: &[f64; 4]) -> ([f64; 2], [f64; 2]) {
        let v = &self.vehicle;
        let (at, ab) = (v.cylinder_bore_area_m2, v.cylinder_annulus_area_m2);
        let mut displaced = [0.0; 2];
        let mut flow = [0.0; 2];
        for (c, circuit) in [CIRCUIT_A, CIRCUIT_B].iter().enumerate() {
            for &(i, top) in circuit {
                let area = if top { at } else { -ab };
                displaced[c] += area * s[i];
                flow[c] += area * sd[i];
            }
        }
        (flow, displaced)
    }

    /// The chambers of circuit `c` (its four, in [`CIRCUIT_A`]/[`CIRCUIT_B`] order) for strut
    /// rates `sd` and the hydraulic states `hyd`.
    fn chambers(&self, c: usize, sd: &[f64; 4], hyd: &[f64]) -> [Chamber; 4] {
        let v = &self.vehicle;
        let circuit = if c == 0 { CIRCUIT_A } else { CIRCUIT_B };
        circuit.map(|(i, top)| {
            let (q_piston, r, k) = if top {
                (v.cylinder_bore_area_m2 * sd[i], self.r_top[i], i)
            } else {
                (-v.cylinder_annulus_area_m2 * sd[i], self.r_bottom[i], 4 + i)
            };
            Chamber {
                q_piston,
                r,
                surplus_m3: hyd[VC - PL + k] * VOLUME_UNIT_M3,
                floor_pa: self.floor_pa,
            }
        })
    }

    /// HIS pressures and forces for strut compressions `s`, rates `sd` and the hydraulic states
    /// `hyd` (line pressure deviations in MPa, accumulator volumes in L, chamber oil surplus in
    /// L; see [`VC`]).
    ///
    /// Compressible: `C_L dP_L/dt = Q_c - Q_acc`, `Q_acc = (P_L - p_g)/R_acc`, `dV_acc/dt = Q_acc`,
    /// `p_g = P_s (V_s/(V_s - V_acc))^n`, `C_L = V_L/β`. Incompressible (`V_L = 0`): `V_acc = D_c(s)`
    /// and `P_L = p_g + R_acc Q_c`. Both floored at [`CAVITATION_PRESSURE_PA`] with vapour, and
    /// `Q_c` is the chambers' valve flows, which differ from their pistons' in a chamber that
    /// cavitates.
    pub fn hydraulics(&self, s: &[f64; 4], sd: &[f64; 4], hyd: &[f64]) -> Hydraulics {
        let floor = self.floor_pa;
        let mut h = Hydraulics::default();
        let (_, displaced) = self.circuit_flows(s, sd);
        let ps = self.static_pressure_pa;
        for c in 0..2 {
            let chambers = self.chambers(c, sd, hyd);
            let circuit = if c == 0 { CIRCUIT_A } else { CIRCUIT_B };
            let chamber_vapour: f64 = chambers.iter().map(|ch| -ch.surplus_m3).sum();
            let (p_line, q_acc) = if self.compressible() {
                let raw = ps + hyd[c] * PRESSURE_UNIT_PA;
                let p_line = raw.max(floor);
                h.vapour_m3[c] = self.line_compliance_m3_per_pa * (floor - raw).max(0.0);
                let gas =
                    self.gas_pressure(self.gas_volume_static_m3 - hyd[2 + c] * VOLUME_UNIT_M3);
                let r = self.r_acc[c].max(MIN_ACCUMULATOR_VALVE_PA_S_PER_M3);
                h.gas_pa[c] = gas;
                (p_line, (p_line - gas) / r)
            } else {
                // The accumulator holds the displaced oil and whatever vapour stands for.
                let line_surplus = hyd[c] * VOLUME_UNIT_M3;
                h.vapour_m3[c] = -line_surplus;
                let into_gas = displaced[c] - line_surplus + chamber_vapour;
                let gas = self.gas_pressure(self.gas_volume_static_m3 - into_gas);
                h.gas_pa[c] = gas;
                let r = self.r_acc[c];
                let free = incompressible_line_pa(gas, r, &chambers);
                if line_surplus < 0.0 || free < floor {
                    (floor, if r > 0.0 { (floor - gas) / r } else { 0.0 })
                } else {
                    let q: f64 = chambers.iter().map(|ch| ch.flow(free).0).sum();
                    (free, q)
                }
            };
            h.line_pa[c] = p_line;
            h.cavitating |= h.vapour_m3[c] > 0.0 || p_line <= floor;
            h.vapour_m3[c] = h.vapour_m3[c].max(0.0) + chamber_vapour.max(0.0);
            let r_acc = if self.compressible() {
                self.r_acc[c].max(MIN_ACCUMULATOR_VALVE_PA_S_PER_M3)
            } else {
                self.r_acc[c]
            };
            h.dissipation_w += r_acc * q_acc * q_acc;
            let mut q_c = 0.0;
            for (ch, &(i, top)) in chambers.iter().zip(circuit.iter()) {
                let (q, p) = ch.flow(p_line);
                q_c += q;
                h.chamber_pa[i][usize::from(!top)] = p;
                h.cavitating |= p <= floor;
                h.dissipation_w += ch.r * q * q;
                let k = if top { i } else { 4 + i };
                if ch.at_floor(p_line) {
                    h.state_rate[VC - PL + k] = (ch.q_piston - q) / VOLUME_UNIT_M3;
                }
            }
            if self.compressible() {
                h.state_rate[c] = (q_c - q_acc) / self.line_compliance_m3_per_pa / PRESSURE_UNIT_PA;
                h.state_rate[2 + c] = q_acc / VOLUME_UNIT_M3;
            } else if p_line <= floor {
                // The line's oil surplus: what the chambers send less what the accumulator takes.
                h.state_rate[c] = (q_c - q_acc) / VOLUME_UNIT_M3;
            }
        }
        let v = &self.vehicle;
        let (at, ab) = (v.cylinder_bore_area_m2, v.cylinder_annulus_area_m2);
        for i in 0..4 {
            let [p_top, p_bottom] = h.chamber_pa[i];
            h.force_n[i] = at * (p_top - ps) - ab * (p_bottom - ps);
        }
        h
    }

    /// Strut forces on the body (deviation from static), per wheel.
    pub fn strut_forces(&self, s: &[f64; 4], sd: &[f64; 4], hyd: &[f64]) -> [f64; 4] {
        self.strut_forces_and_rates(s, sd, hyd).0
    }

    /// Strut forces and the derivatives of the hydraulic states (zero without the HIS).
    fn strut_forces_and_rates(
        &self,
        s: &[f64; 4],
        sd: &[f64; 4],
        hyd: &[f64],
    ) -> ([f64; 4], [f64; HYDRAULIC_STATES]) {
        let mut rates = [0.0; HYDRAULIC_STATES];
        let mut f = [0.0; 4];
        for i in 0..4 {
            f[i] = self.k[i] * s[i] + self.c[i] * sd[i];
        }
        match self.configuration {
            Configuration::His => {
                let h = self.hydraulics(s, sd, hyd);
                for i in 0..4 {
                    f[i] += h.force_n[i];
                }
                rates = h.state_rate;
            }
            Configuration::AntiRollBar => {
                let v = &self.vehicle;
                for (l, r, k) in [
                    (0, 1, v.front_anti_roll_bar_n_per_m),
                    (2, 3, v.rear_anti_roll_bar_n_per_m),
                ] {
                    let fa = k * (s[l] - s[r]);
                    f[l] += fa;
                    f[r] -= fa;
                }
            }
            Configuration::None => {}
        }
        (f, rates)
    }

    /// Tyre vertical force deviation (zero total load on lift-off).
    fn tyre_force(&self, i: usize, y: &[f64], inp: &Inputs) -> f64 {
        let v = &self.vehicle;
        let f = v.tyre_stiffness_n_per_m * (inp.road_m[i] - y[W + i])
            + v.tyre_damping_n_s_per_m * (inp.road_rate_m_per_s[i] - y[NQ + W + i]);
        f.max(-self.f_z0[i])
    }

    /// Lateral tyre forces (front ones in the wheel frame; small steer angles).
    fn lateral_forces(&self, y: &[f64], inp: &Inputs) -> [f64; 4] {
        let v = &self.vehicle;
        let u = self.speed_m_per_s.max(0.1);
        let (a, b) = (v.cg_to_front_axle_m, v.cg_to_rear_axle_m);
        let af = inp.steer_rad - (y[VY] + a * y[YAW]) / u;
        let ar = -(y[VY] - b * y[YAW]) / u;
        let cf = v.front_cornering_stiffness_n_per_rad;
        let cr = v.rear_cornering_stiffness_n_per_rad;
        [cf * af, cf * af, cr * ar, cr * ar]
    }

    /// Total mass.
    pub fn total_mass_kg(&self) -> f64 {
        self.vehicle.sprung_mass_kg + self.m_w.iter().sum::<f64>()
    }

    /// Lateral acceleration of the car's CG.
    pub fn lateral_acceleration(&self, y: &[f64], inp: &Inputs) -> f64 {
        let fy = self.lateral_forces(y, inp);
        fy.iter().sum::<f64>() / self.total_mass_kg()
    }

    /// Derivatives of the state.
    pub fn rhs(&self, y: &[f64], inp: &Inputs, dy: &mut [f64]) {
        let v = &self.vehicle;
        let (q, vel) = (&y[..NQ], &y[NQ..2 * NQ]);
        let (s, sd) = self.struts(q, vel);
        let hyd = &y[PL..STATES];
        let (f, rates) = self.strut_forces_and_rates(&s, &sd, hyd);
        let fy = self.lateral_forces(y, inp);
        let m = self.total_mass_kg();
        let a_y = fy.iter().sum::<f64>() / m;
        let ms = v.sprung_mass_kg;
        let dh = v.cg_above_roll_axis_m;
        dy[..NQ].copy_from_slice(vel);
        dy[NQ + Z] = f.iter().sum::<f64>() / ms;
        let roll: f64 = (0..4).map(|i| f[i] * self.y[i]).sum();
        dy[NQ + PHI] =
            (roll + ms * a_y * dh + ms * G_M_PER_S2 * dh * y[PHI]) / v.roll_inertia_kg_m2;
        let pitch: f64 = (0..4).map(|i| f[i] * self.x[i]).sum();
        dy[NQ + THETA] = pitch / v.pitch_inertia_kg_m2;
        for i in 0..4 {
            dy[NQ + W + i] = (self.tyre_force(i, y, inp) - f[i]) / self.m_w[i];
        }
        dy[VY] = a_y - self.speed_m_per_s * y[YAW];
        dy[YAW] = (v.cg_to_front_axle_m * (fy[0] + fy[1]) - v.cg_to_rear_axle_m * (fy[2] + fy[3]))
            / v.yaw_inertia_kg_m2;
        dy[PL..STATES].copy_from_slice(&rates);
    }

    /// Understeer gradient K_us = m/L (b/C_f - a/C_r), rad per m/s² (axle cornering stiffnesses).
    pub fn understeer_rad_per_m_s2(&self) -> f64 {
        let v = &self.vehicle;
        let l = v.cg_to_front_axle_m + v.cg_to_rear_axle_m;
        self.total_mass_kg() / l
            * (v.cg_to_rear_axle_m / (2.0 * v.front_cornering_stiffness_n_per_rad)
                - v.cg_to_front_axle_m / (2.0 * v.rear_cornering_stiffness_n_per_rad))
    }

    /// Mechanical energy relative to static equilibrium (kinetic + springs + tyres + bars + gas
    /// + compressed line oil + the gravity term of the roll axis), for the energy-balance check.
    pub fn energy_j(&self, y: &[f64]) -> f64 {
        let v = &self.vehicle;
        let (q, vel) = (&y[..NQ], &y[NQ..2 * NQ]);
        let mut e = 0.5
            * (v.sprung_mass_kg * vel[Z] * vel[Z]
                + v.roll_inertia_kg_m2 * vel[PHI] * vel[PHI]
                + v.pitch_inertia_kg_m2 * vel[THETA] * vel[THETA]);
        for i in 0..4 {
            e += 0.5 * self.m_w[i] * vel[W + i] * vel[W + i];
            e += 0.5 * v.tyre_stiffness_n_per_m * q[W + i] * q[W + i];
        }
        e -= 0.5 * v.sprung_mass_kg * G_M_PER_S2 * v.cg_above_roll_axis_m * q[PHI] * q[PHI];
        let (s, _) = self.struts(q, vel);
        for i in 0..4 {
            e += 0.5 * self.k[i] * s[i] * s[i];
        }
        match self.configuration {
            Configuration::AntiRollBar => {
                e += 0.5 * v.front_anti_roll_bar_n_per_m * (s[0] - s[1]).powi(2);
                e += 0.5 * v.rear_anti_roll_bar_n_per_m * (s[2] - s[3]).powi(2);
            }
            Configuration::His => {
                // Work done on the gas beyond the static pressure: U(V) - U(V_s) + P_s (V - V_s),
                // U = pV/(n - 1).
                // Compressed line oil (linear compliance): ∫ (P - P_s) dV = C_L (P_L - P_s)²/2.
                // Vapour at the floor: ∫ (P_s - floor) dV_vapour = (P_s - floor) V_vapour.
                let n = v.polytropic_index;
                let vs = self.gas_volume_static_m3;
                let ps = self.static_pressure_pa;
                let floor = self.floor_pa;
                // Zero without vapour (and so for oil in tension, whose floor is -inf).
                let vapour_energy = |v: f64| if v == 0.0 { 0.0 } else { (ps - floor) * v };
                let (_, displaced) = self.circuit_flows(&s, &[0.0; 4]);
                let chamber_vapour = |c: usize| -> f64 {
                    let circuit = if c == 0 { CIRCUIT_A } else { CIRCUIT_B };
                    circuit
                        .iter()
                        .map(|&(i, top)| -y[VC + if top { i } else { 4 + i }] * VOLUME_UNIT_M3)
                        .sum()
                };
                for c in 0..2 {
                    let vapour_ch = chamber_vapour(c);
                    e += vapour_energy(vapour_ch);
                    let into_gas = if self.compressible() {
                        let cl = self.line_compliance_m3_per_pa;
                        let raw = ps + y[PL + c] * PRESSURE_UNIT_PA;
                        let dp = raw.max(floor) - ps;
                        e += 0.5 * cl * dp * dp + vapour_energy(cl * (floor - raw).max(0.0));
                        y[VG + c] * VOLUME_UNIT_M3
                    } else {
                        let line_vapour = -y[PL + c] * VOLUME_UNIT_M3;
                        e += vapour_energy(line_vapour);
                        displaced[c] + line_vapour + vapour_ch
                    };
                    let vol = vs - into_gas;
                    let p = self.gas_pressure(vol);
                    e += (p * vol - ps * vs) / (n - 1.0) + ps * (vol - vs);
                }
            }
            Configuration::None => {}
        }
        e
    }

    /// Power dissipated in dampers, valves and tyres at state `y` (no road motion).
    pub fn dissipation_w(&self, y: &[f64]) -> f64 {
        let (q, vel) = (&y[..NQ], &y[NQ..2 * NQ]);
        let (s, sd) = self.struts(q, vel);
        let mut p: f64 = (0..4).map(|i| self.c[i] * sd[i] * sd[i]).sum();
        p += (0..4)
            .map(|i| self.vehicle.tyre_damping_n_s_per_m * vel[W + i] * vel[W + i])
            .sum::<f64>();
        if self.configuration == Configuration::His {
            p += self.hydraulics(&s, &sd, &y[PL..STATES]).dissipation_w;
        }
        p
    }
}

/// A sampled run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Run {
    /// Sample times.
    pub time_s: Vec<f64>,
    /// States, one row per sample.
    pub states: Vec<[f64; STATES]>,
    /// Lateral acceleration of the CG.
    pub lateral_acc_m_per_s2: Vec<f64>,
    /// Body vertical acceleration z̈.
    pub vertical_acc_m_per_s2: Vec<f64>,
    /// Line pressures of circuits a and b (static pressure when there is no HIS).
    pub line_pa: Vec<[f64; 2]>,
    /// The lowest pressure in the circuits, lines and chambers (static pressure without HIS):
    /// [`CAVITATION_PRESSURE_PA`] where some part cavitates.
    pub lowest_pa: Vec<f64>,
    /// Vapour in circuits a and b (lines and chambers).
    pub vapour_m3: Vec<[f64; 2]>,
    /// The integrator's work.
    pub stats: SolverStats,
}

impl Run {
    /// One state component over time.
    pub fn component(&self, j: usize) -> Vec<f64> {
        self.states.iter().map(|s| s[j]).collect()
    }
}

/// Relative tolerance of the integrator (the step-convergence test tightens it 100-fold).
pub const RELATIVE_TOLERANCE: f64 = 1e-6;
/// Absolute tolerance, one for every state: the scaled states are of order 1e-2 (m, rad), 1e-1
/// (m/s, rad/s) and 1 (MPa), so 1e-9 is a micrometre and a millipascal-second scale.
pub const ABSOLUTE_TOLERANCE: f64 = 1e-9;

/// Fastest rate (1/s) above which the car is integrated with the stiff method. DP54's
/// stability boundary is |hλ| ≈ 3.3, so its steps grow as rate × T/3.3 (measured: 2 200 steps
/// for 4 s at 1 800 1/s), 6 right-hand sides each; the stiff method takes ≈ 2 400 steps
/// whatever the rate, 22 right-hand sides each (finite-difference Jacobian). Break-even ≈ 7 000 1/s.
pub const STIFF_ABOVE_RATE_PER_S: f64 = 5000.0;

impl Car {
    /// Fastest rate of the hydraulics, 1/s (0 when incompressible or without HIS): the larger of
    /// the line node's relaxation through its valves, `1/(R C_L)`, and the wheel hop on the
    /// tyre and the line's oil spring, `√((k_t + (A_T² + A_B²)/C_L)/m_w)`.
    pub fn hydraulic_rate_per_s(&self) -> f64 {
        if !(self.compressible() && self.configuration == Configuration::His) {
            return 0.0;
        }
        let v = &self.vehicle;
        let cl = self.line_compliance_m3_per_pa;
        let r = self.r_acc[0]
            .min(self.r_acc[1])
            .max(MIN_ACCUMULATOR_VALVE_PA_S_PER_M3);
        let area2 = v.cylinder_bore_area_m2.powi(2) + v.cylinder_annulus_area_m2.powi(2);
        let m_w = self.m_w.iter().copied().fold(f64::INFINITY, f64::min);
        let hop = ((v.tyre_stiffness_n_per_m + area2 / cl) / m_w).sqrt();
        (1.0 / (r * cl)).max(hop)
    }

    /// The integrator: DP54 unless the hydraulics are faster than [`STIFF_ABOVE_RATE_PER_S`]
    /// (a stiff bulk modulus or a tiny line volume), then the Rosenbrock `Stiff` method; both
    /// at the module's tolerances with steps up to 50 samples (the error control sets them;
    /// the doc's Integrator section has the measured step counts).
    pub fn method(&self) -> Method {
        let max_step_s = 50.0 * self.vehicle.time_step_s;
        if self.hydraulic_rate_per_s() > STIFF_ABOVE_RATE_PER_S {
            Method::Stiff {
                rtol: RELATIVE_TOLERANCE,
                atol: ABSOLUTE_TOLERANCE,
                max_step_s,
            }
        } else {
            Method::DormandPrince54 {
                rtol: RELATIVE_TOLERANCE,
                atol: ABSOLUTE_TOLERANCE,
                max_step_s,
            }
        }
    }
}

/// Integrates the car from `y0` under `inputs(t)` for `duration_s` with [`Car::method`],
/// sampled every `time_step_s`.
pub fn simulate<I>(
    car: &Car,
    inputs: I,
    y0: [f64; STATES],
    duration_s: f64,
) -> Result<Run, SimError>
where
    I: Fn(f64) -> Inputs,
{
    simulate_with(car, &car.method(), inputs, y0, duration_s)
}

/// [`simulate`] with a given integration method.
pub fn simulate_with<I>(
    car: &Car,
    method: &Method,
    inputs: I,
    y0: [f64; STATES],
    duration_s: f64,
) -> Result<Run, SimError>
where
    I: Fn(f64) -> Inputs,
{
    let dt = car.vehicle.time_step_s;
    let traj = integrate(
        method,
        |t, y, dy| car.rhs(y, &inputs(t), dy),
        0.0,
        &y0,
        duration_s,
        dt,
    )?;
    let mut run = Run {
        stats: traj.stats,
        ..Run::default()
    };
    let mut dy = [0.0; STATES];
    for (k, &t) in traj.times_s.iter().enumerate() {
        let mut y = [0.0; STATES];
        y.copy_from_slice(traj.state(k));
        let inp = inputs(t);
        car.rhs(&y, &inp, &mut dy);
        run.time_s.push(t);
        run.states.push(y);
        run.lateral_acc_m_per_s2
            .push(car.lateral_acceleration(&y, &inp));
        run.vertical_acc_m_per_s2.push(dy[NQ + Z]);
        let (line, lowest, vapour) = if car.configuration == Configuration::His {
            let (s, sd) = car.struts(&y[..NQ], &y[NQ..2 * NQ]);
            let h = car.hydraulics(&s, &sd, &y[PL..STATES]);
            let lowest = h
                .chamber_pa
                .iter()
                .flatten()
                .chain(h.line_pa.iter())
                .copied()
                .fold(f64::INFINITY, f64::min);
            (h.line_pa, lowest, h.vapour_m3)
        } else {
            let ps = car.static_pressure_pa;
            ([ps; 2], ps, [0.0; 2])
        };
        run.line_pa.push(line);
        run.lowest_pa.push(lowest);
        run.vapour_m3.push(vapour);
    }
    Ok(run)
}

/// Static equilibrium of the vertical degrees of freedom under constant `inputs`: Newton on the
/// seven accelerations with a central-difference Jacobian (the model is nearly linear; the gas
/// law is the only non-linearity, three iterations reach round-off). With compressible lines the
/// four hydraulic states are unknowns too, fixed by no flow through the accumulator valves
/// (`P_L = p_g`) and by each circuit's oil volume, conserved from the static state:
/// `D_c(s) = V_acc,c + C_L (P_L,c - P_s)`.
pub fn static_equilibrium(car: &Car, inputs: &Inputs) -> [f64; STATES] {
    let hydraulic = car.compressible() && car.configuration == Configuration::His;
    let unknowns: Vec<usize> = if hydraulic {
        (0..NQ).chain(PL..VC).collect()
    } else {
        (0..NQ).collect()
    };
    let m = unknowns.len();
    let residual = |y: &[f64; STATES]| {
        let mut dy = [0.0; STATES];
        car.rhs(y, inputs, &mut dy);
        let mut r = dy[NQ..2 * NQ].to_vec();
        if hydraulic {
            let (s, _) = car.struts(&y[..NQ], &y[NQ..2 * NQ]);
            let (_, displaced) = car.circuit_flows(&s, &[0.0; 4]);
            let h = car.hydraulics(&s, &[0.0; 4], &y[PL..STATES]);
            for c in 0..2 {
                r.push((h.line_pa[c] - h.gas_pa[c]) / PRESSURE_UNIT_PA);
                let stored = car.line_compliance_m3_per_pa * y[PL + c] * PRESSURE_UNIT_PA;
                r.push((displaced[c] - y[VG + c] * VOLUME_UNIT_M3 - stored) / VOLUME_UNIT_M3);
            }
        }
        r
    };
    let mut y = [0.0; STATES];
    for _ in 0..8 {
        let r = residual(&y);
        let mut j = DMatrix::<f64>::zeros(m, m);
        for (col, &u) in unknowns.iter().enumerate() {
            let h = 1e-6;
            let mut yp = y;
            let mut ym = y;
            yp[u] += h;
            ym[u] -= h;
            let (rp, rm) = (residual(&yp), residual(&ym));
            for row in 0..m {
                j[(row, col)] = (rp[row] - rm[row]) / (2.0 * h);
            }
        }
        let rhs = DMatrix::from_iterator(m, 1, r.iter().map(|x| -x));
        let Some(dx) = j.lu().solve(&rhs) else { break };
        for (col, &u) in unknowns.iter().enumerate() {
            y[u] += dx[col];
        }
        if dx.norm() < 1e-13 {
            break;
        }
    }
    y
}

/// Frequency and damping of a decaying oscillation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeEstimate {
    /// Damped frequency (peak spacing, or |Im λ|/2π).
    pub damped_frequency_hz: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
}

impl ModeEstimate {
    /// What the paper reports for an overdamped response (Table 1: ζ = 1): no frequency.
    pub const OVERDAMPED: Self = Self {
        damped_frequency_hz: 0.0,
        damping_ratio: 1.0,
    };
}

/// Logarithmic decrement (paper 001 eqs. 50-51) of `y - about` from `t_from_s` on, by the
/// shared [`log_decrement_with`]: the same-sign peaks of the first extremum, the first four
/// (three periods), parabolic peaks, peaks below 1e-4 of the first ignored (numerical noise).
/// `None` when fewer than two peaks: an overdamped response.
pub fn log_decrement(time_s: &[f64], y: &[f64], about: f64, t_from_s: f64) -> Option<ModeEstimate> {
    let options = DecrementOptions {
        from_s: t_from_s,
        follow_first_extremum: true,
        max_peaks: Some(4),
        min_peak_fraction: 1e-4,
    };
    log_decrement_with(time_s, y, about, &options).map(|m| ModeEstimate {
        damped_frequency_hz: m.damped_frequency_hz,
        damping_ratio: m.damping_ratio,
    })
}

/// Body modes of the linearised vertical system at static equilibrium: for each complex
/// eigenvalue pair, the eigenvector's kinetic-energy shares of bounce (m_s|z|²), roll (I_x|φ|²),
/// pitch (I_y|θ|²) and the wheels; each body mode is the pair with the largest share of its
/// motion. `OVERDAMPED` when no oscillatory pair has that motion as its largest share.
pub fn body_modes(car: &Car) -> [ModeEstimate; 3] {
    // The vertical states, and the line and accumulator ones when the lines are compressible
    // (the chambers' vapour is none at equilibrium, and a vapour state is not differentiable
    // there: any vapour puts its chamber at the floor).
    let states: Vec<usize> = if car.compressible() && car.configuration == Configuration::His {
        (0..2 * NQ).chain(PL..VC).collect()
    } else {
        (0..2 * NQ).collect()
    };
    let inp = Inputs::default();
    let full = numeric_jacobian(|_, y, d| car.rhs(y, &inp, d), 0.0, &[0.0; STATES]);
    let jac = full
        .select_rows(states.iter())
        .select_columns(states.iter());
    let v = &car.vehicle;
    let weights = [
        v.sprung_mass_kg,
        v.roll_inertia_kg_m2,
        v.pitch_inertia_kg_m2,
    ];
    let mut best: [Option<(f64, ModeEstimate)>; 3] = [None; 3];
    for (lambda, vec) in oscillatory_eigenpairs(&jac) {
        let mut shares = [0.0; 4];
        for (k, w) in weights.iter().enumerate() {
            shares[k] = w * vec[k].norm_sqr();
        }
        shares[3] = (0..4).map(|i| car.m_w[i] * vec[W + i].norm_sqr()).sum();
        let total: f64 = shares.iter().sum();
        if total <= 0.0 {
            continue;
        }
        let (argmax, _) = shares
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap_or((3, &0.0));
        if argmax == 3 {
            continue;
        }
        let share = shares[argmax] / total;
        let wn = lambda.norm();
        let est = ModeEstimate {
            damped_frequency_hz: lambda.im / (2.0 * std::f64::consts::PI),
            damping_ratio: -lambda.re / wn,
        };
        if best[argmax].is_none_or(|(s, _)| share > s) {
            best[argmax] = Some((share, est));
        }
    }
    best.map(|b| b.map_or(ModeEstimate::OVERDAMPED, |(_, m)| m))
}

/// Half-cosine ramp from 0 to 1 over `[t0, t0 + rise]` and its derivative.
fn ramp(t: f64, t0: f64, rise: f64) -> (f64, f64) {
    use std::f64::consts::PI;
    if t <= t0 {
        (0.0, 0.0)
    } else if t >= t0 + rise {
        (1.0, 0.0)
    } else {
        let u = (t - t0) / rise;
        (
            0.5 * (1.0 - (PI * u).cos()),
            0.5 * PI / rise * (PI * u).sin(),
        )
    }
}

/// Start of the road step and of the steering.
const INPUT_START_S: f64 = 0.1;
/// Rise time of the left-front step (a true step would give an infinite road rate).
pub const STEP_RISE_S: f64 = 0.01;

/// The left-front step: the road under the left-front tyre alone rises by `height_m` (a rig
/// input: the rear wheel never meets it, as paper 001's "left front wheel step input").
pub fn left_front_step(height_m: f64) -> impl Fn(f64) -> Inputs {
    move |t| {
        let (r, rd) = ramp(t, INPUT_START_S, STEP_RISE_S);
        let mut inp = Inputs::default();
        inp.road_m[0] = height_m * r;
        inp.road_rate_m_per_s[0] = height_m * rd;
        inp
    }
}

/// A half-sine bump of `height_m` and `length_m` under the left wheels, met by the front at
/// x = 1 m and by the rear a wheelbase later (x_i = u t - l_i).
pub fn left_half_bump(car: &Car, height_m: f64, length_m: f64) -> impl Fn(f64) -> Inputs {
    use std::f64::consts::PI;
    let u = car.speed_m_per_s;
    let l = car.vehicle.cg_to_front_axle_m + car.vehicle.cg_to_rear_axle_m;
    move |t| {
        let mut inp = Inputs::default();
        for (i, lag) in [(0, 0.0), (2, l)] {
            let x = u * t - lag - 1.0;
            if x > 0.0 && x < length_m {
                let w = PI / length_m;
                inp.road_m[i] = height_m * (w * x).sin();
                inp.road_rate_m_per_s[i] = height_m * w * u * (w * x).cos();
            }
        }
        inp
    }
}

/// Slalom through pylons `spacing_m` apart, the shared [`Steering::Slalom`]: path
/// y = A sin(π x/d) over `pylons` half-periods from `INPUT_START_S`, kinematic road-wheel angle
/// δ = (L + K_us u²) y'' (small slopes); steering frequency u/(2d), peak lateral acceleration
/// A (π u/d)² (physics.md §3.3).
pub fn slalom_steering(car: &Car, spacing_m: f64, amplitude_m: f64, pylons: usize) -> Steering {
    Steering::Slalom {
        pylon_spacing_m: spacing_m,
        amplitude_m,
        speed_m_per_s: car.speed_m_per_s,
        wheelbase_m: car.vehicle.cg_to_front_axle_m + car.vehicle.cg_to_rear_axle_m,
        understeer_rad_per_m_s2: car.understeer_rad_per_m_s2(),
        pylons,
        start_s: INPUT_START_S,
    }
}

/// The slalom's inputs (no road input), checked by [`Steering::validate`].
pub fn slalom(
    car: &Car,
    spacing_m: f64,
    amplitude_m: f64,
    pylons: usize,
) -> Result<impl Fn(f64) -> Inputs, SimError> {
    let steering = slalom_steering(car, spacing_m, amplitude_m, pylons);
    steering.validate()?;
    Ok(move |t| Inputs {
        steer_rad: steering.road_wheel_angle_rad(t),
        ..Inputs::default()
    })
}

/// Slalom duration: the end of the path ([`Steering::duration_s`]) plus 1.5 s of run-out.
pub fn slalom_duration_s(car: &Car, spacing_m: f64, pylons: usize) -> f64 {
    let path_end = slalom_steering(car, spacing_m, 0.0, pylons)
        .duration_s()
        .unwrap_or(INPUT_START_S);
    path_end + 1.5
}

/// The `left-front-step` scenario's name.
const STEP: &str = "left-front-step";
/// The `half-bump` scenario's name.
const BUMP: &str = "half-bump";
/// The `slalom` scenario's name.
const SLALOM: &str = "slalom";

/// A number setting's kind: its default and allowed range.
fn number(default: f64, min_allowed: f64, max_allowed: f64) -> SettingKind {
    SettingKind::Number {
        default,
        min_allowed,
        max_allowed,
    }
}

/// The kind of a `static_circuit_pressure_pa` setting with this default.
fn pressure(default: f64) -> SettingKind {
    number(default, 1.0e4, 2.0e7)
}

settings! {
    /// Settings of the `left-front-step` scenario.
    pub struct StepSettings {
        /// roll control: the roll-resistant HIS (no bars), anti-roll bars (no HIS), or neither
        /// (paper 002's 0-bar HIS)
        configuration: Configuration, "", Configuration::kind(Configuration::His);
        /// step height (estimate: paper 001 gives peaks, not the height)
        step_height_m: f64, "m", number(0.1, 0.001, 0.3);
        /// circuit pressure at design ride height (estimate, above paper 001's largest
        /// precharge)
        static_circuit_pressure_pa: f64, "Pa", pressure(1.0e6);
        /// simulated time
        duration_s: f64, "s", number(4.0, 0.5, 30.0);
        /// oil at low pressure: cavitates at 1 kPa absolute (lines and chambers stand at that
        /// floor while vapour fills what the flows cannot), or goes into tension as paper 001's
        /// linear valves have it
        oil: Oil, "", Oil::kind(Oil::Cavitating);
    }
}

settings! {
    /// Settings of the `half-bump` scenario.
    pub struct BumpSettings {
        /// roll control: the roll-resistant HIS (no bars), anti-roll bars (no HIS), or neither
        /// (paper 002's 0-bar HIS)
        configuration: Configuration, "", Configuration::kind(Configuration::His);
        /// bump height (estimate)
        bump_height_m: f64, "m", number(0.1, 0.001, 0.3);
        /// bump length along the road (estimate)
        bump_length_m: f64, "m", number(1.0, 0.1, 20.0);
        /// forward speed (estimate: 36 km/h)
        speed_m_per_s: f64, "m/s", number(10.0, 0.5, 50.0);
        /// circuit pressure at design ride height (estimate)
        static_circuit_pressure_pa: f64, "Pa", pressure(1.0e6);
        /// simulated time
        duration_s: f64, "s", number(4.0, 0.5, 30.0);
        /// oil at low pressure: cavitates at 1 kPa absolute (lines and chambers stand at that
        /// floor while vapour fills what the flows cannot), or goes into tension as paper 001's
        /// linear valves have it
        oil: Oil, "", Oil::kind(Oil::Cavitating);
    }
}

settings! {
    /// Settings of the `slalom` scenario.
    pub struct SlalomSettings {
        /// roll control: the roll-resistant HIS (no bars), anti-roll bars (no HIS), or neither
        /// (paper 002's 0-bar HIS)
        configuration: Configuration, "", Configuration::kind(Configuration::His);
        /// forward speed (paper 002: 30 km/h)
        speed_m_per_s: f64, "m/s", number(30.0 / 3.6, 1.0, 40.0);
        /// pylon spacing (paper 002: 10 m)
        pylon_spacing_m: f64, "m", number(10.0, 2.0, 100.0);
        /// lateral amplitude of the sinusoidal path (1.15 m gives paper 002's 0.8 g at 30 km/h)
        path_amplitude_m: f64, "m", number(1.15, 0.01, 10.0);
        /// number of pylons passed (half-periods of the path)
        pylons: f64, "1", number(6.0, 1.0, 40.0);
        /// circuit pressure with the car loaded (paper 002: 40 bar precharge rises to 47 bar)
        static_circuit_pressure_pa: f64, "Pa", pressure(4.7e6);
        /// oil at low pressure: cavitates at 1 kPa absolute (lines and chambers stand at that
        /// floor while vapour fills what the flows cannot), or goes into tension as paper 001's
        /// linear valves have it
        oil: Oil, "", Oil::kind(Oil::Cavitating);
    }
}

impl SlalomSettings {
    /// Pylons passed, a whole number of at least one.
    pub fn pylon_count(&self) -> usize {
        self.pylons.round().max(1.0) as usize
    }
}

/// A run's scenario with its decoded settings.
#[derive(Debug, Clone, PartialEq)]
pub enum Scenario {
    /// `left-front-step`.
    LeftFrontStep(StepSettings),
    /// `half-bump`.
    HalfBump(BumpSettings),
    /// `slalom`.
    Slalom(SlalomSettings),
}

impl Scenario {
    /// Decodes `run` by its scenario's name in `info`.
    pub fn of(info: &ModelInfo, run: &ScenarioRun) -> Result<Self, SimError> {
        Ok(match info.scenarios.get(run.scenario).map(|s| s.name) {
            Some(STEP) => Self::LeftFrontStep(StepSettings::decode(&run.settings)?),
            Some(BUMP) => Self::HalfBump(BumpSettings::decode(&run.settings)?),
            Some(SLALOM) => Self::Slalom(SlalomSettings::decode(&run.settings)?),
            _ => return Err(info.unknown_scenario(run.scenario)),
        })
    }

    /// The roll-control system, static circuit pressure (Pa) and forward speed (m/s; 0 on the
    /// rig) of the run.
    /// How the oil behaves at low pressure.
    fn oil(&self) -> Oil {
        match self {
            Self::LeftFrontStep(s) => s.oil,
            Self::HalfBump(s) => s.oil,
            Self::Slalom(s) => s.oil,
        }
    }

    fn car_settings(&self) -> (Configuration, f64, f64) {
        match self {
            Self::LeftFrontStep(s) => (s.configuration, s.static_circuit_pressure_pa, 0.0),
            Self::HalfBump(s) => (
                s.configuration,
                s.static_circuit_pressure_pa,
                s.speed_m_per_s,
            ),
            Self::Slalom(s) => (
                s.configuration,
                s.static_circuit_pressure_pa,
                s.speed_m_per_s,
            ),
        }
    }
}

/// Modal and peak responses of the left-front step: log decrement of roll, pitch and bounce about
/// the new static equilibrium from the end of the ramp, the eigenvalue cross-check, peaks; in the
/// order of the `left-front-step` scenario's responses.
pub fn step_responses(car: &Car, height_m: f64, duration_s: f64) -> Result<Vec<f64>, SimError> {
    step_responses_with(car, &car.method(), height_m, duration_s)
}

/// [`step_responses`] with a given integration method.
pub fn step_responses_with(
    car: &Car,
    method: &Method,
    height_m: f64,
    duration_s: f64,
) -> Result<Vec<f64>, SimError> {
    let input = left_front_step(height_m);
    let run = simulate_with(car, method, &input, [0.0; STATES], duration_s)?;
    let eq = static_equilibrium(car, &input(duration_s + 1.0));
    let t_from = INPUT_START_S + STEP_RISE_S;
    let decay = |j: usize| {
        log_decrement(&run.time_s, &run.component(j), eq[j], t_from)
            .unwrap_or(ModeEstimate::OVERDAMPED)
    };
    let (roll, pitch, bounce) = (decay(PHI), decay(THETA), decay(Z));
    let [eb, er, ep] = body_modes(car);
    let (p_max, p_min) = pressure_extremes(&run);
    Ok(vec![
        roll.damped_frequency_hz,
        roll.damping_ratio,
        pitch.damped_frequency_hz,
        pitch.damping_ratio,
        bounce.damped_frequency_hz,
        bounce.damping_ratio,
        peak_abs(&run, PHI),
        peak_abs(&run, THETA),
        peak_abs(&run, Z),
        p_max,
        p_min,
        er.damped_frequency_hz,
        er.damping_ratio,
        ep.damped_frequency_hz,
        ep.damping_ratio,
        eb.damped_frequency_hz,
        eb.damping_ratio,
    ])
}

fn peak_abs(run: &Run, j: usize) -> f64 {
    run.states.iter().map(|s| s[j].abs()).fold(0.0, f64::max)
}

fn peak_abs_of(x: &[f64]) -> f64 {
    x.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

/// The highest line pressure and the lowest pressure in the circuits (lines and chambers).
fn pressure_extremes(run: &Run) -> (f64, f64) {
    (
        run.line_pa
            .iter()
            .flatten()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
        run.lowest_pa.iter().copied().fold(f64::INFINITY, f64::min),
    )
}

/// Peak responses of the left half-bump, in the `half-bump` scenario's order.
pub fn bump_responses(
    car: &Car,
    height_m: f64,
    length_m: f64,
    duration_s: f64,
) -> Result<Vec<f64>, SimError> {
    let run = simulate(
        car,
        left_half_bump(car, height_m, length_m),
        [0.0; STATES],
        duration_s,
    )?;
    let (p_max, p_min) = pressure_extremes(&run);
    Ok(vec![
        peak_abs(&run, PHI),
        peak_abs(&run, THETA),
        peak_abs(&run, Z),
        peak_abs_of(&run.vertical_acc_m_per_s2),
        p_max,
        p_min,
    ])
}

/// Responses of the slalom, in the `slalom` scenario's order.
pub fn slalom_responses(
    car: &Car,
    spacing_m: f64,
    amplitude_m: f64,
    pylons: usize,
) -> Result<Vec<f64>, SimError> {
    let duration = slalom_duration_s(car, spacing_m, pylons);
    let run = simulate(
        car,
        slalom(car, spacing_m, amplitude_m, pylons)?,
        [0.0; STATES],
        duration,
    )?;
    let roll = run.component(PHI);
    let dt = car.vehicle.time_step_s;
    let rms = crate::core::sim::signal::rms_time(&roll, dt);
    let (p_max, p_min) = pressure_extremes(&run);
    let dp = run
        .line_pa
        .iter()
        .map(|p| (p[0] - p[1]).abs())
        .fold(0.0, f64::max);
    Ok(vec![
        peak_abs_of(&roll),
        rms,
        peak_abs_of(&run.lateral_acc_m_per_s2),
        peak_abs(&run, YAW),
        p_max,
        p_min,
        dp,
    ])
}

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

impl Model for HisFullCar {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// `cavitation` when the lowest pressure in the circuits reached [`CAVITATION_PRESSURE_PA`]:
    /// with the floor, some line or chamber stood at it holding vapour; with oil in tension (and
    /// in samples stored before the floor), it went below, onto states that cannot exist.
    fn state_warnings(
        &self,
        run: &ScenarioRun,
        _vehicle: &[f64],
        responses: &[f64],
    ) -> Vec<StateWarning> {
        let lowest = self
            .info
            .response_value(run, responses, "min_circuit_pressure_pa");
        match lowest {
            Some(p) if p < CAVITATION_PRESSURE_PA => vec![StateWarning {
                name: "cavitation",
                message: format!(
                    "the lowest circuit pressure is {:.0} kPa absolute, below the {:.0} kPa at \
                     which oil cavitates: with oil in tension (paper 001's linear valves) this \
                     sample's responses stand on a state that cannot exist",
                    p / 1e3,
                    CAVITATION_PRESSURE_PA / 1e3
                ),
            }],
            Some(p) if p == CAVITATION_PRESSURE_PA => vec![StateWarning {
                name: "cavitation",
                message: format!(
                    "the oil cavitated: some line or chamber stood at the {:.0} kPa floor holding \
                     vapour until the valves refilled it (a lumped picture: no dissolved-air lag, \
                     no collapse pressure peaks)",
                    CAVITATION_PRESSURE_PA / 1e3
                ),
            }],
            _ => Vec::new(),
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::sim::registry::SettingValue;

    #[test]
    fn every_scenario_decodes_its_settings_by_name() {
        let m = HisFullCar::new();
        let names: Vec<&str> = m.info.scenarios.iter().map(|s| s.name).collect();
        assert_eq!(names, [STEP, BUMP, SLALOM]);
        // Each setting set to a distinct value lands in the field of its name: the catalogue
        // and the struct read the same list.
        for (i, sc) in m.info.scenarios.iter().enumerate() {
            let mut run = m.info.default_run(i);
            for (k, v) in run.settings.iter_mut().enumerate() {
                if let SettingValue::Number(x) = v {
                    *x = 1000.0 + k as f64;
                }
            }
            run.settings[0] = SettingValue::Choice(Configuration::AntiRollBar.index());
            let oil = sc.settings.iter().position(|s| s.name == "oil").unwrap();
            run.settings[oil] = SettingValue::Choice(Oil::Tension.index());
            let decoded = Scenario::of(&m.info, &run).unwrap();
            let (configuration, ps, speed) = decoded.car_settings();
            assert_eq!(configuration, Configuration::AntiRollBar);
            assert_eq!(decoded.oil(), Oil::Tension);
            let at = |name: &str| {
                1000.0 + sc.settings.iter().position(|s| s.name == name).unwrap() as f64
            };
            assert_eq!(ps, at("static_circuit_pressure_pa"), "{}", sc.name);
            match decoded {
                Scenario::LeftFrontStep(s) => {
                    assert_eq!(speed, 0.0);
                    assert_eq!(
                        (s.step_height_m, s.duration_s),
                        (at("step_height_m"), at("duration_s"))
                    );
                }
                Scenario::HalfBump(s) => {
                    assert_eq!(speed, at("speed_m_per_s"));
                    assert_eq!(
                        (s.bump_height_m, s.bump_length_m, s.duration_s),
                        (at("bump_height_m"), at("bump_length_m"), at("duration_s"))
                    );
                }
                Scenario::Slalom(s) => {
                    assert_eq!(speed, at("speed_m_per_s"));
                    assert_eq!(
                        (s.pylon_spacing_m, s.path_amplitude_m, s.pylons),
                        (at("pylon_spacing_m"), at("path_amplitude_m"), at("pylons"))
                    );
                }
            }
        }
    }

    fn car(design: Design, configuration: Configuration, ps: f64) -> Car {
        Car::new(DEFAULT_VEHICLE, design, configuration, ps, 0.0)
    }

    /// The same car with incompressible oil (no line volume: the previous formulation).
    fn rigid_car(design: Design, configuration: Configuration, ps: f64) -> Car {
        let v = Vehicle {
            line_volume_m3: 0.0,
            ..DEFAULT_VEHICLE
        };
        Car::new(v, design, configuration, ps, 0.0)
    }

    fn open_valves(cyl: f64, acc: f64, precharge_pa: f64) -> Design {
        Design {
            front_cylinder_valve_opening_fraction: cyl,
            rear_cylinder_valve_opening_fraction: cyl,
            accumulator_a_valve_opening_fraction: acc,
            accumulator_b_valve_opening_fraction: acc,
            accumulator_precharge_pa: precharge_pa,
            ..NOMINAL_DESIGN
        }
    }

    /// Response indices of the left-front step.
    const ROLL_F: usize = 0;
    const ROLL_Z: usize = 1;
    const PITCH_F: usize = 2;
    const BOUNCE_F: usize = 4;
    const MAX_ROLL: usize = 6;

    /// Paper 001's 10 cm left-front step with oil in tension, as the paper's linear valves have
    /// it: the tables' trends are those of that model. With the floor (the default) the same
    /// steps stand at 1 kPa for 0.1-0.4 s, and five of the trends fail (the doc's Validation
    /// gives the figures).
    fn step(design: Design, configuration: Configuration) -> Vec<f64> {
        step_with(design, configuration, Oil::Tension)
    }

    fn step_with(design: Design, configuration: Configuration, oil: Oil) -> Vec<f64> {
        step_responses(&car(design, configuration, 1.0e6).with_oil(oil), 0.1, 4.0).unwrap()
    }

    #[test]
    fn a_cavitating_step_conserves_each_circuits_oil_and_refills_its_vapour() {
        // Paper 001's 10 cm step with every valve at 60 %: in tension the circuits fall to
        // -4.4 MPa absolute; with the floor no sample goes below 1 kPa, some stand at it with
        // vapour, and the vapour is refilled before the end. Throughout, each circuit's oil is
        // conserved, D_c(s) + V_vapour,chambers = V_acc + C_L (P_raw - P_s) (a linear invariant
        // of the equations, which Runge-Kutta methods keep to rounding).
        let design = open_valves(0.6, 0.6, 500_000.0);
        let tension = step_with(design, Configuration::His, Oil::Tension);
        assert!(tension[10] < -4.0e6, "{}", tension[10]);
        let c = car(design, Configuration::His, 1.0e6);
        let run = simulate(&c, left_front_step(0.1), [0.0; STATES], 4.0).unwrap();
        let floor = CAVITATION_PRESSURE_PA;
        assert!(run.lowest_pa.iter().all(|&p| p >= floor));
        let at_floor = run.lowest_pa.iter().filter(|&&p| p == floor).count();
        assert!(at_floor > 50, "{at_floor} samples at the floor");
        let most = run.vapour_m3.iter().flatten().copied().fold(0.0, f64::max);
        assert!(most > 1e-6, "{most} m^3 of vapour");
        assert_eq!(run.vapour_m3.last().unwrap(), &[0.0; 2]);
        let cl = c.line_compliance_m3_per_pa;
        for y in &run.states {
            let (s, _) = c.struts(&y[..NQ], &y[NQ..2 * NQ]);
            let (_, displaced) = c.circuit_flows(&s, &[0.0; 4]);
            for (k, circuit) in [CIRCUIT_A, CIRCUIT_B].iter().enumerate() {
                let vapour: f64 = circuit
                    .iter()
                    .map(|&(i, top)| -y[VC + if top { i } else { 4 + i }] * VOLUME_UNIT_M3)
                    .sum();
                let stored = y[VG + k] * VOLUME_UNIT_M3 + cl * y[PL + k] * PRESSURE_UNIT_PA;
                // Rounding of states of order 1e-3 L over 4 000 steps: 1e-12 of the 0.1 L
                // the step displaces.
                assert!(
                    (displaced[k] + vapour - stored).abs() < 1e-12 * 1e-4,
                    "{k}: {} + {vapour} vs {stored}",
                    displaced[k]
                );
            }
        }
    }

    #[test]
    fn table2_cylinder_valves_add_pitch_and_bounce_damping() {
        // Paper 001 Table 2 (accumulator valves at 60 %): closing the eight cylinder valves from
        // 100 % to 60 % raises pitch and bounce damping and lowers their damped frequencies.
        let open = step(open_valves(1.0, 0.6, 500_000.0), Configuration::His);
        let shut = step(open_valves(0.6, 0.6, 500_000.0), Configuration::His);
        for (f, z) in [(PITCH_F, PITCH_F + 1), (BOUNCE_F, BOUNCE_F + 1)] {
            assert!(shut[z] > 1.1 * open[z], "{z}: {} vs {}", open[z], shut[z]);
            assert!(shut[f] < open[f], "{f}: {} vs {}", open[f], shut[f]);
        }
    }

    #[test]
    fn log_decrement_recovers_an_analytic_damped_oscillator() {
        // x = e^{-ζωt} cos(ω_d t): successive peaks give ζ and f_d exactly (up to peak location).
        for zeta in [0.05, 0.2, 0.5] {
            let wn = 2.0 * std::f64::consts::PI * 1.5;
            let wd = wn * (1.0f64 - zeta * zeta).sqrt();
            let dt = 1e-3;
            let t: Vec<f64> = (0..8000).map(|i| i as f64 * dt).collect();
            let y: Vec<f64> = t
                .iter()
                .map(|&t| 0.3 + (-zeta * wn * t).exp() * (wd * t).cos())
                .collect();
            let m = log_decrement(&t, &y, 0.3, 0.0).unwrap();
            // Parabolic peak location on 1 ms samples of a 0.67 s period: ~1e-4 relative.
            assert!(
                (m.damping_ratio / zeta - 1.0).abs() < 2e-3,
                "ζ {zeta}: {m:?}"
            );
            let fd = wd / (2.0 * std::f64::consts::PI);
            assert!(
                (m.damped_frequency_hz / fd - 1.0).abs() < 2e-3,
                "ζ {zeta}: {m:?}"
            );
        }
        // A monotone decay has no second peak: overdamped.
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|t| (-3.0 * t).exp()).collect();
        assert!(log_decrement(&t, &y, 0.0, 0.0).is_none());
    }

    #[test]
    fn the_catalogue_and_the_decoded_structs_agree_name_by_name() {
        let m = HisFullCar::new();
        let info = m.info();
        let p: Vec<&str> = info.parameters.iter().map(|p| p.name).collect();
        let d: Vec<&str> = info.vehicle.iter().map(|v| v.name).collect();
        assert_eq!(p, Design::NAMES);
        assert_eq!(d, Vehicle::NAMES);
        let nominal: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
        let defaults: Vec<f64> = info.vehicle.iter().map(|v| v.default).collect();
        assert_eq!(Design::from_slice(&nominal).unwrap(), NOMINAL_DESIGN);
        assert_eq!(Vehicle::from_slice(&defaults).unwrap(), DEFAULT_VEHICLE);
        // Every objective and constraint term reads a response its scenario returns.
        for sc in &info.scenarios {
            let names: Vec<&str> = sc.responses.iter().map(|r| r.name).collect();
            let o = &sc.default_objectives;
            for t in o.handling.iter().chain(&o.comfort) {
                assert!(names.contains(&t.response.as_str()), "{}: {}", sc.name, t.response);
            }
        }
    }

    #[test]
    fn left_front_step_settles_at_the_closed_form_static_equilibrium() {
        // Without HIS or bars each corner is the spring in series with the tyre, k_e = k k_t/(k + k_t);
        // the body balance Σ F = 0, Σ F y + m g Δh φ = 0, Σ F x = 0 with F_i = k_e,i (r_i - z_bi)
        // is three linear equations, solved here independently of the model's Newton solve.
        let c = car(NOMINAL_DESIGN, Configuration::None, 1.0e6);
        let v = DEFAULT_VEHICLE;
        let h = 0.1;
        let kt = v.tyre_stiffness_n_per_m;
        let ke = |k: f64| k * kt / (k + kt);
        let kef = ke(NOMINAL_DESIGN.front_spring_stiffness_n_per_m);
        let ker = ke(NOMINAL_DESIGN.rear_spring_stiffness_n_per_m);
        let ks = [kef, kef, ker, ker];
        let (a, b, t) = (v.cg_to_front_axle_m, v.cg_to_rear_axle_m, v.track_m);
        let xs = [a, a, -b, -b];
        let ys = [t / 2.0, -t / 2.0, t / 2.0, -t / 2.0];
        let r = [h, 0.0, 0.0, 0.0];
        // Unknowns (z, φ, θ); z_bi = z + y_i φ + x_i θ.
        let mut m = nalgebra::Matrix3::<f64>::zeros();
        let mut f = nalgebra::Vector3::<f64>::zeros();
        for i in 0..4 {
            let row = [1.0, ys[i], xs[i]];
            let weights = [1.0, ys[i], xs[i]];
            for (eq, w) in weights.iter().enumerate() {
                for (u, g) in row.iter().enumerate() {
                    m[(eq, u)] += ks[i] * w * g;
                }
                f[eq] += ks[i] * w * r[i];
            }
        }
        m[(1, 1)] -= v.sprung_mass_kg * G_M_PER_S2 * v.cg_above_roll_axis_m;
        let x = m.lu().solve(&f).unwrap();
        let run = simulate(&c, left_front_step(h), [0.0; STATES], 12.0).unwrap();
        let last = run.states.last().unwrap();
        let eq = static_equilibrium(&c, &left_front_step(h)(20.0));
        for (k, j) in [Z, PHI, THETA].iter().enumerate() {
            // Newton on an exactly linear system: round-off only.
            assert!(
                (eq[*j] - x[k]).abs() < 1e-9 * x[k].abs().max(1e-3),
                "{j}: {} vs {}",
                eq[*j],
                x[k]
            );
            // After 12 s the slowest body mode (ζω ≈ 1.2 1/s) has decayed by e^-14.
            assert!(
                (last[*j] - x[k]).abs() < 1e-5 * x[k].abs().max(1e-3),
                "{j}: {} vs {}",
                last[*j],
                x[k]
            );
        }
    }

    #[test]
    fn his_roll_stiffness_matches_the_closed_form() {
        // Body rolled by φ over fixed wheels: s_i = -y_i φ; circuit a's chambers take in
        // G φ, G = (A_T + A_B) t. Incompressible: the gas volume grows by that, so
        // Δp_a = -Δp_b = -G φ/C_g with C_g = V_s/(n P_s), and the moment is -K φ with
        // K = 2 G²/C_g = 2 (A_T + A_B)² t² n P_s / V_s, V_s = V_0 (p_0/P_s)^(1/n).
        // Compressible, at rest: the line and the gas share the volume at one pressure
        // (compliances in parallel), Δp = -G φ/(C_g + C_L), K = 2 G²/(C_g + C_L).
        let ps = 1.0e6;
        let v = DEFAULT_VEHICLE;
        let n = v.polytropic_index;
        let vs =
            v.accumulator_volume_m3 * (NOMINAL_DESIGN.accumulator_precharge_pa / ps).powf(1.0 / n);
        let g = (v.cylinder_bore_area_m2 + v.cylinder_annulus_area_m2) * v.track_m;
        let c_gas = vs / (n * ps);
        let c_line = v.line_volume_m3 / v.oil_bulk_modulus_pa;
        let phi = 1e-5;
        // Gas law curvature at a 1e-5 rad roll: relative error ~ (n+1)/2 ΔV/V_s ≈ 1e-4.
        let rigid = rigid_car(NOMINAL_DESIGN, Configuration::His, ps);
        let s: [f64; 4] = std::array::from_fn(|i| -rigid.y[i] * phi);
        let h = rigid.hydraulics(&s, &[0.0; 4], &[0.0; HYDRAULIC_STATES]);
        let moment: f64 = (0..4).map(|i| h.force_n[i] * rigid.y[i]).sum();
        let k_rigid = 2.0 * g * g / c_gas;
        assert!(
            (-moment / phi / k_rigid - 1.0).abs() < 1e-3,
            "{} vs {k_rigid}",
            -moment / phi
        );
        // The compressible car at the closed-form hydraulic state: no flow anywhere (every
        // hydraulic rate ~0) and the series-compliance moment.
        let soft = car(NOMINAL_DESIGN, Configuration::His, ps);
        let dp = g * phi / (c_gas + c_line);
        let mut hyd = [0.0; HYDRAULIC_STATES];
        hyd[..4].copy_from_slice(&[
            -dp / PRESSURE_UNIT_PA,
            dp / PRESSURE_UNIT_PA,
            -c_gas * dp / VOLUME_UNIT_M3,
            c_gas * dp / VOLUME_UNIT_M3,
        ]);
        let h = soft.hydraulics(&s, &[0.0; 4], &hyd);
        let moment: f64 = (0..4).map(|i| h.force_n[i] * soft.y[i]).sum();
        let k_soft = 2.0 * g * g / (c_gas + c_line);
        assert!(
            (-moment / phi / k_soft - 1.0).abs() < 1e-3,
            "{} vs {k_soft}",
            -moment / phi
        );
        // Rates relative to the pressure (MPa) and volume (L) scales of the state: the gas law's
        // curvature leaves ~1e-4 of Δp as an imbalance.
        for (k, r) in h.state_rate.iter().enumerate() {
            if k >= 4 {
                assert_eq!(*r, 0.0, "chamber {k}: no vapour");
                continue;
            }
            let scale = if k < 2 {
                dp / PRESSURE_UNIT_PA
            } else {
                c_gas * dp / VOLUME_UNIT_M3
            };
            let tau = if k < 2 {
                soft.r_acc[0] * c_line
            } else {
                soft.r_acc[0] * c_gas
            };
            assert!(r.abs() * tau < 1e-3 * scale, "rate {k}: {r}");
        }
        // Bounce displaces only the rod volume: Δp equal in both circuits, no roll moment.
        let hb = rigid.hydraulics(&[1e-4; 4], &[0.0; 4], &[0.0; HYDRAULIC_STATES]);
        let roll_moment: f64 = (0..4).map(|i| hb.force_n[i] * rigid.y[i]).sum();
        assert!(roll_moment.abs() < 1e-9 * hb.force_n[0].abs());
        assert!((hb.gas_pa[0] - hb.gas_pa[1]).abs() < 1e-9 * ps);
    }

    #[test]
    fn energy_lost_in_a_free_decay_equals_the_energy_dissipated() {
        // No road input: dE/dt = -P (dampers, valves, tyre damping); E(0) - E(T) = ∫P dt.
        for configuration in [
            Configuration::His,
            Configuration::AntiRollBar,
            Configuration::None,
        ] {
            let c = car(open_valves(0.8, 0.7, 200_000.0), configuration, 1.0e6);
            let mut y0 = [0.0; STATES];
            y0[NQ + Z] = 0.2;
            y0[NQ + PHI] = 0.3;
            y0[NQ + THETA] = -0.1;
            y0[NQ + W] = 0.5;
            let run = simulate(&c, |_| Inputs::default(), y0, 2.0).unwrap();
            let e0 = c.energy_j(&run.states[0]);
            let e1 = c.energy_j(run.states.last().unwrap());
            let dt = DEFAULT_VEHICLE.time_step_s;
            let p: Vec<f64> = run.states.iter().map(|s| c.dissipation_w(s)).collect();
            let dissipated: f64 = p.windows(2).map(|w| 0.5 * (w[0] + w[1]) * dt).sum();
            // Trapezoid rule on 1 ms samples of the 13 Hz wheel-hop dissipation: relative error
            // ≈ (ω dt)²/12 ≈ 6e-4 of that part; RK4's O(dt⁴) is far below.
            let rel = (e0 - e1 - dissipated).abs() / e0;
            assert!(rel < 1e-3, "{configuration:?}: {e0} {e1} {dissipated}");
            assert!(e1 < 0.05 * e0, "{configuration:?} decays");
        }
    }

    /// Every response of `a` within `tol` of `b`'s, relative to `b` (floored at 1e-6 for the
    /// responses that are zero by symmetry).
    fn assert_responses_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
        assert_eq!(a.len(), b.len());
        for k in 0..a.len() {
            let scale = b[k].abs().max(1e-6);
            assert!(
                (a[k] - b[k]).abs() / scale < tol,
                "{what}: response {k}: {} vs {}",
                a[k],
                b[k]
            );
        }
    }

    #[test]
    fn tightening_the_tolerance_leaves_the_step_responses_converged() {
        // The default method (DP54 at rtol 1e-6) against DP54 at 1e-9 and the stiff method at
        // 1e-8, on the same 1 ms output grid: every response within 2e-3 relative (peaks and
        // decrements are read from the same samples, so the difference is the integration's).
        let c = car(open_valves(0.8, 0.8, 250_000.0), Configuration::His, 1.0e6);
        assert!(matches!(c.method(), Method::DormandPrince54 { .. }));
        let max_step_s = 0.05;
        let base = step_responses(&c, 0.1, 4.0).unwrap();
        for m in [
            Method::DormandPrince54 {
                rtol: 1e-9,
                atol: 1e-12,
                max_step_s,
            },
            Method::Stiff {
                rtol: 1e-8,
                atol: 1e-11,
                max_step_s,
            },
        ] {
            let fine = step_responses_with(&c, &m, 0.1, 4.0).unwrap();
            assert_responses_close(&base, &fine, 2e-3, &format!("{m:?}"));
        }
    }

    #[test]
    fn the_integrator_is_chosen_by_the_hydraulic_rate_and_each_choice_takes_fewer_steps() {
        // At the default 1 L and 0.5 GPa the hydraulics are slow (rate 250 1/s) and DP54
        // takes fewer steps than the stiff method; with a 1e12 Pa bulk modulus (the
        // incompressible limit) the line node relaxes in ~1e-6 s, DP54 is held by stability and
        // the L-stable stiff method takes far fewer steps.
        let design = open_valves(0.6, 0.6, 500_000.0);
        let steps = |beta: f64, m: &dyn Fn(&Car) -> Method| {
            let v = Vehicle {
                oil_bulk_modulus_pa: beta,
                ..DEFAULT_VEHICLE
            };
            let c = Car::new(v, design, Configuration::His, 1e6, 0.0);
            let run = simulate_with(&c, &m(&c), left_front_step(0.1), [0.0; STATES], 1.0).unwrap();
            (
                c.method(),
                run.stats.steps_accepted + run.stats.steps_rejected,
            )
        };
        let tol = |stiff: bool| {
            move |c: &Car| {
                let max_step_s = 50.0 * c.vehicle.time_step_s;
                let (rtol, atol) = (RELATIVE_TOLERANCE, ABSOLUTE_TOLERANCE);
                if stiff {
                    Method::Stiff {
                        rtol,
                        atol,
                        max_step_s,
                    }
                } else {
                    Method::DormandPrince54 {
                        rtol,
                        atol,
                        max_step_s,
                    }
                }
            }
        };
        let (soft_choice, soft_dp) = steps(5e8, &tol(false));
        let (_, soft_stiff) = steps(5e8, &tol(true));
        assert!(matches!(soft_choice, Method::DormandPrince54 { .. }));
        assert!(soft_dp < soft_stiff, "{soft_dp} vs {soft_stiff}");
        let (hard_choice, hard_dp) = steps(1e12, &tol(false));
        let (_, hard_stiff) = steps(1e12, &tol(true));
        assert!(matches!(hard_choice, Method::Stiff { .. }));
        assert!(10 * hard_stiff < hard_dp, "{hard_stiff} vs {hard_dp}");
    }

    #[test]
    fn the_stiffest_allowed_lines_still_integrate() {
        // Near the corner of the allowed vehicle data: C_L = 3e-16 m³/Pa, just above 1e-6 of the
        // gas's 2.2e-10 (line time constant ~1e-6 s), is integrated by the L-stable method and
        // lands within 1e-3 of the incompressible responses (as the limit test); 1e-9 m³ at
        // 1e12 Pa (C_L = 1e-21) is below the threshold and is the incompressible model itself.
        let design = open_valves(0.6, 0.6, 500_000.0);
        let rigid = step_responses(&rigid_car(design, Configuration::His, 1e6), 0.1, 4.0).unwrap();
        for (volume, compressible) in [(3e-4, true), (1e-9, false)] {
            let v = Vehicle {
                line_volume_m3: volume,
                oil_bulk_modulus_pa: 1e12,
                ..DEFAULT_VEHICLE
            };
            let c = Car::new(v, design, Configuration::His, 1e6, 0.0);
            assert_eq!(c.compressible(), compressible);
            assert_eq!(matches!(c.method(), Method::Stiff { .. }), compressible);
            let a = step_responses(&c, 0.1, 4.0).unwrap();
            assert_responses_close(&a, &rigid, 1e-3, &format!("{volume}"));
        }
    }

    /// Integrates the hydraulic states alone (RK4 at 0.1 ms) with the struts at rest apart from
    /// wheel 0, compressed at `-speed` (drawing) until `t1_s` and at `speed` after it, holding
    /// the states `held` at zero; the samples' times and hydraulic states. Two integrations, so
    /// that no RK4 stage straddles the reversal.
    fn hydraulics_only(
        car: &Car,
        speed: f64,
        t1_s: f64,
        held: &[usize],
        t_end_s: f64,
    ) -> Vec<(f64, Hydraulics)> {
        let dt = 1e-4;
        let mut out = Vec::new();
        let mut y0 = vec![0.0; HYDRAULIC_STATES];
        for (rate, t0, t1) in [(-speed, 0.0, t1_s), (speed, t1_s, t_end_s)] {
            let rhs = |_t: f64, y: &[f64], dy: &mut [f64]| {
                let h = car.hydraulics(&[0.0; 4], &[rate, 0.0, 0.0, 0.0], y);
                dy.copy_from_slice(&h.state_rate);
                for &k in held {
                    dy[k] = 0.0;
                }
            };
            let traj = integrate(&Method::Rk4 { step_s: dt }, rhs, t0, &y0, t1, dt).unwrap();
            for (k, &t) in traj.times_s.iter().enumerate() {
                let h = car.hydraulics(&[0.0; 4], &[rate, 0.0, 0.0, 0.0], traj.state(k));
                out.push((t, h));
            }
            y0 = traj.state(traj.times_s.len() - 1).to_vec();
        }
        out
    }

    #[test]
    fn a_piston_drawing_oil_from_a_shut_line_cavitates_at_the_floor_and_refills_before_rising() {
        // Closed form: one top chamber (valve resistance 0: the chamber is the line) draws oil
        // at Q = A_T v from its line of compliance C = V_L/β at P_s, the accumulator valve shut.
        // The pressure falls as P_s - Q t / C until the floor at t* = C (P_s - floor) / Q; then
        // the oil stays at the floor and vapour grows as Q (t - t*). Pushed back at Q from t1,
        // the vapour is refilled at 2 t1 - t*, and only then does the pressure rise, at Q / C.
        let ps = 1.0e6;
        let floor = CAVITATION_PRESSURE_PA;
        let mut car = car(NOMINAL_DESIGN, Configuration::His, ps);
        car.r_acc = [1e300; 2];
        car.r_top = [0.0; 4];
        car.r_bottom = [0.0; 4];
        let c = car.line_compliance_m3_per_pa;
        let speed = 0.2;
        let q = car.vehicle.cylinder_bore_area_m2 * speed;
        let t_star = c * (ps - floor) / q;
        let t1 = 0.05;
        let refilled = 2.0 * t1 - t_star;
        // Until 0.11 s: wheel 0's annulus, in circuit b, draws that line back below P_s after
        // t1 and would reach the floor itself at 2 t1 + C P_s/(A_B v) ≈ 0.12 s.
        assert!(t_star < t1 && refilled < 0.1, "t* = {t_star}");
        let dt = 1e-4;
        let mut floored = 0;
        for (t, h) in hydraulics_only(&car, speed, t1, &[], 0.11) {
            let drawn = q * if t <= t1 { t } else { 2.0 * t1 - t };
            let want_p = (ps - drawn / c).max(floor);
            let want_vapour = (drawn - c * (ps - floor)).max(0.0);
            // The rates are constant between switches, so RK4 is exact up to rounding.
            assert!(
                (h.line_pa[0] - want_p).abs() < 1e-6 * ps,
                "t = {t}: {} vs {want_p}",
                h.line_pa[0]
            );
            assert!(
                (h.vapour_m3[0] - want_vapour).abs() < 1e-9 * q,
                "t = {t}: vapour {} vs {want_vapour}",
                h.vapour_m3[0]
            );
            // The chamber is the line, so its pressure and force follow the floored line.
            assert_eq!(h.chamber_pa[0][0], h.line_pa[0]);
            if t > t_star + dt && t < refilled - dt {
                assert!(h.cavitating, "t = {t}");
                floored += 1;
            } else if t < t_star - dt || t > refilled + dt {
                assert!(!h.cavitating, "t = {t}");
            }
        }
        assert!(floored > 100, "{floored} samples at the floor");
    }

    #[test]
    fn a_chamber_whose_valve_cannot_feed_its_piston_holds_vapour_until_the_piston_returns() {
        // Closed form: the line held at P_s, the top chamber of wheel 0 behind a valve R with
        // R Q = 2 (P_s - floor) for its piston's draw Q. The chamber stands at the floor, the
        // valve passes (P_s - floor)/R = Q/2 and vapour grows at Q/2 up to Q t1/2. Pushed back
        // at Q from t1, the valve still feeds Q/2 in while the piston takes Q of volume, so the
        // vapour shrinks at 3Q/2 and is gone at t1 + t1/3; then the chamber stands at P_s + R Q.
        let ps = 1.0e6;
        let floor = CAVITATION_PRESSURE_PA;
        let mut car = car(NOMINAL_DESIGN, Configuration::His, ps);
        let speed = 0.2;
        let q = car.vehicle.cylinder_bore_area_m2 * speed;
        let r = 2.0 * (ps - floor) / q;
        car.r_top[0] = r;
        let t1 = 0.03;
        let refilled = t1 + t1 / 3.0;
        let held: Vec<usize> = (0..HYDRAULIC_STATES).filter(|&k| k != VC - PL).collect();
        let dt = 1e-4;
        for (t, h) in hydraulics_only(&car, speed, t1, &held, 0.06) {
            let want_vapour = if t <= t1 {
                0.5 * q * t
            } else {
                (0.5 * q * t1 - 1.5 * q * (t - t1)).max(0.0)
            };
            // Piecewise-constant rates: RK4 is exact but for the step holding the refill,
            // which can end up to 1.5 Q dt away.
            assert!(
                (h.vapour_m3[0] - want_vapour).abs() < 1.5 * q * dt,
                "t = {t}: vapour {} vs {want_vapour}",
                h.vapour_m3[0]
            );
            assert_eq!(h.line_pa[0], ps);
            let p = h.chamber_pa[0][0];
            if t < refilled - dt {
                assert_eq!(p, floor, "t = {t}");
                // The force sees the floor: A_T (floor - P_s), not the tension -R Q would give.
                let at = car.vehicle.cylinder_bore_area_m2;
                let ab = car.vehicle.cylinder_annulus_area_m2;
                let bottom = h.chamber_pa[0][1] - ps;
                assert!((h.force_n[0] - (at * (floor - ps) - ab * bottom)).abs() < 1e-9 * at * ps);
            } else if t > refilled + dt {
                assert!((p - (ps + r * q)).abs() < 1e-9 * ps, "t = {t}: {p}");
            }
        }
    }

    #[test]
    fn an_incompressible_circuit_floors_its_line_as_the_compressible_one_does() {
        // The incompressible line's pressure is the root of P - p_g - R_acc Q_c(P) = 0 with the
        // chambers' valve flows; checked against bisection of the same equation, for chambers
        // on either side of their floor, and with the line itself below it.
        let ch = |q_piston: f64, r: f64| Chamber {
            q_piston,
            r,
            surplus_m3: 0.0,
            floor_pa: CAVITATION_PRESSURE_PA,
        };
        let cases = [
            (1.0e6, 1e8, vec![ch(-1e-3, 4e8), ch(2e-4, 4e8), ch(-2e-4, 1e9), ch(0.0, 4e8)]),
            (1.0e6, 1e9, vec![ch(-5e-3, 4e8), ch(-5e-3, 4e8), ch(1e-4, 4e8), ch(0.0, 0.0)]),
            (5.0e5, 3e9, vec![ch(-1e-3, 1e9), ch(-1e-4, 1e8), ch(1e-3, 4e8), ch(0.0, 4e8)]),
        ];
        for (gas, r_acc, chambers) in cases {
            let g = |p: f64| p - gas - r_acc * chambers.iter().map(|c| c.flow(p).0).sum::<f64>();
            let (mut lo, mut hi) = (-1e12, 1e12);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if g(mid) > 0.0 { hi = mid } else { lo = mid }
            }
            let p = incompressible_line_pa(gas, r_acc, &chambers);
            assert!((p - lo).abs() < 1e-6 * gas, "{p} vs {lo}");
        }
    }

    #[test]
    fn a_stiff_bulk_modulus_recovers_the_incompressible_model() {
        // β → ∞ makes the line compliance vanish: modes and step responses tend to those of the
        // algebraic (incompressible) formulation. At 1e12 Pa, C_L = 1e-15 m³/Pa against the gas's
        // C_g ≈ 2e-10: a relative effect ~1e-5; tolerance 1e-3 covers the decrement's sampling.
        let design = open_valves(0.6, 0.6, 500_000.0);
        let stiff_oil = Car::new(
            Vehicle {
                oil_bulk_modulus_pa: 1e12,
                ..DEFAULT_VEHICLE
            },
            design,
            Configuration::His,
            1e6,
            0.0,
        );
        let rigid = rigid_car(design, Configuration::His, 1e6);
        let a = step_responses(&stiff_oil, 0.1, 4.0).unwrap();
        let b = step_responses(&rigid, 0.1, 4.0).unwrap();
        assert_responses_close(&a, &b, 1e-3, "beta 1e12");
    }

    #[test]
    fn log_decrement_of_roll_agrees_with_the_linearised_roll_mode() {
        // Left-right symmetry decouples roll from bounce and pitch, so roll's free decay is
        // nearly a single mode (the antisymmetric wheel hop is 10x faster and damped out).
        for configuration in [Configuration::None, Configuration::AntiRollBar] {
            let r = step(NOMINAL_DESIGN, configuration);
            let (f, z, fe, ze) = (r[ROLL_F], r[ROLL_Z], r[11], r[12]);
            assert!(
                (f / fe - 1.0).abs() < 0.05,
                "{configuration:?}: {f} vs {fe}"
            );
            assert!((z - ze).abs() < 0.05, "{configuration:?}: {z} vs {ze}");
        }
        // With the HIS, roll is no longer one mode: the gas relaxing through the accumulator
        // valves adds a real mode, which the decrement of the roll signal mixes in. With the
        // valves closed (60/60) that mode is slow and small and the frequency still agrees.
        let r = step(open_valves(0.6, 0.6, 500_000.0), Configuration::His);
        assert!((r[ROLL_F] / r[11] - 1.0).abs() < 0.05, "{r:?}");
    }

    #[test]
    fn table1_closing_the_accumulator_valves_raises_roll_frequency_and_lowers_its_damping() {
        // Paper 001 Table 1 (cylinder valves at 60 %), accumulator valves 100 → 60 %: roll
        // frequency 3.73 → 4.23 Hz (+13 %), damping 0.27 → 0.07 (-75 %), peak +20 %. The
        // valve's damping has the tyres (and the line oil) in series: past its optimum,
        // closing it stiffens roll and takes damping away. Both the decrement and the
        // linearised roll mode must move that way.
        let open = step(open_valves(0.6, 1.0, 500_000.0), Configuration::His);
        let shut = step(open_valves(0.6, 0.6, 500_000.0), Configuration::His);
        assert!(shut[ROLL_F] > 1.1 * open[ROLL_F], "{open:?} {shut:?}");
        assert!(shut[ROLL_Z] < 0.8 * open[ROLL_Z], "{open:?} {shut:?}");
        assert!(shut[11] > 1.1 * open[11], "{open:?} {shut:?}");
        assert!(shut[12] < 0.8 * open[12], "{open:?} {shut:?}");
        assert!(shut[MAX_ROLL] > 1.05 * open[MAX_ROLL], "{open:?} {shut:?}");
    }

    #[test]
    fn table2_with_the_accumulator_valves_closed_the_cylinder_valves_leave_roll_alone() {
        // Paper 001 Table 2 (accumulator valves at 60 %), cylinder valves 100 → 60 %: roll
        // frequency -0.4 %, damping 0.06 → 0.07. Here within 2 % and 0.02.
        let open = step(open_valves(1.0, 0.6, 500_000.0), Configuration::His);
        let shut = step(open_valves(0.6, 0.6, 500_000.0), Configuration::His);
        assert!(
            (shut[ROLL_F] / open[ROLL_F] - 1.0).abs() < 0.02,
            "{open:?} {shut:?}"
        );
        assert!(
            (shut[ROLL_Z] - open[ROLL_Z]).abs() < 0.02,
            "{open:?} {shut:?}"
        );
    }

    #[test]
    fn table1_accumulator_valves_move_roll_not_pitch_or_bounce() {
        // Paper 001 Table 1 (cylinder valves at 60 %): pitch and bounce change < 3 % as the
        // accumulator valves go from 100 % to 60 %.
        let open = step(open_valves(0.6, 1.0, 500_000.0), Configuration::His);
        let shut = step(open_valves(0.6, 0.6, 500_000.0), Configuration::His);
        for k in [PITCH_F, BOUNCE_F] {
            assert!(
                (shut[k] / open[k] - 1.0).abs() < 0.03,
                "{k}: {} vs {}",
                open[k],
                shut[k]
            );
        }
        // Roll is the mode they move: its damping changes by more than 10 %.
        assert!(
            (shut[ROLL_Z] / open[ROLL_Z] - 1.0).abs() > 0.1,
            "{open:?} {shut:?}"
        );
    }

    #[test]
    fn table3_lower_precharge_stiffens_roll_and_leaves_pitch_and_bounce() {
        // Paper 001 Table 3 (valves open): 500 → 50 kPa raises roll frequency (+62 %) and
        // roll peak, lowers roll damping; pitch and bounce frequencies change < 2 %.
        let high = step(open_valves(1.0, 1.0, 500_000.0), Configuration::His);
        let low = step(open_valves(1.0, 1.0, 50_000.0), Configuration::His);
        assert!(
            low[ROLL_F] > 1.2 * high[ROLL_F],
            "{} vs {}",
            low[ROLL_F],
            high[ROLL_F]
        );
        assert!(low[ROLL_Z] < high[ROLL_Z]);
        for k in [PITCH_F, BOUNCE_F] {
            assert!(
                (low[k] / high[k] - 1.0).abs() < 0.05,
                "{k}: {} vs {}",
                high[k],
                low[k]
            );
        }
    }

    #[test]
    fn table1_the_conventional_car_rolls_slower_than_the_his_car() {
        // Paper 001 Table 1 "Con system": roll 1.40 Hz, well below the HIS car's 3.73 Hz in
        // Table 1's first row (cylinder valves 60 %, accumulator valves open).
        let his = step(open_valves(0.6, 1.0, 500_000.0), Configuration::His);
        let con = step(NOMINAL_DESIGN, Configuration::None);
        assert!(con[ROLL_F] < his[ROLL_F]);
        assert!(con[MAX_ROLL] > 0.0);
    }

    #[test]
    fn slalom_roll_orders_none_above_anti_roll_bar_above_his() {
        // Paper 002 Fig. 10: 0-bar HIS (none) rolls most, then anti-roll bars, then 40-bar HIS.
        let model = HisFullCar::new();
        let info = model.info();
        let veh: Vec<f64> = info.vehicle.iter().map(|d| d.default).collect();
        let mut params: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
        params[4] = 4.0e6;
        let (idx, _) = info.scenario("slalom").unwrap();
        let roll = |config: usize| {
            let mut run = info.default_run(idx);
            run.settings[0] = SettingValue::Choice(config);
            model.simulate(&run, &params, &veh).unwrap()
        };
        let (his, arb, none) = (roll(0), roll(1), roll(2));
        assert!(
            none[0] > arb[0] && arb[0] > his[0],
            "{none:?} {arb:?} {his:?}"
        );
        // Path-derived steering: peak lateral acceleration A (πu/d)² = 7.88 m/s² (0.8 g);
        // the open-loop linear car reaches it within 15 % (tyre lag and understeer estimate).
        let target = 1.15 * (std::f64::consts::PI * (30.0 / 3.6) / 10.0).powi(2);
        for r in [&his, &arb, &none] {
            assert!((r[2] / target - 1.0).abs() < 0.15, "{} vs {target}", r[2]);
        }
    }

    #[test]
    fn the_warning_says_whether_the_oil_stood_at_the_floor_or_went_below_it() {
        // All valves at 60 %, the default 10 cm step: the floor holds the circuits at 1 kPa
        // (the default), tension takes them below zero; gentle valves on a 1 cm step neither.
        let m = HisFullCar::new();
        let info = m.info();
        let veh: Vec<f64> = info.vehicle.iter().map(|d| d.default).collect();
        let mut params: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
        for k in 0..4 {
            params[k] = 0.6;
        }
        let (idx, sc) = info.scenario(STEP).unwrap();
        let at = |name: &str| sc.settings.iter().position(|s| s.name == name).unwrap();
        let warnings = |oil: Oil, height_m: f64, params: &[f64]| {
            let mut run = info.default_run(idx);
            run.settings[at("oil")] = SettingValue::Choice(oil.index());
            run.settings[at("step_height_m")] = SettingValue::Number(height_m);
            let r = m.simulate(&run, params, &veh).unwrap();
            let lowest = info.response_value(&run, &r, "min_circuit_pressure_pa").unwrap();
            (lowest, m.state_warnings(&run, &veh, &r))
        };
        let (p, w) = warnings(Oil::Cavitating, 0.1, &params);
        assert_eq!(p, CAVITATION_PRESSURE_PA);
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].name, "cavitation");
        assert!(w[0].message.contains("stood at the 1 kPa floor"), "{}", w[0].message);
        let (p, w) = warnings(Oil::Tension, 0.1, &params);
        assert!(p < -4.0e6, "{p}");
        assert_eq!(w.len(), 1);
        assert!(w[0].message.contains("cannot exist"), "{}", w[0].message);
        let nominal: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
        let (p, w) = warnings(Oil::Cavitating, 0.01, &nominal);
        assert!(p > 1e5 && w.is_empty(), "{p} {w:?}");
    }

    #[test]
    fn the_model_rejects_a_precharge_above_the_static_pressure_and_bad_arity() {
        let m = HisFullCar::new();
        let info = m.info();
        let veh: Vec<f64> = info.vehicle.iter().map(|d| d.default).collect();
        let mut params: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
        params[4] = 2.0e6; // above the step scenario's 1 MPa
        assert!(matches!(
            m.evaluate(&params, &veh),
            Err(SimError::OutOfRange { ref name, .. }) if name == "accumulator_precharge_pa"
        ));
        assert!(matches!(
            m.evaluate(&params[..8], &veh),
            Err(SimError::Arity { .. })
        ));
        params[4] = 3.0e5;
        for (i, sc) in info.scenarios.iter().enumerate() {
            let out = m.simulate(&info.default_run(i), &params, &veh).unwrap();
            assert_eq!(out.len(), sc.responses.len(), "{}", sc.name);
            assert!(out.iter().all(|x| x.is_finite()), "{}: {out:?}", sc.name);
        }
    }
}
