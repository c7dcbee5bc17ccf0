//! Options with a fixed set of variants, each with one stable name: the name used in requests,
//! stored jobs, responses, the command line and error messages. [`name_table!`] declares the
//! enum and its names in one list, so that parsing, printing and the list of allowed names
//! cannot drift apart; serde, clap and the OpenAPI check build on [`Named`] outside `core`.

/// An option whose variants each have one stable name.
pub trait Named: Sized + Copy + PartialEq + std::fmt::Debug + 'static {
    /// What the option is called in messages, e.g. `kernel`.
    const WHAT: &'static str;

    /// Every variant, in the documented order.
    fn all() -> Vec<Self>;

    /// The variant's stable name.
    fn name(self) -> &'static str;

    /// Every variant's name, in the documented order.
    fn names() -> Vec<&'static str> {
        Self::all().into_iter().map(Self::name).collect()
    }

    /// The variant of this name, if any.
    fn from_name(s: &str) -> Option<Self> {
        Self::all().into_iter().find(|v| v.name() == s)
    }

    /// The variant of this name, or a message naming the value and every allowed name:
    /// `'x' is not one of: a, b`.
    fn parse_name(s: &str) -> Result<Self, String> {
        Self::from_name(s).ok_or_else(|| Self::not_one_of(s))
    }

    /// `'x' is not one of: a, b` (every allowed name).
    fn not_one_of(s: &str) -> String {
        format!("'{s}' is not one of: {}", Self::names().join(", "))
    }
}

/// Declares a field-less enum with one stable name per variant, and from that one list its
/// `ALL` and `NAMES` arrays, `name`, `from_name`, `Display` and [`Named`]:
///
/// ```ignore
/// name_table! {
///     /// Whether a larger response is better.
///     #[derive(Debug, Clone, Copy, PartialEq, Eq)]
///     pub enum Sense: "sense" {
///         /// Larger is better.
///         Maximize = "maximize",
///         /// Smaller is better.
///         Minimize = "minimize",
///     }
/// }
/// ```
macro_rules! name_table {
    (
        $(#[$meta:meta])*
        $vis:vis enum $ty:ident : $what:literal {
            $( $(#[$vmeta:meta])* $variant:ident = $name:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis enum $ty {
            $( $(#[$vmeta])* $variant, )+
        }

        impl $ty {
            /// Every variant, in the documented order.
            pub const ALL: [$ty; [$($name),+].len()] = [$($ty::$variant),+];
            /// Every variant's stable name, in the documented order.
            pub const NAMES: [&'static str; [$($name),+].len()] = [$($name),+];

            /// Stable name used in requests, storage and responses.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name,)+
                }
            }

            /// Parses [`Self::name`].
            pub fn from_name(s: &str) -> Option<Self> {
                match s {
                    $($name => Some($ty::$variant),)+
                    _ => None,
                }
            }
        }

        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl $crate::core::names::Named for $ty {
            const WHAT: &'static str = $what;
            fn all() -> Vec<Self> {
                $ty::ALL.to_vec()
            }
            fn name(self) -> &'static str {
                $ty::name(self)
            }
            fn from_name(s: &str) -> Option<Self> {
                $ty::from_name(s)
            }
        }
    };
}
pub(crate) use name_table;

/// An option that is either chosen automatically (`auto`) or one named variant of `T`:
/// the kernel and the mean function of a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Auto<T> {
    /// Chosen automatically (by the fit).
    Auto,
    /// This one.
    Is(T),
}

/// The name of [`Auto::Auto`].
pub const AUTO: &str = "auto";

impl<T: Named> Auto<T> {
    /// The named variant, or `None` for `auto`.
    pub fn named(self) -> Option<T> {
        match self {
            Auto::Auto => None,
            Auto::Is(t) => Some(t),
        }
    }

    /// Whether it is `auto`.
    pub fn is_auto(self) -> bool {
        self == Auto::Auto
    }
}

impl<T: Named> Named for Auto<T> {
    const WHAT: &'static str = T::WHAT;
    fn all() -> Vec<Self> {
        std::iter::once(Auto::Auto)
            .chain(T::all().into_iter().map(Auto::Is))
            .collect()
    }
    fn name(self) -> &'static str {
        match self {
            Auto::Auto => AUTO,
            Auto::Is(t) => t.name(),
        }
    }
}

impl<T: Named> std::fmt::Display for Auto<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(Named::name(*self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    name_table! {
        /// A test option.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        enum Colour: "colour" {
            /// Red.
            Red = "red",
            /// Dark blue.
            DarkBlue = "dark_blue",
        }
    }

    #[test]
    fn a_name_table_parses_back_every_name_and_lists_them_in_its_messages() {
        assert_eq!(Colour::NAMES, ["red", "dark_blue"]);
        for c in Colour::ALL {
            assert_eq!(Colour::from_name(c.name()), Some(c));
            assert_eq!(c.to_string(), c.name());
        }
        assert_eq!(Colour::from_name("Red"), None);
        assert_eq!(
            Colour::parse_name("green").unwrap_err(),
            "'green' is not one of: red, dark_blue"
        );
    }

    #[test]
    fn auto_adds_one_name_in_front_of_the_table() {
        assert_eq!(Auto::<Colour>::names(), ["auto", "red", "dark_blue"]);
        assert_eq!(Auto::<Colour>::from_name("auto"), Some(Auto::Auto));
        assert_eq!(
            Auto::<Colour>::from_name("dark_blue"),
            Some(Auto::Is(Colour::DarkBlue))
        );
        assert_eq!(
            Auto::<Colour>::parse_name("x").unwrap_err(),
            "'x' is not one of: auto, red, dark_blue"
        );
        assert_eq!(Auto::<Colour>::WHAT, "colour");
    }
}
