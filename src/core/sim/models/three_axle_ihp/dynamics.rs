//! Equations of motion of the three-axle vehicle with (un)connected hydro-pneumatic struts.
//!
//! Twenty states: body heave `z`, roll `φ`, pitch `θ` (each with its rate), lateral velocity
//! `v` and yaw rate `r` of the vehicle, and the vertical position and velocity of the six
//! wheels. All positions are measured from static equilibrium; the equations are written out
//! in `docs/models/three-axle-ihp.md` and in the doc comments below.

use crate::core::sim::error::SimError;
use crate::core::sim::inputs::choice;
use crate::core::sim::polytrope::Polytrope;

/// Front left, front right, intermediate left, intermediate right, rear left, rear right.
pub const STATION_NAMES: [&str; 6] = ["fl", "fr", "ml", "mr", "rl", "rr"];
/// Station indices.
pub const FL: usize = 0;
/// Front right.
pub const FR: usize = 1;
/// Intermediate left.
pub const ML: usize = 2;
/// Intermediate right.
pub const MR: usize = 3;
/// Rear left.
pub const RL: usize = 4;
/// Rear right.
pub const RR: usize = 5;

/// The annulus chamber of unit `i` feeds the piston chamber of unit `FEEDS[i]` through the
/// conductor `R_4 i 1 FEEDS[i]` of paper 000 Table 2 (FL→RR, FR→RL, ML→FR, MR→FL, RL→MR,
/// RR→ML): read off the conductor names and the volume terms of eqs. 3-6.
pub const FEEDS: [usize; 6] = [RR, RL, FR, FL, MR, ML];
/// The unit whose annulus feeds the piston chamber of unit `i` (the inverse of [`FEEDS`]).
pub const FED_BY: [usize; 6] = [MR, ML, RR, RL, FR, FL];

/// Number of states.
pub const STATES: usize = 20;
/// Heave of the body's centre of gravity (up), m.
pub const Z: usize = 0;
/// Roll angle (right-hand about x forward: left side up), rad.
pub const PHI: usize = 2;
/// Pitch angle (right-hand about y left: nose down), rad.
pub const THETA: usize = 4;
/// Lateral velocity (left), m/s.
pub const V: usize = 6;
/// Yaw rate (left turn positive), rad/s.
pub const R: usize = 7;
/// First wheel vertical position; wheel `i` is at `ZT + i`, its velocity at `ZT + 6 + i`.
pub const ZT: usize = 8;

/// Standard gravity, m/s².
pub const G_M_PER_S2: f64 = 9.81;

choice! {
    /// Whether the annulus chambers are connected to the other units (paper 000 Fig. 2) or not
    /// (the `configuration` setting, options in its order).
    pub enum Configuration {
        /// Coupled roll and pitch ring of Fig. 2.
        Interconnected = "interconnected",
        /// Single-acting units: no annulus flow (`A_pr = 0`), the rod ratios are ignored.
        Unconnected = "unconnected",
    }
}

/// The effective normalised design of one axle (paper 000 eqs. 8-10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxleDesign {
    /// `n_V30`: static gas volume over the nominal one.
    pub gas_volume_ratio: f64,
    /// `n_Damp`: orifice pressure-drop scale (1 = the nominal orifice).
    pub damping_ratio: f64,
    /// `n_Ar`: piston-rod area over piston area (1 = no annulus, mathematically unconnected).
    pub piston_rod_area_ratio: f64,
}

