//! What can be wrong with an asset: the finding codes `check` reports, each
//! with its severity. Every refusal of [`crate::resample()`] has one of the
//! error codes.

use std::fmt;
use std::str::FromStr;

/// How serious a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// Worth knowing; never fails a check.
    Info,
    /// Likely to play wrong somewhere.
    Warning,
    /// Broken: `resample` refuses the asset (or, for
    /// [`Code::OverSpeed`], the gate's own limit is passed).
    Error,
}

impl Severity {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Severity::Info => "info",
            Severity::Warning => "warning",
            Severity::Error => "error",
        }
    }
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

macro_rules! codes {
    ($($variant:ident $name:literal $severity:ident $meaning:literal,)*) => {
        /// A finding code: serialised, parsed and printed in kebab case
        /// (`non-finite-value`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
        #[non_exhaustive]
        pub enum Code {
            $(#[doc = $meaning] $variant,)*
        }

        impl Code {
            /// Every code, in the order `check --help` and the README list them.
            pub const ALL: &'static [Code] = &[$(Code::$variant,)*];

            /// The kebab-case name.
            pub fn name(self) -> &'static str {
                match self { $(Code::$variant => $name,)* }
            }

            /// How serious it is.
            pub fn severity(self) -> Severity {
                match self { $(Code::$variant => Severity::$severity,)* }
            }

            /// What it means, in a few words.
            pub fn meaning(self) -> &'static str {
                match self { $(Code::$variant => $meaning,)* }
            }
        }
    };
}

codes! {
    UnsupportedExtension "unsupported-extension" Error "the asset requires an extension keyslerp cannot carry over",
    InvalidDocument "invalid-document" Error "a member of the document is missing or has the wrong type",
    InvalidReference "invalid-reference" Error "an index refers to no element of its array",
    InvalidBufferView "invalid-buffer-view" Error "a buffer view lies outside its buffer or is malformed",
    InvalidAccessor "invalid-accessor" Error "an accessor cannot be decoded, or does not fit the sampler that uses it",
    NonFiniteValue "non-finite-value" Error "a key time or value is NaN or infinite",
    NonIncreasingTime "non-increasing-time" Error "key times do not strictly increase",
    ZeroLengthKey "zero-length-key" Error "a rotation key has zero length",
    OutputTooLarge "output-too-large" Error "the dense frames would pass the frame or value limit at this frame rate",
    Float32Overflow "float32-overflow" Error "an interpolated value between keys exceeds the float32 range",
    DegenerateSpline "degenerate-spline" Error "a cubic spline rotation passes through zero length at a frame",
    BoundNotMet "bound-not-met" Error "keys reduced to an error bound: even keys at every allowed time are further from the curve than the bound",
    NoMinkowskiPath "no-minkowski-path" Error "a LINEAR rotation segment has no Minkowski path (Minkowski space, when such segments are refused)",
    EuclideanFallback "euclidean-fallback" Warning "a LINEAR rotation segment has no Minkowski path and is interpolated by Euclidean slerp instead",
    NonUnitKey "non-unit-key" Warning "rotation keys are not unit length (beyond 1e-3)",
    SignFlip "sign-flip" Warning "consecutive rotation keys lie in opposite hemispheres (negative dot product)",
    HalfTurn "half-turn" Warning "consecutive rotation keys are 180° ± 1° apart: the direction hangs on their signs",
    UnknownPointer "unknown-pointer" Warning "a KHR_animation_pointer channel animates something the extension does not list: it is kept as it is, not resampled",
    BoundExceeded "bound-exceeded" Error "with --source: the file plays further from its source's curve than the bound (a channel, or a node origin in world space), or is not made from it",
    OverSpeed "over-speed" Error "the resampled rotation turns faster than the check's speed limit (a limit of the check, not of resampling)",
}

impl fmt::Display for Code {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown finding code.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown finding code {given:?} (known: {})", Code::ALL.iter().map(|c| c.name()).collect::<Vec<_>>().join(", "))]
pub struct UnknownCode {
    /// What was given.
    pub given: String,
}

impl FromStr for Code {
    type Err = UnknownCode;
    fn from_str(s: &str) -> Result<Code, UnknownCode> {
        Code::ALL
            .iter()
            .copied()
            .find(|c| c.name() == s)
            .ok_or_else(|| UnknownCode { given: s.to_string() })
    }
}

impl serde::Serialize for Code {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_kebab_case_and_parse_back() {
        for &c in Code::ALL {
            assert_eq!(c.name().parse::<Code>(), Ok(c));
            assert!(
                c.name()
                    .bytes()
                    .all(|b| b.is_ascii_lowercase() || b == b'-' || b.is_ascii_digit())
            );
            assert_eq!(serde_json::to_value(c).unwrap(), serde_json::json!(c.name()));
            assert_eq!(Code::ALL.iter().filter(|d| d.name() == c.name()).count(), 1);
        }
        let e = "nope".parse::<Code>().unwrap_err().to_string();
        assert!(e.contains("\"nope\"") && e.contains("sign-flip"), "{e}");
    }
}
