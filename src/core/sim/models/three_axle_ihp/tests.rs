//! Tests of the three-axle model against independent expectations: statics, closed-form gas
//! and orifice stiffness/damping, the linear heave frequency, step convergence, and the
//! paper's trends (section 3.1) and Tables 4/6 direction.

// The six stations index several parallel arrays (forces, positions, struts): index loops
// read more plainly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::dynamics::*;
use super::*;
use crate::core::sim::SettingValue;
use crate::core::sim::models::testing::Named;
use crate::core::sim::integrate::{Method, integrate_observed};

fn uniform(gas: f64, damp: f64, rod: f64) -> [AxleDesign; 3] {
    [AxleDesign {
        gas_volume_ratio: gas,
        damping_ratio: damp,
        piston_rod_area_ratio: rod,
    }; 3]
}

fn plant(config: Configuration, gas: f64, damp: f64, rod: f64) -> Plant {
    Plant::new(&PAPER_VEHICLE, &uniform(gas, damp, rod), config).unwrap()
}

/// The nominal design with the three common ratios set.
fn common(gas: f64, damp: f64, rod: f64) -> Suspension {
    Suspension {
        gas_volume_ratio: gas,
        damping_ratio: damp,
        piston_rod_area_ratio: rod,
        ..Suspension::NOMINAL
    }
}

fn nominal_params() -> Vec<f64> {
    ThreeAxleIhp::new()
        .info
        .parameters
        .iter()
        .map(|p| p.nominal)
        .collect()
}

fn default_vehicle() -> Vec<f64> {
    ThreeAxleIhp::new()
        .info
        .vehicle
        .iter()
        .map(|d| d.default)
        .collect()
}

/// Runs a scenario (0 both, 1 ride, 2 lane change) with common ratios and a configuration.
fn responses(scenario: usize, config: usize, gas: f64, damp: f64, rod: f64) -> Named {
    let m = ThreeAxleIhp::new();
    let p = common(gas, damp, rod).to_vec();
    let mut run = m.info.default_run(scenario);
    m.info
        .set_setting(&mut run, "configuration", SettingValue::Choice(config))
        .unwrap();
    Named::of(&m.info, scenario, m.simulate(&run, &p, &default_vehicle()).unwrap())
}

const INTER: usize = 0;
const UNCON: usize = 1;
/// Responses of the ride (and of `ride-and-lane-change`).
const SUM: &str = "weighted_rms_vertical_acceleration_sum_m_per_s2";
const ROLL_ACC: &str = "rms_roll_acceleration_rad_per_s2";
const PITCH_ACC: &str = "rms_pitch_acceleration_rad_per_s2";
const MAX_ROLL: &str = "max_roll_angle_rad";
const MAX_LAT_ACC: &str = "max_lateral_acceleration_m_per_s2";

#[test]
fn static_loads_carry_the_weight_with_no_pitch_moment_for_every_rod_ratio() {
    for (config, rod) in [
        (Configuration::Unconnected, 1.0),
        (Configuration::Interconnected, 1.0),
        (Configuration::Interconnected, 0.8),
        (Configuration::Interconnected, 0.6),
    ] {
        let p = plant(config, 1.0, 1.0, rod);
        let f = p.strut_forces_n(&[0.0; 6], &[0.0; 6]);
        let weight = PAPER_VEHICLE.sprung_mass_kg * G_M_PER_S2;
        let total: f64 = f.iter().sum();
        let moment: f64 = (0..6).map(|i| p.x_m[i] * f[i]).sum();
        let roll: f64 = (0..6).map(|i| p.y_m[i] * f[i]).sum();
        // Exact statics up to the LU solve's round-off on ~1e4 N loads.
        assert!(
            (total - weight).abs() < 1e-6 * weight,
            "{total} vs {weight}"
        );
        assert!(moment.abs() < 1e-6 * weight, "pitch moment {moment}");
        assert!(roll.abs() < 1e-6 * weight, "roll moment {roll}");
        for i in 0..6 {
            assert!((f[i] - p.static_strut_load_n[i]).abs() < 1e-6 * weight);
        }
        // The load distribution follows Table 2's pressures to within the 0.4 % moment fix.
        let scale = f[0] / (PAPER_VEHICLE.table_pressure_pa[0] * PAPER_VEHICLE.piston_area_m2);
        for k in 0..3 {
            let r = f[2 * k]
                / (PAPER_VEHICLE.table_pressure_pa[k] * PAPER_VEHICLE.piston_area_m2)
                / scale;
            assert!((r - 1.0).abs() < 0.01, "axle {k}: {r}");
        }
    }
}

#[test]
fn rest_is_an_equilibrium_of_the_equations_of_motion() {
    let p = plant(Configuration::Interconnected, 1.0, 1.0, 0.7);
    let tyre = tyre_law();
    let mut dy = [1.0; STATES];
    let inputs = Inputs {
        speed_m_per_s: 16.0,
        steer_rad: 0.0,
        road_m: [0.0; 6],
    };
    p.rhs(&tyre, &inputs, &[0.0; STATES], &mut dy);
    // Accelerations of order force round-off / mass: 1e-6 N / 150 kg.
    assert!(dy.iter().all(|d| d.abs() < 1e-8), "{dy:?}");
}

fn numeric_stiffness(p: &Plant, shape: [f64; 6], i: usize) -> f64 {
    let h = 1e-6;
    let e: [f64; 6] = std::array::from_fn(|k| h * shape[k]);
    let m: [f64; 6] = std::array::from_fn(|k| -h * shape[k]);
    -(p.strut_forces_n(&e, &[0.0; 6])[i] - p.strut_forces_n(&m, &[0.0; 6])[i]) / (2.0 * h)
}

