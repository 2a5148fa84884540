//! Which errors are the user's to fix ([`ErrorClass`]): the command line
//! maps them to its exit codes, bad input (2) or a failure of the
//! simulation or a tool (1). The parameter error that every subsystem
//! reports is [`ParamError`], in [`crate::param`]; this module sits above
//! the subsystems (it knows their error types) and nothing in the library
//! depends on it.

use std::error::Error;

pub use crate::param::ParamError;
use crate::render::tools::ToolError;
use crate::rod::RodError;
use crate::run::RunError;
use crate::run::folder::FolderError;
use crate::scene::SceneError;
use crate::world::WorldError;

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
    fn a_param_error_is_bad_input() {
        let e = crate::param::share("impact_loss", 2.0).unwrap_err();
        assert_eq!(
            ErrorClass::of_chain([&e as &(dyn Error + 'static)]).exit_code(),
            2
        );
    }
}
