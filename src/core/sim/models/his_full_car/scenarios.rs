//! The scenarios of `his-full-car` (`left-front-step`, `half-bump`, `slalom`): their inputs and
//! settings, the `Scenario` enum a run decodes into, and the responses of each.

use super::*;
use crate::core::sim::error::SimError;
use crate::core::sim::integrate::Method;
use crate::core::sim::manoeuvre::Steering;
use crate::core::sim::inputs::settings;
use crate::core::sim::registry::{ScenarioRun, SettingKind, ModelInfo};

/// Half-cosine ramp from 0 to 1 over `[t0, t0 + rise]` and its derivative.
pub(super) fn ramp(t: f64, t0: f64, rise: f64) -> (f64, f64) {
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
pub(super) const INPUT_START_S: f64 = 0.1;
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
pub(super) const STEP: &str = "left-front-step";
/// The `half-bump` scenario's name.
pub(super) const BUMP: &str = "half-bump";
/// The `slalom` scenario's name.
pub(super) const SLALOM: &str = "slalom";

/// A number setting's kind: its default and allowed range.
pub(super) fn number(default: f64, min_allowed: f64, max_allowed: f64) -> SettingKind {
    SettingKind::Number {
        default,
        min_allowed,
        max_allowed,
    }
}

/// The kind of a `static_circuit_pressure_pa` setting with this default.
pub(super) fn pressure(default: f64) -> SettingKind {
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
    pub(super) fn oil(&self) -> Oil {
        match self {
            Self::LeftFrontStep(s) => s.oil,
            Self::HalfBump(s) => s.oil,
            Self::Slalom(s) => s.oil,
        }
    }

    pub(super) fn car_settings(&self) -> (Configuration, f64, f64) {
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

pub(super) fn peak_abs(run: &Run, j: usize) -> f64 {
    run.states.iter().map(|s| s[j].abs()).fold(0.0, f64::max)
}

pub(super) fn peak_abs_of(x: &[f64]) -> f64 {
    x.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

/// The highest line pressure and the lowest pressure in the circuits (lines and chambers),
/// the oil's declared state (`min_circuit_pressure_pa`).
pub(super) fn pressure_extremes(run: &Run) -> (f64, f64) {
    let mut lowest = super::STATE_RANGES[0].extreme();
    run.lowest_pa.iter().for_each(|&p| lowest.observe(p));
    (
        run.line_pa
            .iter()
            .flatten()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
        lowest.value(),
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
