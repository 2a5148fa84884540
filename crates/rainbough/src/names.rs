//! One list of names for every enum a user names: on the command line, in
//! scene files and in JSON. [`Named`] follows [`Integrator`]'s
//! `ALL` / `name` / `from_name`: the command line builds its value parsers
//! from it, so a new variant reaches the command line by being listed here,
//! and the test below holds each name to the enum's serde name.
//!
//! The impls live here, in one table, rather than beside each enum, so that
//! the whole set can be read (and checked) at once. Each `name` is an
//! exhaustive match (or the enum's own), so a new variant does not compile
//! until it has a name; `ALL` is the list to extend beside it. Like
//! [`crate::error`], this module sits above the subsystems whose enums it
//! names, and nothing in the library depends on it.

use crate::bench::rod::CantileverMode;
use crate::mesh::pieces::PiecePolicy;
use crate::mesh::{Unit, UpAxis};
use crate::render::pov::Quality;
use crate::rod::{DampingModel, Integrator};
use crate::scene::{Preset, StartState, WaterRoute};

/// An enum with a fixed list of values, each with one name.
pub trait Named: Copy + Sized + 'static {
    /// Every value, in the order listings show them.
    const ALL: &'static [Self];

    /// Its name in files and on the command line.
    #[must_use]
    fn name(self) -> &'static str;

    /// Parses a name as written by [`Named::name`].
    #[must_use]
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|v| v.name() == name)
    }
}

impl Named for Integrator {
    const ALL: &'static [Self] = &Integrator::ALL;
    fn name(self) -> &'static str {
        Integrator::name(self)
    }
}

impl Named for Preset {
    const ALL: &'static [Self] = &[Self::Paper, Self::Physical];
    fn name(self) -> &'static str {
        Preset::name(self)
    }
}

impl Named for CantileverMode {
    const ALL: &'static [Self] = &[Self::Sag, Self::TipLoad, Self::Freq, Self::Twist];
    fn name(self) -> &'static str {
        CantileverMode::name(self)
    }
}

impl Named for DampingModel {
    const ALL: &'static [Self] = &[Self::AlongSprings, Self::Mass];
    fn name(self) -> &'static str {
        match self {
            Self::AlongSprings => "along-springs",
            Self::Mass => "mass",
        }
    }
}

impl Named for Quality {
    const ALL: &'static [Self] = &[Self::Draft, Self::Final];
    fn name(self) -> &'static str {
        Quality::name(self)
    }
}

impl Named for UpAxis {
    const ALL: &'static [Self] = &[Self::Y, Self::Z];
    fn name(self) -> &'static str {
        match self {
            Self::Y => "y",
            Self::Z => "z",
        }
    }
}

impl Named for Unit {
    const ALL: &'static [Self] = &[Self::M, Self::Cm, Self::Mm];
    fn name(self) -> &'static str {
        Unit::name(self)
    }
}

impl Named for StartState {
    const ALL: &'static [Self] = &StartState::ALL;
    fn name(self) -> &'static str {
        StartState::name(self)
    }
}

impl Named for WaterRoute {
    const ALL: &'static [Self] = &WaterRoute::ALL;
    fn name(self) -> &'static str {
        WaterRoute::name(self)
    }
}

impl Named for PiecePolicy {
    const ALL: &'static [Self] = &PiecePolicy::ALL;
    fn name(self) -> &'static str {
        PiecePolicy::name(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every value is listed once, round-trips through its name, and (for
    /// the enums that serde reads) has the name serde gives it.
    fn check<T: Named + PartialEq + std::fmt::Debug>(serde_name: impl Fn(T) -> Option<String>) {
        for (i, &v) in T::ALL.iter().enumerate() {
            assert_eq!(T::from_name(v.name()), Some(v));
            assert!(!T::ALL[..i].contains(&v), "{v:?} listed twice");
            if let Some(s) = serde_name(v) {
                assert_eq!(s, v.name(), "serde and Named disagree on {v:?}");
            }
        }
        assert_eq!(T::from_name("no-such-name"), None);
    }

    fn serde_name<T: serde::Serialize>(v: T) -> Option<String> {
        serde_json::to_value(v)
            .ok()
            .and_then(|j| j.as_str().map(String::from))
    }

    #[test]
    fn names_round_trip_and_match_serde() {
        check::<Integrator>(serde_name);
        check::<Preset>(serde_name);
        check::<CantileverMode>(serde_name);
        check::<DampingModel>(serde_name);
        check::<UpAxis>(serde_name);
        check::<Unit>(serde_name);
        check::<Quality>(|_| None);
        check::<StartState>(serde_name);
        check::<PiecePolicy>(serde_name);
        check::<WaterRoute>(serde_name);
    }
}
