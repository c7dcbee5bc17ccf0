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

use crate::core::score::{Objectives, Sense, Term};
use crate::core::sim::analysis;
use crate::core::sim::error::SimError;
use crate::core::sim::inputs::{choice, parameters, settings, vehicle_data};
use crate::core::sim::integrate::{Method, integrate_observed_rates};
use crate::core::sim::registry::{
    Model, ModelInfo, ResponseInfo, ScenarioInfo, ScenarioRun, Series, SettingKind, StateWarning,
    Trace, check_inputs, check_run,
};
use crate::core::sim::road::{RoadProfile, Side};
use std::f64::consts::PI;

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

choice! {
    /// Which sprung mass the strut carries (the `load_case` setting).
    pub enum LoadCase {
        /// 4430 kg (Table 1).
        NoLoad = "no-load",
        /// 9430 kg (Table 1).
        FullLoad = "full-load",
    }
}

choice! {
    /// Table 2's bench displacement signals (the `signal` setting), as [`TABLE2_SIGNALS`].
    pub enum Signal {
        /// 2.7 mm at 1 Hz.
        One = "1: 2.7 mm, 1 Hz",
        /// 2.7 mm at 2.5 Hz.
        Two = "2: 2.7 mm, 2.5 Hz",
        /// 2.7 mm at 4.5 Hz.
        Three = "3: 2.7 mm, 4.5 Hz",
        /// 6 mm at 1 Hz.
        Four = "4: 6 mm, 1 Hz",
        /// 15 mm at 1 Hz.
        Five = "5: 15 mm, 1 Hz",
    }
}

impl Signal {
    /// Amplitude (m) and frequency (Hz) of the signal.
    pub fn amplitude_and_frequency(self) -> (f64, f64) {
        TABLE2_SIGNALS[self.index()]
    }
}

/// The `road-step` scenario's name.
const ROAD_STEP: &str = "road-step";
/// The `sine-displacement` scenario's name.
const SINE_DISPLACEMENT: &str = "sine-displacement";
/// The `road-profile` scenario's name.
const ROAD_PROFILE: &str = "road-profile";

settings! {
    /// Settings of the `road-step` scenario.
    pub struct StepSettings {
        /// sprung mass carried: no-load 4430 kg or full-load 9430 kg (Table 1)
        load_case: LoadCase, "", LoadCase::kind(LoadCase::NoLoad);
        /// height of the road step (not in the paper; default 0.02 m, which puts the full-load
        /// peak accelerations in Table 5's range)
        step_height_m: f64, "m", SettingKind::Number {
            default: DEFAULT_STEP_M,
            min_allowed: 0.001,
            max_allowed: 0.3,
        };
        /// time the road takes to reach the step height, half-cosine (not in the paper; 0 =
        /// ideal step)
        step_rise_time_s: f64, "s", SettingKind::Number {
            default: DEFAULT_RISE_S,
            min_allowed: 0.0,
            max_allowed: 2.0,
        };
    }
}

impl StepSettings {
    /// The road step these settings give.
    pub fn step(&self) -> RoadStep {
        RoadStep {
            height_m: self.step_height_m,
            rise_time_s: self.step_rise_time_s,
        }
    }
}

settings! {
    /// Settings of the `sine-displacement` scenario.
    pub struct SineSettings {
        /// Table 2 displacement signal (amplitude, frequency)
        signal: Signal, "", Signal::kind(Signal::One);
        /// sprung mass carried: no-load 4430 kg or full-load 9430 kg (Table 1)
        load_case: LoadCase, "", LoadCase::kind(LoadCase::NoLoad);
    }
}

settings! {
    /// Settings of the `road-profile` scenario.
    pub struct ProfileSettings {
        /// sprung mass carried: no-load 4430 kg or full-load 9430 kg (Table 1)
        load_case: LoadCase, "", LoadCase::kind(LoadCase::NoLoad);
        /// driving speed over the profile (default 5 m/s, 18 km/h)
        speed_m_per_s: f64, "m/s", SettingKind::Number {
            default: DEFAULT_SPEED_M_PER_S,
            min_allowed: 1.0,
            max_allowed: 20.0,
        };
        /// road height against distance under the tyre, linear between points; the tyre starts
        /// on the first point at rest, heights count from the first one (default: 5 m flat, a
        /// 0.1 m high 2 m long half-cosine bump sampled every 0.1 m, flat to 10 m)
        road_profile: Series, "m", SettingKind::Series {
            x: ("distance", "m"),
            y: ("height", "m"),
            x_allowed: (0.0, 10_000.0),
            y_allowed: (-1.0, 1.0),
            max_points: 20_000,
            default: (&DEFAULT_PROFILE_X_M, &DEFAULT_PROFILE_Z_M),
        };
        /// time simulated after the tyre passes the profile's last point (run length = profile
        /// length / speed + this)
        settling_tail_s: f64, "s", SettingKind::Number {
            default: DEFAULT_TAIL_S,
            min_allowed: 0.0,
            max_allowed: 60.0,
        };
    }
}

impl ProfileSettings {
    /// The drive these settings give.
    pub fn drive(&self) -> Result<ProfileDrive, SimError> {
        ProfileDrive::new(
            &self.road_profile.x,
            &self.road_profile.y,
            self.speed_m_per_s,
            self.settling_tail_s,
        )
    }
}

/// A run's scenario with its decoded settings.
#[derive(Debug, Clone, PartialEq)]
pub enum Scenario {
    /// `road-step`.
    RoadStep(StepSettings),
    /// `sine-displacement`.
    SineDisplacement(SineSettings),
    /// `road-profile`.
    RoadProfile(ProfileSettings),
}

impl Scenario {
    /// Decodes `run` by its scenario's name in `info`.
    pub fn of(info: &ModelInfo, run: &ScenarioRun) -> Result<Self, SimError> {
        Ok(match info.scenarios.get(run.scenario).map(|s| s.name) {
            Some(ROAD_STEP) => Self::RoadStep(StepSettings::decode(&run.settings)?),
            Some(SINE_DISPLACEMENT) => Self::SineDisplacement(SineSettings::decode(&run.settings)?),
            Some(ROAD_PROFILE) => Self::RoadProfile(ProfileSettings::decode(&run.settings)?),
            _ => return Err(info.unknown_scenario(run.scenario)),
        })
    }
}

impl LoadCase {
    /// The sprung mass of this case.
    pub fn sprung_mass_kg(self, v: &Vehicle) -> f64 {
        match self {
            Self::NoLoad => v.no_load_sprung_mass_kg,
            Self::FullLoad => v.full_load_sprung_mass_kg,
        }
    }

