//! `three-axle-ihp`: the three-axle 9000 kg vehicle of paper 000 with hydro-pneumatic struts at
//! six stations, unconnected or interconnected in coupled roll and pitch.
//!
//! The body has heave, roll, pitch, lateral and yaw motion; each of the six wheels moves
//! vertically on a linear tyre spring and carries a Magic Formula lateral force (bus/truck set).
//! The struts ([`dynamics::Plant::strut_forces_n`]) are the paper's eqs. 3-6 reconstructed from
//! the physics: an adiabatic gas spring per unit whose volume is changed by its own piston and
//! by the annulus of the unit that feeds it, a quadratic orifice between piston chamber and
//! accumulator, and a laminar conductor from each annulus to the piston chamber of another unit
//! (the ring FL→RR, FR→RL, ML→FR, MR→FL, RL→MR, RR→ML of the `R_4` conductor names). Oil is
//! incompressible, so the strut forces are algebraic in the strut extensions and rates and the
//! system is not stiff: fixed-step RK4 at `time_step_s` (1 ms) integrates the random road and
//! the steering series (convergence on halving the step is a test), Dormand-Prince 5(4) the
//! built-in lane changes onto the same output grid ([`LANE_CHANGE_METHOD`]).
//!
//! ```text
//! V_i = V_s,i + A_p x_i - A_pr,j x_j                (j feeds i)
//! F_i = A_p (P_s,i (V_s,i/V_i)^κ - K_i Q_i|Q_i|) - A_pr,i p_a,i
//! Q_i = A_p x'_i - A_pr,j x'_j,   p_a,i = p_c,k + A_pr,i x'_i / G_i   (i feeds k)
//! K_i = n_Damp ρ / (2 C_D² A_v²),   A_pr = A_p (1 - n_Ar),   V_s = n_V30 V_30n
//! ```
//!
//! Static equilibrium: the strut loads `W_i` carry `M g` with zero pitch moment (distributed
//! like the Table 2 pressures); the static pressures solve `A_p P_s,i - A_pr,i P_s,k = W_i`
//! around the ring, so every design sits at the same ride height. Every reconstruction and
//! assumption is listed with its reason in `docs/models/three-axle-ihp.md`.

pub mod dynamics;
#[cfg(test)]
mod tests;

use crate::core::score::{Objectives, Sense, Term};
use crate::core::sim::error::SimError;
use crate::core::sim::integrate::{Method, integrate_observed_interpolated_rates};
use std::cell::Cell;
use crate::core::sim::iso2631::{Weighting, weighted};
use crate::core::sim::manoeuvre::Steering;
use crate::core::sim::inputs::{choice, parameters, settings, vehicle_data};
use crate::core::sim::registry::{
    Model, ModelInfo, ResponseInfo, ScenarioInfo, ScenarioRun, Series, SettingKind, Trace,
    check_inputs, check_run,
};
use crate::core::sim::road::{RandomRoad, RandomRoadSpec, RoadClass, TrackCorrelation};
use crate::core::sim::signal::rms_time;
use crate::core::sim::states::{Side, StateRange};
use crate::core::sim::tyre::{MfTyre, Tyre};
use dynamics::{AxleDesign, Configuration, Inputs, PHI, Plant, R, STATES, V, Vehicle};

/// The paper's vehicle (Table 2) and the estimates physics.md §5.1/§5.4 gives for what it lacks.
pub const PAPER_VEHICLE: Vehicle = Vehicle {
    sprung_mass_kg: 9000.0,
    roll_inertia_kg_m2: 4400.0,
    pitch_inertia_kg_m2: 28_000.0,
    yaw_inertia_kg_m2: 30_000.0,
    cg_to_front_axle_m: 2.0,
    cg_to_intermediate_axle_m: 0.3,
    cg_to_rear_axle_m: 2.0,
    track_width_m: 2.0,
    cg_height_m: 1.4,
    roll_axis_height_m: 0.5,
    unsprung_mass_kg: 150.0,
    tyre_stiffness_n_per_m: 6.0e5,
    piston_area_m2: 0.007,
    polytropic_index: 1.4,
    nominal_gas_volume_m3: 1.9e-3,
    table_pressure_pa: [23.7e5, 21.9e5, 20.6e5],
    oil_density_kg_per_m3: 800.0,
    discharge_coefficient: 0.8,
    orifice_diameter_m: ORIFICE_DIAMETER_M,
    conductance_m3_per_pa_s: [2.92e-8, 5.08e-8, 5.85e-8],
};

/// Nominal orifice diameter (not in the paper). Chosen from paper 000 §3.1, which says the
/// vertical acceleration has a minimum inside the damping range 0.4-2.5: with this orifice the
/// unconnected vehicle at the nominal gas volume on the default road has its minimum at
/// `n_Damp` = 1, the geometric centre of that range (an 8 mm orifice put it below 0.1).
pub const ORIFICE_DIAMETER_M: f64 = 15.0e-3;
/// Default ISO 8608 class: B. The paper's class is not stated;
/// class B reproduces its Table 4 accelerations at its Table 5 optimum sets within 10 %
/// (class C, twice the amplitude, gave twice the accelerations).
pub const DEFAULT_ROAD_CLASS: RoadClassOption = RoadClassOption::B;
/// Default length of the single lane change: with it the paper's unconnected ride optimum
/// (Table 5: n_V30 1.47, n_Damp 0.83) rolls 7.9° as in Table 4 (the paper's Fig. 7 steering
/// trace is not recoverable, so its severity is calibrated on that roll angle).
pub const DEFAULT_LANE_CHANGE_LENGTH_M: f64 = 27.0;
/// Default integration and output step (1 kHz, as the brief asks).
pub const TIME_STEP_S: f64 = 1.0e-3;
/// Ride runs start from rest with the road faded in over this time, which is then discarded.
pub const RIDE_WARM_UP_S: f64 = 1.0;
/// Random-road band (cycles/m): 50 m to 0.35 m wavelengths (physics.md §2.1's upper limit).
pub const ROAD_BAND_CYCLES_PER_M: (f64, f64) = (0.02, 2.83);
/// Harmonics of the random road (a 364 m period, longer than any run at the default settings).
pub const ROAD_COMPONENTS: usize = 1024;
/// Left/right coherence cutoff of the `coherent` option (physics.md §2.2 (iii)).
pub const COHERENCE_CUTOFF_CYCLES_PER_M: f64 = 0.01;
/// Lane changes start after this settling time and run this long after the manoeuvre ends.
pub const LANE_CHANGE_START_S: f64 = 0.5;
/// Time simulated after the steering input ends.
pub const LANE_CHANGE_TAIL_S: f64 = 3.0;
/// The built-in lane changes' integrator, on the `time_step_s` output grid: DP54. Their
/// path-derived steer is smooth but for the curvature steps where the path starts and ends,
/// where the error control shortens the steps, and it lasts seconds, so no step can stride
/// over it. At the defaults it agrees with RK4 at 0.1 ms to 1e-4 relative, where RK4 at 1 ms
/// is 1e-3 off, in two thirds of RK4's time (docs/models/three-axle-ihp.md, Integrator).
pub const LANE_CHANGE_METHOD: Method = Method::DormandPrince54 {
    rtol: 1e-6,
    atol: 1e-9,
    max_step_s: 0.05,
};