#[test]
fn heave_and_roll_stiffness_equal_the_adiabatic_closed_forms() {
    // Uniform extension: V_i = V_s + A_r x, and A_p P_i - A_pr P_k = W_i, so
    // k_heave,i = κ W_i A_r / V_s. Roll (x_i = ±x by side): every link crosses sides, so
    // V_i = V_s ± (A_p + A_pr) x and k_roll,i = κ (A_p + A_pr)(A_p P_i + A_pr P_k) / V_s.
    let v = PAPER_VEHICLE;
    for rod in [1.0, 0.8, 0.6] {
        let p = plant(Configuration::Interconnected, 1.3, 1.0, rod);
        let apr = v.piston_area_m2 * (1.0 - rod);
        let ar = v.piston_area_m2 - apr;
        let vs = 1.3 * v.nominal_gas_volume_m3;
        let roll_shape: [f64; 6] = std::array::from_fn(|i| p.y_m[i].signum());
        for i in 0..6 {
            let heave = v.polytropic_index * p.static_strut_load_n[i] * ar / vs;
            let got = numeric_stiffness(&p, [1.0; 6], i);
            // Central difference of a smooth power law at h = 1 µm: ~1e-7 relative.
            assert!(
                (got / heave - 1.0).abs() < 1e-5,
                "rod {rod}, {i}: {got} vs {heave}"
            );
            let k = FEEDS[i];
            let roll = v.polytropic_index
                * (v.piston_area_m2 + apr)
                * (v.piston_area_m2 * p.struts[i].static_pressure_pa
                    + apr * p.struts[k].static_pressure_pa)
                / vs;
            let got = numeric_stiffness(&p, roll_shape, i) * roll_shape[i];
            assert!(
                (got / roll - 1.0).abs() < 1e-5,
                "rod {rod}, {i}: {got} vs {roll}"
            );
        }
    }
}

#[test]
fn lowering_the_rod_ratio_softens_heave_and_stiffens_roll() {
    // Paper section 2: the interconnection raises roll stiffness without raising the vertical.
    let ratio = |rod: f64| {
        let p = plant(Configuration::Interconnected, 1.0, 1.0, rod);
        let roll_shape: [f64; 6] = std::array::from_fn(|i| p.y_m[i].signum());
        let heave: f64 = (0..6).map(|i| numeric_stiffness(&p, [1.0; 6], i)).sum();
        let roll: f64 = (0..6)
            .map(|i| numeric_stiffness(&p, roll_shape, i) * roll_shape[i])
            .sum();
        (heave, roll)
    };
    let (h1, r1) = ratio(1.0);
    let (h6, r6) = ratio(0.6);
    // Closed forms: heave ∝ n_Ar (0.6x), roll ∝ (2 - n_Ar)² (A_p P_i + A_pr P_k)/... ≈ 1.96/0.6 ... > 2x.
    assert!((h6 / h1 - 0.6).abs() < 1e-6, "heave ratio {}", h6 / h1);
    assert!(r6 / r1 > 2.0, "roll ratio {}", r6 / r1);
    let unconnected = plant(Configuration::Unconnected, 1.0, 1.0, 0.6);
    let h_u: f64 = (0..6)
        .map(|i| numeric_stiffness(&unconnected, [1.0; 6], i))
        .sum();
    assert!(
        (h_u / h1 - 1.0).abs() < 1e-9,
        "n_Ar = 1 is mathematically unconnected"
    );
}

#[test]
fn orifice_and_conductor_forces_equal_their_closed_forms() {
    // Uniform rate ẋ: Q = A_r ẋ in every unit, so F_i - W_i = -K A_r³ ẋ|ẋ| - A_pr² ẋ / G_i.
    let v = PAPER_VEHICLE;
    for (rod, damp) in [(1.0, 1.0), (0.7, 2.0), (0.6, 0.4)] {
        let p = plant(Configuration::Interconnected, 1.0, damp, rod);
        let apr = v.piston_area_m2 * (1.0 - rod);
        let ar = v.piston_area_m2 - apr;
        let area = 0.25 * std::f64::consts::PI * v.orifice_diameter_m.powi(2);
        let k = damp * v.oil_density_kg_per_m3 / (2.0 * (v.discharge_coefficient * area).powi(2));
        for xd in [0.3, -0.1] {
            let f = p.strut_forces_n(&[0.0; 6], &[xd; 6]);
            for i in 0..6 {
                let expected = -k * ar.powi(3) * xd * xd.abs()
                    - apr * apr * xd / p.struts[i].conductance_m3_per_pa_s;
                let got = f[i] - p.static_strut_load_n[i];
                assert!(
                    (got - expected).abs() < 1e-9 * p.static_strut_load_n[i],
                    "{got} vs {expected}"
                );
            }
        }
    }
}

#[test]
fn small_free_heave_oscillation_has_the_two_mass_closed_form_frequency() {
    // Heave does not couple into pitch or roll (k_i ∝ W_i, Σ x_i W_i = 0), so the body mode is
    // that of M on K_s = κ A_r M g / V_s in series with 6 m_t on 6 k_t:
    // ω² roots of M·6m_t ω⁴ - (K_s(M + 6m_t) + 6k_t M) ω² + K_s 6 k_t = 0.
    let v = PAPER_VEHICLE;
    let p = plant(Configuration::Interconnected, 1.0, 0.05, 0.8);
    let ar = 0.8 * v.piston_area_m2;
    let ks = v.polytropic_index * ar * v.sprung_mass_kg * G_M_PER_S2 / v.nominal_gas_volume_m3;
    let (m, mu, kt) = (
        v.sprung_mass_kg,
        6.0 * v.unsprung_mass_kg,
        6.0 * v.tyre_stiffness_n_per_m,
    );
    let b = ks * (m + mu) + kt * m;
    let w2 = (b - (b * b - 4.0 * m * mu * ks * kt).sqrt()) / (2.0 * m * mu);
    let expected_period = 2.0 * std::f64::consts::PI / w2.sqrt();
    // Start in the body mode shape (wheels at z_t = z ks/(ks + kt - mu w²)) with 2 mm.
    let z0 = 2e-3;
    let zt0 = z0 * ks / (ks + kt - mu * w2);
    let tyre = tyre_law();
    let f = |_t: f64, y: &[f64], dy: &mut [f64]| {
        p.rhs(
            &tyre,
            &Inputs {
                speed_m_per_s: 10.0,
                steer_rad: 0.0,
                road_m: [0.0; 6],
            },
            y,
            dy,
        )
    };
    let mut y = [0.0; STATES];
    y[Z] = z0;
    for i in 0..6 {
        y[ZT + i] = zt0;
    }
    let dt = 1e-3;
    let mut crossings = Vec::new();
    let mut prev = y[Z];
    let method = Method::Rk4 { step_s: dt };
    integrate_observed(&method, f, 0.0, &y, 8000.0 * dt, dt, |t, y| {
        if prev > 0.0 && y[Z] <= 0.0 {
            // Linear interpolation of the downward zero crossing.
            crossings.push(t - dt + dt * prev / (prev - y[Z]));
        }
        prev = y[Z];
        Ok(())
    })
    .unwrap();
    assert!(crossings.len() >= 4, "{crossings:?}");
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    // The residual quadratic damping (n_Damp = 0.05) and 0.1 % gas nonlinearity shift the
    // frequency by far less than 0.5 %; interpolated crossings resolve it to ~1e-5 s.
    assert!(
        (period / expected_period - 1.0).abs() < 5e-3,
        "{period} vs {expected_period}"
    );
}

