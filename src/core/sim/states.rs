//! The valid ranges of a model's states, and the named warnings of a run that left one.
//!
//! A model declares, per state that can leave the range where its physics hold (the oil
//! cavitating, a tyre off the ground, a strut at its stop), a [`StateRange`]: the response
//! that records the state's extreme over a run, the side of the limit the state must stay on,
//! the limit, and the warning's name and message. The run tracks that extreme with an
//! [`Extreme`], and [`warnings`] reads the declared ranges off a run's responses, so a stored
//! sample gets the same warnings as a fresh one. Imports nothing from the registry, which
//! calls it (`Model::state_warnings`).

/// A sample whose run left the range where the model's physics hold (the oil cavitating, a
/// tyre off the ground, a strut at its stop): its responses exist but stand on a state that
/// cannot. Derived from the responses, so stored samples carry it too.
#[derive(Debug, Clone, PartialEq)]
pub struct StateWarning {
    /// What left its range, e.g. `cavitation`.
    pub name: &'static str,
    /// What happened, with the value, its unit and the limit.
    pub message: String,
}

/// The side of its limit a state must stay on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Strictly above: reaching the limit leaves the range (a tyre's load at 0 N, the oil at
    /// its vapour pressure).
    Above,
    /// At or above: only going below leaves (a strut past full extension).
    AtLeast,
    /// Strictly below: reaching the limit leaves the range.
    Below,
    /// At or below: only going above leaves (a strut past its stroke).
    AtMost,
}

impl Side {
    /// Whether `value` is outside the range this side of `limit` bounds; never for NaN.
    pub fn leaves(self, value: f64, limit: f64) -> bool {
        match self {
            Self::Above => value <= limit,
            Self::AtLeast => value < limit,
            Self::Below => value >= limit,
            Self::AtMost => value > limit,
        }
    }

    /// Whether the state can leave by falling (its run's lowest value is what counts).
    pub fn is_lower(self) -> bool {
        matches!(self, Self::Above | Self::AtLeast)
    }
}

/// One state's declared valid range: where its run's extreme is recorded, the limit, and the
/// warning a run that passed the limit carries.
#[derive(Debug, Clone, Copy)]
pub struct StateRange {
    /// The warning's name, e.g. `cavitation` (ranges may share one: a strut has two stops).
    pub warning: &'static str,
    /// The response holding the state's extreme over the run on the side it can leave (its
    /// lowest value for [`Side::Above`] and [`Side::AtLeast`], its highest for the others).
    pub response: &'static str,
    /// Which side of the limit the state must stay on.
    pub side: Side,
    /// The limit, from the sample's vehicle data (in the catalogue's order; possibly empty or
    /// of an older catalogue, so it must not fail).
    pub limit: fn(vehicle: &[f64]) -> f64,
    /// The warning's message, from the response's value and the limit.
    pub message: fn(value: f64, limit: f64) -> String,
}

impl StateRange {
    /// A tracker of this state's extreme over a run, from no value yet.
    pub fn extreme(&self) -> Extreme {
        Extreme::new(self.side)
    }
}

/// A state's extreme over a run on the side of its range it can leave: its lowest value for
/// a lower limit, its highest for an upper one (by `f64::min`/`f64::max`, so a NaN is passed
/// over). What a [`StateRange`]'s response records.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extreme {
    lower: bool,
    value: f64,
}

impl Extreme {
    /// No value yet: +inf for a lower limit, -inf for an upper one.
    pub fn new(side: Side) -> Self {
        let lower = side.is_lower();
        let value = if lower {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        };
        Self { lower, value }
    }

    /// Starts from `value` instead: a bound the response never passes (a load ratio is at
    /// most 1 in the run's record when it starts from static).
    pub fn starting_at(self, value: f64) -> Self {
        Self { value, ..self }
    }

    /// Takes one value of the state.
    pub fn observe(&mut self, x: f64) {
        self.value = if self.lower {
            self.value.min(x)
        } else {
            self.value.max(x)
        };
    }

    /// The extreme so far.
    pub fn value(&self) -> f64 {
        self.value
    }
}

