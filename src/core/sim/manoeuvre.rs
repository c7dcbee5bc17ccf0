//! Steering inputs for handling manoeuvres (physics.md §3): open-loop time functions and
//! path-derived steering for lane changes, the ISO 3888-1 double lane change and slaloms.
//!
//! Path-derived steering follows physics.md §3.3: the vehicle is taken to travel along x at
//! constant speed v (x = v·(t - start)), the path y(x) is smooth, its curvature is taken in the
//! small-slope form κ = y''(x) (the paths here have slopes below ~0.2, where the exact
//! y''/(1 + y'²)^(3/2) differs by < 6 %), the lateral acceleration is a_y = v²·κ and the
//! road-wheel angle is the kinematic angle plus the understeer term,
//! δ = L·κ + K_us·a_y = (L + K_us·v²)·κ. Angles are road-wheel angles, positive to the left
//! (anticlockwise from above), matching y positive to the left.

use std::f64::consts::PI;

use super::error::SimError;

/// ISO 3888-1 section lengths (physics.md §3.1): entry, transition, offset lane, transition,
/// exit (15 m + 15 m).
pub const DLC_SECTIONS_M: [f64; 5] = [15.0, 30.0, 25.0, 25.0, 30.0];

/// A steering input.
#[derive(Debug, Clone, PartialEq)]
pub enum Steering {
    /// A fixed road-wheel angle from t = 0 (steady-state cornering).
    Constant {
        /// Road-wheel angle.
        angle_rad: f64,
    },
    /// A ramp from 0 at `start_s` to `angle_rad` at `start_s + ramp_s`, then held (ISO 7401 step).
    Step {
        /// Final road-wheel angle.
        angle_rad: f64,
        /// Start of the ramp.
        start_s: f64,
        /// Ramp duration (0 for an ideal step).
        ramp_s: f64,
    },
    /// `amplitude·sin(2πf(t - start))` from `start_s`, for `periods` periods (None: no end).
    Sine {
        /// Road-wheel amplitude.
        amplitude_rad: f64,
        /// Frequency.
        frequency_hz: f64,
        /// Start time.
        start_s: f64,
        /// Number of periods, or None to continue.
        periods: Option<f64>,
    },
    /// Single lane change by the path y(x) = (Y/2)(1 - cos(πx/X)), kinematic road-wheel angle from curvature.
    LaneChange {
        /// Y, positive to the left.
        lateral_offset_m: f64,
        /// X, the longitudinal length of the transition.
        length_m: f64,
        /// Constant forward speed.
        speed_m_per_s: f64,
        /// L.
        wheelbase_m: f64,
        /// Understeer gradient K_us (road-wheel rad per m/s² of lateral acceleration).
        understeer_rad_per_m_s2: f64,
        /// Time at which the vehicle enters the transition.
        start_s: f64,
    },
    /// ISO 3888-1 double lane change path (centre line through the cone lanes), path-derived steering.
    ///
    /// Sections (physics.md §3.1): 15 m entry (lane 1.1w + 0.25 m), 30 m transition, 25 m offset
    /// lane (1.2w + 0.25 m), 25 m transition, 30 m exit (1.3w + 0.25 m, right edge aligned with
    /// the entry's); 125 m in all, entered at t = 0. The 3.5 m offset is read as in Chrono's path
    /// file `ISO_double_lane_change2.txt`: the right cone lines of sections 1 and 3 are 3.5 m
    /// apart, so the lane centre moves by 3.5 + 0.05w; the exit lane's centre is 0.1w left of the
    /// entry's. Each transition is a full cosine y = a + (b - a)(1 - cos(π s/X))/2 over its
    /// section, so the path is at the offset lane's centre through all of section 3 and at the
    /// exit lane's centre through sections 5-6. Peak a_y = v²·(Δy/2)(π/X)²: the second
    /// (25 m) transition is the harder one.
    DoubleLaneChange {
        /// w.
        vehicle_width_m: f64,
        /// Constant forward speed (80 km/h in the standard).
        speed_m_per_s: f64,
        /// L.
        wheelbase_m: f64,
        /// K_us.
        understeer_rad_per_m_s2: f64,
    },
    /// Sinusoidal path through pylons `pylon_spacing_m` apart with `amplitude_m`, `pylons` of them.
    ///
    /// y(x) = A sin(πx/d) for 0 ≤ x ≤ n·d: the path passes pylon k (at x = (k - ½)·d on the
    /// centre line) at ±A, alternately left and right, first left. Steering frequency v/(2d),
    /// peak a_y = A(πv/d)² (physics.md §3.3; paper 002: d = 10 m at 30 km/h).
    Slalom {
        /// d.
        pylon_spacing_m: f64,
        /// A, the lateral offset at each pylon.
        amplitude_m: f64,
        /// Constant forward speed.
        speed_m_per_s: f64,
        /// L.
        wheelbase_m: f64,
        /// K_us.
        understeer_rad_per_m_s2: f64,
        /// Number of pylons n.
        pylons: usize,
        /// Time at which the vehicle is at x = 0.
        start_s: f64,
    },
    /// A steering-angle time series given by the user (road-wheel angle), linear interpolation, held beyond the ends.
    Series {
        /// Strictly increasing times.
        times_s: Vec<f64>,
        /// Road-wheel angles at those times.
        angles_rad: Vec<f64>,
    },
}