#[test]
fn the_steady_steer_gains_reproduce_the_bicycle_model_steady_state() {
    // Drive the full model with a constant small steer at 15 m/s until steady; then
    // δ = L κ + K a_y with the closed-form L and K (tyres linear at 0.2°).
    let p = plant(Configuration::Interconnected, 1.0, 1.0, 0.8);
    let tyre = tyre_law();
    let c_axle: [f64; 3] = std::array::from_fn(|k| {
        let fz = p.static_tyre_load_n[2 * k];
        2.0 * fz * (tyre(-1e-5) - tyre(1e-5)) / 2e-5
    });
    let (l, k_us) = p.steady_steer_gains(c_axle);
    let (u, delta) = (15.0, 0.2f64.to_radians());
    let mut last = (0.0, 0.0);
    run(
        &p,
        |_| Inputs {
            speed_m_per_s: u,
            steer_rad: delta,
            road_m: [0.0; 6],
        },
        &Method::Rk4 { step_s: 1e-3 },
        1e-3,
        15_000,
        |_, y, _, _| last = (y[R], y[PHI]),
    )
    .unwrap();
    let kappa = last.0 / u;
    let predicted = delta / (l + k_us * u * u);
    // The MF is 0.3 % below linear at 0.2° and roll/load transfer are second order: 2 %.
    assert!(
        (kappa / predicted - 1.0).abs() < 0.02,
        "{kappa} vs {predicted}"
    );
}

#[test]
fn halving_the_step_changes_the_responses_by_less_than_a_thousandth() {
    let m = ThreeAxleIhp::new();
    let p = nominal_params();
    let run = m.info.default_run(0);
    let at = |dt: f64| {
        let veh = VehicleData {
            time_step_s: dt,
            ..VehicleData::DEFAULT
        };
        Named::of(&m.info, 0, m.simulate(&run, &p, &veh.to_vec()).unwrap())
    };
    let (r2, r1, r05) = (at(2e-3), at(1e-3), at(5e-4));
    for (k, _) in r1.iter() {
        let d1 = (r2[k] - r1[k]).abs();
        let d05 = (r1[k] - r05[k]).abs();
        if k == MAX_LAT_ACC {
            // The (1 - cos) path's curvature, hence the road-wheel angle, steps at the start and
            // end of the lane change, and the peak lateral acceleration sits on that step: its
            // sampled maximum converges at first order (the change halves per halving).
            assert!(
                d05 <= 0.6 * d1 + 1e-12 && d05 <= 5e-3 * r05[k],
                "response {k}: {d1} then {d05}"
            );
            continue;
        }
        // RK4 errors fall ~16x per halving; the weighting filter's bilinear warping and the
        // road's sampling change with the step too, so only the size is checked: at 1 ms the
        // change on halving is under 1e-3 of the response.
        assert!(
            d05 <= 1e-3 * r05[k].abs() + 1e-12,
            "response {k}: {d1} then {d05}"
        );
    }
}

#[test]
fn validation_section_3_1_trends_of_the_ride_responses() {
    // Lower gas volume → stiffer → higher vertical, roll and pitch accelerations.
    for config in [INTER, UNCON] {
        let soft = responses(1, config, 2.5, 1.0, 0.8);
        let mid = responses(1, config, 1.0, 1.0, 0.8);
        let stiff = responses(1, config, 0.4, 1.0, 0.8);
        for k in [SUM, ROLL_ACC, PITCH_ACC] {
            assert!(
                stiff[k] > mid[k] && mid[k] > soft[k],
                "config {config} response {k}"
            );
        }
    }
    // Lower rod ratio → lower vertical acceleration, higher roll and pitch acceleration, from
    // n_Ar 1 to 0.6 (the paper's range): at the paper's interconnected optimum (n_V30 2.5,
    // n_Damp 0.4) and at the nominal gas volume with high damping. At n_V30 = n_Damp = 1 the
    // vertical trend reverses below n_Ar 0.8 (1.054, 1.047, 1.138 m/s² at 1, 0.8, 0.6): the
    // heave damping falls as n_Ar³ and is already at its optimum there (see the docs).
    for (gas, damp) in [(2.5, 0.4), (1.0, 2.5)] {
        let r1 = responses(1, INTER, gas, damp, 1.0);
        let r6 = responses(1, INTER, gas, damp, 0.6);
        assert!(r6[SUM] < r1[SUM], "sum {} vs {}", r6[SUM], r1[SUM]);
        for k in [ROLL_ACC, PITCH_ACC] {
            assert!(
                r6[k] > r1[k],
                "{gas} {damp}: response {k} {} vs {}",
                r6[k],
                r1[k]
            );
        }
    }
}

#[test]
fn validation_section_3_1_trends_of_the_lane_change_roll_angle() {
    let roll = |gas, damp, rod| responses(2, INTER, gas, damp, rod)[LC_MAX_ROLL];
    let base = roll(1.0, 1.0, 0.8);
    assert!(roll(0.5, 1.0, 0.8) < base, "lower gas volume, less roll");
    assert!(roll(1.0, 2.0, 0.8) < base, "more damping, less roll");
    assert!(roll(1.0, 1.0, 0.6) < base, "lower rod ratio, less roll");
    // The volume ratio has the stronger influence: over the paper's ranges.
    let by_gas = roll(2.5, 1.0, 0.8) - roll(0.4, 1.0, 0.8);
    let by_damp = roll(1.0, 0.4, 0.8) - roll(1.0, 2.5, 0.8);
    assert!(by_gas > by_damp, "gas {by_gas} vs damping {by_damp}");
}

