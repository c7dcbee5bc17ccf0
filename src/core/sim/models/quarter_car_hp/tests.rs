//! Tests of the strut and the quarter car against closed forms (static equilibrium, gas
//! stiffness, orifice law), the compressible-annulus model, step convergence and the paper's
//! tables, and of the road-profile scenario.

use super::dynamics::*;
use super::scenarios::*;
use super::*;
use crate::core::sim::integrate::{Method, integrate_observed};
use std::f64::consts::PI;
use crate::core::sim::models::testing::Named;
use crate::core::sim::registry::SettingValue;

/// A run's responses of the scenario named `scenario`, read by name.
fn named(scenario: &str, values: Vec<f64>) -> Named {
    Named::of_scenario(&QuarterCarHp::new().info, scenario, values)
}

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
    // The sine scenario's settings set by name land in the fields of their names: the
    // fourth signal is decoded as the signal, the full load as the load case.
    let mut run = m.info.default_run(1);
    let choice = |i: usize| SettingValue::Choice(i);
    m.info
        .set_setting(&mut run, "signal", choice(Signal::Four.index()))
        .unwrap();
    m.info
        .set_setting(&mut run, "load_case", choice(LoadCase::FullLoad.index()))
        .unwrap();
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
    let (r1, r2) = (named(ROAD_STEP, run(1e-3)), named(ROAD_STEP, run(5e-4)));
    // Setting time is read on the output grid: it can move by about one step (1 ms).
    let settle = "setting_time_s";
    assert!((r1[settle] - r2[settle]).abs() <= 2.5e-3, "{} vs {}", r1[settle], r2[settle]);
    for (name, a) in r1.iter().filter(|(name, _)| *name != settle) {
        let b = r2[name];
        let rel = (a - b).abs() / b.abs();
        assert!(rel < 1e-2, "{name}: {a} vs {b} ({rel})");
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
        let r: Vec<Named> = holes
            .iter()
            .map(|&h| {
                let d = Design {
                    damping_hole_diameter_m: h,
                    ..PAPER_DESIGN
                };
                named(
                    ROAD_STEP,
                    road_step_responses(&PAPER_VEHICLE, &d, load, DEFAULT_STEP).unwrap(),
                )
            })
            .collect();
        let (settle, peak) = ("setting_time_s", "peak_vertical_acceleration_m_per_s2");
        for w in r.windows(2) {
            assert!(
                w[1][settle] > w[0][settle],
                "{load:?}: setting time {} then {}",
                w[0][settle],
                w[1][settle]
            );
            assert!(
                w[1][peak] < w[0][peak],
                "{load:?}: peak {} then {}",
                w[0][peak],
                w[1][peak]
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
        named(SINE_DISPLACEMENT, loop_metrics(&x, &y).to_vec())
    };
    let r: Vec<Named> = (0..5).map(m).collect();
    let (force, work) = ("max_rod_force_n", "dissipated_energy_per_cycle_j");
    // Same amplitude 2.7 mm: force and loop area grow with frequency (1, 2.5, 4.5 Hz).
    assert!(r[0][force] < r[1][force] && r[1][force] < r[2][force]);
    assert!(r[0][work] < r[1][work] && r[1][work] < r[2][work]);
    // Same frequency 1 Hz: force grows with amplitude (2.7, 6, 15 mm).
    assert!(r[0][force] < r[3][force] && r[3][force] < r[4][force]);
    // Energy is dissipated, never produced.
    assert!(r.iter().all(|m| m[work] > 0.0));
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
    let p = Design {
        precharge_pressure_pa: 3.0e6,
        ..PAPER_DESIGN
    }
    .to_vec();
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
            let [setting_time_s, ..] = step_metrics(&r, v.time_step_s).unwrap();
            setting_time_s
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
                let [max_rod_force_n, ..] = loop_metrics(&x, &y);
                max_rod_force_n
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


mod road_profile {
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

    fn responses(load: LoadCase, drive: &ProfileDrive) -> Named {
        let r = road_profile_responses(&PAPER_VEHICLE, &PAPER_DESIGN, load, drive).unwrap();
        named(ROAD_PROFILE, r)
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
            let peak = r["peak_vertical_acceleration_m_per_s2"];
            let weighted = r["weighted_rms_vertical_acceleration_m_per_s2"];
            assert!(peak < 1e-8 && weighted < 1e-8, "{r:?}");
            let travel = r["max_suspension_travel_m"];
            assert!(travel < 1e-9, "travel {travel}");
            let (rod_max, rod_min) = (r["max_rod_force_n"], r["min_rod_force_n"]);
            assert!(rod_max.abs() < 1e-4 && rod_min.abs() < 1e-4, "rod {r:?}");
            let (tyre_max, tyre_min) = (r["max_tyre_force_n"], r["min_tyre_force_n"]);
            assert!((tyre_max - static_tyre).abs() < 1e-4 && (tyre_min - static_tyre).abs() < 1e-4);
            let tyre_rms = r["rms_dynamic_tyre_force_n"];
            assert!(tyre_rms < 1e-4, "tyre rms {tyre_rms}");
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
            let ours = r["peak_vertical_acceleration_m_per_s2"];
            assert!((ours / peak - 1.0).abs() < tol, "{ours} vs {peak}");
            let ours = r["weighted_rms_vertical_acceleration_m_per_s2"];
            assert!((ours / rms - 1.0).abs() < tol, "{ours} vs {rms}");
            let travel = a.compression_m.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
            let ours = r["max_suspension_travel_m"];
            assert!((ours / travel - 1.0).abs() < tol, "{ours} vs {travel}");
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
            for ((name, p), (_, q)) in a.iter().zip(b.iter()) {
                assert!(
                    (p - q).abs() <= 1e-12 * q.abs().max(1.0),
                    "{load:?} {name}: {p} vs {q}"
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
            let r: Vec<Named> = [2.5, 5.0, 10.0]
                .iter()
                .map(|&v| responses(load, &default_drive(v)))
                .collect();
            let peak = "peak_vertical_acceleration_m_per_s2";
            assert!(
                r[1][peak] > 1.5 * r[0][peak],
                "{load:?}: {} then {}",
                r[0][peak],
                r[1][peak]
            );
            assert!(r[2][peak] > r[1][peak], "{load:?}: {} then {}", r[1][peak], r[2][peak]);
            let contact = "min_tyre_force_n";
            assert!(
                r[0][contact] > 0.0 && r[1][contact] == 0.0,
                "{load:?}: contact {:?}",
                [r[0][contact], r[1][contact]]
            );
            // The comfort measure grows with speed too.
            let comfort = "weighted_rms_vertical_acceleration_m_per_s2";
            assert!(r[0][comfort] < r[1][comfort] && r[1][comfort] < r[2][comfort]);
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
            responses(LoadCase::NoLoad, &default_drive(DEFAULT_SPEED_M_PER_S)).values
        );
        let flat_road = crate::core::sim::registry::Series {
            x: vec![0.0, 30.0],
            y: vec![0.0, 0.0],
        };
        info.set_setting(&mut run, "road_profile", SettingValue::Series(flat_road))
            .unwrap();
        let flat = named(ROAD_PROFILE, m.simulate(&run, &nominal, &veh).unwrap());
        assert!(flat["peak_vertical_acceleration_m_per_s2"] < 1e-8);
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
        info.set_setting(&mut run, "speed_m_per_s", SettingValue::Number(speed))
            .unwrap();
        info.set_setting(&mut run, "road_profile", SettingValue::Series(Series { x, y }))
            .unwrap();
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
