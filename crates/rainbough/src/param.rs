//! The one parameter error of the library ([`ParamError`]: a field path,
//! the value and what was expected) with the small checks that every
//! `*Params::validate` builds on. It depends on nothing else in the crate,
//! so every subsystem can use it.

use std::fmt::Display;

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
    }
}