/// A path-based manoeuvre reduced to its essentials.
struct PathSpec<'a> {
    steering: &'a Steering,
    speed: f64,
    gain: f64,
    start: f64,
    length: f64,
}

fn invalid(name: &str, reason: &str) -> SimError {
    SimError::InvalidSettings {
        name: name.to_string(),
        reason: reason.to_string(),
    }
}

fn positive(name: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(name, "must be finite and > 0"))
    }
}

fn finite(name: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(name, "must be finite"))
    }
}

fn angle(name: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v.abs() < PI / 2.0 {
        Ok(())
    } else {
        Err(invalid(
            name,
            "must be a road-wheel angle in (-π/2, π/2) rad",
        ))
    }
}

/// Cosine transition from `a` to `b` over [0, len]: (value, second derivative) at s.
fn transition(a: f64, b: f64, len: f64, s: f64) -> (f64, f64) {
    let s = s.clamp(0.0, len);
    let arg = PI * s / len;
    let half = 0.5 * (b - a);
    (
        a + half * (1.0 - arg.cos()),
        half * (PI / len).powi(2) * arg.cos(),
    )
}

/// ISO 3888-1 centre line: (y, y'') at distance x from the start of section 1.
fn dlc_path(width_m: f64, x: f64) -> (f64, f64) {
    let [s1, s2, s3, s4, _] = DLC_SECTIONS_M;
    let offset = 3.5 + 0.05 * width_m;
    let exit = 0.1 * width_m;
    if x < s1 {
        (0.0, 0.0)
    } else if x < s1 + s2 {
        transition(0.0, offset, s2, x - s1)
    } else if x < s1 + s2 + s3 {
        (offset, 0.0)
    } else if x < s1 + s2 + s3 + s4 {
        transition(offset, exit, s4, x - s1 - s2 - s3)
    } else {
        (exit, 0.0)
    }
}

