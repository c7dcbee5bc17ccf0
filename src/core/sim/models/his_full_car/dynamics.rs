//! The full car's equations of motion with the HIS circuits (line volumes, accumulators, the
//! cavitation floor), their integration, static equilibrium and the body modes.

// Wheel-indexed loops run over several parallel per-wheel arrays (positions, rates, masses);
// an index reads closer to the equations than zipped iterators.
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::core::sim::analysis::{
    DecrementOptions, log_decrement_with, numeric_jacobian, oscillatory_eigenpairs,
};
use crate::core::sim::error::SimError;
use crate::core::sim::integrate::{Method, SolverStats, integrate};
use nalgebra::DMatrix;

pub(super) const G_M_PER_S2: f64 = 9.81;

/// Position (0..7) and velocity (7..14) of bounce, roll, pitch, four wheels; then v_y, r.
pub(super) const Z: usize = 0;
pub(super) const PHI: usize = 1;
pub(super) const THETA: usize = 2;
pub(super) const W: usize = 3;
pub(super) const NQ: usize = 7;
pub(super) const VY: usize = 14;
pub(super) const YAW: usize = 15;
/// Line pressure deviation `P_L,c - P_s` of circuits a and b, in MPa (scaled so that one
/// absolute tolerance suits every state: positions ~1e-2 m, pressures ~1 MPa).
pub(super) const PL: usize = 16;
/// Oil volume that has entered accumulators a and b since the static state, in litres.
pub(super) const VG: usize = 18;
/// Oil surplus of the eight chambers (top chambers of wheels 0..3, then bottom chambers), in
/// litres: minus the vapour volume a cavitating chamber holds, zero otherwise (see
/// [`CAVITATION_PRESSURE_PA`]). Vapour is negative so that the stiff method's forward-difference
/// Jacobian, perturbing a state upwards, never creates vapour at a state that has none.
pub(super) const VC: usize = 20;
/// Number of states.
pub const STATES: usize = 28;
/// Scale of the line-pressure states.
pub(super) const PRESSURE_UNIT_PA: f64 = 1.0e6;
/// Scale of the accumulator-volume states.
pub(super) const VOLUME_UNIT_M3: f64 = 1.0e-3;
/// Smallest accumulator-valve coefficient with a compliant line: a fully open valve joins the
/// line and the gas into one node, which the separate states cannot represent; 1e5 Pa s/m³
/// drops 0.1 kPa at 1 L/s, nothing next to the cylinder valves' 4e8.
pub(super) const MIN_ACCUMULATOR_VALVE_PA_S_PER_M3: f64 = 1.0e5;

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
pub(super) const CIRCUIT_A: [(usize, bool); 4] = [(0, true), (1, false), (2, true), (3, false)];
pub(super) const CIRCUIT_B: [(usize, bool); 4] = [(0, false), (1, true), (2, false), (3, true)];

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
    pub(super) x: [f64; 4],
    pub(super) y: [f64; 4],
    pub(super) k: [f64; 4],
    pub(super) c: [f64; 4],
    pub(super) m_w: [f64; 4],
    f_z0: [f64; 4],
    pub(super) r_top: [f64; 4],
    pub(super) r_bottom: [f64; 4],
    pub(super) r_acc: [f64; 2],
    gas_volume_static_m3: f64,
    /// Line compliance V_L/β per circuit; 0 for the incompressible limit.
    pub(super) line_compliance_m3_per_pa: f64,
    /// The lowest pressure the oil takes: [`CAVITATION_PRESSURE_PA`], or -inf for oil in
    /// tension ([`Oil::Tension`]).
    pub(super) floor_pa: f64,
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
pub(super) const HYDRAULIC_STATES: usize = STATES - PL;

/// A chamber: its piston's outflow `q_piston`, its valve `r` and its oil surplus `surplus_m3`
/// (minus its vapour) beside a line at `line_pa`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Chamber {
    pub(super) q_piston: f64,
    pub(super) r: f64,
    pub(super) surplus_m3: f64,
    /// The circuit's floor ([`Car::floor_pa`]).
    pub(super) floor_pa: f64,
}

impl Chamber {
    /// Whether it stands at the floor with its line at `line_pa`: it holds vapour, or its valve
    /// would need a pressure below the floor to pass the piston's flow. A valve of zero
    /// resistance makes the chamber part of the line (which has its own floor).
    pub(super) fn at_floor(&self, line_pa: f64) -> bool {
        self.r > 0.0
            && (self.surplus_m3 < 0.0 || line_pa + self.r * self.q_piston < self.floor_pa)
    }

