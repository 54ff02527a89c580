//! adr: bias-aware joystick remapping.
//!
//! The pipeline, one module a stage: `inflection` (unstable-sample omission), `build` (which runs
//! validation, omission, the bias profile, the reach model per twist bin and assembly, one
//! submodule each), `hull`, `star` and `radial` (the reach geometry), `mapping`
//! and `table` (the map φ and its lookups); at run time `runtime` chains `guard`, the map and
//! `smoothing` (ADR_s: `moving_average`, or `one_euro`, `lowpass`) each tick; `csvnum` parses
//! a recording's numbers. Only `bindings` knows about Python.

pub mod build;
pub mod coverage;
pub mod csvnum;
pub mod guard;
pub mod hull;
pub mod inflection;
pub mod lowpass;
pub mod mapping;
pub mod moving_average;
pub mod one_euro;
pub mod parallel;
pub mod radial;
pub mod runtime;
pub mod saturation;
pub mod smoothing;
pub mod star;
pub mod stats;
pub mod support;
pub mod table;
#[cfg(test)]
mod test_rng;

mod bindings;
