//! A model's inputs and outputs declared once, as typed structs with named fields.
//!
//! [`parameters!`], [`vehicle_data!`] and [`responses!`] each declare a struct of `f64` fields
//! and, from the same list, the catalogue entries the API serves ([`ParamInfo`],
//! [`VehicleDatum`], [`ResponseInfo`]). A field's name is its catalogue name (with its unit, as
//! `front_spring_stiffness_n_per_m`), its doc comment is the catalogue's description, and the
//! order of the fields is the order of the catalogue and of `from_slice`/`to_vec`. So the
//! dynamics read `p.front_spring_stiffness_n_per_m`, never `params[0]`, and a catalogue that
//! disagrees with the struct that decodes it cannot be written.
//!
//! ```text
//! parameters! {
//!     /// Suspension design parameters.
//!     pub struct Suspension {
//!         /// front spring stiffness (paper: 18-35 N/mm)
//!         front_spring_stiffness_n_per_m: "N/m",
//!             bounds [18_000.0, 35_000.0], nominal 26_500.0, allowed [1_000.0, 500_000.0];
//!     }
//! }
//! ```
//!
//! [`ParamInfo`]: super::registry::ParamInfo
//! [`VehicleDatum`]: super::registry::VehicleDatum
//! [`ResponseInfo`]: super::registry::ResponseInfo

use super::error::SimError;
use super::registry::{Series, SettingValue};

/// `Ok` when `got` values were given for `expected` names (`what`: `parameters`, ...).
pub fn arity(what: &'static str, expected: usize, got: usize) -> Result<(), SimError> {
    if expected == got {
        Ok(())
    } else {
        Err(SimError::Arity {
            what,
            expected,
            got,
        })
    }
}