/// Best comfort (sum response) on a grid subject to the roll limit: (sum, roll, gas, damping).
fn best_on_grid(config: usize, limit_rad: f64) -> (f64, f64, f64, f64) {
    let rods: &[f64] = if config == INTER { &[0.6, 0.8] } else { &[1.0] };
    let mut best = (f64::INFINITY, 0.0, 0.0, 0.0);
    for &gas in &[0.4, 0.6, 0.85, 1.2, 1.45, 1.7, 2.1, 2.5] {
        for &damp in &[0.4, 0.8, 1.3, 2.5] {
            for &rod in rods {
                let r = responses(0, config, gas, damp, rod);
                if r[MAX_ROLL] <= limit_rad && r[SUM] < best.0 {
                    best = (r[SUM], r[MAX_ROLL], gas, damp);
                }
            }
        }
    }
    best
}

#[test]
fn validation_tables_4_and_6_interconnected_beats_unconnected_at_the_same_roll_limit() {
    // Paper Table 4: 55 % at 8°, 62 % at 4° (its genetic algorithm over the continuous box).
    for (limit_deg, paper_pct) in [(8.0f64, 55.0), (4.0, 62.0)] {
        let limit = limit_deg.to_radians();
        let uncon = best_on_grid(UNCON, limit);
        let inter = best_on_grid(INTER, limit);
        let gain = 100.0 * (1.0 - inter.0 / uncon.0);
        eprintln!(
            "{limit_deg}°: unconnected {uncon:?}, interconnected {inter:?}, improvement {gain:.1} %"
        );
        assert!(inter.0 < uncon.0, "{limit_deg}°: {inter:?} vs {uncon:?}");
        // The 8 x 4 grid places the unconnected optimum on the roll limit only to within one
        // grid step (about 0.5° of roll, a few % of acceleration): 6 percentage points.
        assert!(
            (gain - paper_pct).abs() < 6.0,
            "{limit_deg}°: {gain:.1} % vs the paper's {paper_pct} %"
        );
    }
}

/// The paper's optimum sets (Tables 5, 7, 8) as per-axle (gas, damping, rod) triples.
fn per_axle(config: usize, axles: [[f64; 3]; 3], scenario: usize) -> Named {
    let m = ThreeAxleIhp::new();
    let [front, intermediate, rear] = axles;
    let p = Suspension {
        front_gas_volume_ratio: front[0],
        intermediate_gas_volume_ratio: intermediate[0],
        rear_gas_volume_ratio: rear[0],
        front_damping_ratio: front[1],
        intermediate_damping_ratio: intermediate[1],
        rear_damping_ratio: rear[1],
        front_piston_rod_area_ratio: front[2],
        intermediate_piston_rod_area_ratio: intermediate[2],
        rear_piston_rod_area_ratio: rear[2],
        ..common(1.0, 1.0, 1.0)
    }
    .to_vec();
    let mut run = m.info.default_run(scenario);
    m.info
        .set_setting(&mut run, "configuration", SettingValue::Choice(config))
        .unwrap();
    Named::of(&m.info, scenario, m.simulate(&run, &p, &default_vehicle()).unwrap())
}

#[test]
fn validation_section_3_1_damping_ratio_has_an_interior_ride_minimum() {
    // "There is a certain damping ratio resulting in minimum acceleration": the summed vertical
    // acceleration of the unconnected vehicle at the nominal gas volume, and the roll
    // acceleration of the interconnected one (n_Ar 0.8), over the paper's range 0.4-2.5.
    let damps = [0.4, 0.55, 0.7, 1.0, 1.4, 1.8, 2.5];
    let interior = |values: &[f64], margin: f64, what: &str| {
        let (k, min) = values
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, v)| (k, *v))
            .unwrap();
        eprintln!("{what}: {values:?}");
        assert!(
            k > 0 && k + 1 < values.len(),
            "{what}: minimum at {}",
            damps[k]
        );
        let ends = values[0].min(values[values.len() - 1]);
        assert!(min < (1.0 - margin) * ends, "{what}: {min} vs ends {ends}");
    };
    let vertical: Vec<f64> = damps
        .iter()
        .map(|&d| responses(1, UNCON, 1.0, d, 1.0)[SUM])
        .collect();
    // Measured 3 % below both ends; 1 % keeps it clear of the road realisation's noise.
    interior(&vertical, 0.01, "unconnected vertical");
    let roll: Vec<f64> = damps
        .iter()
        .map(|&d| responses(1, INTER, 1.0, d, 0.8)[ROLL_ACC])
        .collect();
    interior(&roll, 0.0, "interconnected roll acceleration");
}

#[test]
fn validation_table_4_roll_angle_of_the_unconnected_ride_optimum() {
    // Table 4/5: n_V30 1.47, n_Damp 0.83 unconnected rolls 7.9° in the paper's lane change.
    // This is the calibration point of the default lane-change length (27 m); the tolerance is
    // the paper's last digit plus the 0.28°/m of a 1 m step in the length.
    let roll = responses(2, UNCON, 1.47, 0.83, 1.0)[LC_MAX_ROLL].to_degrees();
    assert!((roll - 7.9).abs() < 0.35, "{roll}°");
}