impl Steering {
    /// Checks every setting; `InvalidSettings` names the field and what is allowed.
    pub fn validate(&self) -> Result<(), SimError> {
        match self {
            Steering::Constant { angle_rad } => angle("angle_rad", *angle_rad),
            Steering::Step {
                angle_rad,
                start_s,
                ramp_s,
            } => {
                angle("angle_rad", *angle_rad)?;
                finite("start_s", *start_s)?;
                if ramp_s.is_finite() && *ramp_s >= 0.0 {
                    Ok(())
                } else {
                    Err(invalid("ramp_s", "must be finite and ≥ 0"))
                }
            }
            Steering::Sine {
                amplitude_rad,
                frequency_hz,
                start_s,
                periods,
            } => {
                angle("amplitude_rad", *amplitude_rad)?;
                positive("frequency_hz", *frequency_hz)?;
                finite("start_s", *start_s)?;
                match periods {
                    Some(p) => positive("periods", *p),
                    None => Ok(()),
                }
            }
            Steering::LaneChange {
                lateral_offset_m,
                length_m,
                speed_m_per_s,
                wheelbase_m,
                understeer_rad_per_m_s2,
                start_s,
            } => {
                finite("lateral_offset_m", *lateral_offset_m)?;
                positive("length_m", *length_m)?;
                positive("speed_m_per_s", *speed_m_per_s)?;
                positive("wheelbase_m", *wheelbase_m)?;
                finite("understeer_rad_per_m_s2", *understeer_rad_per_m_s2)?;
                finite("start_s", *start_s)?;
                self.check_peak_angle("lateral_offset_m")
            }
            Steering::DoubleLaneChange {
                vehicle_width_m,
                speed_m_per_s,
                wheelbase_m,
                understeer_rad_per_m_s2,
            } => {
                if !(vehicle_width_m.is_finite()
                    && *vehicle_width_m > 0.0
                    && *vehicle_width_m <= 5.0)
                {
                    return Err(invalid("vehicle_width_m", "must be in (0, 5] m"));
                }
                positive("speed_m_per_s", *speed_m_per_s)?;
                positive("wheelbase_m", *wheelbase_m)?;
                finite("understeer_rad_per_m_s2", *understeer_rad_per_m_s2)?;
                self.check_peak_angle("understeer_rad_per_m_s2")
            }
            Steering::Slalom {
                pylon_spacing_m,
                amplitude_m,
                speed_m_per_s,
                wheelbase_m,
                understeer_rad_per_m_s2,
                pylons,
                start_s,
            } => {
                positive("pylon_spacing_m", *pylon_spacing_m)?;
                finite("amplitude_m", *amplitude_m)?;
                positive("speed_m_per_s", *speed_m_per_s)?;
                positive("wheelbase_m", *wheelbase_m)?;
                finite("understeer_rad_per_m_s2", *understeer_rad_per_m_s2)?;
                finite("start_s", *start_s)?;
                if *pylons == 0 {
                    return Err(invalid("pylons", "must be at least 1"));
                }
                self.check_peak_angle("amplitude_m")
            }
            Steering::Series {
                times_s,
                angles_rad,
            } => {
                if times_s.is_empty() {
                    return Err(invalid("times_s", "must hold at least one time"));
                }
                if times_s.len() != angles_rad.len() {
                    return Err(invalid("angles_rad", "must have as many values as times_s"));
                }
                if times_s.iter().any(|t| !t.is_finite())
                    || times_s.windows(2).any(|w| w[1] <= w[0])
                {
                    return Err(invalid("times_s", "must be finite and strictly increasing"));
                }
                for a in angles_rad {
                    angle("angles_rad", *a)?;
                }
                Ok(())
            }
        }
    }

    /// A path whose steering would need a road-wheel angle of 90° or more is not drivable.
    /// `field` is the setting named in the error.
    fn check_peak_angle(&self, field: &str) -> Result<(), SimError> {
        let Some(p) = self.path_spec() else {
            return Ok(());
        };
        let peak = (0..=1000)
            .map(|i| {
                let x = p.length * i as f64 / 1000.0;
                (p.gain * self.path_at(x).1).abs()
            })
            .fold(0.0, f64::max);
        if peak.is_finite() && peak < PI / 2.0 {
            Ok(())
        } else {
            Err(invalid(
                field,
                "with this path, wheelbase and understeer gradient the road-wheel angle would reach 90°; use a gentler path",
            ))
        }
    }