/// Vehicle data (paper 000 Table 2 and the estimates of physics.md §5), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// Sprung mass M.
    pub sprung_mass_kg: f64,
    /// Roll inertia of the sprung mass about its CG.
    pub roll_inertia_kg_m2: f64,
    /// Pitch inertia of the sprung mass about its CG.
    pub pitch_inertia_kg_m2: f64,
    /// Yaw inertia of the whole vehicle.
    pub yaw_inertia_kg_m2: f64,
    /// a: front axle ahead of the CG.
    pub cg_to_front_axle_m: f64,
    /// b: intermediate axle behind the CG.
    pub cg_to_intermediate_axle_m: f64,
    /// c: rear axle behind the CG.
    pub cg_to_rear_axle_m: f64,
    /// Track width (struts at the wheel stations).
    pub track_width_m: f64,
    /// CG height above ground.
    pub cg_height_m: f64,
    /// Roll-axis height above ground.
    pub roll_axis_height_m: f64,
    /// Unsprung mass per wheel station.
    pub unsprung_mass_kg: f64,
    /// Tyre vertical stiffness.
    pub tyre_stiffness_n_per_m: f64,
    /// Piston area A_p.
    pub piston_area_m2: f64,
    /// Polytropic index κ.
    pub polytropic_index: f64,
    /// Nominal static gas volume V_30n.
    pub nominal_gas_volume_m3: f64,
    /// Table 2 static gas pressures, front/intermediate/rear (they set the load distribution).
    pub table_pressure_pa: [f64; 3],
    /// Oil density ρ.
    pub oil_density_kg_per_m3: f64,
    /// Orifice discharge coefficient C_D.
    pub discharge_coefficient: f64,
    /// Nominal orifice diameter (reconstructed; not in the paper).
    pub orifice_diameter_m: f64,
    /// Conductor conductances of the front, intermediate and rear annuli, m³/(Pa s).
    pub conductance_m3_per_pa_s: [f64; 3],
}

/// The fixed quantities of one strut at one design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strut {
    /// Annulus area `A_pr = A_p (1 - n_Ar)` (zero when unconnected).
    pub annulus_area_m2: f64,
    /// Gas pressure at static equilibrium.
    pub static_pressure_pa: f64,
    /// Gas volume at static equilibrium `n_V30 V_30n`.
    pub static_volume_m3: f64,
    /// Orifice coefficient `K = n_Damp ρ / (2 C_D² A_v²)`: Δp = K Q |Q|.
    pub orifice_pa_s2_per_m6: f64,
    /// Conductance of this unit's annulus conductor.
    pub conductance_m3_per_pa_s: f64,
}

/// Smallest gas volume the law is evaluated at, as a fraction of the static volume: below it
/// the pressure is held (a numerical bump stop; the paper gives no stroke limits).
pub const MIN_VOLUME_FRACTION: f64 = 0.2;

/// The vehicle at one design: geometry, struts and static loads, ready to integrate.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    /// Vehicle data.
    pub vehicle: Vehicle,
    /// Configuration.
    pub configuration: Configuration,
    /// The six struts.
    pub struts: [Strut; 6],
    /// Longitudinal station positions from the CG (forward positive).
    pub x_m: [f64; 6],
    /// Lateral station positions (left positive).
    pub y_m: [f64; 6],
    /// Static strut loads (they carry the sprung weight with zero pitch moment).
    pub static_strut_load_n: [f64; 6],
    /// Static tyre loads (strut load plus the unsprung weight).
    pub static_tyre_load_n: [f64; 6],
    /// Distance of each station behind the front axle (road delay = this / speed).
    pub behind_front_m: [f64; 6],
    /// Inverse of the lateral/roll mass matrix `[[m, -M h], [-M h, I_xx + M h²]]`.
    lat_roll_inverse: [[f64; 2]; 2],
    /// `x^κ` of the gas law at the vehicle's polytropic index: `powf` to round-off (2e-15
    /// relative) in a third of its time, which was 30 % of a ride's.
    gas_law: Polytrope,
}

/// What drives the vehicle at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// Forward speed, constant.
    pub speed_m_per_s: f64,
    /// Front road-wheel angle.
    pub steer_rad: f64,
    /// Road elevation under each wheel.
    pub road_m: [f64; 6],
}

/// Lateral tyre force per newton of vertical load at a slip angle (ISO sign: F_y = -C α for
/// small α), `F_y = F_z μ_y(α)`: the tyre's curve has no load dependence, so the two wheels of
/// an axle, at one slip angle, share one evaluation.
pub type TyreLaw<'a> = &'a dyn Fn(f64) -> f64;