/// The warnings of a run, in the order of `ranges`: one for each range whose response (read by
/// `response`, by name; a range whose response the run's scenario lacks is skipped) passed the
/// limit taken from `vehicle`.
pub fn warnings(
    ranges: &[StateRange],
    vehicle: &[f64],
    response: impl Fn(&str) -> Option<f64>,
) -> Vec<StateWarning> {
    ranges
        .iter()
        .filter_map(|range| {
            let value = response(range.response)?;
            let limit = (range.limit)(vehicle);
            range.side.leaves(value, limit).then(|| StateWarning {
                name: range.warning,
                message: (range.message)(value, limit),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const SIDES: [Side; 4] = [Side::Above, Side::AtLeast, Side::Below, Side::AtMost];

    /// Whether some value of `trace` is outside the range, checked value by value (not from
    /// the extreme), by where each value stands against the limit.
    fn some_value_outside(trace: &[f64], side: Side, limit: f64) -> bool {
        use std::cmp::Ordering::{Equal, Greater, Less};
        trace.iter().any(|x| match x.partial_cmp(&limit) {
            Some(Less) => matches!(side, Side::Above | Side::AtLeast),
            Some(Equal) => matches!(side, Side::Above | Side::Below),
            Some(Greater) => matches!(side, Side::Below | Side::AtMost),
            None => false,
        })
    }

    /// The direct scan: the smallest (or largest) value by comparisons, starting from the
    /// first one.
    fn scanned(trace: &[f64], lower: bool) -> f64 {
        let mut best = trace[0];
        for &x in &trace[1..] {
            if (lower && x < best) || (!lower && x > best) {
                best = x;
            }
        }
        best
    }

    /// Values around a limit of 0, the limit itself often (ties must be caught).
    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            3 => -10.0f64..10.0,
            1 => Just(0.0),
            1 => Just(-0.0),
            1 => (-3i32..=3).prop_map(f64::from),
        ]
    }

    proptest! {
        #[test]
        fn the_tracked_extreme_is_the_trace_s_min_or_max_and_leaves_exactly_when_a_value_does(
            trace in prop::collection::vec(value(), 1..200),
            side in prop::sample::select(SIDES.to_vec()),
            limit in prop_oneof![Just(0.0), Just(1.0), -5.0f64..5.0],
        ) {
            let mut e = Extreme::new(side);
            for &x in &trace {
                e.observe(x);
            }
            prop_assert_eq!(e.value(), scanned(&trace, side.is_lower()));
            prop_assert_eq!(
                side.leaves(e.value(), limit),
                some_value_outside(&trace, side, limit)
            );
        }

        #[test]
        fn warnings_name_in_declared_order_every_range_a_trace_left(
            traces in prop::collection::vec(prop::collection::vec(value(), 1..50), 4),
            limit in -2.0f64..2.0,
        ) {
            // Four ranges on four states (the vehicle's first datum is the limit), two of
            // them sharing a warning's name, as a strut's two stops do.
            let at = |v: &[f64]| v[0];
            let say = |x: f64, l: f64| format!("{x} past {l}");
            let ranges = [
                StateRange { warning: "a", response: "s0", side: Side::Above, limit: at, message: say },
                StateRange { warning: "b", response: "s1", side: Side::AtMost, limit: at, message: say },
                StateRange { warning: "b", response: "s2", side: Side::AtLeast, limit: at, message: say },
                StateRange { warning: "c", response: "s3", side: Side::Below, limit: at, message: say },
            ];
            let responses: Vec<f64> = ranges
                .iter()
                .zip(&traces)
                .map(|(r, t)| {
                    let mut e = r.extreme();
                    t.iter().for_each(|&x| e.observe(x));
                    e.value()
                })
                .collect();
            let read = |name: &str| {
                ranges.iter().position(|r| r.response == name).map(|i| responses[i])
            };
            let got: Vec<(&str, String)> = warnings(&ranges, &[limit], read)
                .into_iter()
                .map(|w| (w.name, w.message))
                .collect();
            let expected: Vec<(&str, String)> = ranges
                .iter()
                .zip(&traces)
                .zip(&responses)
                .filter(|((r, t), _)| some_value_outside(t, r.side, limit))
                .map(|((r, _), &x)| (r.warning, say(x, limit)))
                .collect();
            prop_assert_eq!(got, expected);
        }
    }

    #[test]
    fn a_range_whose_response_the_scenario_lacks_gives_no_warning() {
        let range = StateRange {
            warning: "tyre_lift_off",
            response: "min_tyre_load_ratio",
            side: Side::Above,
            limit: |_| 0.0,
            message: |_, _| String::new(),
        };
        assert!(warnings(&[range], &[], |_| None).is_empty());
        assert_eq!(warnings(&[range], &[], |_| Some(0.0)).len(), 1);
        assert!(warnings(&[range], &[], |_| Some(f64::NAN)).is_empty());
    }
}