#[test]
fn validation_tables_4_to_8_accelerations_and_gains_at_the_papers_optimum_sets() {
    // (config, per-axle sets, paper acceleration m/s², paper roll °), Tables 4-8.
    let common = |g: f64, d: f64, r: f64| [[g, d, r]; 3];
    let cases = [
        ("T5 uncon 8°", UNCON, common(1.47, 0.83, 1.0), 0.90, 7.9),
        ("T5 inter 8°", INTER, common(2.50, 0.40, 0.60), 0.43, 4.4),
        ("T5 uncon 4°", UNCON, common(0.76, 1.73, 1.0), 1.32, 4.0),
        ("T5 inter 4°", INTER, common(2.26, 0.50, 0.60), 0.48, 4.0),
        (
            "T7 uncon 8°",
            UNCON,
            [[1.00, 1.61, 1.0], [1.47, 0.41, 1.0], [2.50, 0.42, 1.0]],
            0.77,
            7.7,
        ),
        (
            "T7 inter 8°",
            INTER,
            [[2.45, 0.76, 0.63], [2.45, 0.43, 0.62], [2.50, 0.41, 0.63]],
            0.46,
            5.0,
        ),
        (
            "T8 uncon 4°",
            UNCON,
            [[0.50, 2.50, 1.0], [0.44, 0.77, 1.0], [2.50, 0.41, 1.0]],
            1.00,
            4.0,
        ),
        (
            "T8 inter 4°",
            INTER,
            [[2.39, 1.28, 0.65], [1.82, 0.41, 0.61], [2.47, 0.50, 0.60]],
            0.48,
            3.9,
        ),
    ];
    let got: Vec<(f64, f64)> = cases
        .iter()
        .map(|c| {
            let r = per_axle(c.1, c.2, 0);
            (r[SUM], r[MAX_ROLL].to_degrees())
        })
        .collect();
    for (c, g) in cases.iter().zip(&got) {
        eprintln!(
            "{}: acceleration {:.3} (paper {}), roll {:.2}° (paper {})",
            c.0, g.0, c.3, g.1, c.4
        );
    }
    // Table 4 accelerations at the Table 5 sets: the default road (class B, 60 km/h) is the
    // class whose level matches (class C doubles them). 12 %: the paper's two digits (up to
    // 6 % on 0.43) plus the 5 s, single-seed road sample.
    for k in 0..4 {
        let rel = got[k].0 / cases[k].3 - 1.0;
        assert!(
            rel.abs() < 0.12,
            "{}: {:.3} vs {}",
            cases[k].0,
            got[k].0,
            cases[k].3
        );
    }
    // The lane change is calibrated on the Table 5 unconnected ride optimum (7.9°); the
    // per-axle unconnected ride optimum of Table 7 (7.7°) is then an independent check.
    assert!((got[4].1 - 7.7).abs() < 0.5, "T7 roll {}", got[4].1);
    // Gains: Table 4 states 55 % and 62 %; Table 6 40 % and 52 % (from its rounded numbers).
    // 3 points for the common sets (the paper's own rounding is 1-2 points); 7 points per axle,
    // where our Table 8 unconnected set is 34 % above the paper's 1.00 m/s².
    for (pair, paper, tol) in [
        ((0, 1), 55.0, 3.0),
        ((2, 3), 62.0, 3.0),
        ((4, 5), 40.0, 7.0),
        ((6, 7), 52.0, 7.0),
    ] {
        let ours = 100.0 * (1.0 - got[pair.1].0 / got[pair.0].0);
        eprintln!(
            "{} -> {}: gain {ours:.1} % (paper {paper} %)",
            cases[pair.0].0, cases[pair.1].0
        );
        assert!((ours - paper).abs() < tol, "{ours} vs {paper}");
    }
}

#[test]
fn the_model_rejects_bad_inputs_with_named_errors() {
    let m = ThreeAxleIhp::new();
    let veh = default_vehicle();
    let run = m.info.default_run(1);
    let p = common(0.0, 1.0, 0.8).to_vec();
    assert!(matches!(
        m.simulate(&run, &p, &veh),
        Err(SimError::OutOfRange { .. })
    ));
    let p = Suspension {
        front_gas_volume_ratio: 8.0, // effective 64 > 10
        ..common(8.0, 1.0, 0.8)
    }
    .to_vec();
    match m.simulate(&run, &p, &veh) {
        Err(SimError::OutOfRange { name, .. }) => assert!(name.contains("front_gas_volume_ratio")),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        m.simulate(&run, &p[..5], &veh),
        Err(SimError::Arity { .. })
    ));
}

#[test]
fn the_parameters_and_vehicle_data_decode_by_name() {
    // The catalogue is the structs' (same names, same order), and each value given in the
    // catalogue's order lands in the field of its name; the default vehicle data are the
    // paper's vehicle and the 1 kHz step.
    let info = ThreeAxleIhp::new().info;
    let names = |list: Vec<&'static str>| list;
    assert_eq!(
        names(info.parameters.iter().map(|p| p.name).collect()),
        Suspension::NAMES
    );
    assert_eq!(
        names(info.vehicle.iter().map(|d| d.name).collect()),
        VehicleData::NAMES
    );
    let distinct = |n: usize| (0..n).map(|k| 1000.0 + k as f64).collect::<Vec<f64>>();
    let p = Suspension::from_slice(&distinct(info.parameters.len())).unwrap();
    for (k, entry) in info.parameters.iter().enumerate() {
        assert_eq!(p.get(entry.name), Some(1000.0 + k as f64), "{}", entry.name);
    }
    let v = VehicleData::from_slice(&distinct(info.vehicle.len())).unwrap();
    for (k, entry) in info.vehicle.iter().enumerate() {
        assert_eq!(v.get(entry.name), Some(1000.0 + k as f64), "{}", entry.name);
    }
    // The dynamics' vehicle reads the named fields: the three static pressures and the three
    // conductances front to rear.
    let (plant_vehicle, dt) = v.vehicle();
    let at = |name: &str| v.get(name).unwrap();
    assert_eq!(
        plant_vehicle.table_pressure_pa,
        [
            at("front_static_pressure_pa"),
            at("intermediate_static_pressure_pa"),
            at("rear_static_pressure_pa")
        ]
    );
    assert_eq!(
        plant_vehicle.conductance_m3_per_pa_s,
        [
            at("front_conductance_m3_per_pa_s"),
            at("intermediate_conductance_m3_per_pa_s"),
            at("rear_conductance_m3_per_pa_s")
        ]
    );
    assert_eq!(plant_vehicle.orifice_diameter_m, at("orifice_diameter_m"));
    assert_eq!(dt, at("time_step_s"));
    assert_eq!(VehicleData::DEFAULT.vehicle(), (PAPER_VEHICLE, TIME_STEP_S));
    // The per-axle designs multiply the common ratio by the axle's own factor.
    let d = axle_designs(&Suspension {
        gas_volume_ratio: 2.0,
        rear_gas_volume_ratio: 0.5,
        intermediate_damping_ratio: 1.5,
        front_piston_rod_area_ratio: 0.75,
        ..Suspension::NOMINAL
    })
    .unwrap();
    assert_eq!(
        [d[0].gas_volume_ratio, d[1].gas_volume_ratio, d[2].gas_volume_ratio],
        [2.0, 2.0, 1.0]
    );
    assert_eq!(d[1].damping_ratio, 1.5);
    assert_eq!(d[0].piston_rod_area_ratio, 0.8 * 0.75);
}

