//! One module per subcommand.

pub mod check_plan;
pub mod demo;
pub mod dwell;
pub mod model;
pub mod plan;
pub mod reproduce;
pub mod reproduce_args;
pub mod reproduce_library;
pub mod reproduce_planning;
pub mod show;
pub mod synth;
pub mod verify;

/// The system's frame in words (position, heading, convention, declared or recognised), or
/// why it has none, for `funnel synth` and `funnel show`.
pub(crate) fn frame_text(system: &funnel_core::System) -> String {
    match (system.frame(), system.frame_error()) {
        (Some(f), _) => f.describe(&system.states),
        (None, Some(why)) => format!("none ({why})"),
        (None, None) => "none".into(),
    }
}