    /// Its valve's outflow into the line at `line_pa` and its pressure.
    pub(super) fn flow(&self, line_pa: f64) -> (f64, f64) {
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
pub(super) fn incompressible_line_pa(gas_pa: f64, r_acc: f64, chambers: &[Chamber]) -> f64 {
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
    pub(super) fn struts(&self, q: &[f64], v: &[f64]) -> ([f64; 4], [f64; 4]) {
        let mut s = [0.0; 4];
        let mut sd = [0.0; 4];
        for i in 0..4 {
            s[i] = q[W + i] - (q[Z] + self.y[i] * q[PHI] + self.x[i] * q[THETA]);
            sd[i] = v[W + i] - (v[Z] + self.y[i] * v[PHI] + self.x[i] * v[THETA]);
        }
        (s, sd)
    }

    /// Gas pressure of a circuit whose gas volume is `volume_m3` (adiabatic from the static point).
    pub(super) fn gas_pressure(&self, volume_m3: f64) -> f64 {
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
    pub(super) fn circuit_flows(&self, s: &[f64; 4], sd: &[f64; 4]) -> ([f64; 2], [f64; 2]) {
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
    pub(super) fn chambers(&self, c: usize, sd: &[f64; 4], hyd: &[f64]) -> [Chamber; 4] {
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
    pub(super) fn strut_forces_and_rates(
        &self,
        s: &[f64; 4],
        sd: &[f64; 4],
        hyd: &[f64],
    ) -> ([f64; 4], [f64; HYDRAULIC_STATES]) {
        let (f, h) = self.strut_forces_and_hydraulics(s, sd, hyd);
        (f, h.map_or([0.0; HYDRAULIC_STATES], |h| h.state_rate))
    }

    /// Strut forces and the HIS state they come from (`None` without the HIS).
    fn strut_forces_and_hydraulics(
        &self,
        s: &[f64; 4],
        sd: &[f64; 4],
        hyd: &[f64],
    ) -> ([f64; 4], Option<Hydraulics>) {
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
                return (f, Some(h));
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
        (f, None)
    }

    /// Tyre vertical force deviation (zero total load on lift-off).
    pub(super) fn tyre_force(&self, i: usize, y: &[f64], inp: &Inputs) -> f64 {
        let v = &self.vehicle;
        let f = v.tyre_stiffness_n_per_m * (inp.road_m[i] - y[W + i])
            + v.tyre_damping_n_s_per_m * (inp.road_rate_m_per_s[i] - y[NQ + W + i]);
        f.max(-self.f_z0[i])
    }

    /// Lateral tyre forces (front ones in the wheel frame; small steer angles).
    pub(super) fn lateral_forces(&self, y: &[f64], inp: &Inputs) -> [f64; 4] {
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
        self.rhs_observed(y, inp, dy);
    }

    /// [`Car::rhs`], returning what a sample records beside the derivative: the lateral
    /// acceleration ([`Car::lateral_acceleration`]) and the HIS state ([`Car::hydraulics`] at
    /// the state's struts; `None` without the HIS), so that a sample computes neither twice.
    pub(super) fn rhs_observed(
        &self,
        y: &[f64],
        inp: &Inputs,
        dy: &mut [f64],
    ) -> (f64, Option<Hydraulics>) {
        let v = &self.vehicle;
        let (q, vel) = (&y[..NQ], &y[NQ..2 * NQ]);
        let (s, sd) = self.struts(q, vel);
        let hyd = &y[PL..STATES];
        let (f, h) = self.strut_forces_and_hydraulics(&s, &sd, hyd);
        let rates = h.map_or([0.0; HYDRAULIC_STATES], |h| h.state_rate);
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
        (a_y, h)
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
    let n = traj.len();
    let mut run = Run {
        stats: traj.stats,
        time_s: Vec::with_capacity(n),
        states: Vec::with_capacity(n),
        lateral_acc_m_per_s2: Vec::with_capacity(n),
        vertical_acc_m_per_s2: Vec::with_capacity(n),
        line_pa: Vec::with_capacity(n),
        lowest_pa: Vec::with_capacity(n),
        vapour_m3: Vec::with_capacity(n),
    };
    let mut dy = [0.0; STATES];
    for (k, &t) in traj.times_s.iter().enumerate() {
        let mut y = [0.0; STATES];
        y.copy_from_slice(traj.state(k));
        let inp = inputs(t);
        // One evaluation gives the accelerations and the HIS state of the sample.
        let (lateral_acc, hydraulics) = car.rhs_observed(&y, &inp, &mut dy);
        run.time_s.push(t);
        run.states.push(y);
        run.lateral_acc_m_per_s2.push(lateral_acc);
        run.vertical_acc_m_per_s2.push(dy[NQ + Z]);
        let (line, lowest, vapour) = if let Some(h) = hydraulics {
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
