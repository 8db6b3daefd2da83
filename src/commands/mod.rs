//! One module per subcommand.

pub mod demo;
pub mod model;
pub mod synth;
pub mod verify;
