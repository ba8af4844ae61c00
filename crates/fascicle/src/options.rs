//! What the stages' options share: values chosen by name from a short list ([`Choice`]).

use crate::error::{Error, Result};

/// An option whose value is one of a few named choices (`solver = amg`): the one list of names
/// that parsing, printing, the command line's help and the reports use. Implemented with
/// [`named_choices!`](crate::named_choices), which also gives the type `FromStr` and `Display`.
pub trait Choice: Copy + PartialEq + 'static {
    /// What the choice is of, as messages name it ("solver").
    const WHAT: &'static str;
    /// Every value, in the order help lists them.
    const ALL: &'static [Self];
    /// The value's name.
    fn name(self) -> &'static str;
    /// One line on what the value does (a phrase for `--help`, without a final full stop).
    fn description(self) -> &'static str;
}

/// The value of `T` named `s` (trimmed, ASCII case-insensitive, `_` and `-` alike); the error
/// lists the names.
pub fn parse_choice<T: Choice>(s: &str) -> Result<T> {
    let wanted = s.trim().replace('_', "-");
    T::ALL
        .iter()
        .copied()
        .find(|v| v.name().eq_ignore_ascii_case(&wanted))
        .ok_or_else(|| {
            let names: Vec<&str> = T::ALL.iter().map(|v| v.name()).collect();
            let list = match names.split_last() {
                Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
                _ => names.join(""),
            };
            Error::input(format!("unknown {} '{s}': expected {list}", T::WHAT))
        })
}

/// Implements [`Choice`], `FromStr` (through [`parse_choice`]) and `Display` (the name) for an
/// enum from one table: `named_choices!(Solver, "solver", [Amg => "amg": "…", …]);`.
#[macro_export]
macro_rules! named_choices {
    ($ty:ident, $what:literal, [$($variant:ident => $name:literal: $description:literal),+ $(,)?]) => {
        impl $crate::options::Choice for $ty {
            const WHAT: &'static str = $what;
            const ALL: &'static [Self] = &[$($ty::$variant),+];
            fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
            fn description(self) -> &'static str {
                match self {
                    $($ty::$variant => $description),+
                }
            }
        }

        impl std::str::FromStr for $ty {
            type Err = $crate::error::Error;
            fn from_str(s: &str) -> $crate::error::Result<Self> {
                $crate::options::parse_choice(s)
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str($crate::options::Choice::name(*self))
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::tubes::FitMode;
    use crate::field::solver::Solver;
    use crate::field::BoundaryCondition;
    use crate::render::{ColorBy, View};
    use crate::surface::repair::ComponentPolicy;
    use crate::trace::SeedingMethod;
    use crate::volume::MesherKind;

    fn round_trips<T: Choice + std::str::FromStr + std::fmt::Display + std::fmt::Debug>() {
        assert!(!T::ALL.is_empty());
        for &v in T::ALL {
            assert!(!v.description().is_empty(), "{v:?}");
            assert_eq!(v.to_string(), v.name());
            assert!(v.name().parse::<T>().ok() == Some(v), "{v:?}");
            let shouted = format!(" {} ", v.name().to_uppercase());
            assert!(shouted.parse::<T>().ok() == Some(v), "{v:?}");
        }
        let e = parse_choice::<T>("nonsense").err().unwrap().to_string();
        assert!(e.contains(T::WHAT) && e.contains(T::ALL[0].name()), "{e}");
    }

    #[test]
    fn every_choice_parses_its_own_names_and_lists_them_when_asked_for_another() {
        round_trips::<ComponentPolicy>();
        round_trips::<MesherKind>();
        round_trips::<Solver>();
        round_trips::<BoundaryCondition>();
        round_trips::<SeedingMethod>();
        round_trips::<FitMode>();
        round_trips::<View>();
        round_trips::<ColorBy>();
        assert_eq!(
            "per_fascicle".parse::<FitMode>().unwrap(),
            FitMode::PerFascicle
        );
        let e = "poisson".parse::<SeedingMethod>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown seeding method 'poisson': expected area, flux, grid or volume"
        );
    }
}