#[test]
fn every_scenario_returns_its_declared_responses() {
    let m = ThreeAxleIhp::new();
    for (i, sc) in m.info.scenarios.iter().enumerate() {
        let r = m
            .simulate(
                &m.info.default_run(i),
                &nominal_params(),
                &default_vehicle(),
            )
            .unwrap();
        assert_eq!(r.len(), sc.responses.len(), "{}", sc.name);
        assert!(
            r.iter().all(|x| x.is_finite() && *x >= 0.0),
            "{}: {r:?}",
            sc.name
        );
        let names: Vec<&str> = sc.responses.iter().map(|r| r.name).collect();
        assert!(sc.default_objectives.resolve(&names).is_ok());
    }
}

/// Index of the `steering-series` and `lane-change` scenarios, and the lane-change responses.
const SERIES: usize = 3;
const LANE: usize = 2;
const LC_MAX_ROLL: &str = "max_roll_angle_rad";
const LC_MAX_LAT_ACC: &str = "max_lateral_acceleration_m_per_s2";
const LC_MIN_TYRE: &str = "min_tyre_load_ratio";

/// Runs `steering-series` unconnected at the nominal design with this curve at 60 km/h.
fn series_evaluation(x: Vec<f64>, y: Vec<f64>) -> (Named, LaneChangeResult) {
    let m = ThreeAxleIhp::new();
    let mut run = m.info.default_run(SERIES);
    m.info
        .set_setting(&mut run, "configuration", SettingValue::Choice(UNCON))
        .unwrap();
    m.info
        .set_setting(&mut run, "steering_angle", SettingValue::Series(Series { x, y }))
        .unwrap();
    check_run(&m.info, &run).unwrap();
    let job = Scenario::of(&m.info, &run).unwrap().job();
    let (r, _, lane) = evaluate(&job, &nominal_params(), &default_vehicle()).unwrap();
    (Named::of(&m.info, SERIES, r), lane.unwrap())
}

/// The default single lane change (unconnected, nominal design) sampled every `h_s` from 0 to
/// its end, ending on 0 (the steer after the path ends); with `capture_steps` the curvature
/// steps at the start and end are kept by extra points 1 µs inside the path.
fn sampled_lane_change(h_s: f64, capture_steps: bool) -> (Vec<f64>, Vec<f64>) {
    let m = ThreeAxleIhp::new();
    let mut run = m.info.default_run(LANE);
    m.info
        .set_setting(&mut run, "configuration", SettingValue::Choice(UNCON))
        .unwrap();
    let s = Scenario::of(&m.info, &run).unwrap().job().lane_change.unwrap();
    let (v, _) = VehicleData::DEFAULT.vehicle();
    let designs = axle_designs(&Suspension::NOMINAL).unwrap();
    let plant = Plant::new(&v, &designs, Configuration::Unconnected).unwrap();
    let steering = lane_change_steering(&plant, &s).unwrap();
    let end = steering.duration_s().unwrap();
    let mut x: Vec<f64> = (0..)
        .map(|k| k as f64 * h_s)
        .take_while(|t| *t < end - 1e-9)
        .collect();
    if capture_steps {
        let eps = 1e-6;
        for t in [LANE_CHANGE_START_S + eps, end - eps] {
            let i = x.partition_point(|&xi| xi < t);
            if x[i - 1] < t && x.get(i).is_none_or(|&xi| xi > t) {
                x.insert(i, t);
            }
        }
    }
    let mut y: Vec<f64> = x
        .iter()
        .map(|&t| steering.road_wheel_angle_rad(t))
        .collect();
    x.push(end);
    y.push(0.0);
    (x, y)
}

#[test]
fn steering_series_of_the_sampled_lane_change_reproduces_the_lane_change() {
    // The lane change integrated as a series is (RK4 at the output step), so that the two
    // differ by the steer alone (the scenario's DP54 is 3.7e-4 closer to the converged roll).
    let reference = {
        let m = ThreeAxleIhp::new();
        let mut run = m.info.default_run(LANE);
        m.info
            .set_setting(&mut run, "configuration", SettingValue::Choice(UNCON))
            .unwrap();
        let s = Scenario::of(&m.info, &run).unwrap().job().lane_change.unwrap();
        let (v, dt) = VehicleData::DEFAULT.vehicle();
        let designs = axle_designs(&common(1.0, 1.0, 1.0)).unwrap();
        let plant = Plant::new(&v, &designs, Configuration::Unconnected).unwrap();
        let steering = lane_change_steering(&plant, &s).unwrap();
        let r = steered(&plant, &steering, s.speed_m_per_s, &Method::Rk4 { step_s: dt }, dt).unwrap();
        Named {
            names: vec![
                LC_MAX_ROLL,
                LC_MAX_LAT_ACC,
                "max_yaw_rate_rad_per_s",
                "max_roll_rate_rad_per_s",
                LC_MIN_TYRE,
            ],
            values: vec![
                r.max_roll_rad,
                r.max_lateral_acc_m_per_s2,
                r.max_yaw_rate_rad_per_s,
                r.max_roll_rate_rad_per_s,
                r.min_tyre_load_ratio,
            ],
        }
    };
    // The scenario's own run (DP54) differs from it by RK4's error at 1 ms: 1.0e-3 on the peak
    // lateral acceleration (first order, on the curvature step), 3.7e-4 on the roll.
    let scenario = responses(LANE, UNCON, 1.0, 1.0, 1.0);
    assert_eq!(scenario.names.len(), reference.names.len());
    for (name, b) in reference.iter() {
        let a = scenario[name];
        assert!((a - b).abs() <= 2e-3 * b.abs(), "{name}: {a} vs {b}");
    }
    // With the steps kept, the series differs from the path steer only by linear
    // interpolation of δ = δ_0 cos(π u (t - t_0)/X) between 10 ms samples: at most
    // δ_0 (π u h/X)² / 8 = 4.7e-5 δ_0 (u = 16.67 m/s, X = 27 m), plus two 1 µs ramps (impulse
    // 1e-6 δ_0 s against the half period's 0.5 δ_0 s). A peak response then moves by at most
    // that relative steer error times the ratio of the steer-to-response gain (L1 norm of the
    // impulse response) to the nominal peak per δ_0; for this non-resonant manoeuvre that
    // ratio is below 2, so 1e-4 relative (2 × 4.7e-5) bounds every response (the tyre-load
    // ratio relative to its drop from 1). Measured: at most 3.8e-5 (the roll rate).
    let (x, y) = sampled_lane_change(0.01, true);
    let (r, _) = series_evaluation(x, y);
    for (name, want) in reference.iter() {
        let scale = if name == LC_MIN_TYRE { 1.0 - want } else { want };
        let d = (r[name] - want).abs();
        assert!(d <= 1e-4 * scale, "{name}: {} vs {want}", r[name]);
    }
    // Plain sampling ramps each curvature step over one interval: a missing triangle of
    // δ_0 h/2 at the start and end, against the half period's δ_0 X/(π u): π u h/(2 X) = 1 % of
    // the manoeuvre's steer impulse at 10 ms per step, so the roll angle (an integral of the
    // steer) is within 2 %. The peak lateral acceleration sits on the first step (the tyre
    // force follows the steer directly, before yaw builds up), so the ramp cuts it at first
    // order in h: halving the interval halves its error.
    let plain = |h: f64| {
        let (x, y) = sampled_lane_change(h, false);
        series_evaluation(x, y).0
    };
    let (r10, r5) = (plain(0.01), plain(0.005));
    let roll = (r10[LC_MAX_ROLL] - reference[LC_MAX_ROLL]).abs();
    assert!(
        roll <= 0.02 * reference[LC_MAX_ROLL],
        "max roll {} vs {}",
        r10[LC_MAX_ROLL],
        reference[LC_MAX_ROLL]
    );
    let (d10, d5) = (
        (r10[LC_MAX_LAT_ACC] - reference[LC_MAX_LAT_ACC]).abs(),
        (r5[LC_MAX_LAT_ACC] - reference[LC_MAX_LAT_ACC]).abs(),
    );
    assert!(
        d5 <= 0.6 * d10 && d10 <= 0.05 * reference[LC_MAX_LAT_ACC],
        "{d10} then {d5}"
    );
}

