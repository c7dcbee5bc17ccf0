//! Exploration of the `his-full-car` model (papers 001/002), moved out of the unit tests: it
//! asserts nothing, it prints.
//!
//! ```text
//! cargo run --release --example his_explore -- measure      # integrators' work, time per run
//! cargo run --release --example his_explore -- compliance   # step responses over line
//!                                                           # compliances and valve coefficients
//! ```
//! `HIS_EXPLORE_CYL=1` makes `compliance` sweep the cylinder-valve coefficient instead.

use sprung::core::sim::integrate::Method;
use sprung::core::sim::models::his_full_car::{
    ABSOLUTE_TOLERANCE, Car, Configuration, DEFAULT_VEHICLE, Design, HisFullCar, NOMINAL_DESIGN,
    RELATIVE_TOLERANCE, STATES, Vehicle, left_front_step, simulate, simulate_with, step_responses,
};
use sprung::core::sim::{Model, SettingValue};

fn main() {
    match std::env::args().nth(1).as_deref() {
        Some("measure") => measure_integrators_and_time_per_evaluation(),
        Some("compliance") => explore_compliance(),
        _ => eprintln!("usage: his_explore measure|compliance"),
    }
}

fn car(design: Design, configuration: Configuration, ps: f64) -> Car {
    Car::new(DEFAULT_VEHICLE, design, configuration, ps, 0.0)
}

fn step(design: Design, configuration: Configuration) -> Vec<f64> {
    step_responses(&car(design, configuration, 1.0e6), 0.1, 4.0).unwrap()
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

fn measure_integrators_and_time_per_evaluation() {
    let c = car(open_valves(0.6, 0.6, 500_000.0), Configuration::His, 1e6);
    let v = c.vehicle;
    for (name, m) in [
        (
            "stiff",
            Method::Stiff {
                rtol: RELATIVE_TOLERANCE,
                atol: ABSOLUTE_TOLERANCE,
                max_step_s: v.time_step_s,
            },
        ),
        (
            "dp54",
            Method::DormandPrince54 {
                rtol: RELATIVE_TOLERANCE,
                atol: ABSOLUTE_TOLERANCE,
                max_step_s: v.time_step_s,
            },
        ),
        (
            "dp54-free",
            Method::DormandPrince54 {
                rtol: RELATIVE_TOLERANCE,
                atol: ABSOLUTE_TOLERANCE,
                max_step_s: 0.1,
            },
        ),
        (
            "stiff-free",
            Method::Stiff {
                rtol: RELATIVE_TOLERANCE,
                atol: ABSOLUTE_TOLERANCE,
                max_step_s: 0.1,
            },
        ),
    ] {
        for beta in [5e8, 1e10, 1e12] {
            let cb = Car::new(
                Vehicle {
                    oil_bulk_modulus_pa: beta,
                    ..v
                },
                c.design,
                Configuration::His,
                1e6,
                0.0,
            );
            let t0 = std::time::Instant::now();
            let run = simulate_with(&cb, &m, left_front_step(0.1), [0.0; STATES], 4.0);
            let el = t0.elapsed();
            match run {
                Ok(r) => println!(
                    "{name} beta {beta:.0e}: {:?} {:.1} ms",
                    r.stats,
                    el.as_secs_f64() * 1e3
                ),
                Err(e) => println!("{name} beta {beta:.0e}: {e:?}"),
            }
        }
    }
    for cf in [
        Configuration::His,
        Configuration::AntiRollBar,
        Configuration::None,
    ] {
        let c = car(NOMINAL_DESIGN, cf, 1e6);
        let r = simulate(&c, left_front_step(0.1), [0.0; STATES], 4.0).unwrap();
        println!("default method {cf:?} step: {:?}", r.stats);
    }
    let model = HisFullCar::new();
    let info = model.info();
    let veh: Vec<f64> = info.vehicle.iter().map(|d| d.default).collect();
    let mut params: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
    for (i, sc) in info.scenarios.iter().enumerate() {
        params[4] = if sc.name == "slalom" { 4.0e6 } else { 5.0e5 };
        let run = info.default_run(i);
        let t0 = std::time::Instant::now();
        let n = 5;
        for _ in 0..n {
            model.simulate(&run, &params, &veh).unwrap();
        }
        println!(
            "{}: {:.1} ms per evaluation",
            sc.name,
            t0.elapsed().as_secs_f64() * 1e3 / n as f64
        );
    }
}

fn explore_compliance() {
    // HIS_EXPLORE_CYL set: sweep the cylinder-valve coefficient instead.
    let r_cyl0 = DEFAULT_VEHICLE.cylinder_valve_coefficient_pa_s_per_m3;
    let cases: Vec<(f64, f64, f64)> = if std::env::var("HIS_EXPLORE_CYL").is_ok() {
        vec![(1e-3, 2e9, 1e9), (1e-3, 2e9, 2e9), (1e-3, 2e9, 5e9)]
    } else {
        [
            (1e-3, 2e9),
            (0.0, 2e9),
            (2e-3, 2e9),
            (4e-3, 2e9),
            (1e-3, 5e8),
            (4e-3, 5e8),
        ]
        .iter()
        .map(|&(a, b)| (a, b, r_cyl0))
        .collect()
    };
    for (vol, r_acc, r_cyl) in cases {
        let v = Vehicle {
            line_volume_m3: vol,
            accumulator_valve_coefficient_pa_s_per_m3: r_acc,
            cylinder_valve_coefficient_pa_s_per_m3: r_cyl,
            ..DEFAULT_VEHICLE
        };
        println!(
            "C_L {:.1e} R_acc {r_acc:.0e} R_cyl {r_cyl:.0e}",
            vol / v.oil_bulk_modulus_pa
        );
        for (cyl, acc, p0) in [
            (1.0, 1.0, 5e5),
            (0.6, 1.0, 5e5),
            (0.6, 0.6, 5e5),
            (1.0, 0.6, 5e5),
            (1.0, 1.0, 5e4),
        ] {
            let c = Car::new(v, open_valves(cyl, acc, p0), Configuration::His, 1e6, 0.0);
            let r = step_responses(&c, 0.1, 4.0).unwrap();
            println!(
                "  {cyl}/{acc}/{p0:.0e}: {:.4?} p {:.3e} {:.3e}",
                &r[..9],
                r[9],
                r[10]
            );
            println!("      eigen {:.3?}", &r[11..]);
        }
    }
    for cf in [Configuration::None, Configuration::AntiRollBar] {
        let r = step(NOMINAL_DESIGN, cf);
        println!("  {cf:?}: {:.4?} eigen {:.3?}", &r[..9], &r[11..]);
    }
    let model = HisFullCar::new();
    let info = model.info();
    let veh: Vec<f64> = info.vehicle.iter().map(|d| d.default).collect();
    let mut params: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
    params[4] = 4.0e6;
    let (idx, _) = info.scenario("slalom").unwrap();
    for config in 0..3 {
        let mut run = info.default_run(idx);
        run.settings[0] = SettingValue::Choice(config);
        println!(
            "slalom {config}: {:.4?}",
            model.simulate(&run, &params, &veh).unwrap()
        );
    }
}
