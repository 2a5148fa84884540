//! Benchmarks: problems with known answers, timed. The command line's
//! `rainbough bench ...` prints what these functions return.

pub mod rain;
pub mod rod;
pub mod speed;
