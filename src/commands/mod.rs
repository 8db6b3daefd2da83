//! One module per subcommand.

pub mod demo;
pub mod model;
pub mod reproduce;
pub mod synth;
pub mod verify;