    fn path_spec(&self) -> Option<PathSpec<'_>> {
        let gain = |l: f64, k: f64, v: f64| l + k * v * v;
        match *self {
            Steering::LaneChange {
                length_m,
                speed_m_per_s,
                wheelbase_m,
                understeer_rad_per_m_s2,
                start_s,
                ..
            } => Some(PathSpec {
                steering: self,
                speed: speed_m_per_s,
                gain: gain(wheelbase_m, understeer_rad_per_m_s2, speed_m_per_s),
                start: start_s,
                length: length_m,
            }),
            Steering::DoubleLaneChange {
                speed_m_per_s,
                wheelbase_m,
                understeer_rad_per_m_s2,
                ..
            } => Some(PathSpec {
                steering: self,
                speed: speed_m_per_s,
                gain: gain(wheelbase_m, understeer_rad_per_m_s2, speed_m_per_s),
                start: 0.0,
                length: DLC_SECTIONS_M.iter().sum(),
            }),
            Steering::Slalom {
                pylon_spacing_m,
                speed_m_per_s,
                wheelbase_m,
                understeer_rad_per_m_s2,
                pylons,
                start_s,
                ..
            } => Some(PathSpec {
                steering: self,
                speed: speed_m_per_s,
                gain: gain(wheelbase_m, understeer_rad_per_m_s2, speed_m_per_s),
                start: start_s,
                length: pylons as f64 * pylon_spacing_m,
            }),
            _ => None,
        }
    }

    /// (y, y'') of a path-based manoeuvre at distance x from its start (held outside).
    fn path_at(&self, x: f64) -> (f64, f64) {
        match *self {
            Steering::LaneChange {
                lateral_offset_m,
                length_m,
                ..
            } => {
                if x <= 0.0 {
                    (0.0, 0.0)
                } else if x >= length_m {
                    (lateral_offset_m, 0.0)
                } else {
                    transition(0.0, lateral_offset_m, length_m, x)
                }
            }
            Steering::DoubleLaneChange {
                vehicle_width_m, ..
            } => dlc_path(vehicle_width_m, x.max(0.0)),
            Steering::Slalom {
                pylon_spacing_m,
                amplitude_m,
                pylons,
                ..
            } => {
                if x <= 0.0 || x >= pylons as f64 * pylon_spacing_m {
                    (0.0, 0.0)
                } else {
                    let k = PI / pylon_spacing_m;
                    (
                        amplitude_m * (k * x).sin(),
                        -amplitude_m * k * k * (k * x).sin(),
                    )
                }
            }
            _ => (0.0, 0.0),
        }
    }

    /// Road-wheel angle at time t (positive to the left).
    pub fn road_wheel_angle_rad(&self, t_s: f64) -> f64 {
        if let Some(p) = self.path_spec() {
            let x = p.speed * (t_s - p.start);
            return p.gain * p.steering.path_at(x).1;
        }
        match self {
            Steering::Constant { angle_rad } => *angle_rad,
            Steering::Step {
                angle_rad,
                start_s,
                ramp_s,
            } => {
                if t_s < *start_s {
                    0.0
                } else if *ramp_s > 0.0 && t_s < start_s + ramp_s {
                    angle_rad * (t_s - start_s) / ramp_s
                } else {
                    *angle_rad
                }
            }
            Steering::Sine {
                amplitude_rad,
                frequency_hz,
                start_s,
                periods,
            } => {
                let tau = t_s - start_s;
                let ended = periods.is_some_and(|p| tau * frequency_hz > p);
                if tau < 0.0 || ended {
                    0.0
                } else {
                    amplitude_rad * (2.0 * PI * frequency_hz * tau).sin()
                }
            }
            Steering::Series {
                times_s,
                angles_rad,
            } => interpolate(times_s, angles_rad, t_s),
            _ => 0.0,
        }
    }

    /// The intended path's lateral offset and lateral acceleration at t (for path-based manoeuvres; None otherwise).
    ///
    /// Returns the lateral offset y (m, positive left) of the intended path at t; its lateral
    /// acceleration is [`Steering::target_lateral_acceleration_m_per_s2`].
    pub fn target_lateral_m(&self, t_s: f64) -> Option<f64> {
        let p = self.path_spec()?;
        Some(self.path_at(p.speed * (t_s - p.start)).0)
    }

    /// The intended path's lateral acceleration a_y = v²·y'' at t (path-based manoeuvres only).
    pub fn target_lateral_acceleration_m_per_s2(&self, t_s: f64) -> Option<f64> {
        let p = self.path_spec()?;
        Some(p.speed * p.speed * self.path_at(p.speed * (t_s - p.start)).1)
    }

    /// When the input is complete: the end of the path, the ramp, the last sine period or the
    /// series; None for inputs without an end (constant, endless sine).
    pub fn duration_s(&self) -> Option<f64> {
        if let Some(p) = self.path_spec() {
            return Some(p.start + p.length / p.speed);
        }
        match self {
            Steering::Constant { .. } => None,
            Steering::Step {
                start_s, ramp_s, ..
            } => Some(start_s + ramp_s),
            Steering::Sine {
                frequency_hz,
                start_s,
                periods,
                ..
            } => periods.map(|p| start_s + p / frequency_hz),
            Steering::Series { times_s, .. } => times_s.last().copied(),
            _ => None,
        }
    }
}