#[test]
fn a_zero_steering_series_keeps_the_truck_straight() {
    let (r, lane) = series_evaluation(vec![0.0, 2.0], vec![0.0, 0.0]);
    // No steer: the slip angles are zero and the Magic Formula (no shifts) gives no lateral
    // force, and the vehicle is left/right symmetric, so roll comes only from round-off in
    // summing mirror strut forces (~1e-12 of ~1e4 N loads); rest residual accelerations
    // are < 1e-8 (the equilibrium test), so over 5 s angles and rates stay below 1e-7.
    for name in [
        LC_MAX_ROLL,
        LC_MAX_LAT_ACC,
        "max_yaw_rate_rad_per_s",
        "max_roll_rate_rad_per_s",
    ] {
        assert!(r[name].abs() < 1e-7, "{name}: {}", r[name]);
    }
    assert!((r[LC_MIN_TYRE] - 1.0).abs() < 1e-7, "{}", r[LC_MIN_TYRE]);
    // Run length: the series' end (2 s) plus the 3 s tail, at 1 ms.
    assert_eq!(lane.roll_trace.0.len(), 5001);
}

#[test]
fn negating_the_steering_series_mirrors_the_roll_response() {
    let (x, y): (Vec<f64>, Vec<f64>) = DEFAULT_STEERING_TIMES_S
        .iter()
        .zip(&DEFAULT_STEERING_ANGLES_RAD)
        .map(|(t, a)| (*t, 3.0 * a))
        .unzip();
    let neg: Vec<f64> = y.iter().map(|a| -a).collect();
    let (r, lane) = series_evaluation(x.clone(), y);
    let (rn, lane_n) = series_evaluation(x, neg);
    assert!(
        r[LC_MAX_ROLL] > 1e-3,
        "the steer rolls the body: {}",
        r[LC_MAX_ROLL]
    );
    // The vehicle, its struts' ring (FL→RR mirrors FR→RL, ML→FR mirrors MR→FL, RL→MR mirrors
    // RR→ML) and the odd tyre law are mirror symmetric: the mirrored run is the same run with
    // y → -y, up to round-off in sums taken in a different order (1e-9 of the peaks).
    for (name, v) in r.iter() {
        assert!(
            (v - rn[name]).abs() <= 1e-9 * v.abs(),
            "{name}: {v} vs {}",
            rn[name]
        );
    }
    let peak = r[LC_MAX_ROLL];
    for (a, b) in lane.roll_trace.1.iter().zip(&lane_n.roll_trace.1) {
        assert!((a + b).abs() <= 1e-9 * peak, "{a} vs {b}");
    }
}

#[test]
fn a_wheel_at_zero_load_warns_of_lift_off_in_every_lane_change_scenario() {
    let m = ThreeAxleIhp::new();
    let mut with_ratio = 0;
    for (i, sc) in m.info.scenarios.iter().enumerate() {
        let run = m.info.default_run(i);
        let mut r = vec![0.5; sc.responses.len()];
        let at = sc.responses.iter().position(|x| x.name == "min_tyre_load_ratio");
        let names = |r: &[f64]| -> Vec<&str> {
            m.state_warnings(&run, &[], r)
                .into_iter()
                .map(|w| w.name)
                .collect()
        };
        // Half the static load on the lightest wheel: on the road.
        assert!(names(&r).is_empty(), "{}", sc.name);
        if let Some(k) = at {
            with_ratio += 1;
            r[k] = 0.0;
            assert_eq!(names(&r), ["tyre_lift_off"], "{}", sc.name);
        }
    }
    // The lane change alone, with the ride, and steered by a series.
    assert_eq!(with_ratio, 3);
}

