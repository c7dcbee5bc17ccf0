//! serde for the options of [`crate::core::names`]: each is read and written by its one name
//! table, and a value that is not in it is refused naming every allowed one
//! (`'white' is not one of: fixed, estimated`), in requests and stored jobs alike.

use std::marker::PhantomData;

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};

use crate::core::acquire::Method;
use crate::core::doe::{LhsCriterion, ScaleKind};
use crate::core::gp::{Kernel, MeanFunction, Noise};
use crate::core::names::{Auto, Named};
use crate::core::score::Sense;
use crate::core::study::{Scalarisation, SurrogateMode};

/// Reads a [`Named`] option from a string.
fn deserialize_named<'de, T: Named, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
    struct NameVisitor<T>(PhantomData<T>);
    impl<T: Named> Visitor<'_> for NameVisitor<T> {
        type Value = T;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "one of: {}", T::names().join(", "))
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<T, E> {
            T::parse_name(v).map_err(E::custom)
        }
    }
    d.deserialize_str(NameVisitor(PhantomData))
}

macro_rules! serde_by_name {
    ($($ty:ty),+ $(,)?) => {$(
        impl Serialize for $ty {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(Named::name(*self))
            }
        }
        impl<'de> Deserialize<'de> for $ty {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                deserialize_named(d)
            }
        }
        /// A string of the name table (the OpenAPI document's enum list of the option).
        impl schemars::JsonSchema for $ty {
            fn inline_schema() -> bool {
                true
            }
            fn schema_name() -> std::borrow::Cow<'static, str> {
                stringify!($ty).replace(' ', "").into()
            }
            fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
                schemars::json_schema!({"type": "string", "enum": <$ty as Named>::names()})
            }
        }
    )+};
}

serde_by_name!(
    Kernel,
    Auto<Kernel>,
    Noise,
    MeanFunction,
    Auto<MeanFunction>,
    SurrogateMode,
    Scalarisation,
    LhsCriterion,
    PlanCriterion,
    ScaleKind,
    Sense,
    Method,
);

/// A job's plan criterion as stored: a Latin hypercube criterion, or `data` for a job created
/// from data (its samples were not planned).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanCriterion {
    /// A planned job's criterion.
    Lhs(LhsCriterion),
    /// A job created from data.
    Data,
}

/// The name of [`PlanCriterion::Data`].
pub const DATA_CRITERION: &str = "data";

impl Named for PlanCriterion {
    const WHAT: &'static str = LhsCriterion::WHAT;
    fn all() -> Vec<Self> {
        LhsCriterion::ALL
            .into_iter()
            .map(PlanCriterion::Lhs)
            .chain(std::iter::once(PlanCriterion::Data))
            .collect()
    }
    fn name(self) -> &'static str {
        match self {
            PlanCriterion::Lhs(c) => c.name(),
            PlanCriterion::Data => DATA_CRITERION,
        }
    }
}

