//! Tests of the EV model: the exact discretisation against the RK4 reference, the catalogue
//! against the structs, and the paper's trends.

use super::dynamics::*;
use crate::core::sim::signal::rms_time;
use super::*;

/// The centre of the paper's box.
const NOMINAL: Suspension = Suspension::NOMINAL;

#[test]
fn the_catalogue_and_the_decoded_structs_agree_name_by_name() {
    let m = EvCornering::new();
    let info = m.info();
    let p: Vec<&str> = info.parameters.iter().map(|p| p.name).collect();
    let d: Vec<&str> = info.vehicle.iter().map(|v| v.name).collect();
    let r: Vec<&str> = info.scenarios[0].responses.iter().map(|r| r.name).collect();
    assert_eq!(p, Suspension::NAMES);
    assert_eq!(d, Vehicle::NAMES);
    assert_eq!(r, Responses::NAMES);
    // Every objective term reads a response the scenario returns.
    for t in paper_objectives()
        .handling
        .iter()
        .chain(&paper_objectives().comfort)
    {
        assert!(
            Responses::NAMES.contains(&t.response.as_str()),
            "{}",
            t.response
        );
    }
    // The catalogue's defaults decode to the paper's vehicle, and a run's vector in the
    // catalogue's order returns the responses in theirs.
    let defaults: Vec<f64> = info.vehicle.iter().map(|v| v.default).collect();
    assert_eq!(Vehicle::from_slice(&defaults).unwrap(), PAPER_VEHICLE);
    assert_eq!(PAPER_VEHICLE.sprung_mass_kg, 243.0, "paper 003 Table 1");
    let nominal: Vec<f64> = info.parameters.iter().map(|p| p.nominal).collect();
    let served = m.evaluate(&nominal, &defaults).unwrap();
    assert_eq!(
        served,
        responses(&PAPER_VEHICLE, &NOMINAL).unwrap().to_vec()
    );
}

#[test]
fn steady_roll_under_constant_lateral_acceleration_equals_the_closed_form() {
    // φ_ss = m a_y h / ((k_f + k_r) t²): the static balance of the roll equation.
    let v = Vehicle {
        duration_s: 20.0,
        ..PAPER_VEHICLE
    };
    let a_y = 2.45;
    let m = v.sprung_mass_kg * a_y * v.cg_height_m;
    let tr = simulate(
        &v,
        &NOMINAL,
        |_| Loads {
            roll_moment_n_m: m,
            ..Loads::default()
        },
        [0.0; STATES],
    )
    .unwrap();
    let expected = m
        / ((NOMINAL.front_spring_stiffness_n_per_m + NOMINAL.rear_spring_stiffness_n_per_m)
            * v.half_track_m.powi(2));
    let last = *tr.roll_rad.last().unwrap();
    // Roll decays with ζω ≈ 17 1/s, so after 20 s the transient is below 1e-100 of it;
    // what is left is RK4 round-off, far under 1e-9 relative.
    assert!(
        ((last - expected) / expected).abs() < 1e-9,
        "{last} vs {expected}"
    );
}