/// Most points of a user's steering series (the registry's series limit).
pub const STEERING_SERIES_MAX_POINTS: usize = 20_000;
/// Accepted times of a steering series: a run of at most 120 s plus the tail.
pub const STEERING_SERIES_TIME_S: (f64, f64) = (0.0, 120.0);
/// Accepted road-wheel angles of a steering series (about 34°, beyond any truck's lock).
pub const STEERING_SERIES_ANGLE_RAD: (f64, f64) = (-0.6, 0.6);
/// Default steering series, times: held at 0 to 0.5 s, then one 2 s sine period sampled at 0.1 s.
pub static DEFAULT_STEERING_TIMES_S: [f64; 22] = [
    0.0, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0, 2.1, 2.2,
    2.3, 2.4, 2.5,
];
/// Default steering series, road-wheel angles: `0.03 sin(π (t - 0.5))` rad (left, then right:
/// a lane-change-like steer; 6 decimals).
pub static DEFAULT_STEERING_ANGLES_RAD: [f64; 22] = [
    0.0, 0.0, 0.009271, 0.017634, 0.024271, 0.028532, 0.03, 0.028532, 0.024271, 0.017634, 0.009271,
    0.0, -0.009271, -0.017634, -0.024271, -0.028532, -0.03, -0.028532, -0.024271, -0.017634,
    -0.009271, 0.0,
];

choice! {
    /// ISO 8608 road classes (the `road_class` setting), as [`RoadClass::ALL`].
    pub enum RoadClassOption {
        A = "A",
        B = "B",
        C = "C",
        D = "D",
        E = "E",
        F = "F",
        G = "G",
        H = "H",
    }
}

choice! {
    /// Left/right relation of the road tracks (the `track_correlation` setting).
    pub enum Correlation {
        /// Coherent below [`COHERENCE_CUTOFF_CYCLES_PER_M`], independent above.
        Coherent = "coherent",
        /// Independent tracks.
        Independent = "independent",
        /// The same track on both sides.
        Identical = "identical",
    }
}

choice! {
    /// Weighting of the vertical accelerations (the `weighting` setting): the ISO 2631-1
    /// Annex A cascade, or paper 000's eq. 7.
    pub enum RideWeighting {
        /// ISO 2631-1 Wk.
        Iso2631 = "iso-2631-1",
        /// The paper's third-order Zuo-Nayfeh Wk.
        ZuoNayfeh = "zuo-nayfeh",
    }
}

choice! {
    /// The lane change (the `manoeuvre` setting).
    pub enum Manoeuvre {
        /// One (1 - cos) lane change.
        SingleLaneChange = "single-lane-change",
        /// The ISO 3888-1 double lane change.
        DoubleLaneChange = "iso-3888-1-double-lane-change",
    }
}

settings! {
    /// The setting every scenario starts with.
    pub struct ConfigurationGroup {
        /// interconnected (coupled roll and pitch ring of paper 000 Fig. 2) or unconnected
        /// (single-acting units; the piston-rod ratios are then ignored)
        configuration: Configuration, "", Configuration::kind(Configuration::Interconnected);
    }
}

settings! {
    /// The random-road settings (of `random-road`, and of `ride-and-lane-change` with the speed
    /// as `ride_speed_m_per_s`).
    pub struct RideGroup {
        /// forward speed on the random road (default 60 km/h; paper Fig. 6 uses several speeds,
        /// not stated)
        speed_m_per_s: f64, "m/s", SettingKind::Number {
            default: 16.67,
            min_allowed: 1.0,
            max_allowed: 40.0,
        };
        /// ISO 8608 class, the geometric mean of its band (Gd(0.1 c/m) = 64e-6 m^3 for B, 256e-6
        /// for C); default B, which reproduces the paper's Table 4 accelerations
        road_class: RoadClassOption, "", RoadClassOption::kind(DEFAULT_ROAD_CLASS);
        /// evaluated length of the random-road run, after a 1 s fade-in
        duration_s: f64, "s", SettingKind::Number {
            default: 5.0,
            min_allowed: 1.0,
            max_allowed: 60.0,
        };
        /// seed of the road phases (ChaCha8); rounded to an integer
        road_seed: f64, "", SettingKind::Number {
            default: 2016.0,
            min_allowed: 0.0,
            max_allowed: 9.007_199_254_740_991e15,
        };
        /// left/right tracks: coherent (γ = n_c²/(n_c²+n²), n_c = 0.01 c/m, physics.md §2.2),
        /// independent or identical
        track_correlation: Correlation, "", Correlation::kind(Correlation::Coherent);
        /// ISO 2631-1 Wk cascade (default) or the paper's third-order Zuo-Nayfeh Wk (eq. 7)
        weighting: RideWeighting, "", RideWeighting::kind(RideWeighting::Iso2631);
    }
}

impl RideGroup {
    /// The random-road run these settings ask for.
    pub fn ride(&self) -> RideSettings {
        RideSettings {
            speed_m_per_s: self.speed_m_per_s,
            class: RoadClass::ALL[self.road_class.index()],
            duration_s: self.duration_s,
            seed: self.road_seed.round() as u64,
            correlation: match self.track_correlation {
                Correlation::Coherent => TrackCorrelation::LowFrequencyCoherent {
                    cutoff_cycles_per_m: COHERENCE_CUTOFF_CYCLES_PER_M,
                },
                Correlation::Independent => TrackCorrelation::Independent,
                Correlation::Identical => TrackCorrelation::Identical,
            },
            weighting: match self.weighting {
                RideWeighting::Iso2631 => Weighting::Wk,
                RideWeighting::ZuoNayfeh => Weighting::WkZuoNayfeh,
            },
        }
    }
}

settings! {
    /// The lane-change settings (of `lane-change`, and of `ride-and-lane-change` with the speed
    /// as `lane_change_speed_m_per_s`).
    pub struct LaneChangeGroup {
        /// forward speed in the lane change (default 60 km/h; the paper's is not stated)
        speed_m_per_s: f64, "m/s", SettingKind::Number {
            default: 16.67,
            min_allowed: 2.0,
            max_allowed: 35.0,
        };
        /// single lane change along y = (Y/2)(1 - cos(π x/X)), or the ISO 3888-1 double lane
        /// change
        manoeuvre: Manoeuvre, "", Manoeuvre::kind(Manoeuvre::SingleLaneChange);
        /// lateral offset Y of the single lane change (one lane, 3.5 m)
        lateral_offset_m: f64, "m", SettingKind::Number {
            default: 3.5,
            min_allowed: 0.5,
            max_allowed: 10.0,
        };
        /// length X of the single lane change (default 27 m: the paper's unconnected ride
        /// optimum then rolls 7.9°, its Table 4)
        lane_change_length_m: f64, "m", SettingKind::Number {
            default: DEFAULT_LANE_CHANGE_LENGTH_M,
            min_allowed: 10.0,
            max_allowed: 300.0,
        };
    }
}

