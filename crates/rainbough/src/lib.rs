//! rainbough: rain on tree branches.
//!
//! The library holds all physics, I/O and rendering; the `rainbough`
//! command is a thin layer over it. Start with [`rod`], the extended
//! three-prism spring model (ETPSM) of branches and petioles, and
//! [`bench`], the validation benchmarks that hold it to beam theory.

#![warn(missing_docs)]

pub mod bench;
pub mod rod;