#[test]
fn free_heave_decay_matches_the_damped_oscillator() {
    // z(0) = 1 cm, no load: z(t) = z0 e^{-ζωt}(cos ω_d t + ζω/ω_d sin ω_d t).
    let v = Vehicle {
        duration_s: 2.0,
        ..PAPER_VEHICLE
    };
    let s = Suspension {
        front_damping_n_s_per_m: 300.0,
        rear_damping_n_s_per_m: 300.0,
        ..NOMINAL
    };
    let mut init = [0.0; STATES];
    init[Z] = 0.01;
    let tr = simulate(&v, &s, |_| Loads::default(), init).unwrap();
    let k = s.front_spring_stiffness_n_per_m + s.rear_spring_stiffness_n_per_m;
    let c = s.front_damping_n_s_per_m + s.rear_damping_n_s_per_m;
    let wn = (k / v.sprung_mass_kg).sqrt();
    let zeta = c / (2.0 * (k * v.sprung_mass_kg).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let max_err = tr
        .time_s
        .iter()
        .zip(&tr.heave_m)
        .map(|(&t, &z)| {
            let exact = 0.01
                * (-zeta * wn * t).exp()
                * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
            (z - exact).abs()
        })
        .fold(0.0, f64::max);
    // RK4 local error ~ (ω dt)^5/120 per step with ω dt ≈ 0.015: ~1e-11 of z0 per step.
    assert!(max_err < 1e-10, "max error {max_err}");
    // Frequency and damping ratio recovered from successive peaks (logarithmic decrement).
    let peaks: Vec<(f64, f64)> = (1..tr.heave_m.len() - 1)
        .filter(|&i| tr.heave_m[i] > tr.heave_m[i - 1] && tr.heave_m[i] >= tr.heave_m[i + 1])
        .map(|i| (tr.time_s[i], tr.heave_m[i]))
        .collect();
    let (t1, z1) = peaks[0];
    let (t2, z2) = peaks[1];
    let delta = (z1 / z2).ln();
    let zeta_est = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    let wd_est = 2.0 * std::f64::consts::PI / (t2 - t1);
    // Peak times are quantised to dt = 1 ms on a 0.4 s period: 0.5 % on the frequency.
    assert!((wd_est / wd - 1.0).abs() < 5e-3, "ω_d {wd_est} vs {wd}");
    assert!(
        (zeta_est / zeta - 1.0).abs() < 1e-2,
        "ζ {zeta_est} vs {zeta}"
    );
}

#[test]
fn halving_the_time_step_changes_the_responses_as_a_fourth_order_method_predicts() {
    let run = |dt: f64| {
        rk4_responses(
            &Vehicle {
                time_step_s: dt,
                ..PAPER_VEHICLE
            },
            &NOMINAL,
        )
        .unwrap()
    };
    let (r1, r2, r4) = (run(2e-3).to_vec(), run(1e-3).to_vec(), run(5e-4).to_vec());
    for (k, name) in Responses::NAMES.iter().enumerate() {
        let d1 = (r1[k] - r2[k]).abs();
        let d2 = (r2[k] - r4[k]).abs();
        let rel = d2 / r4[k].abs();
        // At the paper's 1 ms step the change on halving is tiny...
        assert!(rel < 1e-6, "{name}: relative change {rel}");
        // ...and shrinks at least 8x per halving (16x is the leading-order RK4/Simpson rate;
        // round-off dominates once the difference is near 1e-13, so that case passes).
        assert!(
            d2 < 1e-13 * r4[k].abs() || d1 / d2 > 8.0,
            "{name}: {d1} then {d2}"
        );
    }
}

/// Corners and centre of the paper's box, and a soft, lightly damped setting outside it.
const SETTINGS: [Suspension; 4] = [
    NOMINAL,
    Suspension {
        front_spring_stiffness_n_per_m: 35_000.0,
        rear_spring_stiffness_n_per_m: 18_000.0,
        front_damping_n_s_per_m: 1_500.0,
        rear_damping_n_s_per_m: 2_500.0,
    },
    Suspension {
        front_spring_stiffness_n_per_m: 18_000.0,
        rear_spring_stiffness_n_per_m: 35_000.0,
        front_damping_n_s_per_m: 2_500.0,
        rear_damping_n_s_per_m: 1_500.0,
    },
    Suspension {
        front_spring_stiffness_n_per_m: 5_000.0,
        rear_spring_stiffness_n_per_m: 5_000.0,
        front_damping_n_s_per_m: 50.0,
        rear_damping_n_s_per_m: 50.0,
    },
];

fn assert_close(got: &Responses, want: &Responses, rel: f64, what: &str) {
    for name in Responses::NAMES {
        let (g, w) = (got.get(name).unwrap(), want.get(name).unwrap());
        let err = ((g - w) / w).abs();
        assert!(err < rel, "{what}: {name}: {g} vs {w} ({err:e})");
    }
}

#[test]
fn the_exact_discretisation_agrees_with_a_tenth_of_a_millisecond_rk4_reference() {
    // Issue 15: the paper's 1 ms output grid solved exactly against RK4 at 0.1 ms (its own
    // grid, so the RMS quadratures differ too): within 1e-6 relative on every response.
    let fine = Vehicle {
        time_step_s: 1e-4,
        ..PAPER_VEHICLE
    };
    for s in SETTINGS {
        let exact = responses(&PAPER_VEHICLE, &s).unwrap();
        let reference = rk4_responses(&fine, &s).unwrap();
        assert_close(&exact, &reference, 1e-6, "1 ms exact vs 0.1 ms RK4");
        // On the same 1 ms grid only RK4's own error remains (~1e-10, see the halving test).
        let rk4 = rk4_responses(&PAPER_VEHICLE, &s).unwrap();
        assert_close(&exact, &rk4, 1e-8, "1 ms exact vs 1 ms RK4");
    }
}

#[test]
fn phase_changes_between_output_points_are_met_at_their_times() {
    // Profile phases ending off the 1 ms output grid: the exact solution crosses them
    // mid-step. The 0.05 ms RK4 reference has them on its grid; its every 20th point is the
    // 1 ms grid, so both RMS quadratures see the same samples and only the integration
    // differs (RK4 at 0.05 ms: below 1e-12).
    let coarse = Vehicle {
        accel_end_s: 2.99965,
        cruise_end_s: 6.00035,
        duration_s: 9.0,
        ..PAPER_VEHICLE
    };
    let fine = Vehicle {
        time_step_s: 5e-5,
        ..coarse
    };
    let tr = simulate(
        &fine,
        &NOMINAL,
        |t| cornering_loads(&fine, t),
        [0.0; STATES],
    )
    .unwrap();
    let dt = coarse.time_step_s;
    let rms = |x: &[f64]| rms_time(&x.iter().step_by(20).copied().collect::<Vec<_>>(), dt);
    let steer =
        ((coarse.cg_to_front_axle_m + coarse.cg_to_rear_axle_m) / coarse.track_radius_m).atan();
    let reference = Responses {
        pitch_angle_rms: rms(&tr.pitch_rad),
        pitch_acceleration_rms: rms(&tr.pitch_acc_rad_per_s2),
        roll_angle_rms: rms(&tr.roll_rad),
        roll_acceleration_rms: rms(&tr.roll_acc_rad_per_s2),
        heave_acceleration_rms: rms(&tr.heave_acc_m_per_s2),
        lateral_acceleration_rms: rms(&tr.lateral_acc_m_per_s2),
        yaw_rate_gain_rms: rms(&tr.yaw_rate_rad_per_s) / steer,
    };
    assert_close(
        &responses(&coarse, &NOMINAL).unwrap(),
        &reference,
        1e-9,
        "off-grid phases",
    );
}

#[test]
fn stiffer_springs_reduce_roll_and_lower_damping_raises_yaw_rate_gain() {
    // Paper 003 section 3.1.1: stiffness lowers roll; lower damping gives higher yaw gain.
    let base = responses(&PAPER_VEHICLE, &NOMINAL).unwrap();
    let stiff = responses(
        &PAPER_VEHICLE,
        &Suspension {
            front_spring_stiffness_n_per_m: 35_000.0,
            rear_spring_stiffness_n_per_m: 35_000.0,
            ..NOMINAL
        },
    )
    .unwrap();
    let soft_damped = responses(
        &PAPER_VEHICLE,
        &Suspension {
            front_damping_n_s_per_m: 1_500.0,
            rear_damping_n_s_per_m: 1_500.0,
            ..NOMINAL
        },
    )
    .unwrap();
    assert!(stiff.roll_angle_rms < base.roll_angle_rms);
    assert!(soft_damped.yaw_rate_gain_rms > base.yaw_rate_gain_rms);
}

#[test]
fn the_model_rejects_inputs_outside_their_ranges() {
    let m = EvCornering::new();
    let veh: Vec<f64> = m.info.vehicle.iter().map(|d| d.default).collect();
    assert!(matches!(
        m.evaluate(&[-1.0, 2e4, 2e3, 2e3], &veh),
        Err(SimError::OutOfRange { .. })
    ));
    assert!(matches!(
        m.evaluate(&[2e4, 2e4, 2e3], &veh),
        Err(SimError::Arity { .. })
    ));
    let mut bad = veh.clone();
    bad[11] = 2.0; // cruise ends before acceleration ends
    assert!(matches!(
        m.evaluate(&[2e4, 2e4, 2e3, 2e3], &bad),
        Err(SimError::OutOfRange { .. })
    ));
    assert_eq!(m.evaluate(&[2e4, 2e4, 2e3, 2e3], &veh).unwrap().len(), 7);
}