impl LaneChangeGroup {
    /// The lane change these settings ask for.
    pub fn lane_change(&self) -> LaneChangeSettings {
        LaneChangeSettings {
            speed_m_per_s: self.speed_m_per_s,
            double: self.manoeuvre == Manoeuvre::DoubleLaneChange,
            lateral_offset_m: self.lateral_offset_m,
            length_m: self.lane_change_length_m,
        }
    }
}

settings! {
    /// Settings of a run steered by a user's road-wheel angle series.
    pub struct SteeringSeriesSettings {
        /// forward speed, constant through the run (default 60 km/h, as the lane change)
        speed_m_per_s: f64, "m/s", SettingKind::Number {
            default: 16.67,
            min_allowed: 2.0,
            max_allowed: 35.0,
        };
        /// road-wheel steering angle of the front axle (positive left) against time from the
        /// start of the run, linear between points and held at the last value; the run lasts 3 s
        /// beyond the last time. Default: one 2 s sine period of 0.03 rad from 0.5 s, a
        /// lane-change-like steer
        steering_angle: Series, "rad", SettingKind::Series {
            x: ("time", "s"),
            y: ("road-wheel steering angle", "rad"),
            x_allowed: STEERING_SERIES_TIME_S,
            y_allowed: STEERING_SERIES_ANGLE_RAD,
            max_points: STEERING_SERIES_MAX_POINTS,
            default: (&DEFAULT_STEERING_TIMES_S, &DEFAULT_STEERING_ANGLES_RAD),
        };
    }
}

/// The `ride-and-lane-change` scenario's name.
const RIDE_AND_LANE_CHANGE: &str = "ride-and-lane-change";
/// The `random-road` scenario's name.
const RANDOM_ROAD: &str = "random-road";
/// The `lane-change` scenario's name.
const LANE_CHANGE: &str = "lane-change";
/// The `steering-series` scenario's name.
const STEERING_SERIES: &str = "steering-series";

settings! {
    /// Settings of `ride-and-lane-change`: the random road and the lane change of one design.
    pub struct RideAndLaneChangeScenario {
        ..base: ConfigurationGroup;
        ..ride: RideGroup { speed_m_per_s => ride_speed_m_per_s };
        ..lane_change: LaneChangeGroup { speed_m_per_s => lane_change_speed_m_per_s };
    }
}

settings! {
    /// Settings of `random-road`.
    pub struct RandomRoadScenario {
        ..base: ConfigurationGroup;
        ..ride: RideGroup;
    }
}

settings! {
    /// Settings of `lane-change`.
    pub struct LaneChangeScenario {
        ..base: ConfigurationGroup;
        ..lane_change: LaneChangeGroup;
    }
}

settings! {
    /// Settings of `steering-series`.
    pub struct SteeringSeriesScenario {
        ..base: ConfigurationGroup;
        ..steering: SteeringSeriesSettings;
    }
}

/// A run's scenario with its decoded settings.
#[derive(Debug, Clone, PartialEq)]
pub enum Scenario {
    /// `ride-and-lane-change`.
    RideAndLaneChange(RideAndLaneChangeScenario),
    /// `random-road`.
    RandomRoad(RandomRoadScenario),
    /// `lane-change`.
    LaneChange(LaneChangeScenario),
    /// `steering-series`.
    SteeringSeries(SteeringSeriesScenario),
}

impl Scenario {
    /// Decodes `run` by its scenario's name in `info`.
    pub fn of(info: &ModelInfo, run: &ScenarioRun) -> Result<Self, SimError> {
        let s = &run.settings;
        Ok(match info.scenarios.get(run.scenario).map(|s| s.name) {
            Some(RIDE_AND_LANE_CHANGE) => {
                Self::RideAndLaneChange(RideAndLaneChangeScenario::decode(s)?)
            }
            Some(RANDOM_ROAD) => Self::RandomRoad(RandomRoadScenario::decode(s)?),
            Some(LANE_CHANGE) => Self::LaneChange(LaneChangeScenario::decode(s)?),
            Some(STEERING_SERIES) => Self::SteeringSeries(SteeringSeriesScenario::decode(s)?),
            _ => return Err(info.unknown_scenario(run.scenario)),
        })
    }

    /// What the scenario runs.
    pub fn job(&self) -> Job {
        let (base, ride, lane_change, steering_series) = match self {
            Self::RideAndLaneChange(s) => (
                &s.base,
                Some(s.ride.ride()),
                Some(s.lane_change.lane_change()),
                None,
            ),
            Self::RandomRoad(s) => (&s.base, Some(s.ride.ride()), None, None),
            Self::LaneChange(s) => (&s.base, None, Some(s.lane_change.lane_change()), None),
            Self::SteeringSeries(s) => (&s.base, None, None, Some(s.steering.clone())),
        };
        Job {
            configuration: base.configuration,
            ride,
            lane_change,
            steering_series,
        }
    }
}

/// Settings of a random-road run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RideSettings {
    /// Forward speed.
    pub speed_m_per_s: f64,
    /// ISO 8608 class (geometric mean of the class).
    pub class: RoadClass,
    /// Evaluated duration (after the warm-up).
    pub duration_s: f64,
    /// Road phase seed.
    pub seed: u64,
    /// Left/right relation.
    pub correlation: TrackCorrelation,
    /// Weighting of the vertical accelerations.
    pub weighting: Weighting,
}

/// Settings of a lane-change run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaneChangeSettings {
    /// Forward speed.
    pub speed_m_per_s: f64,
    /// Single (1 - cos) lane change, or the ISO 3888-1 double lane change.
    pub double: bool,
    /// Lateral offset of the single lane change.
    pub lateral_offset_m: f64,
    /// Length of the single lane change.
    pub length_m: f64,
}

/// Responses of a ride run.
#[derive(Debug, Clone, PartialEq)]
pub struct RideResult {
    /// Weighted rms vertical acceleration at the six seat points (above the struts).
    pub point_weighted_rms_m_per_s2: [f64; 6],
    /// Weighted rms of the sum of the six accelerations (paper 000's objective).
    pub sum_weighted_rms_m_per_s2: f64,
    /// Unweighted rms roll acceleration.
    pub roll_acc_rms_rad_per_s2: f64,
    /// Unweighted rms pitch acceleration.
    pub pitch_acc_rms_rad_per_s2: f64,
    /// rms roll angle.
    pub roll_rms_rad: f64,
    /// Largest over the wheels of rms(dynamic tyre load) / static load.
    pub dynamic_tyre_load_ratio: f64,
    /// Time series of the summed seat-point acceleration (unweighted), after the warm-up.
    pub sum_acceleration_m_per_s2: Vec<f64>,
}

/// Responses of a lane-change run.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneChangeResult {
    /// max |φ|.
    pub max_roll_rad: f64,
    /// max |a_y|.
    pub max_lateral_acc_m_per_s2: f64,
    /// max |r|.
    pub max_yaw_rate_rad_per_s: f64,
    /// max |φ'|.
    pub max_roll_rate_rad_per_s: f64,
    /// Smallest tyre load over static load, over all wheels and times.
    pub min_tyre_load_ratio: f64,
    /// Times and roll angle, for the trace.
    pub roll_trace: (Vec<f64>, Vec<f64>),
}

