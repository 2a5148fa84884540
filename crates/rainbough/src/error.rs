//! The one parameter error of the library ([`ParamError`]: a field path,
//! the value and what was expected) with the small checks that every
//! `*Params::validate` builds on, and which errors are the user's to fix.
//! The command line maps [`ErrorClass`] to its exit codes: bad input (2)
//! or a failure of the simulation or a tool (1).

use std::error::Error;
use std::fmt::Display;

use crate::render::tools::ToolError;
use crate::rod::RodError;
use crate::run::RunError;
use crate::run::folder::FolderError;
use crate::scene::SceneError;
use crate::world::WorldError;

/// A parameter out of range: which field (a dotted path, prefixed by the
/// tables above it with [`ParamError::under`]), its value, and what is
/// allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field} = {value}: expected {expected}")]
pub struct ParamError {
    /// Dotted field path, e.g. `rain.impact_loss`.
    pub field: String,
    /// The value, as the user wrote it (numbers in Rust's shortest form).
    pub value: String,
    /// What is allowed.
    pub expected: String,
}

impl ParamError {
    /// `field = value: expected expected`.
    #[must_use]
    pub fn new(field: impl Into<String>, value: impl Display, expected: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }

    /// The same error for a field inside `table`: `table.field`.
    #[must_use]
    pub fn under(mut self, table: &str) -> Self {
        self.field = format!("{table}.{}", self.field);
        self
    }
}

/// `Ok` if `ok`, else the error `field = value: expected expected`.
pub fn check(
    ok: bool,
    field: &str,
    value: impl Display,
    expected: impl Into<String>,
) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError::new(field, value, expected))
    }
}

/// A finite number > 0.
pub fn positive(field: &str, v: f64) -> Result<(), ParamError> {
    check(v.is_finite() && v > 0.0, field, v, "a finite number > 0")
}

/// A finite number >= 0.
pub fn non_negative(field: &str, v: f64) -> Result<(), ParamError> {
    check(v.is_finite() && v >= 0.0, field, v, "a finite number >= 0")
}

/// A share in [0, 1].
pub fn share(field: &str, v: f64) -> Result<(), ParamError> {
    check((0.0..=1.0).contains(&v), field, v, "a share in [0, 1]")
}

/// Whether an error is the user's to fix or a failure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorClass {
    /// Bad input: a parameter out of range, a file that cannot be read or
    /// parsed, a missing tool. Exit code 2.
    BadInput,
    /// The simulation failed (it became unstable) or a tool that ran
    /// failed. Exit code 1.
    Failure,
}

impl ErrorClass {
    /// The class of an error chain (`error`, its source, its source's
    /// source, ...): bad input if any link is.
    #[must_use]
    pub fn of_chain<'a>(chain: impl IntoIterator<Item = &'a (dyn Error + 'static)>) -> Self {
        if chain.into_iter().any(is_bad_input) {
            Self::BadInput
        } else {
            Self::Failure
        }
    }

    /// The command line's exit code: 2 for bad input, 1 for a failure.
    #[must_use]
    pub fn exit_code(self) -> u8 {
        match self {
            Self::BadInput => 2,
            Self::Failure => 1,
        }
    }
}

/// Whether `error` (one link of a chain; callers walk the chain, or use
/// [`ErrorClass::of_chain`]) says the input was bad: a parameter out of
/// range, a file that cannot be read or parsed, a missing tool. An
/// unstable simulation or a tool that ran and failed is not bad input.
#[must_use]
pub fn is_bad_input(error: &(dyn Error + 'static)) -> bool {
    if let Some(e) = error.downcast_ref::<RodError>() {
        return !matches!(e, RodError::Unstable { .. });
    }
    if let Some(e) = error.downcast_ref::<WorldError>() {
        return e.is_bad_input();
    }
    if let Some(e) = error.downcast_ref::<RunError>() {
        // `RunError::World` is transparent: its source skips the
        // `WorldError`, so it is looked at here.
        return match e {
            RunError::World(w) => w.is_bad_input(),
            RunError::Folder(f) => matches!(f, FolderError::Manifest { .. }),
            _ => false,
        };
    }
    if let Some(e) = error.downcast_ref::<FolderError>() {
        return matches!(e, FolderError::Manifest { .. });
    }
    if let Some(e) = error.downcast_ref::<ToolError>() {
        return matches!(e, ToolError::Missing { .. });
    }
    error.is::<SceneError>() || error.is::<ParamError>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_param_error_names_its_path_value_and_expectation() {
        let e = share("impact_loss", 2.0).unwrap_err().under("rain");
        assert_eq!(
            e.to_string(),
            "rain.impact_loss = 2: expected a share in [0, 1]"
        );
        assert!(positive("x", f64::NAN).is_err());
        assert!(non_negative("x", 0.0).is_ok());
        assert_eq!(
            ErrorClass::of_chain([&e as &(dyn Error + 'static)]).exit_code(),
            2
        );
    }
}