/// Static strut loads per axle and side: the Table 2 pressures times the piston area, scaled
/// to carry exactly `M g / 2` per side, then corrected by the least change that zeroes the
/// pitch moment about the CG (`W = s w0 - x̂ (x·s w0)/(x̂·x̂)`, `x̂ = x - mean x`).
pub fn static_axle_loads_n(v: &Vehicle) -> [f64; 3] {
    let x = [
        v.cg_to_front_axle_m,
        -v.cg_to_intermediate_axle_m,
        -v.cg_to_rear_axle_m,
    ];
    let w0: [f64; 3] = std::array::from_fn(|k| v.table_pressure_pa[k] * v.piston_area_m2);
    let s = 0.5 * v.sprung_mass_kg * G_M_PER_S2 / w0.iter().sum::<f64>();
    let sw: [f64; 3] = std::array::from_fn(|k| s * w0[k]);
    let mean = x.iter().sum::<f64>() / 3.0;
    let xh: [f64; 3] = std::array::from_fn(|k| x[k] - mean);
    let moment: f64 = (0..3).map(|k| x[k] * sw[k]).sum();
    let xhh: f64 = xh.iter().map(|a| a * a).sum();
    std::array::from_fn(|k| sw[k] - xh[k] * moment / xhh)
}

/// Static gas pressures of the ring: `A_p P_i - A_pr,i P_FEEDS[i] = W_i` for each unit.
pub fn static_pressures_pa(area_m2: f64, annulus_m2: &[f64; 6], load_n: &[f64; 6]) -> [f64; 6] {
    let mut m = nalgebra::SMatrix::<f64, 6, 6>::zeros();
    let mut b = nalgebra::SVector::<f64, 6>::zeros();
    for i in 0..6 {
        m[(i, i)] = area_m2;
        m[(i, FEEDS[i])] -= annulus_m2[i];
        b[i] = load_n[i];
    }
    // Diagonally dominant for A_pr < A_p (the cycle product is (A_pr/A_p)^6 < 1): LU is exact enough.
    let p = m.lu().solve(&b).unwrap_or(b / area_m2);
    std::array::from_fn(|i| p[i])
}