/// The Magic Formula bus/truck tyre (dyn block): lateral force per newton of vertical load at
/// a slip angle (its curve has no load dependence: `F_y = F_z μ_y(α)`).
fn tyre_law() -> impl Fn(f64) -> f64 {
    let tyre = Tyre::MagicFormula(MfTyre::bus_truck());
    move |alpha| tyre.lateral_force_n(alpha, 1.0)
}

/// The inputs of a run at the last two times asked for: RK4 asks for each time more than once
/// (its two middle stages share one, and each step's end is the next one's start), and the
/// random road under six wheels is the costly part of them.
struct RecentInputs<I> {
    inputs: I,
    last: Cell<[(f64, Inputs); 2]>,
}

impl<I: Fn(f64) -> Inputs> RecentInputs<I> {
    fn new(inputs: I) -> Self {
        let none = Inputs {
            speed_m_per_s: 0.0,
            steer_rad: 0.0,
            road_m: [0.0; 6],
        };
        Self {
            inputs,
            last: Cell::new([(f64::NAN, none); 2]),
        }
    }

    fn at(&self, t: f64) -> Inputs {
        let [older, newer] = self.last.get();
        if newer.0 == t {
            return newer.1;
        }
        if older.0 == t {
            return older.1;
        }
        let now = (self.inputs)(t);
        self.last.set([newer, (t, now)]);
        now
    }
}

/// Integrates `plant` from static equilibrium for `steps` output steps of `dt` with `method`,
/// calling `sample` with the time, state, derivative and inputs at every output time
/// (including t = 0). With RK4 the derivative is the next step's first stage; with DP54 (the
/// lane changes, whose steps are several output steps long) it is the derivative of the
/// method's dense output, so no output time costs an evaluation of the equations
/// (`integrate_observed_interpolated_rates`: it moved the peak lateral acceleration by 1e-10
/// relative and halved the lane change's evaluations).
fn run<I, S>(
    plant: &Plant,
    inputs: I,
    method: &Method,
    dt: f64,
    steps: usize,
    mut sample: S,
) -> Result<(), SimError>
where
    I: Fn(f64) -> Inputs,
    S: FnMut(f64, &[f64], &[f64], &Inputs),
{
    let tyre = tyre_law();
    let inputs = RecentInputs::new(inputs);
    let f = |t: f64, y: &[f64], dy: &mut [f64]| plant.rhs(&tyre, &inputs.at(t), y, dy);
    let t_end = steps as f64 * dt;
    integrate_observed_interpolated_rates(method, f, 0.0, &[0.0; STATES], t_end, dt, |t, y, dy| {
        if y.iter().chain(dy).any(|x| !x.is_finite()) {
            return Err(SimError::Diverged { t_s: t });
        }
        sample(t, y, dy, &inputs.at(t));
        Ok(())
    })?;
    Ok(())
}

/// Random-road ride run: the road faded in over [`RIDE_WARM_UP_S`], metrics over the
/// following `duration_s`. Wheel i sees the road at `x = u t - l_i` (l_i behind the front
/// axle), which gives the axle delays.
pub fn ride(plant: &Plant, s: &RideSettings, dt: f64) -> Result<RideResult, SimError> {
    let road = RandomRoad::shared(&RandomRoadSpec {
        class: s.class,
        n_min_cycles_per_m: ROAD_BAND_CYCLES_PER_M.0,
        n_max_cycles_per_m: ROAD_BAND_CYCLES_PER_M.1,
        components: ROAD_COMPONENTS,
        correlation: s.correlation,
        seed: s.seed,
    })?;
    let u = s.speed_m_per_s;
    // Wheels 2k (left) and 2k + 1 (right) share axle k's distance, and the axles follow the
    // front one: the road's carrier is taken once per time for the three.
    let axles = road.followers(std::array::from_fn::<_, 3, _>(|k| {
        plant.behind_front_m[2 * k]
    }));
    let inputs = |t: f64| {
        let fade = if t < RIDE_WARM_UP_S {
            0.5 * (1.0 - (std::f64::consts::PI * t / RIDE_WARM_UP_S).cos())
        } else {
            1.0
        };
        Inputs {
            speed_m_per_s: u,
            steer_rad: 0.0,
            road_m: {
                let under = road.elevations_following_m(u * t, &axles);
                std::array::from_fn(|i| fade * under[i / 2][i % 2])
            },
        }
    };
    let steps = ((RIDE_WARM_UP_S + s.duration_s) / dt).round() as usize;
    // The body's heave, pitch and roll accelerations: every seat point's vertical acceleration
    // is `z'' - x_i θ'' + y_i φ''`, and the weighting filter is linear, so the points' weighted
    // accelerations are the same combination of the three weighted ones (three filter passes
    // for the six points and their sum, to rounding).
    let mut body: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(steps + 1));
    let mut sum = Vec::with_capacity(steps + 1);
    let (mut roll_acc, mut pitch_acc, mut roll) = (Vec::new(), Vec::new(), Vec::new());
    let mut tyre_dyn: [Vec<f64>; 6] = std::array::from_fn(|_| Vec::new());
    let warm = (RIDE_WARM_UP_S / dt).round() as usize;
    let mut n = 0usize;
    let method = Method::Rk4 { step_s: dt };
    run(plant, inputs, &method, dt, steps, |_, y, dy, now| {
        sum.push((0..6).map(|i| plant.point_acceleration(i, dy)).sum::<f64>());
        body[0].push(dy[dynamics::Z + 1]);
        body[1].push(dy[dynamics::THETA + 1]);
        body[2].push(dy[PHI + 1]);
        if n >= warm {
            roll_acc.push(dy[PHI + 1]);
            pitch_acc.push(dy[dynamics::THETA + 1]);
            roll.push(y[PHI]);
            let fz = plant.tyre_loads_n(&now.road_m, y);
            for i in 0..6 {
                tyre_dyn[i].push(fz[i] / plant.static_tyre_load_n[i] - 1.0);
            }
        }
        n += 1;
    })?;
    // The weighting filters start at rest at t = 0 and run through the warm-up, so their own
    // transient (0.4 Hz high-pass: ~0.4 s) has died out when the evaluation starts.
    let w = match s.weighting {
        Weighting::WkZuoNayfeh => Weighting::WkZuoNayfeh,
        _ => Weighting::Wk,
    };
    let [heave_w, pitch_w, roll_w] = [
        weighted(w, &body[0], dt)?,
        weighted(w, &body[1], dt)?,
        weighted(w, &body[2], dt)?,
    ];
    let point_w = |i: usize, k: usize| {
        heave_w[k] - plant.x_m[i] * pitch_w[k] + plant.y_m[i] * roll_w[k]
    };
    let mut point_rms = [0.0; 6];
    for (i, r) in point_rms.iter_mut().enumerate() {
        let aw: Vec<f64> = (warm..heave_w.len()).map(|k| point_w(i, k)).collect();
        *r = rms_time(&aw, dt);
    }
    let sum_w: Vec<f64> = (warm..heave_w.len())
        .map(|k| (0..6).map(|i| point_w(i, k)).sum::<f64>())
        .collect();
    Ok(RideResult {
        point_weighted_rms_m_per_s2: point_rms,
        sum_weighted_rms_m_per_s2: rms_time(&sum_w, dt),
        roll_acc_rms_rad_per_s2: rms_time(&roll_acc, dt),
        pitch_acc_rms_rad_per_s2: rms_time(&pitch_acc, dt),
        roll_rms_rad: rms_time(&roll, dt),
        dynamic_tyre_load_ratio: tyre_dyn.iter().map(|x| rms_time(x, dt)).fold(0.0, f64::max),
        sum_acceleration_m_per_s2: sum[warm..].to_vec(),
    })
}

