//! The integrated run against the analytic step response, and the catalogue against the structs.

use super::*;

fn car(k: f64, c: f64) -> Suspension {
    Suspension {
        spring_stiffness_n_per_m: k,
        damping_n_s_per_m: c,
    }
}

#[test]
fn the_integrated_run_follows_the_analytic_step_response() {
    // RK4 at 1 ms on a 1.4-2.8 Hz oscillator: the global error is O(h^4), ~1e-9 of the step
    // height here; 1e-7 m of a 5 cm step leaves room for the rounding of 3000 steps.
    let v = Vehicle::DEFAULT;
    for s in [car(25_000.0, 2_000.0), car(10_000.0, 500.0), car(40_000.0, 4_000.0)] {
        let (x, _) = trajectory(&v, &s).unwrap();
        for (i, xi) in x.iter().enumerate().skip(1) {
            let t = i as f64 * v.time_step_s;
            let exact = analytic_body_position_m(&v, &s, t);
            assert!((xi - exact).abs() < 1e-7, "t = {t}: {xi} vs {exact}");
        }
    }
}

#[test]
fn the_overshoot_equals_the_analytic_peak_and_the_body_settles_on_the_step() {
    let v = Vehicle::DEFAULT;
    let s = car(25_000.0, 2_000.0);
    let r = responses(&v, &s).unwrap();
    // The analytic peak: the first zero of e' after t = 0, found on a 1 µs grid.
    let peak = (1..3_000_000)
        .map(|i| analytic_body_position_m(&v, &s, i as f64 * 1e-6))
        .fold(f64::MIN, f64::max);
    // The run samples at 1 ms, so its peak may miss the true one by ~ (ω·dt)²/2 of the swing.
    assert!(
        (r.body_overshoot_m - (peak - v.step_height_m)).abs() < 1e-5,
        "{} vs {}",
        r.body_overshoot_m,
        peak - v.step_height_m
    );
    let end = analytic_body_position_m(&v, &s, v.duration_s);
    assert!((end - v.step_height_m).abs() < 1e-3 * v.step_height_m);
    // At t = 0+ the body is still at 0 while the wheel is up: the travel is the whole step.
    assert!((r.suspension_travel_max_m - v.step_height_m).abs() < 1e-12);
}

#[test]
fn critically_damped_and_overdamped_runs_follow_their_analytic_solutions() {
    let v = Vehicle::DEFAULT;
    let (m, h) = (v.sprung_mass_kg, v.step_height_m);
    let k = 10_000.0;
    let critical = 2.0 * (k * m).sqrt();
    for c in [critical, 1.5 * critical] {
        let s = car(k, c);
        let (x, _) = trajectory(&v, &s).unwrap();
        for (i, xi) in x.iter().enumerate().skip(1) {
            let t = i as f64 * v.time_step_s;
            assert!((xi - analytic_body_position_m(&v, &s, t)).abs() < 1e-7);
        }
    }
    // Critically damped, the damper's impulse still carries the body past the step:
    // e(t) = h (ωt - 1) e^(-ωt) peaks at t = 2/ω with e = h/e². The 1 ms grid lands within
    // (ω·dt)²/2 ≈ 2e-5 (relative) of that peak.
    let r = responses(&v, &car(k, critical)).unwrap();
    let exact = h * (-2.0_f64).exp();
    assert!(
        (r.body_overshoot_m / exact - 1.0).abs() < 1e-4,
        "{} vs {exact}",
        r.body_overshoot_m
    );
}