impl PlanCriterion {
    /// The Latin hypercube criterion (`None` for a job created from data).
    pub fn lhs(self) -> Option<LhsCriterion> {
        match self {
            PlanCriterion::Lhs(c) => Some(c),
            PlanCriterion::Data => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::de::DeserializeOwned;

    /// Each name serialises to itself, parses back, and a value off the table is refused
    /// naming every allowed one.
    fn round_trips<T: Named + Serialize + DeserializeOwned>(expected: &[&str]) {
        assert_eq!(T::names(), expected, "{}", T::WHAT);
        for v in T::all() {
            let json = serde_json::to_value(v).unwrap();
            assert_eq!(json, serde_json::json!(v.name()));
            assert_eq!(serde_json::from_value::<T>(json).unwrap(), v);
            assert_eq!(T::from_name(v.name()), Some(v));
        }
        let e = serde_json::from_value::<T>(serde_json::json!("white"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!("'white' is not one of: {}", expected.join(", ")),
            "{}",
            T::WHAT
        );
        let e = serde_json::from_value::<T>(serde_json::json!(3))
            .unwrap_err()
            .to_string();
        assert!(e.contains(&expected.join(", ")), "{e}");
    }

    /// The expected lists are today's wire names, written out (they are what stored jobs and
    /// clients hold, so they must not change).
    #[test]
    fn every_option_round_trips_through_its_name_table_and_lists_the_names_when_refused() {
        round_trips::<Kernel>(&[
            "matern52",
            "matern32",
            "se",
            "matern52_product",
            "matern32_product",
        ]);
        round_trips::<Auto<Kernel>>(&[
            "auto",
            "matern52",
            "matern32",
            "se",
            "matern52_product",
            "matern32_product",
        ]);
        round_trips::<Noise>(&["fixed", "estimated"]);
        round_trips::<MeanFunction>(&["constant", "linear"]);
        round_trips::<Auto<MeanFunction>>(&["auto", "constant", "linear"]);
        round_trips::<SurrogateMode>(&["per_score", "per_response"]);
        round_trips::<Scalarisation>(&["weighted_sum", "tchebycheff", "achievement"]);
        round_trips::<LhsCriterion>(&[
            "maximin",
            "correlation",
            "discrepancy",
            "random",
            "centered",
        ]);
        round_trips::<PlanCriterion>(&[
            "maximin",
            "correlation",
            "discrepancy",
            "random",
            "centered",
            "data",
        ]);
        round_trips::<ScaleKind>(&["linear", "log", "integer", "levels"]);
        round_trips::<Sense>(&["maximize", "minimize"]);
        round_trips::<Method>(&["space_filling", "max_variance", "expected_improvement"]);
    }

    /// Each enum list of a property of openapi.yaml that carries one of these options must be
    /// exactly its name table (with `null` where the field is optional): the request schemas
    /// take theirs from the tables, and this holds the response bodies' to them too, so a new
    /// variant fails here until the document lists it.
    #[test]
    fn every_enum_list_of_an_option_in_openapi_yaml_is_its_name_table() {
        use serde_yaml_ng::Value as Y;
        let text = include_str!("../../../openapi.yaml");
        let doc: Y = serde_yaml_ng::from_str(text).unwrap();
        let tables: &[(&str, Vec<Vec<&str>>)] = &[
            ("kernel", vec![Kernel::names(), Auto::<Kernel>::names()]),
            ("mean", vec![Auto::<MeanFunction>::names()]),
            (
                "mean_function",
                vec![MeanFunction::names(), Auto::<MeanFunction>::names()],
            ),
            ("noise", vec![Noise::names()]),
            ("mode", vec![SurrogateMode::names()]),
            ("surrogate_mode", vec![SurrogateMode::names()]),
            ("recommendation_method", vec![Scalarisation::names()]),
            (
                "criterion",
                vec![
                    LhsCriterion::names(),
                    PlanCriterion::names(),
                    // The surrogates' model selection names its criterion too.
                    vec![crate::core::gp::SELECTION_CRITERION],
                ],
            ),
            ("scale", vec![ScaleKind::names()]),
            ("sense", vec![Sense::names()]),
            (
                "method",
                vec![
                    crate::core::acquire::Method::names(),
                    Scalarisation::names(),
                    // The front's method: the two scalarisations it is computed by.
                    vec![
                        Scalarisation::WeightedSum.name(),
                        Scalarisation::Tchebycheff.name(),
                    ],
                ],
            ),
        ];
        fn walk<'a>(v: &'a Y, out: &mut Vec<(&'a str, Vec<&'a str>)>) {
            match v {
                Y::Mapping(m) => {
                    if let Some(Y::Mapping(props)) = m.get("properties") {
                        for (k, schema) in props {
                            if let (Some(k), Some(Y::Sequence(e))) =
                                (k.as_str(), schema.get("enum"))
                            {
                                out.push((k, e.iter().filter_map(Y::as_str).collect()));
                            }
                        }
                    }
                    for (_, child) in m {
                        walk(child, out);
                    }
                }
                Y::Sequence(s) => s.iter().for_each(|c| walk(c, out)),
                _ => {}
            }
        }
        let mut found = Vec::new();
        walk(&doc, &mut found);
        let mut checked = 0;
        for (prop, list) in &found {
            let Some((_, allowed)) = tables.iter().find(|(k, _)| k == prop) else {
                continue;
            };
            assert!(
                allowed.iter().any(|a| a == list),
                "openapi.yaml: enum of `{prop}` is {list:?}; its name table says one of {allowed:?}"
            );
            checked += 1;
        }
        // Request and stored job, surrogate bodies, recommendations: about twenty lists.
        assert!(checked >= 20, "{checked} enum lists checked: {found:?}");
    }
}