/// The steering of a lane change: path-derived road-wheel angle `δ = L κ + K a_y` with the
/// equivalent wheelbase and understeer gradient of this plant's linear three-axle model.
pub fn lane_change_steering(plant: &Plant, s: &LaneChangeSettings) -> Result<Steering, SimError> {
    let tyre = tyre_law();
    let c_axle: [f64; 3] = std::array::from_fn(|k| {
        let fz = plant.static_tyre_load_n[2 * k];
        let h = 1e-5;
        2.0 * fz * (tyre(-h) - tyre(h)) / (2.0 * h)
    });
    let (wheelbase, understeer) = plant.steady_steer_gains(c_axle);
    let steering = if s.double {
        Steering::DoubleLaneChange {
            vehicle_width_m: plant.vehicle.track_width_m + 0.5,
            speed_m_per_s: s.speed_m_per_s,
            wheelbase_m: wheelbase,
            understeer_rad_per_m_s2: understeer,
        }
    } else {
        Steering::LaneChange {
            lateral_offset_m: s.lateral_offset_m,
            length_m: s.length_m,
            speed_m_per_s: s.speed_m_per_s,
            wheelbase_m: wheelbase,
            understeer_rad_per_m_s2: understeer,
            start_s: LANE_CHANGE_START_S,
        }
    };
    steering.validate()?;
    Ok(steering)
}

/// Lane change on a flat road at constant speed.
pub fn lane_change(
    plant: &Plant,
    s: &LaneChangeSettings,
    dt: f64,
) -> Result<LaneChangeResult, SimError> {
    let steering = lane_change_steering(plant, s)?;
    steered(plant, &steering, s.speed_m_per_s, &LANE_CHANGE_METHOD, dt)
}

/// A run steered by the user's road-wheel angle series (time from the start of the run), on a
/// flat road at constant speed: the lane-change run with this steer in place of the path's.
pub fn steering_series(
    plant: &Plant,
    s: &SteeringSeriesSettings,
    dt: f64,
) -> Result<LaneChangeResult, SimError> {
    let steering = Steering::Series {
        times_s: s.steering_angle.x.clone(),
        angles_rad: s.steering_angle.y.clone(),
    };
    steering.validate()?;
    // RK4 at the output step: a user's series may hold kinks and pulses an adaptive step could
    // stride over.
    steered(plant, &steering, s.speed_m_per_s, &Method::Rk4 { step_s: dt }, dt)
}

/// Runs `steering` at speed `u` on a flat road from rest until [`LANE_CHANGE_TAIL_S`] after
/// the steering input ends, integrated by `method` on the output grid `dt`, and takes the
/// lane-change responses.
pub fn steered(
    plant: &Plant,
    steering: &Steering,
    u: f64,
    method: &Method,
    dt: f64,
) -> Result<LaneChangeResult, SimError> {
    let end = steering
        .duration_s()
        .unwrap_or(LANE_CHANGE_START_S)
        .max(0.0)
        + LANE_CHANGE_TAIL_S;
    let inputs = |t: f64| Inputs {
        speed_m_per_s: u,
        steer_rad: steering.road_wheel_angle_rad(t),
        road_m: [0.0; 6],
    };
    let steps = (end / dt).ceil() as usize;
    let mut out = LaneChangeResult {
        max_roll_rad: 0.0,
        max_lateral_acc_m_per_s2: 0.0,
        max_yaw_rate_rad_per_s: 0.0,
        max_roll_rate_rad_per_s: 0.0,
        min_tyre_load_ratio: 1.0,
        roll_trace: (Vec::with_capacity(steps + 1), Vec::with_capacity(steps + 1)),
    };
    // The run starts from static, every ratio 1.
    let mut lowest_load = STATE_RANGES[0].extreme().starting_at(1.0);
    run(plant, inputs, method, dt, steps, |t, y, dy, _| {
        out.max_roll_rad = out.max_roll_rad.max(y[PHI].abs());
        out.max_roll_rate_rad_per_s = out.max_roll_rate_rad_per_s.max(y[PHI + 1].abs());
        out.max_lateral_acc_m_per_s2 = out.max_lateral_acc_m_per_s2.max((dy[V] + u * y[R]).abs());
        out.max_yaw_rate_rad_per_s = out.max_yaw_rate_rad_per_s.max(y[R].abs());
        let fz = plant.tyre_loads_n(&[0.0; 6], y);
        for (f, s0) in fz.iter().zip(&plant.static_tyre_load_n) {
            lowest_load.observe(f / s0);
        }
        out.roll_trace.0.push(t);
        out.roll_trace.1.push(y[PHI]);
    })?;
    out.min_tyre_load_ratio = lowest_load.value();
    Ok(out)
}

/// The model as the registry serves it.
#[derive(Debug)]
pub struct ThreeAxleIhp {
    info: ModelInfo,
}

impl Default for ThreeAxleIhp {
    fn default() -> Self {
        Self::new()
    }
}

const AXLES: [&str; 3] = ["front", "intermediate", "rear"];
/// Smallest and largest effective (common × per-axle) ratio the model accepts.
const GAS_EFFECTIVE: (f64, f64) = (0.1, 10.0);
const DAMPING_EFFECTIVE: (f64, f64) = (0.05, 20.0);
const ROD_EFFECTIVE: (f64, f64) = (0.05, 1.0);

fn ride_responses() -> Vec<ResponseInfo> {
    let r = |name, unit, description| ResponseInfo {
        name,
        unit,
        description,
    };
    vec![
        r(
            "weighted_rms_vertical_acceleration_fl_m_per_s2",
            "m/s^2",
            "weighted rms vertical acceleration of the body point above the front-left strut (seat point, paper Fig. 5)",
        ),
        r(
            "weighted_rms_vertical_acceleration_fr_m_per_s2",
            "m/s^2",
            "same, front right",
        ),
        r(
            "weighted_rms_vertical_acceleration_ml_m_per_s2",
            "m/s^2",
            "same, intermediate left",
        ),
        r(
            "weighted_rms_vertical_acceleration_mr_m_per_s2",
            "m/s^2",
            "same, intermediate right",
        ),
        r(
            "weighted_rms_vertical_acceleration_rl_m_per_s2",
            "m/s^2",
            "same, rear left",
        ),
        r(
            "weighted_rms_vertical_acceleration_rr_m_per_s2",
            "m/s^2",
            "same, rear right",
        ),
        r(
            "weighted_rms_vertical_acceleration_sum_m_per_s2",
            "m/s^2",
            "weighted rms of the sum of the six point accelerations: paper 000's objective (its Tables 4 and 6 'Acceleration')",
        ),
        r(
            "rms_roll_acceleration_rad_per_s2",
            "rad/s^2",
            "rms body roll acceleration (unweighted, as the paper's Figs. 9, 11, 13)",
        ),
        r(
            "rms_pitch_acceleration_rad_per_s2",
            "rad/s^2",
            "rms body pitch acceleration (unweighted)",
        ),
        r(
            "rms_roll_angle_rad",
            "rad",
            "rms body roll angle on the random road",
        ),
        r(
            "max_rms_dynamic_tyre_load_ratio",
            "1",
            "largest over the six wheels of rms(dynamic tyre load)/static load (road holding)",
        ),
    ]
}