/// The methods every declared struct has: its names, decoding and encoding in catalogue order.
macro_rules! typed_f64_struct {
    ($what:literal, $(#[$meta:meta])* $vis:vis struct $name:ident {
        $( $(#[doc = $doc:literal])+ $field:ident ),+ $(,)?
    }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        $vis struct $name {
            $( $(#[doc = $doc])+ pub $field: f64, )+
        }

        impl $name {
            /// The field names, which are the catalogue's names, in its order.
            pub const NAMES: &'static [&'static str] = &[$(stringify!($field)),+];

            /// Decodes values given in the catalogue's order.
            pub fn from_slice(
                values: &[f64],
            ) -> Result<Self, $crate::core::sim::error::SimError> {
                $crate::core::sim::inputs::arity($what, Self::NAMES.len(), values.len())?;
                let mut next = values.iter().copied();
                // Struct fields are initialised in the order written: the catalogue's.
                Ok(Self { $( $field: next.next().unwrap_or(f64::NAN), )+ })
            }

            /// The values in the catalogue's order.
            pub fn to_vec(self) -> Vec<f64> {
                vec![$(self.$field),+]
            }

            /// The value of the field named `name`.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($field) => Some(self.$field), )+
                    _ => None,
                }
            }
        }
    };
}
pub(crate) use typed_f64_struct;

/// Declares a model's design parameters: a struct and its [`ParamInfo`] catalogue.
///
/// Each field: `name: "unit", bounds [low, high], nominal value, allowed [min, max];` after a
/// doc comment that is its description. `bounds` are the default bounds of a job (the paper's),
/// `nominal` the value used when the parameter is not varied, `allowed` the widest bounds the
/// model accepts.
///
/// [`ParamInfo`]: super::registry::ParamInfo
macro_rules! parameters {
    ($(#[$meta:meta])* $vis:vis struct $name:ident {
        $(
            $(#[doc = $doc:literal])+
            $field:ident: $unit:literal,
                bounds [$lo:expr, $hi:expr], nominal $nominal:expr, allowed [$min:expr, $max:expr];
        )+
    }) => {
        $crate::core::sim::inputs::typed_f64_struct!("parameters", $(#[$meta])* $vis struct $name {
            $( $(#[doc = $doc])+ $field ),+
        });

        impl $name {
            /// The catalogue entries, in the order of [`Self::from_slice`].
            pub fn catalogue() -> Vec<$crate::core::sim::registry::ParamInfo> {
                vec![$(
                    $crate::core::sim::registry::ParamInfo {
                        name: stringify!($field),
                        unit: $unit,
                        description: concat!($($doc),+).trim_ascii(),
                        default_low: $lo,
                        default_high: $hi,
                        nominal: $nominal,
                        min_allowed: $min,
                        max_allowed: $max,
                    }
                ),+]
            }

            /// Every parameter at its nominal value.
            pub const NOMINAL: Self = Self { $( $field: $nominal, )+ };
        }
    };
}
pub(crate) use parameters;

/// Declares a model's vehicle (and scenario) data: a struct, its [`VehicleDatum`] catalogue and
/// its defaults as a constant `DEFAULT`.
///
/// Each field: `name: "unit", default value, allowed [min, max];` after a doc comment that is its
/// description.
///
/// [`VehicleDatum`]: super::registry::VehicleDatum
macro_rules! vehicle_data {
    ($(#[$meta:meta])* $vis:vis struct $name:ident {
        $(
            $(#[doc = $doc:literal])+
            $field:ident: $unit:literal, default $default:expr, allowed [$min:expr, $max:expr];
        )+
    }) => {
        $crate::core::sim::inputs::typed_f64_struct!("vehicle data", $(#[$meta])* $vis struct $name {
            $( $(#[doc = $doc])+ $field ),+
        });

        impl $name {
            /// Every datum at its default.
            pub const DEFAULT: Self = Self { $( $field: $default, )+ };

            /// The catalogue entries, in the order of [`Self::from_slice`].
            pub fn catalogue() -> Vec<$crate::core::sim::registry::VehicleDatum> {
                vec![$(
                    $crate::core::sim::registry::VehicleDatum {
                        name: stringify!($field),
                        unit: $unit,
                        description: concat!($($doc),+).trim_ascii(),
                        default: $default,
                        min_allowed: $min,
                        max_allowed: $max,
                    }
                ),+]
            }
        }
    };
}
pub(crate) use vehicle_data;

/// Declares the responses of a scenario: a struct, written by name, and its [`ResponseInfo`]
/// catalogue.
///
/// Each field: `name: "unit";` after a doc comment that is its description.
///
/// [`ResponseInfo`]: super::registry::ResponseInfo
macro_rules! responses {
    ($(#[$meta:meta])* $vis:vis struct $name:ident {
        $( $(#[doc = $doc:literal])+ $field:ident: $unit:literal; )+
    }) => {
        $crate::core::sim::inputs::typed_f64_struct!("responses", $(#[$meta])* $vis struct $name {
            $( $(#[doc = $doc])+ $field ),+
        });

        impl $name {
            /// The catalogue entries, in the order of [`Self::to_vec`].
            pub fn catalogue() -> Vec<$crate::core::sim::registry::ResponseInfo> {
                vec![$(
                    $crate::core::sim::registry::ResponseInfo {
                        name: stringify!($field),
                        unit: $unit,
                        description: concat!($($doc),+).trim_ascii(),
                    }
                ),+]
            }
        }
    };
}
pub(crate) use responses;

/// A scenario setting's Rust type: how a field of a [`settings!`] struct decodes its
/// [`SettingValue`]. Numbers are `f64`, curves [`Series`], choices an enum of [`choice!`].
pub trait Setting: Sized {
    /// The value of the setting `name`, or why it has the wrong kind.
    fn decode(name: &'static str, value: &SettingValue) -> Result<Self, SimError>;
}

/// The error of a setting given as the wrong kind of value.
pub fn wrong_kind(name: &'static str, needed: &str) -> SimError {
    SimError::InvalidSettings {
        name: name.into(),
        reason: format!("{needed} is needed"),
    }
}

/// A group's catalogue entries under the names a composing [`settings!`] struct serves them:
/// each `(from, to)` renames the setting `from`.
pub fn renamed(
    mut infos: Vec<super::registry::SettingInfo>,
    renames: &[(&'static str, &'static str)],
) -> Vec<super::registry::SettingInfo> {
    for info in &mut infos {
        if let Some((_, to)) = renames.iter().find(|(from, _)| *from == info.name) {
            info.name = to;
        }
    }
    infos
}

impl Setting for f64 {
    fn decode(name: &'static str, value: &SettingValue) -> Result<Self, SimError> {
        match value {
            SettingValue::Number(v) => Ok(*v),
            _ => Err(wrong_kind(name, "a number")),
        }
    }
}

impl Setting for Series {
    fn decode(name: &'static str, value: &SettingValue) -> Result<Self, SimError> {
        match value {
            SettingValue::Series(s) => Ok(s.clone()),
            _ => Err(wrong_kind(name, "a curve {\"x\": [...], \"y\": [...]}")),
        }
    }
}

/// Declares the options of a choice setting as an enum: each variant with the label the API
/// serves and accepts (`NoLoad = "no-load"`), in the catalogue's order. The enum gets `ALL`,
/// `OPTIONS` (the labels), `index`, `label`, `kind(default)` (its [`SettingKind::Choice`]) and
/// decodes as a [`Setting`].
macro_rules! choice {
    ($(#[$meta:meta])* $vis:vis enum $name:ident {
        $( $(#[doc = $doc:literal])* $variant:ident = $label:literal ),+ $(,)?
    }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        $vis enum $name {
            $( $(#[doc = $doc])* $variant, )+
        }

        impl $name {
            /// Every option, in the catalogue's order.
            pub const ALL: &'static [Self] = &[$(Self::$variant),+];
            /// The options' labels, in the catalogue's order.
            pub const OPTIONS: &'static [&'static str] = &[$($label),+];

            /// Position in [`Self::ALL`]: the index a [`SettingValue::Choice`] holds.
            pub fn index(self) -> usize {
                Self::ALL.iter().position(|c| *c == self).unwrap_or(0)
            }

            /// The label the API serves.
            pub fn label(self) -> &'static str {
                Self::OPTIONS[self.index()]
            }

            /// The catalogue kind of a setting of these options with this default.
            pub fn kind(default: Self) -> $crate::core::sim::registry::SettingKind {
                $crate::core::sim::registry::SettingKind::Choice {
                    options: Self::OPTIONS.to_vec(),
                    default: default.index(),
                }
            }
        }

        impl $crate::core::sim::inputs::Setting for $name {
            fn decode(
                name: &'static str,
                value: &$crate::core::sim::registry::SettingValue,
            ) -> Result<Self, $crate::core::sim::error::SimError> {
                match value {
                    $crate::core::sim::registry::SettingValue::Choice(i) => {
                        Self::ALL.get(*i).copied().ok_or_else(|| {
                            $crate::core::sim::error::SimError::OutOfRange {
                                name: name.into(),
                                value: *i as f64,
                                min: 0.0,
                                max: (Self::ALL.len() - 1) as f64,
                            }
                        })
                    }
                    _ => Err($crate::core::sim::inputs::wrong_kind(
                        name,
                        &format!("one of {:?}", Self::OPTIONS),
                    )),
                }
            }
        }
    };
}
pub(crate) use choice;

/// Declares a scenario's settings: a struct with one typed field per setting and its
/// [`SettingInfo`] catalogue, in one list, so a scenario reads `s.step_height_m`, never
/// `settings[1]`.
///
/// Each field: `name: Type, "unit", kind;` after a doc comment that is its description, where
/// `Type` is a [`Setting`] (`f64`, [`Series`] or a [`choice!`] enum) and `kind` the
/// [`SettingKind`] expression of its default and allowed values. `decode` reads the values of a
/// [`ScenarioRun`](super::registry::ScenarioRun) in the catalogue's order; a value of the wrong
/// kind (which [`check_run`](super::registry::check_run) rejects first) is an error, never a
/// panic.
///
/// Scenarios that share settings compose them: after its own fields a struct may hold groups,
/// `..name: Group;`, each another `settings!` struct whose settings follow in its order, served
/// under their own names or renamed, `..ride: RideGroup { speed_m_per_s => ride_speed_m_per_s };`
/// (a rename of a field the group lacks fails to compile). Errors name the served name.
///
/// [`SettingInfo`]: super::registry::SettingInfo
macro_rules! settings {
    ($(#[$meta:meta])* $vis:vis struct $name:ident {
        $( $(#[doc = $doc:literal])+ $field:ident: $ty:ty, $unit:literal, $kind:expr; )*
        $( .. $group:ident: $gty:ty $({ $($from:ident => $to:ident),+ $(,)? })?; )*
    }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq)]
        $vis struct $name {
            $( $(#[doc = $doc])+ pub $field: $ty, )*
            $(
                #[doc = concat!("The settings of [`", stringify!($gty), "`].")]
                pub $group: $gty,
            )*
        }

        impl $name {
            /// How many settings the catalogue serves: its own and its groups'.
            pub const LEN: usize = {
                let own: &[&str] = &[$(stringify!($field)),*];
                own.len() $(+ <$gty>::LEN)*
            };

            /// The setting names the catalogue serves, in its order.
            pub fn names() -> Vec<&'static str> {
                Self::catalogue().iter().map(|s| s.name).collect()
            }

            /// The catalogue entries, in the order of [`Self::decode`].
            pub fn catalogue() -> Vec<$crate::core::sim::registry::SettingInfo> {
                #[allow(unused_mut)]
                let mut out = vec![$(
                    $crate::core::sim::registry::SettingInfo {
                        name: stringify!($field),
                        unit: $unit,
                        description: concat!($($doc),+).trim_ascii(),
                        kind: $kind,
                    }
                ),*];
                $(
                    $($( let _ = |g: $gty| g.$from; )+)?
                    out.extend($crate::core::sim::inputs::renamed(
                        <$gty>::catalogue(),
                        &[$($( (stringify!($from), stringify!($to)) ),+)?],
                    ));
                )*
                out
            }

            /// Decodes a run's setting values, given in the catalogue's order.
            pub fn decode(
                values: &[$crate::core::sim::registry::SettingValue],
            ) -> Result<Self, $crate::core::sim::error::SimError> {
                Self::decode_named(values, &Self::names())
            }

            /// Decodes values given in the catalogue's order whose served names are `names`
            /// (this struct's own, or those a struct holding it as a group serves them under).
            #[allow(unused_assignments, unused_mut, unused_variables)]
            pub fn decode_named(
                values: &[$crate::core::sim::registry::SettingValue],
                names: &[&'static str],
            ) -> Result<Self, $crate::core::sim::error::SimError> {
                $crate::core::sim::inputs::arity("scenario settings", Self::LEN, values.len())?;
                $crate::core::sim::inputs::arity("setting names", Self::LEN, names.len())?;
                let mut at = 0usize;
                Ok(Self {
                    $( $field: {
                        let value = <$ty as $crate::core::sim::inputs::Setting>::decode(
                            names[at],
                            &values[at],
                        )?;
                        at += 1;
                        value
                    }, )*
                    $( $group: {
                        let len = <$gty>::LEN;
                        let value = <$gty>::decode_named(
                            &values[at..at + len],
                            &names[at..at + len],
                        )?;
                        at += len;
                        value
                    }, )*
                })
            }
        }
    };
}
pub(crate) use settings;

#[cfg(test)]
mod tests {
    use super::*;

    parameters! {
        /// Two parameters.
        struct Pair {
            /// the first, in N/m
            first_n_per_m: "N/m", bounds [1.0, 2.0], nominal 1.5, allowed [0.0, 10.0];
            /// the second,
            /// over two lines
            second_s: "s", bounds [3.0, 4.0], nominal 3.5, allowed [0.0, 10.0];
        }
    }

    vehicle_data! {
        /// One datum.
        struct Mass {
            /// the mass
            mass_kg: "kg", default 250.0, allowed [1.0, 1e5];
        }
    }

    responses! {
        /// Two responses.
        struct Out {
            /// the peak
            peak_m: "m";
            /// the rms
            rms_m_per_s2: "m/s^2";
        }
    }

    choice! {
        /// A load.
        enum Load {
            /// empty
            Empty = "empty",
            Full = "full",
        }
    }

    settings! {
        /// A scenario's settings.
        struct Drive {
            /// what is carried
            load: Load, "", Load::kind(Load::Full);
            /// the speed
            speed_m_per_s: f64, "m/s", crate::core::sim::registry::SettingKind::Number {
                default: 5.0, min_allowed: 1.0, max_allowed: 20.0,
            };
            /// the road
            road: Series, "m", crate::core::sim::registry::SettingKind::Series {
                x: ("distance", "m"),
                y: ("height", "m"),
                x_allowed: (0.0, 10.0),
                y_allowed: (-1.0, 1.0),
                max_points: 10,
                default: (&[0.0, 1.0], &[0.0, 0.0]),
            };
        }
    }

    settings! {
        /// Two drives, out and back, the second's settings renamed.
        struct Trip {
            /// how many trips
            trips: f64, "", crate::core::sim::registry::SettingKind::Number {
                default: 1.0, min_allowed: 1.0, max_allowed: 9.0,
            };
            ..out: Drive;
            ..back: Drive { load => return_load, speed_m_per_s => return_speed_m_per_s };
        }
    }

    #[test]
    fn groups_follow_the_own_settings_in_order_under_their_served_names() {
        let names = [
            "trips",
            "load",
            "speed_m_per_s",
            "road",
            "return_load",
            "return_speed_m_per_s",
            "road",
        ];
        assert_eq!(Trip::names(), names);
        assert_eq!(Trip::LEN, names.len());
        let cat = Trip::catalogue();
        // A renamed setting keeps its group's description, unit and kind.
        assert_eq!(cat[5].description, "the speed");
        assert_eq!(cat[5].unit, "m/s");
        assert_eq!(cat[5].kind, Drive::catalogue()[1].kind);
        let road = Series {
            x: vec![0.0, 2.0],
            y: vec![0.0, 0.1],
        };
        let values = [
            SettingValue::Number(2.0),
            SettingValue::Choice(0),
            SettingValue::Number(7.5),
            SettingValue::Series(road.clone()),
            SettingValue::Choice(1),
            SettingValue::Number(3.0),
            SettingValue::Series(road.clone()),
        ];
        let t = Trip::decode(&values).unwrap();
        assert_eq!(t.trips, 2.0);
        assert_eq!((t.out.load, t.out.speed_m_per_s), (Load::Empty, 7.5));
        assert_eq!((t.back.load, t.back.speed_m_per_s), (Load::Full, 3.0));
        assert_eq!(t.back.road, road);
        // An error in a group names the setting as served.
        let mut bad = values.clone();
        bad[5] = SettingValue::Choice(0);
        assert!(
            matches!(Trip::decode(&bad), Err(SimError::InvalidSettings { name, .. }) if name == "return_speed_m_per_s")
        );
        bad = values.clone();
        bad[4] = SettingValue::Choice(7);
        assert!(
            matches!(Trip::decode(&bad), Err(SimError::OutOfRange { name, .. }) if name == "return_load")
        );
        assert!(matches!(
            Trip::decode(&values[..6]),
            Err(SimError::Arity {
                expected: 7,
                got: 6,
                ..
            })
        ));
    }

    #[test]
    fn settings_decode_by_name_and_type_in_the_catalogues_order() {
        use crate::core::sim::registry::SettingKind;
        let cat = Drive::catalogue();
        assert_eq!(Drive::names(), ["load", "speed_m_per_s", "road"]);
        assert_eq!(cat[0].description, "what is carried");
        assert!(matches!(
            &cat[0].kind,
            SettingKind::Choice { options, default: 1 } if options == &["empty", "full"]
        ));
        assert_eq!((Load::Full.index(), Load::Full.label()), (1, "full"));
        let road = Series {
            x: vec![0.0, 2.0],
            y: vec![0.0, 0.1],
        };
        let values = [
            SettingValue::Choice(0),
            SettingValue::Number(7.5),
            SettingValue::Series(road.clone()),
        ];
        let d = Drive::decode(&values).unwrap();
        assert_eq!((d.load, d.speed_m_per_s, d.road), (Load::Empty, 7.5, road));
        // The wrong kind, an unknown option and a wrong count are errors naming the setting.
        let mut bad = values.clone();
        bad[1] = SettingValue::Choice(1);
        assert!(
            matches!(Drive::decode(&bad), Err(SimError::InvalidSettings { name, .. }) if name == "speed_m_per_s")
        );
        bad = values.clone();
        bad[0] = SettingValue::Choice(2);
        assert!(
            matches!(Drive::decode(&bad), Err(SimError::OutOfRange { name, max, .. }) if name == "load" && max == 1.0)
        );
        assert!(matches!(
            Drive::decode(&values[..2]),
            Err(SimError::Arity {
                expected: 3,
                got: 2,
                ..
            })
        ));
    }

    #[test]
    fn the_catalogue_names_the_fields_in_the_order_from_slice_reads_them() {
        let cat = Pair::catalogue();
        let names: Vec<_> = cat.iter().map(|p| p.name).collect();
        assert_eq!(names, ["first_n_per_m", "second_s"]);
        assert_eq!(Pair::NAMES, names.as_slice());
        assert_eq!(cat[0].unit, "N/m");
        assert_eq!(cat[0].description, "the first, in N/m");
        assert_eq!(cat[1].description, "the second, over two lines");
        assert_eq!(
            (cat[1].default_low, cat[1].default_high, cat[1].nominal),
            (3.0, 4.0, 3.5)
        );
        let p = Pair::from_slice(&[1.25, 3.75]).unwrap();
        assert_eq!((p.first_n_per_m, p.second_s), (1.25, 3.75));
        assert_eq!(p.to_vec(), [1.25, 3.75]);
        assert_eq!(p.get("second_s"), Some(3.75));
        assert_eq!(p.get("third"), None);
        assert_eq!(Pair::NOMINAL.to_vec(), [1.5, 3.5]);
    }

    #[test]
    fn a_wrong_count_is_an_arity_error_naming_what() {
        let e = Pair::from_slice(&[1.0]).unwrap_err();
        assert!(matches!(
            e,
            SimError::Arity {
                what: "parameters",
                expected: 2,
                got: 1
            }
        ));
        assert!(Mass::from_slice(&[]).is_err());
        assert!(Out::from_slice(&[1.0, 2.0, 3.0]).is_err());
    }

    #[test]
    fn vehicle_defaults_and_responses_follow_their_declarations() {
        assert_eq!(Mass::DEFAULT.mass_kg, 250.0);
        assert_eq!(Mass::DEFAULT.to_vec(), [250.0]);
        assert_eq!(Mass::DEFAULT.get("mass_kg"), Some(250.0));
        let d = &Mass::catalogue()[0];
        assert_eq!((d.name, d.unit, d.default), ("mass_kg", "kg", 250.0));
        assert_eq!((d.min_allowed, d.max_allowed), (1.0, 1e5));
        let r = Out::catalogue();
        assert_eq!(r[1].name, "rms_m_per_s2");
        assert_eq!(r[1].unit, "m/s^2");
        let o = Out {
            peak_m: 0.1,
            rms_m_per_s2: 2.0,
        };
        assert_eq!(o.to_vec(), [0.1, 2.0]);
        assert_eq!(o.get("peak_m"), Some(0.1));
    }
}