    /// The paper's five hole diameters for this case (Tables 4 and 5), whose means normalise eq. 17.
    pub fn paper_hole_diameters_m(self) -> [f64; 5] {
        match self {
            Self::NoLoad => [0.0067, 0.0065, 0.0062, 0.0060, 0.0056],
            Self::FullLoad => [0.0062, 0.0056, 0.0053, 0.0050, 0.0045],
        }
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
fn acceleration_rms(a: &[f64], dt_s: f64) -> Result<f64, SimError> {
    let w = crate::core::sim::iso2631::weighted(crate::core::sim::iso2631::Weighting::Wk, a, dt_s)?;
    Ok(crate::core::sim::signal::rms_time(&w, dt_s))
}

/// Default `road-profile` curve, distances: 5 m flat, a 2 m half-cosine bump sampled every
/// 0.1 m, flat to 10 m.
pub static DEFAULT_PROFILE_X_M: [f64; 23] = [
    0.0, 5.0, 5.1, 5.2, 5.3, 5.4, 5.5, 5.6, 5.7, 5.8, 5.9, 6.0, 6.1, 6.2, 6.3, 6.4, 6.5, 6.6, 6.7,
    6.8, 6.9, 7.0, 10.0,
];
/// Default `road-profile` curve, heights: h (1 - cos(2π (x - 5 m)/2 m))/2 with h = 0.1 m on the
/// bump (rounded to the µm), a haul-road bump or spilled-rock ridge.
pub static DEFAULT_PROFILE_Z_M: [f64; 23] = [
    0.0, 0.0, 0.002447, 0.009549, 0.020611, 0.034549, 0.05, 0.065451, 0.079389, 0.090451, 0.097553,
    0.1, 0.097553, 0.090451, 0.079389, 0.065451, 0.05, 0.034549, 0.020611, 0.009549, 0.002447, 0.0,
    0.0,
];
/// Default driving speed over the profile (a loaded haul truck on a bench road: 18 km/h).
pub const DEFAULT_SPEED_M_PER_S: f64 = 5.0;
/// Default time simulated after the tyre leaves the profile's last point: the full-load body
/// mode (1.4 Hz) rings down within the paper's largest setting time, 4.3 s.
pub const DEFAULT_TAIL_S: f64 = 5.0;
/// Most output steps of a `road-profile` run (an hour at 1 ms): the run keeps the acceleration
/// and tyre-force histories (8 bytes a step each) for the ISO 2631 filter and the rms.
pub const MAX_PROFILE_STEPS: usize = 3_600_000;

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

/// The `road-profile` responses, in the scenario's order.
pub fn road_profile_responses(
    v: &Vehicle,
    d: &Design,
    load: LoadCase,
    drive: &ProfileDrive,
) -> Result<Vec<f64>, SimError> {
    let r = road_profile(v, d, load, drive)?;
    let dt = v.time_step_s;
    let peak = r
        .sprung_acceleration_m_per_s2
        .iter()
        .fold(0.0f64, |m, a| m.max(a.abs()));
    let weighted = acceleration_rms(&r.sprung_acceleration_m_per_s2, dt)?;
    let (x_min, x_max) = r.compression_range_m;
    let x_s = r.strut.static_compression_m;
    Ok(vec![
        peak,
        weighted,
        x_max.max(-x_min),
        x_s + x_max,
        x_s + x_min,
        r.rod_force_range_n.1,
        r.rod_force_range_n.0,
        r.tyre_force_range_n.1,
        r.tyre_force_range_n.0,
        crate::core::sim::signal::rms_time(&r.dynamic_tyre_force_n, dt),
    ])
}

/// The Table 3 weight pairs (B on setting time, C on peak acceleration).
pub const WEIGHT_PAIRS: [(f64, f64); 5] =
    [(0.3, 0.7), (0.4, 0.6), (0.5, 0.5), (0.6, 0.4), (0.7, 0.3)];

/// Eq. 17 for one design: s = B T/T̄ + C a/ā, with T̄, ā the means over the compared designs.
pub fn comprehensive_index(
    setting_time_s: f64,
    peak_acceleration_m_per_s2: f64,
    mean_setting_time_s: f64,
    mean_peak_acceleration_m_per_s2: f64,
    weights: (f64, f64),
) -> f64 {
    weights.0 * setting_time_s / mean_setting_time_s
        + weights.1 * peak_acceleration_m_per_s2 / mean_peak_acceleration_m_per_s2
}

/// A Table 2 displacement signal: (amplitude, frequency).
/// Table 2 as extracted shows 2.7 mm only on row 2; the text lists amplitudes 2.7, 6 and 15 mm
/// and frequencies 1, 2.5 and 4.5 Hz, so rows 1-3 share the merged 2.7 mm cell.
pub const TABLE2_SIGNALS: [(f64, f64); 5] = [
    (0.0027, 1.0),
    (0.0027, 2.5),
    (0.0027, 4.5),
    (0.006, 1.0),
    (0.015, 1.0),
];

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

/// The road-step responses, in the scenario's order.
pub fn road_step_responses(
    v: &Vehicle,
    d: &Design,
    load: LoadCase,
    step: RoadStep,
) -> Result<Vec<f64>, SimError> {
    let run = road_step(v, d, load, step)?;
    let [settle, peak, weighted] = step_metrics(&run, v.time_step_s)?;
    // Eq. 17's normalisation: the means over the designs the paper compares for this load case
    // (Tables 4, 5), each run with this sample's other parameters.
    let mut sum_t = 0.0;
    let mut sum_a = 0.0;
    for hole in load.paper_hole_diameters_m() {
        let reference = Design {
            damping_hole_diameter_m: hole,
            ..*d
        };
        let m = step_metrics(&road_step(v, &reference, load, step)?, v.time_step_s)?;
        sum_t += m[0];
        sum_a += m[1];
    }
    let (mean_t, mean_a) = (sum_t / 5.0, sum_a / 5.0);
    let mut out = vec![settle, peak, weighted];
    out.extend(
        WEIGHT_PAIRS
            .iter()
            .map(|&w| comprehensive_index(settle, peak, mean_t, mean_a, w)),
    );
    let strut = run.strut.expect("road_step sets the strut");
    let max_compression = run
        .compression_m
        .iter()
        .fold(f64::NEG_INFINITY, |m, &x| m.max(x));
    out.push(strut.static_compression_m + max_compression);
    out.push(strut.static_compression_m);
    Ok(out)
}

impl Model for QuarterCarHp {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// `tyre_lift_off` when the smallest tyre force is 0 (the tyre left the road), and
    /// `strut_at_stop` when the strut went past its stroke onto the compression stop or below
    /// full extension onto the extension stop (the end stops are an assumption: the paper has
    /// none, so responses from there on rest on [`END_STOP_N_PER_M`]).
    fn state_warnings(
        &self,
        run: &ScenarioRun,
        vehicle: &[f64],
        responses: &[f64],
    ) -> Vec<StateWarning> {
        let get = |name: &str| self.info.response_value(run, responses, name);
        let stroke_m = Vehicle::from_slice(vehicle)
            .map_or(PAPER_VEHICLE.cylinder_stroke_m, |v| v.cylinder_stroke_m);
        let mut out = Vec::new();
        if get("min_tyre_force_n").is_some_and(|f| f <= 0.0) {
            out.push(StateWarning {
                name: "tyre_lift_off",
                message: "the tyre force fell to 0 N: the wheel left the road, so for that time \
                          the tyre neither holds the road nor carries load"
                    .into(),
            });
        }
        if let Some(x) = get("max_strut_compression_m").filter(|x| *x > stroke_m) {
            out.push(StateWarning {
                name: "strut_at_stop",
                message: format!(
                    "the strut compressed {:.1} mm, past its {:.0} mm stroke onto the compression \
                     stop (an assumed {:.0} MN/m spring)",
                    x * 1e3,
                    stroke_m * 1e3,
                    END_STOP_N_PER_M / 1e6
                ),
            });
        }
        if let Some(x) = get("min_strut_compression_m").filter(|x| *x < 0.0) {
            out.push(StateWarning {
                name: "strut_at_stop",
                message: format!(
                    "the strut extended {:.1} mm beyond full extension onto the extension stop \
                     (an assumed {:.0} MN/m spring)",
                    -x * 1e3,
                    END_STOP_N_PER_M / 1e6
                ),
            });
        }
        out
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::sim::integrate::integrate_observed;
    use crate::core::sim::registry::SettingValue;

    #[test]
    fn every_scenario_decodes_its_default_run_into_its_own_variant() {
        let m = QuarterCarHp::new();
        let names: Vec<&str> = m.info.scenarios.iter().map(|s| s.name).collect();
        assert_eq!(names, [ROAD_STEP, SINE_DISPLACEMENT, ROAD_PROFILE]);
        for (i, name) in names.iter().enumerate() {
            let sc = Scenario::of(&m.info, &m.info.default_run(i)).unwrap();
            let variant = match &sc {
                Scenario::RoadStep(s) => {
                    assert_eq!(s.step(), DEFAULT_STEP);
                    ROAD_STEP
                }
                Scenario::SineDisplacement(s) => {
                    assert_eq!(s.signal.amplitude_and_frequency(), TABLE2_SIGNALS[0]);
                    SINE_DISPLACEMENT
                }
                Scenario::RoadProfile(s) => {
                    assert_eq!(s.road_profile.x, DEFAULT_PROFILE_X_M);
                    ROAD_PROFILE
                }
            };
            assert_eq!(variant, *name);
        }
        // The sine scenario's first setting is the signal, the others' the load case: the
        // fourth signal is decoded as the signal, not as a load case.
        let mut run = m.info.default_run(1);
        run.settings[0] = SettingValue::Choice(3);
        run.settings[1] = SettingValue::Choice(1);
        let Scenario::SineDisplacement(s) = Scenario::of(&m.info, &run).unwrap() else {
            panic!("scenario 1 is {SINE_DISPLACEMENT}");
        };
        assert_eq!((s.signal, s.load_case), (Signal::Four, LoadCase::FullLoad));
        assert_eq!(Signal::ALL.len(), TABLE2_SIGNALS.len());
        assert!(Scenario::of(&m.info, &ScenarioRun { scenario: 3, settings: vec![] }).is_err());
    }

    fn strut(load: LoadCase, v: &Vehicle, d: &Design) -> Strut {
        Strut::new(v, d, load.sprung_mass_kg(v) * GRAVITY_M_PER_S2).unwrap()
    }

    /// Vehicle without dissipation other than the orifices (for the energy balance).
    fn frictionless() -> Vehicle {
        Vehicle {
            kinetic_friction_n: 0.0,
            static_friction_n: 0.0,
            tyre_damping_n_s_per_m: 0.0,
            ..PAPER_VEHICLE
        }
    }

    #[test]
    fn static_state_carries_the_load_at_the_isothermal_charge_volume() {
        for load in [LoadCase::NoLoad, LoadCase::FullLoad] {
            let v = PAPER_VEHICLE;
            let s = strut(load, &v, &PAPER_DESIGN);
            let mg = load.sprung_mass_kg(&v) * GRAVITY_M_PER_S2;
            // (p_s - p_atm) A_r = m g; Boyle: p_s V_s = p_pre V_acc (absolute pressures).
            assert!((s.static_force_n() / mg - 1.0).abs() < 1e-12);
            let p_pre = ATMOSPHERIC_PA + PAPER_DESIGN.precharge_pressure_pa;
            assert!(
                (s.static_pressure_pa * s.static_gas_volume_m3
                    / (p_pre * PAPER_DESIGN.accumulator_volume_m3)
                    - 1.0)
                    .abs()
                    < 1e-12
            );
            // At rest at x = 0 the rod force is the static force and the gas pressure p_s.
            let (f, p1) = s.rod_force_n(0.0, 0.0, 2.0 * s.static_pressure_pa).unwrap();
            assert!((p1 / s.static_pressure_pa - 1.0).abs() < 1e-10);
            assert!((f / mg - 1.0).abs() < 1e-9);
        }
        // No-load static pressure 2.46 MPa gauge (= 4430 kg g / A_r, A_r = π 0.15²/4), compression
        // ≈ V_acc (1 - p_pre/p_s)/A_r = 116.4 mm plus 0.8 mm of oil compression (by hand).
        let s = strut(LoadCase::NoLoad, &PAPER_VEHICLE, &PAPER_DESIGN);
        assert!(((s.static_pressure_pa - ATMOSPHERIC_PA) / 2.4584e6 - 1.0).abs() < 1e-3);
        assert!(
            (s.static_compression_m - 0.1172).abs() < 5e-4,
            "{}",
            s.static_compression_m
        );
    }

    #[test]
    fn a_quarter_car_left_at_static_equilibrium_stays_there() {
        let r = quarter_car(
            &PAPER_VEHICLE,
            &PAPER_DESIGN,
            LoadCase::FullLoad,
            RoadStep::FLAT,
            [0.0; STATES],
            &ROAD_STEP_METHOD,
        )
        .unwrap();
        let drift = r
            .compression_m
            .iter()
            .chain(&r.sprung_acceleration_m_per_s2)
            .fold(0.0f64, |m, x| m.max(x.abs()));
        // Newton solves p1 to 1e-12 relative: forces balance to ~1e-12 of the load.
        assert!(drift < 1e-8, "drift {drift}");
    }

    #[test]
    fn gas_stiffness_matches_eq15_closed_form_and_the_force_derivative() {
        // Eq. 15 with the oil compliance negligible (K = 1e11, δ = 0):
        // k(x) = γ p_s V_s^γ A_r² / (V_s - A_r x)^(γ+1).
        let v = Vehicle {
            oil_bulk_modulus_pa: 1e11,
            ..PAPER_VEHICLE
        };
        for load in [LoadCase::NoLoad, LoadCase::FullLoad] {
            let s = strut(load, &v, &PAPER_DESIGN);
            for x in [-0.05, 0.0, 0.03] {
                let g = s.gamma;
                let closed = g
                    * s.static_pressure_pa
                    * s.static_gas_volume_m3.powf(g)
                    * s.rod_area_m2.powi(2)
                    / (s.static_gas_volume_m3 - s.rod_area_m2 * x).powf(g + 1.0);
                let k = s.gas_stiffness_n_per_m(x);
                // The residual oil compliance V10/K = 2e-13 m³/Pa against the gas's V/(γp)
                // (≥ 2.5e-10 at 30 mm full load): up to 1.3e-3 relative.
                assert!((k / closed - 1.0).abs() < 3e-3, "x {x}: {k} vs {closed}");
                let h = 1e-5;
                let fd = (s.rod_force_n(x + h, 0.0, s.static_pressure_pa).unwrap().0
                    - s.rod_force_n(x - h, 0.0, s.static_pressure_pa).unwrap().0)
                    / (2.0 * h);
                // Central difference: error ~ h² k''/6, below 1e-7 relative here.
                assert!((fd / k - 1.0).abs() < 1e-6, "x {x}: {fd} vs {k}");
            }
        }
        // With K = 1 GPa the series compliance softens the spring: k = A_r²/(V/(γp) + V10/K).
        let s = strut(LoadCase::NoLoad, &PAPER_VEHICLE, &PAPER_DESIGN);
        let gas_only =
            s.rod_area_m2.powi(2) * s.gamma * s.static_pressure_pa / s.static_gas_volume_m3;
        let series = 1.0 / (1.0 / gas_only + s.oil_compliance_m3_per_pa / s.rod_area_m2.powi(2));
        assert!((s.gas_stiffness_n_per_m(0.0) / series - 1.0).abs() < 1e-9);
    }

    #[test]
    fn orifice_law_is_quadratic_and_the_check_valve_softens_compression() {
        let s = strut(LoadCase::NoLoad, &PAPER_VEHICLE, &PAPER_DESIGN);
        let q = 1e-3;
        assert!((s.orifice_drop_pa(2.0 * q) / s.orifice_drop_pa(q) - 4.0).abs() < 1e-12);
        assert!((s.orifice_flow_m3_per_s(s.orifice_drop_pa(-q)) / -q - 1.0).abs() < 1e-12);
        // Check valve of the hole's diameter: twice the area in compression, a quarter of the drop.
        assert!((s.orifice_drop_pa(-q) / s.orifice_drop_pa(q) + 4.0).abs() < 1e-12);
        // Δp = ρ Q² / (2 (n C A)²) by hand: 850 · 1e-6 / (2 · (2 · 0.62 · π 0.0053²/4)²).
        let a = 2.0 * 0.62 * PI / 4.0 * 0.0053f64.powi(2);
        assert!((s.orifice_drop_pa(-q) + 850.0 * q * q / (2.0 * a * a)).abs() < 1e-6);
    }

    #[test]
    fn free_decay_loses_exactly_the_energy_the_orifices_dissipate() {
        // No friction, no tyre damping: E = ½m_s ż_s² + ½m_u ż_u² + U_gas(x) + ½k_t z_u², and
        // E(0) - E(T) = ∫ (F - F_k(x)) ẋ dt, with
        // U_gas = (p V_g - p_s V_s)/(γ-1) + c (p² - p_s²)/2 - p_s A_r x.
        let v = Vehicle {
            time_step_s: 1e-4,
            duration_s: 3.0,
            ..frictionless()
        };
        let load = LoadCase::NoLoad;
        let s = strut(load, &v, &PAPER_DESIGN);
        let ms = load.sprung_mass_kg(&v);
        let r = quarter_car(
            &v,
            &PAPER_DESIGN,
            load,
            RoadStep::FLAT,
            [0.04, 0.0, 0.0, 0.0],
            &Method::Rk4 {
                step_s: v.time_step_s,
            },
        )
        .unwrap();
        let energy = |i: usize| {
            let x = r.compression_m[i];
            let p = s.gas_pressure_pa(x, s.static_pressure_pa).unwrap();
            let vg = s.static_gas_volume_m3 * (s.static_pressure_pa / p).powf(1.0 / s.gamma);
            let c = s.oil_compliance_m3_per_pa;
            let u = (p * vg - s.static_pressure_pa * s.static_gas_volume_m3) / (s.gamma - 1.0)
                + 0.5 * c * (p * p - s.static_pressure_pa.powi(2))
                - s.static_pressure_pa * s.rod_area_m2 * x;
            0.5 * ms * r.sprung_speed_m_per_s[i].powi(2)
                + 0.5 * v.unsprung_mass_kg * r.unsprung_speed_m_per_s[i].powi(2)
                + u
                + 0.5 * v.tyre_stiffness_n_per_m * r.unsprung_displacement_m[i].powi(2)
        };
        let power: Vec<f64> = (0..r.times_s.len())
            .map(|i| {
                let x = r.compression_m[i];
                let xd = r.unsprung_speed_m_per_s[i] - r.sprung_speed_m_per_s[i];
                let elastic =
                    s.rod_force_n(x, 0.0, s.static_pressure_pa).unwrap().0 - s.static_force_n();
                (r.rod_force_n[i] - elastic) * xd
            })
            .collect();
        let dissipated: f64 = power
            .windows(2)
            .map(|w| 0.5 * (w[0] + w[1]) * v.time_step_s)
            .sum();
        let e0 = energy(0);
        let lost = e0 - energy(r.times_s.len() - 1);
        assert!(
            lost > 0.5 * e0,
            "the orifices must take most of it: {lost} of {e0}"
        );
        // Trapezoid rule at 0.1 ms on a power with kinks at the check valve's switching.
        assert!(
            (dissipated / lost - 1.0).abs() < 1e-3,
            "{dissipated} vs {lost}"
        );
    }

    #[test]
    fn halving_the_step_from_1ms_barely_moves_the_responses() {
        let run = |dt: f64| {
            road_step_responses(
                &Vehicle {
                    time_step_s: dt,
                    ..PAPER_VEHICLE
                },
                &PAPER_DESIGN,
                LoadCase::FullLoad,
                DEFAULT_STEP,
            )
            .unwrap()
        };
        let (r1, r2) = (run(1e-3), run(5e-4));
        // Setting time is read on the output grid: it can move by about one step (1 ms).
        assert!((r1[0] - r2[0]).abs() <= 2.5e-3, "{} vs {}", r1[0], r2[0]);
        for k in 1..r1.len() {
            let rel = (r1[k] - r2[k]).abs() / r2[k].abs();
            assert!(rel < 1e-2, "response {k}: {} vs {} ({rel})", r1[k], r2[k]);
        }
    }

    #[test]
    fn the_trajectory_converges_as_the_step_shrinks() {
        let at = |dt: f64| {
            let v = Vehicle {
                time_step_s: dt,
                duration_s: 2.0,
                ..PAPER_VEHICLE
            };
            // RK4 at the output step, as road-profile integrates the same quarter car.
            let rk4 = Method::Rk4 { step_s: dt };
            let r = quarter_car(
                &v,
                &PAPER_DESIGN,
                LoadCase::FullLoad,
                DEFAULT_STEP,
                [0.0; STATES],
                &rk4,
            )
            .unwrap();
            *r.sprung_speed_m_per_s.last().unwrap()
        };
        let (a, b, c) = (at(2e-3), at(1e-3), at(5e-4));
        let ratio = (a - b).abs() / (b - c).abs();
        println!("ratio {ratio}: {a} {b} {c}");
        // RK4 gives 16 on smooth problems; the switches of the right-hand side (check valve
        // opening, cavitation floor) lower the observed order, so ask only that the
        // difference shrinks on halving and is small at the paper's 1 ms.
        assert!(ratio > 1.3, "ratio {ratio}: {a} {b} {c}");
        assert!((b - c).abs() < 5e-3 * c.abs().max(1e-3), "{b} vs {c}");
    }

    #[test]
    fn the_road_step_integrator_agrees_with_a_fine_rk4() {
        // DP54 on the 1 ms grid against RK4 at 0.1 ms (ten steps per output) on the same grid:
        // the setting time, peak and weighted acceleration of both load cases at the paper's
        // design and at the smallest and largest holes of Tables 4-5, and the largest
        // compression. Measured: within 9e-7 relative (RK4 at 1 ms: 2e-5 on the setting time).
        let fine = Method::Rk4 {
            step_s: PAPER_VEHICLE.time_step_s / 10.0,
        };
        for load in [LoadCase::NoLoad, LoadCase::FullLoad] {
            for hole in [PAPER_DESIGN.damping_hole_diameter_m, 0.0045, 0.0067] {
                let d = Design {
                    damping_hole_diameter_m: hole,
                    ..PAPER_DESIGN
                };
                let a = road_step(&PAPER_VEHICLE, &d, load, DEFAULT_STEP).unwrap();
                let b = quarter_car(&PAPER_VEHICLE, &d, load, DEFAULT_STEP, [0.0; STATES], &fine)
                    .unwrap();
                let dt = PAPER_VEHICLE.time_step_s;
                let (ma, mb) = (step_metrics(&a, dt).unwrap(), step_metrics(&b, dt).unwrap());
                let largest = |r: &StepRun| r.compression_m.iter().fold(f64::MIN, |m, &x| m.max(x));
                for (k, (x, y)) in ma.iter().zip(&mb).chain([(&largest(&a), &largest(&b))]).enumerate() {
                    let rel = (x - y).abs() / y.abs();
                    println!("{load:?} hole {hole}: metric {k} {x} vs {y} ({rel:.1e})");
                    assert!(rel < 2e-6, "{load:?} hole {hole}: metric {k} {x} vs {y}");
                }
            }
        }
    }

    /// Rod force on the bench with the annulus compressible: p2 a state,
    /// dp2/dt = K/V2 (Q(p1 - p2) - A2 ẋ), V2 = A2 (x_s + x + 20 mm), laminar below 1 kPa.
    fn compressible_bench(s: &Strut, k_oil: f64, amplitude: f64, freq: f64) -> Vec<(f64, f64)> {
        let w = 2.0 * PI * freq;
        let dt = 1e-5;
        let period = 1.0 / freq;
        let steps = (2.0 * period / dt).round() as usize;
        let p_cr = 1e3;
        let flow = |dp: f64| {
            if dp.abs() < p_cr {
                s.orifice_flow_m3_per_s(p_cr.copysign(dp)) * dp.abs() / p_cr
            } else {
                s.orifice_flow_m3_per_s(dp)
            }
        };
        let p1_at = |t: f64| {
            s.gas_pressure_pa(amplitude * (w * t).sin(), s.static_pressure_pa)
                .unwrap()
        };
        let f = |t: f64, y: &[f64], d: &mut [f64]| {
            let x = amplitude * (w * t).sin();
            let xd = amplitude * w * (w * t).cos();
            let v2 = s.annulus_area_m2 * (s.static_compression_m + x + 0.02);
            let p2 = y[0].max(VAPOUR_PA);
            d[0] = k_oil / v2 * (flow(p1_at(t) - p2) - s.annulus_area_m2 * xd);
        };
        let mut out = Vec::new();
        let method = Method::Rk4 { step_s: dt };
        let y0 = [s.static_pressure_pa];
        integrate_observed(&method, f, 0.0, &y0, steps as f64 * dt, dt, |t, y| {
            if t >= period {
                let x = amplitude * (w * t).sin();
                let xd = amplitude * w * (w * t).cos();
                let p2 = y[0].max(VAPOUR_PA);
                let force = p1_at(t) * s.bore_area_m2
                    - p2 * s.annulus_area_m2
                    - ATMOSPHERIC_PA * s.rod_area_m2
                    + s.friction_n(xd)
                    - s.static_force_n();
                out.push((x, force));
            }
            Ok(())
        })
        .unwrap();
        out
    }

    #[test]
    fn the_reduced_strut_matches_the_compressible_annulus_model_on_the_bench() {
        let s = strut(LoadCase::NoLoad, &PAPER_VEHICLE, &PAPER_DESIGN);
        for (a, f) in [TABLE2_SIGNALS[2], TABLE2_SIGNALS[4]] {
            let full = compressible_bench(&s, PAPER_VEHICLE.oil_bulk_modulus_pa, a, f);
            let (x, reduced) =
                bench_loop(&PAPER_VEHICLE, &PAPER_DESIGN, LoadCase::NoLoad, a, f, 2).unwrap();
            let full_max = full.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let full_min = full.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let [max, min, _] = loop_metrics(&x, &reduced);
            println!("{a} {f}: full {full_max} {full_min} reduced {max} {min}");
            // The annulus's hydraulic lag V2/(K dQ/dΔp) is a fraction of a millisecond against
            // periods of 0.2-1 s: its effect on the loop's extremes is well under 5 %.
            assert!(
                (max / full_max - 1.0).abs() < 0.05,
                "max {max} vs {full_max}"
            );
            assert!(
                (min / full_min - 1.0).abs() < 0.05,
                "min {min} vs {full_min}"
            );
        }
    }

    #[test]
    fn eq17_with_mean_normalisation_reproduces_table5_complete_review() {
        // Table 5 (full load): setting time, peak acceleration, complete review; B = 0.7, C = 0.3.
        let rows = [
            (4.318, 1.742, 1.071),
            (3.898, 1.846, 1.013),
            (3.828, 1.854, 1.002),
            (3.528, 1.866, 0.949),
            (3.481, 1.991, 0.960),
        ];
        let mt = rows.iter().map(|r| r.0).sum::<f64>() / 5.0;
        let ma = rows.iter().map(|r| r.1).sum::<f64>() / 5.0;
        for (t, a, s) in rows {
            let ours = comprehensive_index(t, a, mt, ma, WEIGHT_PAIRS[4]);
            // Four rows agree to the paper's rounding (±0.0005 plus its inputs' rounding, 1e-3);
            // the 6.2 mm row gives 1.0742 against the printed 1.071.
            assert!((ours - s).abs() < 4e-3, "{ours} vs {s}");
        }
        // Table 4 (no load) with B = 0.3, C = 0.7: its column sums to 4.953, not k(B + C) = 5,
        // so the paper's sums were over other values; agreement within 0.015.
        let rows = [
            (3.831, 1.197, 0.952),
            (3.617, 1.210, 0.939),
            (3.443, 1.396, 1.013),
            (3.121, 1.454, 1.017),
            (2.354, 1.625, 1.032),
        ];
        let mt = rows.iter().map(|r| r.0).sum::<f64>() / 5.0;
        let ma = rows.iter().map(|r| r.1).sum::<f64>() / 5.0;
        for (t, a, s) in rows {
            let ours = comprehensive_index(t, a, mt, ma, WEIGHT_PAIRS[0]);
            assert!((ours - s).abs() < 0.015, "{ours} vs {s}");
        }
    }

    #[test]
    fn larger_holes_settle_slower_and_peak_lower_as_tables_4_and_5() {
        for load in [LoadCase::NoLoad, LoadCase::FullLoad] {
            let mut holes = load.paper_hole_diameters_m();
            holes.sort_by(f64::total_cmp);
            let r: Vec<Vec<f64>> = holes
                .iter()
                .map(|&h| {
                    let d = Design {
                        damping_hole_diameter_m: h,
                        ..PAPER_DESIGN
                    };
                    road_step_responses(&PAPER_VEHICLE, &d, load, DEFAULT_STEP).unwrap()
                })
                .collect();
            for w in r.windows(2) {
                assert!(
                    w[1][0] > w[0][0],
                    "{load:?}: setting time {} then {}",
                    w[0][0],
                    w[1][0]
                );
                assert!(
                    w[1][1] < w[0][1],
                    "{load:?}: peak {} then {}",
                    w[0][1],
                    w[1][1]
                );
            }
        }
    }

    #[test]
    fn rod_force_grows_with_amplitude_and_frequency_as_fig6() {
        let m = |i: usize| {
            let (a, f) = TABLE2_SIGNALS[i];
            let (x, y) =
                bench_loop(&PAPER_VEHICLE, &PAPER_DESIGN, LoadCase::NoLoad, a, f, 2).unwrap();
            loop_metrics(&x, &y)
        };
        let r: Vec<[f64; 3]> = (0..5).map(m).collect();
        // Same amplitude 2.7 mm: force and loop area grow with frequency (1, 2.5, 4.5 Hz).
        assert!(r[0][0] < r[1][0] && r[1][0] < r[2][0]);
        assert!(r[0][2] < r[1][2] && r[1][2] < r[2][2]);
        // Same frequency 1 Hz: force grows with amplitude (2.7, 6, 15 mm).
        assert!(r[0][0] < r[3][0] && r[3][0] < r[4][0]);
        // Energy is dissipated, never produced.
        assert!(r.iter().all(|m| m[2] > 0.0));
    }

    #[test]
    fn the_model_checks_its_inputs_and_returns_every_response() {
        let m = QuarterCarHp::new();
        let info = m.info();
        let veh: Vec<f64> = info.vehicle.iter().map(|d| d.default).collect();
        let nominal: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
        for i in 0..info.scenarios.len() {
            let out = m.simulate(&info.default_run(i), &nominal, &veh).unwrap();
            assert_eq!(out.len(), info.scenarios[i].responses.len());
            assert!(out.iter().all(|x| x.is_finite()));
            assert!(
                !m.traces(&info.default_run(i), &nominal, &veh)
                    .unwrap()
                    .is_empty()
            );
        }
        // A precharge above the no-load static pressure leaves the strut on its stop.
        let mut p = nominal.clone();
        p[2] = 3.0e6;
        assert!(matches!(
            m.simulate(&info.default_run(0), &p, &veh),
            Err(SimError::OutOfRange { ref name, .. }) if name == "precharge_pressure_pa"
        ));
        assert!(matches!(
            m.simulate(&info.default_run(0), &nominal[..3], &veh),
            Err(SimError::Arity { .. })
        ));
    }

    #[test]
    fn friction_is_eq2_expanded_and_continuous_through_zero_speed() {
        // With static friction: the printed eq. 2, [1 - (F_j - F_d)/F_j · min(|v|, v_s)/v_s] F_j,
        // evaluated by hand, against the expanded form (v_r tiny so tanh is the sign).
        let (fj, fd, vs) = (2500.0, 1800.0, 0.1);
        let v = Vehicle {
            static_friction_n: fj,
            friction_regularisation_speed_m_per_s: 1e-12,
            ..PAPER_VEHICLE
        };
        let s = strut(LoadCase::NoLoad, &v, &PAPER_DESIGN);
        for speed in [0.01, 0.05, 0.1, 0.3] {
            let printed = (1.0 - (fj - fd) / fj * f64::min(speed, vs) / vs) * fj;
            // The two forms are algebraically equal: rounding only.
            assert!(
                (s.friction_n(speed) / printed - 1.0).abs() < 1e-12,
                "{speed}"
            );
            assert!(
                (s.friction_n(-speed) / -printed - 1.0).abs() < 1e-12,
                "{speed}"
            );
        }
        // Defaults (Table 1 gives only F_d; F_j = 0): a viscous band of slope F_d/v_s up to v_s,
        // then F_d, and no jump at zero speed.
        let s = strut(LoadCase::NoLoad, &PAPER_VEHICLE, &PAPER_DESIGN);
        let slope =
            PAPER_VEHICLE.kinetic_friction_n / PAPER_VEHICLE.friction_transition_speed_m_per_s;
        for speed in [1e-6, 1e-3, 0.05] {
            assert!((s.friction_n(speed) / (slope * speed) - 1.0).abs() < 1e-12);
            assert!((s.friction_n(-speed) / (-slope * speed) - 1.0).abs() < 1e-12);
        }
        assert_eq!(s.friction_n(0.0), 0.0);
        assert_eq!(s.friction_n(0.5), PAPER_VEHICLE.kinetic_friction_n);
    }

    #[test]
    fn step_metrics_read_the_setting_time_from_the_peak_speed() {
        // Speed rising to 2 m/s at 0.1 s, then 2 e^-(t - 0.1): it falls by 90 % of the peak
        // ln 10 s after the peak (paper 004 section 4.1), not after the step.
        let dt = 1e-3;
        let times_s: Vec<f64> = (0..=8000).map(|i| i as f64 * dt).collect();
        let speed: Vec<f64> = times_s
            .iter()
            .map(|&t| {
                if t < 0.1 {
                    20.0 * t
                } else {
                    2.0 * (-(t - 0.1)).exp()
                }
            })
            .collect();
        let run = StepRun {
            sprung_acceleration_m_per_s2: vec![0.0; times_s.len()],
            sprung_speed_m_per_s: speed,
            times_s,
            ..StepRun::default()
        };
        let [settle, peak, _] = step_metrics(&run, dt).unwrap();
        // Linear interpolation of an exponential over 1 ms: error ~ dt²/8 ≈ 1e-7 s.
        assert!((settle - 10f64.ln()).abs() < 1e-5, "{settle}");
        assert_eq!(peak, 0.0);
    }

    /// Setting times of the paper's full-load holes (Table 5 order) for vehicle `v`.
    fn full_load_setting_times(v: &Vehicle) -> Vec<f64> {
        LoadCase::FullLoad
            .paper_hole_diameters_m()
            .iter()
            .map(|&h| {
                let d = Design {
                    damping_hole_diameter_m: h,
                    ..PAPER_DESIGN
                };
                let r = road_step(v, &d, LoadCase::FullLoad, DEFAULT_STEP).unwrap();
                step_metrics(&r, v.time_step_s).unwrap()[0]
            })
            .collect()
    }

    #[test]
    fn full_load_setting_times_match_table5_with_the_continuous_friction_law() {
        let table5 = [4.318, 3.898, 3.828, 3.528, 3.481];
        let ours = full_load_setting_times(&PAPER_VEHICLE);
        for (t, paper) in ours.iter().zip(table5) {
            // The last fall below 10 % of the peak happens at a half-period of the 1.4 Hz
            // body mode (0.35 s, 8-10 % of these times), so a row can move by one half-period:
            // tolerance 15 % (measured: within 3 % on four rows, -12 % on 4.5 mm).
            assert!((t / paper - 1.0).abs() < 0.15, "{t} vs {paper} ({ours:?})");
        }
        // The sensitivity that motivated the law: a friction band F_j = F_d = 1800 N reached
        // at 10 mm/s stops the body after a few cycles (measured 0.98-1.37 s), a third of Table 5.
        let coulomb = Vehicle {
            static_friction_n: 1800.0,
            friction_transition_speed_m_per_s: 0.01,
            ..PAPER_VEHICLE
        };
        assert!(full_load_setting_times(&coulomb).iter().all(|&t| t < 1.5));
    }

    #[test]
    fn fig6_forces_need_a_static_friction_that_would_stop_the_road_ringing() {
        // Fig. 6 (text): about 3.8, 5.1 and 8 kN at 2.7, 6 and 15 mm. The defaults (no-load
        // charge, F_j = 0) give far less; a static load of 6500 kg and F_j = 2.8 kN (both
        // fitted: the paper gives neither) come within 12 % of all three ...
        let bench = Vehicle {
            no_load_sprung_mass_kg: 6500.0,
            static_friction_n: 2800.0,
            ..PAPER_VEHICLE
        };
        let max_force = |v: &Vehicle, signals: &[usize]| {
            signals
                .iter()
                .map(|&i| {
                    let (a, f) = TABLE2_SIGNALS[i];
                    let (x, y) = bench_loop(v, &PAPER_DESIGN, LoadCase::NoLoad, a, f, 2).unwrap();
                    loop_metrics(&x, &y)[0]
                })
                .fold(f64::NEG_INFINITY, f64::max)
        };
        for (signals, paper) in [
            (&[0, 1, 2][..], 3800.0),
            (&[3][..], 5100.0),
            (&[4][..], 8000.0),
        ] {
            let fitted = max_force(&bench, signals);
            // "approximately" values read off a plot, two fitted unknowns: 12 %.
            assert!((fitted / paper - 1.0).abs() < 0.12, "{fitted} vs {paper}");
            assert!(max_force(&PAPER_VEHICLE, signals) < 0.75 * paper);
        }
        // ... but the same static friction on the road step stops the full-load body within
        // 1.5 s (measured 0.88-1.23 s), against Table 5's 3.5-4.3 s.
        let road = Vehicle {
            static_friction_n: 2800.0,
            ..PAPER_VEHICLE
        };
        assert!(full_load_setting_times(&road).iter().all(|&t| t < 1.5));
    }

    #[test]
    fn the_road_step_rises_along_a_half_cosine_and_its_rate_is_the_derivative() {
        let step = RoadStep {
            height_m: 0.02,
            rise_time_s: 0.1,
        };
        assert_eq!(step.at(-0.01), (0.0, 0.0));
        assert_eq!(step.at(0.1), (0.02, 0.0));
        // Midway: half the height at the peak rate h π/(2τ).
        let (z, zd) = step.at(0.05);
        assert!((z - 0.01).abs() < 1e-15 && (zd - 0.02 * PI / 0.2).abs() < 1e-12);
        for t in [0.01, 0.033, 0.07, 0.099] {
            let h = 1e-6;
            let fd = (step.at(t + h).0 - step.at(t - h).0) / (2.0 * h);
            // Central difference: truncation h² times the third derivative / 6 (about 1e-10
            // here) plus rounding 1e-16 · 0.02 / h (about 2e-12): 1e-8 is ample.
            assert!((fd - step.at(t).1).abs() < 1e-8, "{t}");
        }
        // τ = 0 is the ideal step with no rate.
        let ideal = RoadStep {
            rise_time_s: 0.0,
            ..step
        };
        assert_eq!(ideal.at(0.0), (0.02, 0.0));
    }
}

#[cfg(test)]
mod road_profile_tests {
    use super::*;

    fn default_drive(speed_m_per_s: f64) -> ProfileDrive {
        ProfileDrive::new(
            &DEFAULT_PROFILE_X_M,
            &DEFAULT_PROFILE_Z_M,
            speed_m_per_s,
            DEFAULT_TAIL_S,
        )
        .unwrap()
    }

    fn responses(load: LoadCase, drive: &ProfileDrive) -> Vec<f64> {
        road_profile_responses(&PAPER_VEHICLE, &PAPER_DESIGN, load, drive).unwrap()
    }

    #[test]
    fn a_flat_profile_leaves_the_truck_at_rest() {
        // Flat at 0.3 m: the offset from zero must not matter (heights count from the first point).
        let drive = ProfileDrive::new(&[0.0, 40.0], &[0.3, 0.3], 8.0, 2.0).unwrap();
        for load in [LoadCase::NoLoad, LoadCase::FullLoad] {
            let r = responses(load, &drive);
            let static_tyre = (load.sprung_mass_kg(&PAPER_VEHICLE)
                + PAPER_VEHICLE.unsprung_mass_kg)
                * GRAVITY_M_PER_S2;
            // As a_quarter_car_left_at_static_equilibrium_stays_there: Newton balances the
            // forces to ~1e-12 of the load, so accelerations stay below 1e-8 m/s², forces
            // (loads of 5e4-1e5 N) within 1e-4 N.
            assert!(r[0] < 1e-8 && r[1] < 1e-8, "{r:?}");
            assert!(r[2] < 1e-9, "travel {}", r[2]);
            assert!(r[5].abs() < 1e-4 && r[6].abs() < 1e-4, "rod {r:?}");
            assert!((r[7] - static_tyre).abs() < 1e-4 && (r[8] - static_tyre).abs() < 1e-4);
            assert!(r[9] < 1e-4, "tyre rms {}", r[9]);
        }
    }

    #[test]
    fn a_finely_sampled_half_cosine_ramp_reproduces_the_road_step() {
        // road-step with rise τ: z_r = h (1 - cos(π t/τ))/2. The same rise as a profile at speed
        // v over L = v τ, sampled at n segments, then flat; tail 10 s - τ so both runs last the
        // road-step's 10 s on the same 1 ms grid.
        let (h, tau, speed, n) = (0.02, 0.1, 5.0, 200);
        let length = speed * tau;
        let x: Vec<f64> = (0..=n).map(|i| length * i as f64 / n as f64).collect();
        let z: Vec<f64> = x
            .iter()
            .map(|&x| 0.5 * h * (1.0 - (PI * x / length).cos()))
            .collect();
        let drive = ProfileDrive::new(&x, &z, speed, PAPER_VEHICLE.duration_s - tau).unwrap();
        let step = RoadStep {
            height_m: h,
            rise_time_s: tau,
        };
        // The chords miss the height by at most h π²/(16 n²) (3e-7 m) and the rate by at most
        // π/(2n) = 0.8 % of its peak, with zero mean over each 0.5 ms segment: the sprung mass
        // sees far less. Tolerance 0.5 % (measured: 0.03-0.075 %).
        let tol = 5e-3;
        for load in [LoadCase::NoLoad, LoadCase::FullLoad] {
            let a = road_step(&PAPER_VEHICLE, &PAPER_DESIGN, load, step).unwrap();
            let b = road_profile(&PAPER_VEHICLE, &PAPER_DESIGN, load, &drive).unwrap();
            let (qa, qb) = (
                &a.sprung_acceleration_m_per_s2,
                &b.sprung_acceleration_m_per_s2,
            );
            assert_eq!(qa.len(), qb.len());
            let [_, peak, rms] = step_metrics(&a, PAPER_VEHICLE.time_step_s).unwrap();
            let diff = qa
                .iter()
                .zip(qb)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            assert!(diff < tol * peak, "{load:?}: {diff} of {peak}");
            let r = responses(load, &drive);
            assert!((r[0] / peak - 1.0).abs() < tol, "{} vs {peak}", r[0]);
            assert!((r[1] / rms - 1.0).abs() < tol, "{} vs {rms}", r[1]);
            let travel = a.compression_m.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
            assert!((r[2] / travel - 1.0).abs() < tol, "{} vs {travel}", r[2]);
        }
    }

    #[test]
    fn inserting_midpoints_in_the_profile_changes_nothing_but_rounding() {
        // The same piecewise-linear road with every segment split in two: z_r and its rate
        // agree to rounding (the midpoint's slope is its segment's), measured within 4e-14.
        let (x, z) = (DEFAULT_PROFILE_X_M.to_vec(), DEFAULT_PROFILE_Z_M.to_vec());
        let mut xm = vec![x[0]];
        let mut zm = vec![z[0]];
        for i in 1..x.len() {
            xm.push(0.5 * (x[i - 1] + x[i]));
            zm.push(0.5 * (z[i - 1] + z[i]));
            xm.push(x[i]);
            zm.push(z[i]);
        }
        let fine = ProfileDrive::new(&xm, &zm, DEFAULT_SPEED_M_PER_S, DEFAULT_TAIL_S).unwrap();
        for load in [LoadCase::NoLoad, LoadCase::FullLoad] {
            let a = responses(load, &default_drive(DEFAULT_SPEED_M_PER_S));
            let b = responses(load, &fine);
            for (k, (p, q)) in a.iter().zip(&b).enumerate() {
                assert!(
                    (p - q).abs() <= 1e-12 * q.abs().max(1.0),
                    "{load:?} response {k}: {p} vs {q}"
                );
            }
        }
    }

    #[test]
    fn a_faster_pass_over_the_bump_peaks_higher() {
        // Measured peaks (m/s²) at 2.5 / 5 / 10 m/s: no load 4.59 / 10.6 / 12.0, full load
        // 5.65 / 9.97 / 10.1. From 5 m/s the wheel leaves the ground on the bump's far side
        // (min tyre force 0), which flattens the growth.
        for load in [LoadCase::NoLoad, LoadCase::FullLoad] {
            let r: Vec<Vec<f64>> = [2.5, 5.0, 10.0]
                .iter()
                .map(|&v| responses(load, &default_drive(v)))
                .collect();
            assert!(
                r[1][0] > 1.5 * r[0][0],
                "{load:?}: {} then {}",
                r[0][0],
                r[1][0]
            );
            assert!(r[2][0] > r[1][0], "{load:?}: {} then {}", r[1][0], r[2][0]);
            assert!(
                r[0][8] > 0.0 && r[1][8] == 0.0,
                "{load:?}: contact {:?}",
                [r[0][8], r[1][8]]
            );
            // The comfort measure grows with speed too.
            assert!(r[0][1] < r[1][1] && r[1][1] < r[2][1]);
        }
    }

    #[test]
    fn the_drive_covers_the_profile_then_the_tail_and_refuses_an_endless_run() {
        let d = default_drive(5.0);
        assert!((d.duration_s() - (10.0 / 5.0 + DEFAULT_TAIL_S)).abs() < 1e-12);
        // At x = 6 m (t = 1.2 s) the tyre is on the bump's top node; the rate is the slope of
        // the segment ahead (falling 0.002447 m over 0.1 m) times the speed.
        let (z, zd) = d.at(1.2);
        assert!((z - 0.1).abs() < 1e-12 && (zd - (0.097553 - 0.1) / 0.1 * 5.0).abs() < 1e-9);
        assert_eq!(d.at(100.0), (0.0, 0.0));
        let long = ProfileDrive::new(&[0.0, 10_000.0], &[0.0, 0.0], 1.0, 60.0).unwrap();
        assert!(matches!(
            road_profile(&PAPER_VEHICLE, &PAPER_DESIGN, LoadCase::NoLoad, &long),
            Err(SimError::InvalidSettings { ref name, .. }) if name == "road_profile"
        ));
        assert!(ProfileDrive::new(&[0.0, 1.0], &[0.0, 0.0], 0.0, 1.0).is_err());
        assert!(ProfileDrive::new(&[1.0, 1.0], &[0.0, 0.0], 5.0, 1.0).is_err());
    }

    #[test]
    fn the_model_reads_the_profile_setting() {
        let m = QuarterCarHp::new();
        let info = m.info();
        let (index, _) = info.scenario("road-profile").unwrap();
        assert_eq!(index, 2, "road-profile comes after the existing scenarios");
        let veh: Vec<f64> = info.vehicle.iter().map(|d| d.default).collect();
        let nominal: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
        let mut run = info.default_run(index);
        assert_eq!(
            m.simulate(&run, &nominal, &veh).unwrap(),
            responses(LoadCase::NoLoad, &default_drive(DEFAULT_SPEED_M_PER_S))
        );
        run.settings[2] =
            crate::core::sim::registry::SettingValue::Series(crate::core::sim::registry::Series {
                x: vec![0.0, 30.0],
                y: vec![0.0, 0.0],
            });
        let flat = m.simulate(&run, &nominal, &veh).unwrap();
        assert!(flat[0] < 1e-8);
        let traces = m.traces(&run, &nominal, &veh).unwrap();
        assert_eq!(traces[0].name, "sprung_acceleration");
        // 30 m at 5 m/s plus the 5 s tail at 1 ms.
        assert_eq!(traces[0].x.len(), 11_001);
    }

    /// Half-cosine bump of `height_m` over `length_m` after 2 m of flat road, then 10 m flat.
    fn bump_run(info: &ModelInfo, height_m: f64, length_m: f64, speed: f64) -> ScenarioRun {
        use crate::core::sim::registry::{Series, SettingValue};
        let (index, _) = info.scenario("road-profile").unwrap();
        let mut run = info.default_run(index);
        let mut x = vec![0.0];
        let mut y = vec![0.0];
        for k in 0..=20 {
            let u = k as f64 / 20.0;
            x.push(2.0 + u * length_m);
            y.push(0.5 * height_m * (1.0 - (2.0 * PI * u).cos()));
        }
        x.push(12.0 + length_m);
        y.push(0.0);
        run.settings[1] = SettingValue::Number(speed);
        run.settings[2] = SettingValue::Series(Series { x, y });
        run
    }

    #[test]
    fn a_harsh_bump_lifts_the_wheel_and_a_gentle_one_does_not() {
        let m = QuarterCarHp::new();
        let info = m.info();
        let veh = PAPER_VEHICLE.to_vec();
        let nominal = PAPER_DESIGN.to_vec();
        let warnings = |run: &ScenarioRun| {
            let r = m.simulate(run, &nominal, &veh).unwrap();
            m.state_warnings(run, &veh, &r)
                .into_iter()
                .map(|w| w.name)
                .collect::<Vec<_>>()
        };
        // 1 cm over 5 m at 2 m/s: the road's largest vertical acceleration is
        // (h/2)(2π v/L)² = 0.03 m/s², far below g, so the tyre stays loaded.
        assert!(warnings(&bump_run(info, 0.01, 5.0, 2.0)).is_empty());
        // 30 cm over 1 m at 15 m/s: (h/2)(2π v/L)² = 1.3e3 m/s², over 100 g: past the crest the
        // road falls away faster than the wheel can follow.
        assert!(warnings(&bump_run(info, 0.3, 1.0, 15.0)).contains(&"tyre_lift_off"));
    }

    #[test]
    fn the_strut_stop_warning_uses_the_samples_stroke() {
        let m = QuarterCarHp::new();
        let info = m.info();
        let (index, sc) = info.scenario("road-profile").unwrap();
        let run = info.default_run(index);
        let mut r = vec![1.0; sc.responses.len()];
        let at = |name: &str| sc.responses.iter().position(|x| x.name == name).unwrap();
        r[at("max_strut_compression_m")] = 0.6;
        r[at("min_strut_compression_m")] = 0.1;
        let short = Vehicle {
            cylinder_stroke_m: 0.5,
            ..PAPER_VEHICLE
        };
        let names = |v: &Vehicle, r: &[f64]| {
            m.state_warnings(&run, &v.to_vec(), r)
                .into_iter()
                .map(|w| w.name)
                .collect::<Vec<_>>()
        };
        // 0.6 m is inside the paper's 0.8 m stroke, past a 0.5 m one.
        assert!(names(&PAPER_VEHICLE, &r).is_empty());
        assert_eq!(names(&short, &r), ["strut_at_stop"]);
        r[at("min_strut_compression_m")] = -0.01;
        assert_eq!(names(&PAPER_VEHICLE, &r), ["strut_at_stop"]);
        r[at("min_tyre_force_n")] = 0.0;
        assert_eq!(names(&PAPER_VEHICLE, &r), ["tyre_lift_off", "strut_at_stop"]);
    }
}