fn lane_change_responses() -> Vec<ResponseInfo> {
    let r = |name, unit, description| ResponseInfo {
        name,
        unit,
        description,
    };
    vec![
        r(
            "max_roll_angle_rad",
            "rad",
            "maximum |roll angle| in the lane change: paper 000's constraint (8° = 0.1396 rad, 4° = 0.0698 rad)",
        ),
        r(
            "max_lateral_acceleration_m_per_s2",
            "m/s^2",
            "maximum |lateral acceleration| v' + u r",
        ),
        r("max_yaw_rate_rad_per_s", "rad/s", "maximum |yaw rate|"),
        r("max_roll_rate_rad_per_s", "rad/s", "maximum |roll rate|"),
        r(
            "min_tyre_load_ratio",
            "1",
            "smallest tyre load over its static load, over all wheels (0 = a wheel lifts off)",
        ),
    ]
}

parameters! {
    /// The twelve design parameters: three ratios common to all axles and a per-axle factor on
    /// each (the effective ratio of an axle is their product, [`axle_designs`]).
    pub struct Suspension {
        /// n_V30, all axles: static gas volume over the nominal 1.9 L (eq. 8); multiplies the per-axle ratios
        gas_volume_ratio: "1",
            bounds [0.4, 2.5], nominal 1.0, allowed [0.1, 10.0];
        /// n_Damp, all axles: orifice pressure-drop scale (eq. 9; 1 = the nominal orifice, higher = more damping); multiplies the per-axle ratios
        damping_ratio: "1",
            bounds [0.4, 2.5], nominal 1.0, allowed [0.05, 20.0];
        /// n_Ar, all axles: rod area over piston area (eq. 10; 1 = no annulus = unconnected); multiplies the per-axle ratios; ignored when unconnected
        piston_rod_area_ratio: "1",
            bounds [0.6, 1.0], nominal 0.8, allowed [0.05, 1.0];
        /// per-axle factor on gas_volume_ratio (Tables 7, 8: hold gas_volume_ratio at 1 and vary these)
        front_gas_volume_ratio: "1",
            bounds [0.4, 2.5], nominal 1.0, allowed [0.1, 10.0];
        /// per-axle factor on gas_volume_ratio (Tables 7, 8: hold gas_volume_ratio at 1 and vary these)
        intermediate_gas_volume_ratio: "1",
            bounds [0.4, 2.5], nominal 1.0, allowed [0.1, 10.0];
        /// per-axle factor on gas_volume_ratio (Tables 7, 8: hold gas_volume_ratio at 1 and vary these)
        rear_gas_volume_ratio: "1",
            bounds [0.4, 2.5], nominal 1.0, allowed [0.1, 10.0];
        /// per-axle factor on damping_ratio
        front_damping_ratio: "1",
            bounds [0.4, 2.5], nominal 1.0, allowed [0.05, 20.0];
        /// per-axle factor on damping_ratio
        intermediate_damping_ratio: "1",
            bounds [0.4, 2.5], nominal 1.0, allowed [0.05, 20.0];
        /// per-axle factor on damping_ratio
        rear_damping_ratio: "1",
            bounds [0.4, 2.5], nominal 1.0, allowed [0.05, 20.0];
        /// per-axle factor on piston_rod_area_ratio (hold piston_rod_area_ratio at 1 to vary these in 0.6-1)
        front_piston_rod_area_ratio: "1",
            bounds [0.6, 1.0], nominal 1.0, allowed [0.05, 1.0];
        /// per-axle factor on piston_rod_area_ratio (hold piston_rod_area_ratio at 1 to vary these in 0.6-1)
        intermediate_piston_rod_area_ratio: "1",
            bounds [0.6, 1.0], nominal 1.0, allowed [0.05, 1.0];
        /// per-axle factor on piston_rod_area_ratio (hold piston_rod_area_ratio at 1 to vary these in 0.6-1)
        rear_piston_rod_area_ratio: "1",
            bounds [0.6, 1.0], nominal 1.0, allowed [0.05, 1.0];
    }
}

