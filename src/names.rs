//! Names of the library's option enums: each prints and parses itself, so
//! front ends need no mirror of them.

/// A name that is none of an enum's names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown value {given:?} (expected one of: {})", expected.join(", "))]
pub struct UnknownName {
    /// What was given.
    pub given: String,
    /// The names accepted.
    pub expected: &'static [&'static str],
}

/// Implements `NAMES`, `name()`, `Display` and `FromStr` for a unit enum.
macro_rules! named {
    ($ty:ty { $($variant:ident = $name:literal),* $(,)? }) => {
        impl $ty {
            /// Every name, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($name),*];

            /// The name it prints and parses as.
            pub fn name(self) -> &'static str {
                match self { $(Self::$variant => $name),* }
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $ty {
            type Err = $crate::names::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s {
                    $($name => Ok(Self::$variant),)*
                    _ => Err($crate::names::UnknownName { given: s.to_string(), expected: Self::NAMES }),
                }
            }
        }
    };
}
pub(crate) use named;
