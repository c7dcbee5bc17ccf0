//! Tests of the full car against closed forms (statics, the incompressible HIS, cavitation of a
//! piston drawing oil from a line), the papers' trends and the catalogue.

use super::dynamics::*;
use super::scenarios::*;
use crate::core::sim::integrate::{Method, integrate};
use super::*;
use crate::core::sim::models::testing::Named;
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
        let arb = SettingValue::Choice(Configuration::AntiRollBar.index());
        m.info.set_setting(&mut run, "configuration", arb).unwrap();
        let tension = SettingValue::Choice(Oil::Tension.index());
        m.info.set_setting(&mut run, "oil", tension).unwrap();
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

/// Response names of the left-front step.
const ROLL_F: &str = "roll_frequency_hz";
const ROLL_Z: &str = "roll_damping_ratio";
const PITCH_F: &str = "pitch_frequency_hz";
const PITCH_Z: &str = "pitch_damping_ratio";
const BOUNCE_F: &str = "bounce_frequency_hz";
const BOUNCE_Z: &str = "bounce_damping_ratio";
const MAX_ROLL: &str = "max_roll_angle_rad";
const MIN_PRESSURE: &str = "min_circuit_pressure_pa";
const ROLL_EIGEN_F: &str = "roll_eigen_frequency_hz";
const ROLL_EIGEN_Z: &str = "roll_eigen_damping_ratio";

/// A run's responses of the scenario named `scenario`, read by name.
fn named(scenario: &str, values: Vec<f64>) -> Named {
    Named::of_scenario(&HisFullCar::new().info, scenario, values)
}

/// Paper 001's 10 cm left-front step with oil in tension, as the paper's linear valves have
/// it: the tables' trends are those of that model. With the floor (the default) the same
/// steps stand at 1 kPa for 0.1-0.4 s, and five of the trends fail (the doc's Validation
/// gives the figures).
fn step(design: Design, configuration: Configuration) -> Named {
    step_with(design, configuration, Oil::Tension)
}

fn step_with(design: Design, configuration: Configuration, oil: Oil) -> Named {
    let car = car(design, configuration, 1.0e6).with_oil(oil);
    named(STEP, step_responses(&car, 0.1, 4.0).unwrap())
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
    assert!(tension[MIN_PRESSURE] < -4.0e6, "{}", tension[MIN_PRESSURE]);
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
    for (f, z) in [(PITCH_F, PITCH_Z), (BOUNCE_F, BOUNCE_Z)] {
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
    let (a, b) = (named(STEP, a.to_vec()), named(STEP, b.to_vec()));
    for ((name, x), (_, y)) in a.iter().zip(b.iter()) {
        let scale = y.abs().max(1e-6);
        assert!((x - y).abs() / scale < tol, "{what}: {name}: {x} vs {y}");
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
        let (f, z, fe, ze) = (r[ROLL_F], r[ROLL_Z], r[ROLL_EIGEN_F], r[ROLL_EIGEN_Z]);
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
    assert!((r[ROLL_F] / r[ROLL_EIGEN_F] - 1.0).abs() < 0.05, "{r:?}");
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
    assert!(shut[ROLL_EIGEN_F] > 1.1 * open[ROLL_EIGEN_F], "{open:?} {shut:?}");
    assert!(shut[ROLL_EIGEN_Z] < 0.8 * open[ROLL_EIGEN_Z], "{open:?} {shut:?}");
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
    let params = Design {
        accumulator_precharge_pa: 4.0e6,
        ..NOMINAL_DESIGN
    }
    .to_vec();
    let (idx, _) = info.scenario(SLALOM).unwrap();
    let roll = |config: Configuration| {
        let mut run = info.default_run(idx);
        let config = SettingValue::Choice(config.index());
        info.set_setting(&mut run, "configuration", config).unwrap();
        named(SLALOM, model.simulate(&run, &params, &veh).unwrap())
    };
    let his = roll(Configuration::His);
    let arb = roll(Configuration::AntiRollBar);
    let none = roll(Configuration::None);
    let max_roll = "max_roll_angle_rad";
    assert!(
        none[max_roll] > arb[max_roll] && arb[max_roll] > his[max_roll],
        "{none:?} {arb:?} {his:?}"
    );
    // Path-derived steering: peak lateral acceleration A (πu/d)² = 7.88 m/s² (0.8 g);
    // the open-loop linear car reaches it within 15 % (tyre lag and understeer estimate).
    let target = 1.15 * (std::f64::consts::PI * (30.0 / 3.6) / 10.0).powi(2);
    for r in [&his, &arb, &none] {
        let a = r["max_lateral_acceleration_m_per_s2"];
        assert!((a / target - 1.0).abs() < 0.15, "{a} vs {target}");
    }
}

#[test]
fn the_warning_says_whether_the_oil_stood_at_the_floor_or_went_below_it() {
    // All valves at 60 %, the default 10 cm step: the floor holds the circuits at 1 kPa
    // (the default), tension takes them below zero; gentle valves on a 1 cm step neither.
    let m = HisFullCar::new();
    let info = m.info();
    let veh: Vec<f64> = info.vehicle.iter().map(|d| d.default).collect();
    // Every valve at 60 %, the rest nominal.
    let params = open_valves(0.6, 0.6, NOMINAL_DESIGN.accumulator_precharge_pa).to_vec();
    let (idx, _) = info.scenario(STEP).unwrap();
    let warnings = |oil: Oil, height_m: f64, params: &[f64]| {
        let mut run = info.default_run(idx);
        let set = |run: &mut ScenarioRun, name: &str, value| {
            info.set_setting(run, name, value).unwrap();
        };
        set(&mut run, "oil", SettingValue::Choice(oil.index()));
        set(&mut run, "step_height_m", SettingValue::Number(height_m));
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
    let precharged = |accumulator_precharge_pa| {
        Design {
            accumulator_precharge_pa,
            ..NOMINAL_DESIGN
        }
        .to_vec()
    };
    let params = precharged(2.0e6); // above the step scenario's 1 MPa
    assert!(matches!(
        m.evaluate(&params, &veh),
        Err(SimError::OutOfRange { ref name, .. }) if name == "accumulator_precharge_pa"
    ));
    assert!(matches!(
        m.evaluate(&params[..8], &veh),
        Err(SimError::Arity { .. })
    ));
    let params = precharged(3.0e5);
    for (i, sc) in info.scenarios.iter().enumerate() {
        let out = m.simulate(&info.default_run(i), &params, &veh).unwrap();
        assert_eq!(out.len(), sc.responses.len(), "{}", sc.name);
        assert!(out.iter().all(|x| x.is_finite()), "{}: {out:?}", sc.name);
    }
}