vehicle_data! {
    /// The catalogue's vehicle data: [`PAPER_VEHICLE`] by name, and the output step.
    pub struct VehicleData {
        /// sprung mass M (Table 2)
        sprung_mass_kg: "kg", default PAPER_VEHICLE.sprung_mass_kg, allowed [100.0, 100_000.0];
        /// sprung roll inertia about the CG (not in the paper; physics.md §5.1: MAN 7t scaled, 4-6e3)
        roll_inertia_kg_m2: "kg m^2", default PAPER_VEHICLE.roll_inertia_kg_m2, allowed [10.0, 1e6];
        /// sprung pitch inertia about the CG (not in the paper; physics.md §5.1: 2.1-3.6e4)
        pitch_inertia_kg_m2: "kg m^2", default PAPER_VEHICLE.pitch_inertia_kg_m2, allowed [10.0, 1e7];
        /// yaw inertia of the vehicle (not in the paper; physics.md §5.1: MAN 7t Izz 3.4e4 for 8.3 t)
        yaw_inertia_kg_m2: "kg m^2", default PAPER_VEHICLE.yaw_inertia_kg_m2, allowed [10.0, 1e7];
        /// a: front axle ahead of the CG (Table 2)
        cg_to_front_axle_m: "m", default PAPER_VEHICLE.cg_to_front_axle_m, allowed [0.1, 10.0];
        /// b: intermediate axle behind the CG (Table 2; 'behind' from the static moment balance of the Table 2 pressures)
        cg_to_intermediate_axle_m: "m", default PAPER_VEHICLE.cg_to_intermediate_axle_m, allowed [-5.0, 10.0];
        /// c: rear axle behind the CG (Table 2)
        cg_to_rear_axle_m: "m", default PAPER_VEHICLE.cg_to_rear_axle_m, allowed [0.1, 10.0];
        /// track width, struts at the wheel stations (Table 2)
        track_width_m: "m", default PAPER_VEHICLE.track_width_m, allowed [0.5, 5.0];
        /// CG height above ground (not in the paper; physics.md §5.1: 1.2-1.5)
        cg_height_m: "m", default PAPER_VEHICLE.cg_height_m, allowed [0.1, 5.0];
        /// roll-axis height above ground (not in the paper; about axle height)
        roll_axis_height_m: "m", default PAPER_VEHICLE.roll_axis_height_m, allowed [0.0, 5.0];
        /// mass per wheel station M_t (Table 2)
        unsprung_mass_kg: "kg", default PAPER_VEHICLE.unsprung_mass_kg, allowed [1.0, 5_000.0];
        /// tyre vertical stiffness k_t (Table 2)
        tyre_stiffness_n_per_m: "N/m", default PAPER_VEHICLE.tyre_stiffness_n_per_m, allowed [1e4, 1e8];
        /// piston area A_p (Table 2)
        piston_area_m2: "m^2", default PAPER_VEHICLE.piston_area_m2, allowed [1e-4, 0.5];
        /// polytropic gas constant κ (Table 2: 1.4, adiabatic)
        polytropic_index: "1", default PAPER_VEHICLE.polytropic_index, allowed [1.0, 1.67];
        /// nominal static gas volume V_30n of every unit (Table 2: 1.9 L)
        nominal_gas_volume_m3: "m^3", default PAPER_VEHICLE.nominal_gas_volume_m3, allowed [1e-5, 0.1];
        /// Table 2 front static gas pressure (23.7 bar); with the others it sets the static load distribution
        front_static_pressure_pa: "Pa", default PAPER_VEHICLE.table_pressure_pa[0], allowed [1e4, 1e8];
        /// Table 2 intermediate static gas pressure (21.9 bar)
        intermediate_static_pressure_pa: "Pa", default PAPER_VEHICLE.table_pressure_pa[1], allowed [1e4, 1e8];
        /// Table 2 rear static gas pressure (20.6 bar)
        rear_static_pressure_pa: "Pa", default PAPER_VEHICLE.table_pressure_pa[2], allowed [1e4, 1e8];
        /// oil density ρ (Table 2)
        oil_density_kg_per_m3: "kg/m^3", default PAPER_VEHICLE.oil_density_kg_per_m3, allowed [100.0, 2000.0];
        /// orifice damping loss factor C_D (Table 2)
        discharge_coefficient: "1", default PAPER_VEHICLE.discharge_coefficient, allowed [0.1, 1.0];
        /// nominal orifice diameter (not in the paper: 15 mm puts the unconnected ride minimum at n_Damp = 1, inside the range as the paper's section 3.1 says; see the docs)
        orifice_diameter_m: "m", default PAPER_VEHICLE.orifice_diameter_m, allowed [1e-4, 0.1];
        /// conductor R_4FL1RR = R_4FR1RL (Table 2, a conductance)
        front_conductance_m3_per_pa_s: "m^3/(Pa s)", default PAPER_VEHICLE.conductance_m3_per_pa_s[0], allowed [1e-12, 1e-3];
        /// conductor R_4ML1FR = R_4MR1FL (Table 2)
        intermediate_conductance_m3_per_pa_s: "m^3/(Pa s)", default PAPER_VEHICLE.conductance_m3_per_pa_s[1], allowed [1e-12, 1e-3];
        /// conductor R_4RL1MR = R_4RR1ML (Table 2)
        rear_conductance_m3_per_pa_s: "m^3/(Pa s)", default PAPER_VEHICLE.conductance_m3_per_pa_s[2], allowed [1e-12, 1e-3];
        /// output step (1 kHz), and RK4's step on the random road and in the steering series (the built-in lane changes integrate adaptively, DP54, onto this grid)
        time_step_s: "s", default TIME_STEP_S, allowed [1e-4, 2e-3];
    }
}

impl VehicleData {
    /// The dynamics' vehicle and the output step.
    pub const fn vehicle(&self) -> (Vehicle, f64) {
        (
            Vehicle {
                sprung_mass_kg: self.sprung_mass_kg,
                roll_inertia_kg_m2: self.roll_inertia_kg_m2,
                pitch_inertia_kg_m2: self.pitch_inertia_kg_m2,
                yaw_inertia_kg_m2: self.yaw_inertia_kg_m2,
                cg_to_front_axle_m: self.cg_to_front_axle_m,
                cg_to_intermediate_axle_m: self.cg_to_intermediate_axle_m,
                cg_to_rear_axle_m: self.cg_to_rear_axle_m,
                track_width_m: self.track_width_m,
                cg_height_m: self.cg_height_m,
                roll_axis_height_m: self.roll_axis_height_m,
                unsprung_mass_kg: self.unsprung_mass_kg,
                tyre_stiffness_n_per_m: self.tyre_stiffness_n_per_m,
                piston_area_m2: self.piston_area_m2,
                polytropic_index: self.polytropic_index,
                nominal_gas_volume_m3: self.nominal_gas_volume_m3,
                table_pressure_pa: [
                    self.front_static_pressure_pa,
                    self.intermediate_static_pressure_pa,
                    self.rear_static_pressure_pa,
                ],
                oil_density_kg_per_m3: self.oil_density_kg_per_m3,
                discharge_coefficient: self.discharge_coefficient,
                orifice_diameter_m: self.orifice_diameter_m,
                conductance_m3_per_pa_s: [
                    self.front_conductance_m3_per_pa_s,
                    self.intermediate_conductance_m3_per_pa_s,
                    self.rear_conductance_m3_per_pa_s,
                ],
            },
            self.time_step_s,
        )
    }
}

fn term(response: &str, weight: f64, sense: Sense) -> Term {
    Term {
        response: response.into(),
        weight,
        sense,
    }
}

impl ThreeAxleIhp {
    /// Builds the catalogue entry.
    pub fn new() -> Self {
        let parameters = Suspension::catalogue();
        let vehicle = VehicleData::catalogue();
        let mut both_responses = ride_responses();
        both_responses.extend(lane_change_responses());
        let info = ModelInfo {
            name: "three-axle-ihp",
            title: "Three-axle 9000 kg vehicle with unconnected or interconnected hydro-pneumatic suspension (paper 000)",
            source: "000_73f58166dcc0efea: Optimization of ride comfort for a three-axle vehicle equipped with interconnected hydro-pneumatic suspension system",
            parameters,
            vehicle,
            scenarios: vec![
                ScenarioInfo {
                    name: RIDE_AND_LANE_CHANGE,
                    description: "paper 000's study: the comfort responses on the random road and the maximum roll angle in the lane change, of the same design (constrain max_roll_angle_rad to 0.1396 or 0.0698)",
                    settings: RideAndLaneChangeScenario::catalogue(),
                    responses: both_responses,
                    default_objectives: Objectives {
                        handling: vec![term("max_roll_angle_rad", 1.0, Sense::Minimize)],
                        comfort: vec![term(
                            "weighted_rms_vertical_acceleration_sum_m_per_s2",
                            1.0,
                            Sense::Minimize,
                        )],
                    },
                },
                ScenarioInfo {
                    name: RANDOM_ROAD,
                    description: "straight run over an ISO 8608 random road, six wheels with axle delays",
                    settings: RandomRoadScenario::catalogue(),
                    responses: ride_responses(),
                    default_objectives: Objectives {
                        handling: vec![term(
                            "max_rms_dynamic_tyre_load_ratio",
                            1.0,
                            Sense::Minimize,
                        )],
                        comfort: vec![term(
                            "weighted_rms_vertical_acceleration_sum_m_per_s2",
                            1.0,
                            Sense::Minimize,
                        )],
                    },
                },
                ScenarioInfo {
                    name: LANE_CHANGE,
                    description: "lane change on a flat road at constant speed, path-derived open-loop steering",
                    settings: LaneChangeScenario::catalogue(),
                    responses: lane_change_responses(),
                    default_objectives: Objectives {
                        handling: vec![term("max_roll_angle_rad", 1.0, Sense::Minimize)],
                        comfort: vec![term("max_roll_rate_rad_per_s", 1.0, Sense::Minimize)],
                    },
                },
                ScenarioInfo {
                    name: STEERING_SERIES,
                    description: "the lane-change run on a flat road at constant speed, steered by the user's road-wheel angle time series instead of the built-in lane change; runs 3 s beyond the series' last time",
                    settings: SteeringSeriesScenario::catalogue(),
                    responses: lane_change_responses(),
                    default_objectives: Objectives {
                        handling: vec![term("max_roll_angle_rad", 1.0, Sense::Minimize)],
                        comfort: vec![term("max_roll_rate_rad_per_s", 1.0, Sense::Minimize)],
                    },
                },
            ],
        };
        Self { info }
    }
}

