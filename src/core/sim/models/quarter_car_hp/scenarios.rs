//! The scenarios of `quarter-car-hp` (`road-step`, `sine-displacement`, `road-profile`): their
//! settings, the `Scenario` enum a run decodes into, and the responses of each.

use super::{DEFAULT_RISE_S, DEFAULT_STEP_M, Design, Vehicle};
use super::dynamics::{
    ProfileDrive, RoadStep, acceleration_rms, road_profile, road_step, step_metrics,
};
use crate::core::sim::error::SimError;
use crate::core::sim::inputs::{choice, settings};
use crate::core::sim::registry::{ModelInfo, ScenarioRun, Series, SettingKind};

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
pub(super) const ROAD_STEP: &str = "road-step";
/// The `sine-displacement` scenario's name.
pub(super) const SINE_DISPLACEMENT: &str = "sine-displacement";
/// The `road-profile` scenario's name.
pub(super) const ROAD_PROFILE: &str = "road-profile";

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