#[test]
fn the_acceleration_rms_equals_that_of_the_analytic_motion() {
    // Underdamped: e = x - h = e^(-at) (A cos ω_d t + B sin ω_d t), a = ζω, so
    // e' = e^(-at) ((ω_d B - a A) cos ω_d t - (a B + ω_d A) sin ω_d t), and the body's
    // acceleration is -(k e + c x')/m. Its RMS on the same grid by the same quadrature must agree
    // with the integrated run's to the RK4 error (~1e-9 relative at 1 ms).
    let v = Vehicle::DEFAULT;
    for s in [car(25_000.0, 2_000.0), car(10_000.0, 800.0)] {
        let (m, k, c, h) = (
            v.sprung_mass_kg,
            s.spring_stiffness_n_per_m,
            s.damping_n_s_per_m,
            v.step_height_m,
        );
        let w = (k / m).sqrt();
        let zeta = c / (2.0 * (k * m).sqrt());
        let (a, wd) = (zeta * w, w * (1.0 - zeta * zeta).sqrt());
        let (big_a, big_b) = (-h, (2.0 * zeta * w * h - a * h) / wd);
        let n = (v.duration_s / v.time_step_s).round() as usize + 1;
        let acc: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * v.time_step_s;
                let (cos, sin, decay) = ((wd * t).cos(), (wd * t).sin(), (-a * t).exp());
                let e = decay * (big_a * cos + big_b * sin);
                let ed = decay * ((wd * big_b - a * big_a) * cos - (a * big_b + wd * big_a) * sin);
                -(k * e + c * ed) / m
            })
            .collect();
        let want = rms_time(&acc, v.time_step_s);
        let got = responses(&v, &s).unwrap().body_acceleration_rms_m_per_s2;
        assert!((got / want - 1.0).abs() < 1e-6, "{got} vs {want}");
    }
}

#[test]
fn the_catalogue_and_the_decoded_structs_agree_name_by_name() {
    let m = LinearQuarterCar::new();
    let info = m.info();
    let p: Vec<_> = info.parameters.iter().map(|p| p.name).collect();
    let d: Vec<_> = info.vehicle.iter().map(|v| v.name).collect();
    let r: Vec<_> = info.scenarios[0].responses.iter().map(|r| r.name).collect();
    assert_eq!(p, Suspension::NAMES);
    assert_eq!(d, Vehicle::NAMES);
    assert_eq!(r, Responses::NAMES);
    let o = &info.scenarios[0].default_objectives;
    for t in o.handling.iter().chain(&o.comfort) {
        assert!(r.contains(&t.response.as_str()), "{}", t.response);
    }
    let nominal = Suspension::NOMINAL;
    let served = m
        .evaluate(&nominal.to_vec(), &Vehicle::DEFAULT.to_vec())
        .unwrap();
    assert_eq!(served, responses(&Vehicle::DEFAULT, &nominal).unwrap().to_vec());
}

#[test]
fn inputs_outside_their_ranges_are_refused_by_name() {
    let m = LinearQuarterCar::new();
    let mut params = Suspension::NOMINAL.to_vec();
    params[0] = -1.0;
    let e = m.evaluate(&params, &Vehicle::DEFAULT.to_vec()).unwrap_err();
    assert!(e.to_string().contains("spring_stiffness_n_per_m"), "{e}");
    let e = m.evaluate(&params[..1], &Vehicle::DEFAULT.to_vec()).unwrap_err();
    assert!(matches!(e, SimError::Arity { .. }), "{e}");
}

#[test]
fn a_run_of_more_than_two_million_steps_is_refused_naming_the_smallest_step() {
    // 600 s at 10 µs would be 6e7 steps: the smallest step for 600 s is 600 / 2e6 = 3e-4 s.
    let m = LinearQuarterCar::new();
    let v = Vehicle {
        duration_s: 600.0,
        time_step_s: 1e-5,
        ..Vehicle::DEFAULT
    };
    let e = m
        .evaluate(&Suspension::NOMINAL.to_vec(), &v.to_vec())
        .unwrap_err();
    match e {
        SimError::OutOfRange { name, min, max, .. } => {
            assert_eq!(name, "time_step_s");
            assert!((min - 3e-4).abs() < 1e-15, "{min}");
            assert_eq!(max, 0.01);
        }
        other => panic!("{other}"),
    }
}
