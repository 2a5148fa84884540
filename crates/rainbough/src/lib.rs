//! rainbough: rain on tree branches.
//!
//! The library holds all physics, I/O and rendering; the `rainbough`
//! command is a thin layer over it. Start with [`rod`], the extended
//! three-prism spring model (ETPSM) of branches and petioles, and
//! [`bench`](mod@bench), the validation benchmarks that hold it to beam theory.

#![warn(missing_docs)]
// Numeric kernels walk several parallel arrays (structures of arrays) by
// index; iterator chains over zipped slices would read worse.
#![allow(clippy::needless_range_loop)]

pub mod bench;
pub mod collide;
pub mod error;
pub mod export;
pub mod files;
pub mod leaf;
pub mod mesh;
pub mod names;
pub mod param;
pub mod probe;
pub mod rain;
pub mod render;
pub mod rod;
pub mod run;
pub mod scene;
mod serde_array;
pub mod skeleton;
pub mod water;
pub mod world;