/// Linear interpolation of (times, values) at t, held beyond the ends.
fn interpolate(times_s: &[f64], values: &[f64], t_s: f64) -> f64 {
    let n = times_s.len().min(values.len());
    if n == 0 {
        return 0.0;
    }
    if t_s <= times_s[0] {
        return values[0];
    }
    if t_s >= times_s[n - 1] {
        return values[n - 1];
    }
    let i = times_s[..n].partition_point(|&x| x <= t_s) - 1;
    let w = (t_s - times_s[i]) / (times_s[i + 1] - times_s[i]);
    values[i] + w * (values[i + 1] - values[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slalom_002() -> Steering {
        // Paper 002: pylons 10 m apart at 30 km/h; 1.15 m amplitude gives ~0.8 g (physics.md §3.3).
        Steering::Slalom {
            pylon_spacing_m: 10.0,
            amplitude_m: 1.15,
            speed_m_per_s: 30.0 / 3.6,
            wheelbase_m: 2.857,
            understeer_rad_per_m_s2: 0.0,
            pylons: 6,
            start_s: 0.5,
        }
    }

    #[test]
    fn slalom_steers_at_v_over_2d_with_peak_lateral_acceleration_a_pi_v_over_d_squared() {
        let s = slalom_002();
        s.validate().unwrap();
        let v: f64 = 30.0 / 3.6;
        let dt = 1e-4;
        let end = s.duration_s().unwrap();
        assert!((end - (0.5 + 60.0 / v)).abs() < 1e-12);
        // Zero crossings of the steering angle inside the manoeuvre: spaced half a period.
        // Offset by 0.37 dt so that no sample falls exactly on a crossing.
        let ts: Vec<f64> = (0..=((end + 0.5) / dt) as usize)
            .map(|i| (i as f64 + 0.37) * dt)
            .collect();
        let d: Vec<f64> = ts.iter().map(|&t| s.road_wheel_angle_rad(t)).collect();
        let crossings: Vec<f64> = (1..ts.len())
            .filter(|&i| d[i - 1] * d[i] < 0.0)
            .map(|i| ts[i])
            .collect();
        assert_eq!(crossings.len(), 5, "{crossings:?}");
        let f =
            0.5 * (crossings.len() - 1) as f64 / (crossings[crossings.len() - 1] - crossings[0]);
        // physics.md §3.3: f = v/(2d) = 0.417 Hz; crossings located to dt = 1e-4 s.
        assert!((f - v / 20.0).abs() < 1e-3, "{f}");
        assert!((f - 0.417).abs() < 1e-3);
        let peak_ay = ts
            .iter()
            .map(|&t| s.target_lateral_acceleration_m_per_s2(t).unwrap().abs())
            .fold(0.0, f64::max);
        let expected = 1.15 * (PI * v / 10.0).powi(2);
        assert!(
            (peak_ay - expected).abs() < 1e-6 * expected,
            "{peak_ay} {expected}"
        );
        // ≈ 0.8 g as physics.md says for A = 1.15 m.
        assert!((expected / 9.81 - 0.8).abs() < 0.02);
        // The peak steering angle is L·κ: 18.5° road-wheel (physics.md §3.3).
        let peak_delta = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            (peak_delta.to_degrees() - 18.5).abs() < 0.2,
            "{}",
            peak_delta.to_degrees()
        );
        // The path passes each pylon at ±A, alternating, first left.
        for k in 1..=6 {
            let t = 0.5 + (k as f64 - 0.5) * 10.0 / v;
            let y = s.target_lateral_m(t).unwrap();
            let sign = if k % 2 == 1 { 1.0 } else { -1.0 };
            assert!((y - sign * 1.15).abs() < 1e-9, "{k}: {y}");
        }
    }

    #[test]
    fn double_lane_change_reaches_the_offset_in_section_3_and_returns_in_sections_5_6() {
        let w = 1.9;
        let v = 80.0 / 3.6;
        let s = Steering::DoubleLaneChange {
            vehicle_width_m: w,
            speed_m_per_s: v,
            wheelbase_m: 2.9,
            understeer_rad_per_m_s2: 0.002,
        };
        s.validate().unwrap();
        assert!((s.duration_s().unwrap() * v - 125.0).abs() < 1e-9);
        let y_at = |x: f64| s.target_lateral_m(x / v).unwrap();
        let offset = 3.5 + 0.05 * w;
        // Cone lanes (centre, half width) per section, from physics.md §3.1 with the right
        // edges of sections 1 and 3 3.5 m apart and section 5-6's aligned with section 1's.
        let right1 = -(1.1 * w + 0.25) / 2.0;
        let lanes = [
            (0.0, 15.0, right1, right1 + 1.1 * w + 0.25),
            (45.0, 70.0, right1 + 3.5, right1 + 3.5 + 1.2 * w + 0.25),
            (95.0, 125.0, right1, right1 + 1.3 * w + 0.25),
        ];
        for (x0, x1, lo, hi) in lanes {
            for i in 0..=100 {
                let x = x0 + (x1 - x0) * i as f64 / 100.0;
                let y = y_at(x);
                // The whole vehicle width stays between the cones.
                assert!(
                    y - w / 2.0 >= lo - 1e-12 && y + w / 2.0 <= hi + 1e-12,
                    "x {x}: {y}"
                );
            }
        }
        assert!((y_at(45.0) - offset).abs() < 1e-12 && (y_at(69.9) - offset).abs() < 1e-12);
        assert!((y_at(95.0) - 0.1 * w).abs() < 1e-12 && (y_at(124.0) - 0.1 * w).abs() < 1e-12);
        // Before the offset lane the path is still moving over; after it, it is moving back.
        assert!(y_at(44.0) < offset && y_at(71.0) < offset);
        // Steering is zero in the straight sections and holds zero after the end.
        for x in [5.0, 50.0, 100.0, 130.0] {
            assert_eq!(s.road_wheel_angle_rad(x / v), 0.0);
        }
    }

    #[test]
    fn lane_change_curvature_integrates_to_the_heading_and_the_offset() {
        let (y, x_len, v, l) = (3.5, 40.0, 20.0, 2.8);
        let s = Steering::LaneChange {
            lateral_offset_m: y,
            length_m: x_len,
            speed_m_per_s: v,
            wheelbase_m: l,
            understeer_rad_per_m_s2: 0.0,
            start_s: 1.0,
        };
        s.validate().unwrap();
        // With K_us = 0, κ = δ/L. Integrate κ over x once (heading, y') and twice (offset y)
        // by the midpoint rule: ∫κ dx over the first half = πY/(2X); over all = 0; ∫∫ = Y.
        let n = 40_000;
        let dx = x_len / n as f64;
        let kappa = |x: f64| s.road_wheel_angle_rad(1.0 + x / v) / l;
        let (mut slope, mut offset, mut slope_half) = (0.0, 0.0, 0.0);
        // Midpoint rule: the (1 - cos) path's curvature jumps at both ends of the transition
        // (the steering steps there), and midpoints never fall on a jump.
        for i in 0..n {
            let x = i as f64 * dx;
            let ds = kappa(x + 0.5 * dx) * dx;
            offset += (slope + 0.5 * ds) * dx;
            slope += ds;
            if i + 1 == n / 2 {
                slope_half = slope;
            }
        }
        // Midpoint error O(dx²): ~1e-8 relative at 40 000 intervals.
        assert!(
            (slope_half - PI * y / (2.0 * x_len)).abs() < 1e-6,
            "{slope_half}"
        );
        assert!(slope.abs() < 1e-9, "{slope}");
        assert!((offset - y).abs() < 1e-5, "{offset}");
        assert_eq!(s.target_lateral_m(0.0), Some(0.0));
        assert_eq!(s.target_lateral_m(10.0), Some(y));
        assert!((s.duration_s().unwrap() - 3.0).abs() < 1e-12);
        // Understeer adds K_us·a_y: δ = (L + K_us v²)κ.
        let s2 = Steering::LaneChange {
            lateral_offset_m: y,
            length_m: x_len,
            speed_m_per_s: v,
            wheelbase_m: l,
            understeer_rad_per_m_s2: 0.004,
            start_s: 1.0,
        };
        let t = 1.3;
        let ratio = s2.road_wheel_angle_rad(t) / s.road_wheel_angle_rad(t);
        assert!((ratio - (l + 0.004 * v * v) / l).abs() < 1e-12);
    }

    #[test]
    fn open_loop_inputs_follow_their_definitions() {
        let step = Steering::Step {
            angle_rad: 0.05,
            start_s: 1.0,
            ramp_s: 0.2,
        };
        assert_eq!(step.road_wheel_angle_rad(0.9), 0.0);
        assert!((step.road_wheel_angle_rad(1.1) - 0.025).abs() < 1e-15);
        assert_eq!(step.road_wheel_angle_rad(5.0), 0.05);
        let sine = Steering::Sine {
            amplitude_rad: 0.02,
            frequency_hz: 0.5,
            start_s: 1.0,
            periods: Some(1.0),
        };
        assert!((sine.road_wheel_angle_rad(1.5) - 0.02).abs() < 1e-15);
        assert_eq!(sine.road_wheel_angle_rad(3.5), 0.0);
        assert_eq!(sine.duration_s(), Some(3.0));
        assert_eq!(Steering::Constant { angle_rad: 0.1 }.duration_s(), None);
    }

    #[test]
    fn series_interpolates_linearly_and_holds_beyond_the_ends() {
        let s = Steering::Series {
            times_s: vec![0.0, 1.0, 3.0],
            angles_rad: vec![0.0, 0.1, -0.1],
        };
        s.validate().unwrap();
        assert_eq!(s.road_wheel_angle_rad(-1.0), 0.0);
        assert!((s.road_wheel_angle_rad(0.5) - 0.05).abs() < 1e-15);
        assert!((s.road_wheel_angle_rad(2.0) - 0.0).abs() < 1e-15);
        assert!((s.road_wheel_angle_rad(2.5) + 0.05).abs() < 1e-15);
        assert_eq!(s.road_wheel_angle_rad(1.0), 0.1);
        assert_eq!(s.road_wheel_angle_rad(9.0), -0.1);
        assert_eq!(s.duration_s(), Some(3.0));
        assert_eq!(s.target_lateral_m(1.0), None);
    }

    #[test]
    fn bad_inputs_are_refused_naming_the_field() {
        let name_of = |s: Steering| match s.validate() {
            Err(SimError::InvalidSettings { name, .. }) => name,
            other => panic!("expected InvalidSettings, got {other:?}"),
        };
        assert_eq!(
            name_of(Steering::Series {
                times_s: vec![0.0, 1.0, 1.0],
                angles_rad: vec![0.0; 3]
            }),
            "times_s"
        );
        assert_eq!(
            name_of(Steering::Series {
                times_s: vec![0.0, 1.0],
                angles_rad: vec![0.0]
            }),
            "angles_rad"
        );
        assert_eq!(
            name_of(Steering::Series {
                times_s: vec![],
                angles_rad: vec![]
            }),
            "times_s"
        );
        let mut slalom = slalom_002();
        if let Steering::Slalom { pylons, .. } = &mut slalom {
            *pylons = 0;
        }
        assert_eq!(name_of(slalom), "pylons");
        let mut slalom = slalom_002();
        if let Steering::Slalom { speed_m_per_s, .. } = &mut slalom {
            *speed_m_per_s = -1.0;
        }
        assert_eq!(name_of(slalom), "speed_m_per_s");
        // Too tight a slalom: 5 m amplitude at 2 m pylons needs more than 90° of steer.
        let mut slalom = slalom_002();
        if let Steering::Slalom {
            pylon_spacing_m,
            amplitude_m,
            ..
        } = &mut slalom
        {
            *pylon_spacing_m = 2.0;
            *amplitude_m = 5.0;
        }
        assert_eq!(name_of(slalom), "amplitude_m");
        assert_eq!(
            name_of(Steering::Sine {
                amplitude_rad: 0.1,
                frequency_hz: 0.0,
                start_s: 0.0,
                periods: None
            }),
            "frequency_hz"
        );
        assert_eq!(
            name_of(Steering::Step {
                angle_rad: 0.1,
                start_s: 0.0,
                ramp_s: -0.1
            }),
            "ramp_s"
        );
        assert_eq!(name_of(Steering::Constant { angle_rad: 2.0 }), "angle_rad");
        assert_eq!(
            name_of(Steering::DoubleLaneChange {
                vehicle_width_m: 0.0,
                speed_m_per_s: 20.0,
                wheelbase_m: 2.8,
                understeer_rad_per_m_s2: 0.0
            }),
            "vehicle_width_m"
        );
    }
}