impl Plant {
    /// Builds the plant for per-axle designs `[front, intermediate, rear]`.
    pub fn new(
        v: &Vehicle,
        design: &[AxleDesign; 3],
        configuration: Configuration,
    ) -> Result<Self, SimError> {
        let half = 0.5 * v.track_width_m;
        let xa = [
            v.cg_to_front_axle_m,
            -v.cg_to_intermediate_axle_m,
            -v.cg_to_rear_axle_m,
        ];
        let x_m: [f64; 6] = std::array::from_fn(|i| xa[i / 2]);
        let y_m: [f64; 6] = std::array::from_fn(|i| if i % 2 == 0 { half } else { -half });
        let axle_load = static_axle_loads_n(v);
        let load: [f64; 6] = std::array::from_fn(|i| axle_load[i / 2]);
        if let Some(k) = (0..3).find(|&k| axle_load[k] <= 0.0) {
            return Err(SimError::OutOfRange {
                name: ["front", "intermediate", "rear"][k].to_string() + "_static_load_n",
                value: axle_load[k],
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        let annulus: [f64; 6] = std::array::from_fn(|i| match configuration {
            Configuration::Unconnected => 0.0,
            Configuration::Interconnected => {
                v.piston_area_m2 * (1.0 - design[i / 2].piston_rod_area_ratio)
            }
        });
        let pressure = static_pressures_pa(v.piston_area_m2, &annulus, &load);
        let orifice_area = 0.25 * std::f64::consts::PI * v.orifice_diameter_m.powi(2);
        let k_nominal = v.oil_density_kg_per_m3
            / (2.0 * v.discharge_coefficient.powi(2) * orifice_area.powi(2));
        let struts = std::array::from_fn(|i| Strut {
            annulus_area_m2: annulus[i],
            static_pressure_pa: pressure[i],
            static_volume_m3: design[i / 2].gas_volume_ratio * v.nominal_gas_volume_m3,
            orifice_pa_s2_per_m6: design[i / 2].damping_ratio * k_nominal,
            conductance_m3_per_pa_s: v.conductance_m3_per_pa_s[i / 2],
        });
        let m_total = v.sprung_mass_kg + 6.0 * v.unsprung_mass_kg;
        let mh = v.sprung_mass_kg * (v.cg_height_m - v.roll_axis_height_m);
        let a11 = m_total;
        let a12 = -mh;
        let a22 = v.roll_inertia_kg_m2 + mh * (v.cg_height_m - v.roll_axis_height_m);
        let det = a11 * a22 - a12 * a12;
        Ok(Self {
            vehicle: *v,
            configuration,
            struts,
            x_m,
            y_m,
            static_strut_load_n: load,
            static_tyre_load_n: std::array::from_fn(|i| load[i] + v.unsprung_mass_kg * G_M_PER_S2),
            behind_front_m: std::array::from_fn(|i| v.cg_to_front_axle_m - x_m[i]),
            lat_roll_inverse: [[a22 / det, -a12 / det], [-a12 / det, a11 / det]],
            gas_law: Polytrope::new(v.polytropic_index),
        })
    }

    /// Gas volumes of the six accumulators at strut extensions `ext` (m, extension positive):
    /// `V_i = V_s,i + A_p x_i - A_pr,j x_j`, j = FED_BY[i] (eqs. 3-6, the bracketed volumes).
    pub fn gas_volumes_m3(&self, ext: &[f64; 6]) -> [f64; 6] {
        let ap = self.vehicle.piston_area_m2;
        std::array::from_fn(|i| {
            let j = FED_BY[i];
            self.struts[i].static_volume_m3 + ap * ext[i] - self.struts[j].annulus_area_m2 * ext[j]
        })
    }

    /// Strut forces on the body (up), N, at extensions `ext` and extension rates `rate`:
    ///
    /// ```text
    /// p_g,i = P_s,i (V_s,i / V_i)^κ                        adiabatic gas
    /// Q_i   = A_p ẋ_i - A_pr,j ẋ_j                         oil into the accumulator side
    /// p_c,i = p_g,i - K_i Q_i |Q_i|                         piston chamber, behind the orifice
    /// p_a,i = p_c,k + A_pr,i ẋ_i / G_i,   k = FEEDS[i]     annulus, laminar conductor
    /// F_i   = A_p p_c,i - A_pr,i p_a,i
    /// ```
    pub fn strut_forces_n(&self, ext: &[f64; 6], rate: &[f64; 6]) -> [f64; 6] {
        let ap = self.vehicle.piston_area_m2;
        let vol = self.gas_volumes_m3(ext);
        let chamber: [f64; 6] = std::array::from_fn(|i| {
            let s = &self.struts[i];
            let j = FED_BY[i];
            let v = vol[i].max(MIN_VOLUME_FRACTION * s.static_volume_m3);
            let gas = s.static_pressure_pa * self.gas_law.pow(s.static_volume_m3 / v);
            let q = ap * rate[i] - self.struts[j].annulus_area_m2 * rate[j];
            gas - s.orifice_pa_s2_per_m6 * q * q.abs()
        });
        std::array::from_fn(|i| {
            let s = &self.struts[i];
            if s.annulus_area_m2 == 0.0 {
                return ap * chamber[i];
            }
            let annulus =
                chamber[FEEDS[i]] + s.annulus_area_m2 * rate[i] / s.conductance_m3_per_pa_s;
            ap * chamber[i] - s.annulus_area_m2 * annulus
        })
    }

    /// Strut extensions and their rates in state `y`: body point above station i minus wheel.
    pub fn extensions(&self, y: &[f64]) -> ([f64; 6], [f64; 6]) {
        let ext = std::array::from_fn(|i| {
            y[Z] - self.x_m[i] * y[THETA] + self.y_m[i] * y[PHI] - y[ZT + i]
        });
        let rate = std::array::from_fn(|i| {
            y[Z + 1] - self.x_m[i] * y[THETA + 1] + self.y_m[i] * y[PHI + 1] - y[ZT + 6 + i]
        });
        (ext, rate)
    }

    /// Tyre vertical loads (zero when the wheel lifts off): `T_i + k_t (z_r,i - z_t,i)`.
    pub fn tyre_loads_n(&self, road_m: &[f64; 6], y: &[f64]) -> [f64; 6] {
        std::array::from_fn(|i| {
            (self.static_tyre_load_n[i]
                + self.vehicle.tyre_stiffness_n_per_m * (road_m[i] - y[ZT + i]))
                .max(0.0)
        })
    }

    /// The equations of motion `dy = f(y, inputs)`:
    ///
    /// ```text
    /// M z''               = Σ (F_i - W_i)
    /// I_yy θ''            = -Σ x_i (F_i - W_i)
    /// (I_xx + M h²) φ'' - M h a_y = M g h φ + Σ y_i (F_i - W_i)        h = h_cg - h_ra
    /// m a_y - M h φ''     = Σ F_y,i,   a_y = v' + u r,   m = M + 6 m_t
    /// I_z r'              = Σ x_i F_y,i
    /// m_t z_t,i''         = F_z,i - m_t g - F_i
    /// F_y,i = F_z,i μ_y(α_i),  α_i = atan((v + x_i r)/u) - δ_i  (δ on the front axle only)
    /// ```
    pub fn rhs(&self, tyre: TyreLaw<'_>, inp: &Inputs, y: &[f64], dy: &mut [f64]) {
        let v = &self.vehicle;
        let (ext, rate) = self.extensions(y);
        let f = self.strut_forces_n(&ext, &rate);
        let fz = self.tyre_loads_n(&inp.road_m, y);
        let u = inp.speed_m_per_s;
        let (mut heave, mut pitch, mut roll, mut lat, mut yaw) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut per_load = 0.0;
        for i in 0..6 {
            let d = f[i] - self.static_strut_load_n[i];
            heave += d;
            pitch -= self.x_m[i] * d;
            roll += self.y_m[i] * d;
            if i % 2 == 0 {
                // Both wheels of an axle run at its slip angle.
                let steer = if i < 2 { inp.steer_rad } else { 0.0 };
                let alpha = if u > 0.0 {
                    // atan2(v + x r, u) for u > 0, at the cost of one division and an atan.
                    ((y[V] + self.x_m[i] * y[R]) / u).atan() - steer
                } else {
                    0.0
                };
                per_load = tyre(alpha);
            }
            // A lifted wheel (F_z = 0) carries no lateral force.
            let fy = fz[i] * per_load;
            lat += fy;
            yaw += self.x_m[i] * fy;
            dy[ZT + i] = y[ZT + 6 + i];
            dy[ZT + 6 + i] = (fz[i] - self.static_tyre_load_n[i] - d) / v.unsprung_mass_kg;
        }
        let h = v.cg_height_m - v.roll_axis_height_m;
        roll += v.sprung_mass_kg * G_M_PER_S2 * h * y[PHI];
        let inv = &self.lat_roll_inverse;
        let a_y = inv[0][0] * lat + inv[0][1] * roll;
        let phi_dd = inv[1][0] * lat + inv[1][1] * roll;
        dy[Z] = y[Z + 1];
        dy[Z + 1] = heave / v.sprung_mass_kg;
        dy[PHI] = y[PHI + 1];
        dy[PHI + 1] = phi_dd;
        dy[THETA] = y[THETA + 1];
        dy[THETA + 1] = pitch / v.pitch_inertia_kg_m2;
        dy[V] = a_y - u * y[R];
        dy[R] = yaw / v.yaw_inertia_kg_m2;
    }

    /// Vertical acceleration of the body point above station i: `z'' - x_i θ'' + y_i φ''`.
    pub fn point_acceleration(&self, i: usize, dy: &[f64]) -> f64 {
        dy[Z + 1] - self.x_m[i] * dy[THETA + 1] + self.y_m[i] * dy[PHI + 1]
    }

    /// Linear three-axle bicycle model of this vehicle: `δ = L κ + K a_y` in steady turning,
    /// with axle cornering stiffnesses `c_axle` (N/rad, two tyres). Returns `(L, K)`:
    /// with `S_n = Σ C x^n`, `L = (S0 S2 - S1²) / (C_f (S0 a - S1))`, `K = -m S1 / (C_f (S0 a - S1))`.
    pub fn steady_steer_gains(&self, c_axle: [f64; 3]) -> (f64, f64) {
        let v = &self.vehicle;
        let x = [self.x_m[0], self.x_m[2], self.x_m[4]];
        let s0: f64 = c_axle.iter().sum();
        let s1: f64 = (0..3).map(|k| c_axle[k] * x[k]).sum();
        let s2: f64 = (0..3).map(|k| c_axle[k] * x[k] * x[k]).sum();
        let m = v.sprung_mass_kg + 6.0 * v.unsprung_mass_kg;
        let den = c_axle[0] * (s0 * v.cg_to_front_axle_m - s1);
        ((s0 * s2 - s1 * s1) / den, -m * s1 / den)
    }
}