#[test]
fn the_catalogue_and_the_decoded_settings_agree_name_by_name() {
    let m = ThreeAxleIhp::new();
    let names = |i: usize| -> Vec<&str> { m.info.scenarios[i].settings.iter().map(|s| s.name).collect() };
    assert_eq!(names(0), RideAndLaneChangeScenario::names());
    assert_eq!(names(1), RandomRoadScenario::names());
    assert_eq!(names(LANE), LaneChangeScenario::names());
    assert_eq!(names(SERIES), SteeringSeriesScenario::names());
    // Each scenario's default run decodes into its own variant, at the catalogue's defaults.
    let default_ride = RideSettings {
        speed_m_per_s: 16.67,
        class: RoadClass::B,
        duration_s: 5.0,
        seed: 2016,
        correlation: TrackCorrelation::LowFrequencyCoherent {
            cutoff_cycles_per_m: COHERENCE_CUTOFF_CYCLES_PER_M,
        },
        weighting: Weighting::Wk,
    };
    let default_lane = LaneChangeSettings {
        speed_m_per_s: 16.67,
        double: false,
        lateral_offset_m: 3.5,
        length_m: DEFAULT_LANE_CHANGE_LENGTH_M,
    };
    let jobs: Vec<Job> = (0..4)
        .map(|i| Scenario::of(&m.info, &m.info.default_run(i)).unwrap().job())
        .collect();
    assert!(matches!(
        Scenario::of(&m.info, &m.info.default_run(0)).unwrap(),
        Scenario::RideAndLaneChange(_)
    ));
    assert_eq!(
        (jobs[0].ride, jobs[0].lane_change),
        (Some(default_ride), Some(default_lane))
    );
    assert_eq!((jobs[1].ride, jobs[1].lane_change), (Some(default_ride), None));
    assert_eq!((jobs[LANE].ride, jobs[LANE].lane_change), (None, Some(default_lane)));
    let series = jobs[SERIES].steering_series.as_ref().unwrap();
    assert_eq!(series.steering_angle.y, DEFAULT_STEERING_ANGLES_RAD);
    assert!(jobs.iter().all(|j| j.configuration == Configuration::Interconnected));
    // The two speeds of the combined scenario, set by name, reach their own runs.
    let mut run = m.info.default_run(0);
    let set = |run: &mut ScenarioRun, name: &str, value: SettingValue| {
        m.info.set_setting(run, name, value).unwrap()
    };
    set(&mut run, "ride_speed_m_per_s", SettingValue::Number(20.0));
    set(&mut run, "lane_change_speed_m_per_s", SettingValue::Number(10.0));
    set(&mut run, "configuration", SettingValue::Choice(UNCON));
    set(&mut run, "manoeuvre", SettingValue::Choice(1));
    set(&mut run, "track_correlation", SettingValue::Choice(2));
    set(&mut run, "weighting", SettingValue::Choice(1));
    set(&mut run, "road_class", SettingValue::Choice(2));
    let job = Scenario::of(&m.info, &run).unwrap().job();
    let (ride, lane) = (job.ride.unwrap(), job.lane_change.unwrap());
    assert_eq!((ride.speed_m_per_s, lane.speed_m_per_s), (20.0, 10.0));
    assert_eq!(job.configuration, Configuration::Unconnected);
    assert!(lane.double);
    assert_eq!(ride.correlation, TrackCorrelation::Identical);
    assert_eq!((ride.weighting, ride.class), (Weighting::WkZuoNayfeh, RoadClass::C));
    // A value of the wrong kind is an error naming the setting, never a panic.
    set(&mut run, "road_class", SettingValue::Number(1.0));
    assert!(matches!(
        Scenario::of(&m.info, &run),
        Err(SimError::InvalidSettings { name, .. }) if name == "road_class"
    ));
    let mut run = m.info.default_run(SERIES);
    set(&mut run, "steering_angle", SettingValue::Number(0.0));
    assert!(matches!(
        Scenario::of(&m.info, &run),
        Err(SimError::InvalidSettings { name, .. }) if name == "steering_angle"
    ));
    assert!(m.info.set_setting(&mut run, "ride_speed_m_per_s", SettingValue::Number(1.0)).is_err());
    let unknown = ScenarioRun {
        scenario: 4,
        settings: vec![],
    };
    assert!(Scenario::of(&m.info, &unknown).is_err());
}

#[test]
fn the_lane_change_integrator_agrees_with_a_fine_rk4() {
    // The built-in lane changes run DP54 on the 1 ms grid; RK4 at 0.1 ms (ten steps per
    // output) on the same grid is the reference. Measured: within 1.3e-4 relative, the peak
    // lateral acceleration (on the curvature step at the path's start, where RK4 at 1 ms is
    // 1e-3 off); the others within 8.5e-5.
    let (v, dt) = VehicleData::DEFAULT.vehicle();
    let designs = axle_designs(&Suspension::NOMINAL).unwrap();
    for (config, double) in [(Configuration::Unconnected, false), (Configuration::Interconnected, true)] {
        let plant = Plant::new(&v, &designs, config).unwrap();
        let s = LaneChangeSettings {
            speed_m_per_s: 16.67,
            double,
            lateral_offset_m: 3.5,
            length_m: DEFAULT_LANE_CHANGE_LENGTH_M,
        };
        let steering = lane_change_steering(&plant, &s).unwrap();
        let fast = steered(&plant, &steering, s.speed_m_per_s, &LANE_CHANGE_METHOD, dt).unwrap();
        let fine = Method::Rk4 { step_s: dt / 10.0 };
        let reference = steered(&plant, &steering, s.speed_m_per_s, &fine, dt).unwrap();
        let pairs = [
            (fast.max_roll_rad, reference.max_roll_rad),
            (fast.max_lateral_acc_m_per_s2, reference.max_lateral_acc_m_per_s2),
            (fast.max_yaw_rate_rad_per_s, reference.max_yaw_rate_rad_per_s),
            (fast.max_roll_rate_rad_per_s, reference.max_roll_rate_rad_per_s),
            (fast.min_tyre_load_ratio, reference.min_tyre_load_ratio),
        ];
        for (k, (a, b)) in pairs.into_iter().enumerate() {
            let rel = (a - b).abs() / b.abs();
            println!("{config:?} double {double} response {k}: {a} vs {b} ({rel:.2e})");
            assert!(rel < 3e-4, "{config:?} double {double} response {k}: {a} vs {b}");
        }
        assert_eq!(fast.roll_trace.0, reference.roll_trace.0);
    }
}