/// Effective per-axle designs (common × per-axle) from the twelve parameters; refuses an
/// effective ratio outside what the model accepts, naming the per-axle parameter.
pub fn axle_designs(p: &Suspension) -> Result<[AxleDesign; 3], SimError> {
    let gas = [
        p.front_gas_volume_ratio,
        p.intermediate_gas_volume_ratio,
        p.rear_gas_volume_ratio,
    ];
    let damping = [
        p.front_damping_ratio,
        p.intermediate_damping_ratio,
        p.rear_damping_ratio,
    ];
    let rod = [
        p.front_piston_rod_area_ratio,
        p.intermediate_piston_rod_area_ratio,
        p.rear_piston_rod_area_ratio,
    ];
    let mut out = [AxleDesign {
        gas_volume_ratio: 1.0,
        damping_ratio: 1.0,
        piston_rod_area_ratio: 1.0,
    }; 3];
    for (k, axle) in AXLES.iter().enumerate() {
        let check = |what: &str, value: f64, (min, max): (f64, f64)| {
            if value >= min && value <= max {
                Ok(value)
            } else {
                Err(SimError::OutOfRange {
                    name: format!("{axle}_{what} x {what}"),
                    value,
                    min,
                    max,
                })
            }
        };
        out[k] = AxleDesign {
            gas_volume_ratio: check(
                "gas_volume_ratio",
                p.gas_volume_ratio * gas[k],
                GAS_EFFECTIVE,
            )?,
            damping_ratio: check("damping_ratio", p.damping_ratio * damping[k], DAMPING_EFFECTIVE)?,
            piston_rod_area_ratio: check(
                "piston_rod_area_ratio",
                p.piston_rod_area_ratio * rod[k],
                ROD_EFFECTIVE,
            )?,
        };
    }
    Ok(out)
}

/// What one run asks for, decoded from its settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Configuration.
    pub configuration: Configuration,
    /// Ride settings, when the scenario has a random-road run.
    pub ride: Option<RideSettings>,
    /// Lane-change settings, when the scenario has one.
    pub lane_change: Option<LaneChangeSettings>,
    /// Steering-series settings, when the scenario is steered by the user's series.
    pub steering_series: Option<SteeringSeriesSettings>,
}

/// The responses of one run and the ride and lane-change results behind them.
pub type Evaluation = (Vec<f64>, Option<RideResult>, Option<LaneChangeResult>);

/// All responses of one run, in the scenario's order, with the results for traces.
pub fn evaluate(job: &Job, params: &[f64], vehicle: &[f64]) -> Result<Evaluation, SimError> {
    let designs = axle_designs(&Suspension::from_slice(params)?)?;
    let (v, dt) = VehicleData::from_slice(vehicle)?.vehicle();
    let plant = Plant::new(&v, &designs, job.configuration)?;
    let mut out = Vec::new();
    let ride_result = match &job.ride {
        Some(s) => {
            let r = ride(&plant, s, dt)?;
            out.extend(r.point_weighted_rms_m_per_s2);
            out.extend([
                r.sum_weighted_rms_m_per_s2,
                r.roll_acc_rms_rad_per_s2,
                r.pitch_acc_rms_rad_per_s2,
                r.roll_rms_rad,
                r.dynamic_tyre_load_ratio,
            ]);
            Some(r)
        }
        None => None,
    };
    let lane_run = match (&job.lane_change, &job.steering_series) {
        (Some(s), _) => Some(lane_change(&plant, s, dt)?),
        (None, Some(s)) => Some(steering_series(&plant, s, dt)?),
        (None, None) => None,
    };
    let lane_result = match lane_run {
        Some(r) => {
            out.extend([
                r.max_roll_rad,
                r.max_lateral_acc_m_per_s2,
                r.max_yaw_rate_rad_per_s,
                r.max_roll_rate_rad_per_s,
                r.min_tyre_load_ratio,
            ]);
            Some(r)
        }
        None => None,
    };
    Ok((out, ride_result, lane_result))
}

/// The tyres' valid range: `tyre_lift_off` when a wheel's load fell to 0 in a lane change
/// (the tyres carry no tension: the wheel left the road, and its lateral force with it).
const STATE_RANGES: [StateRange; 1] = [StateRange {
    warning: "tyre_lift_off",
    response: "min_tyre_load_ratio",
    side: Side::Above,
    limit: |_| 0.0,
    message: |_, _| {
        "a wheel's load fell to 0 in the lane change: it left the road, so for that time it \
         gave no lateral force and the roll responses stand on five wheels"
            .into()
    },
}];

impl Model for ThreeAxleIhp {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    fn state_ranges(&self) -> &[StateRange] {
        &STATE_RANGES
    }

    fn simulate(
        &self,
        run: &ScenarioRun,
        params: &[f64],
        vehicle: &[f64],
    ) -> Result<Vec<f64>, SimError> {
        check_run(&self.info, run)?;
        check_inputs(&self.info, params, vehicle)?;
        Ok(evaluate(&Scenario::of(&self.info, run)?.job(), params, vehicle)?.0)
    }

    fn traces(
        &self,
        run: &ScenarioRun,
        params: &[f64],
        vehicle: &[f64],
    ) -> Result<Vec<Trace>, SimError> {
        check_run(&self.info, run)?;
        check_inputs(&self.info, params, vehicle)?;
        let (_, ride_result, lane_result) = evaluate(&Scenario::of(&self.info, run)?.job(), params, vehicle)?;
        let dt = vehicle[24];
        let mut traces = Vec::new();
        if let Some(r) = ride_result {
            traces.push(Trace {
                name: "summed_seat_acceleration_vs_time".into(),
                x_label: "time after the warm-up [s]".into(),
                y_label: "sum of the six vertical accelerations, unweighted [m/s^2]".into(),
                x: (0..r.sum_acceleration_m_per_s2.len())
                    .map(|i| i as f64 * dt)
                    .collect(),
                y: r.sum_acceleration_m_per_s2,
            });
        }
        if let Some(l) = lane_result {
            traces.push(Trace {
                name: "roll_angle_vs_time".into(),
                x_label: "time [s]".into(),
                y_label: "roll angle [rad]".into(),
                x: l.roll_trace.0,
                y: l.roll_trace.1,
            });
        }
        Ok(traces)
    }
}
