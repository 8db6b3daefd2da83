//! One module per subcommand.

pub(crate) mod check;
pub(crate) mod check_plan;
pub(crate) mod demo;
pub(crate) mod dwell;
pub(crate) mod model;
pub(crate) mod plan;
pub(crate) mod prove;
pub(crate) mod reproduce;
pub(crate) mod reproduce_args;
pub(crate) mod reproduce_library;
pub(crate) mod reproduce_planning;
pub(crate) mod show;
pub(crate) mod synth;
pub(crate) mod verify;

/// The system's frame in words (position, heading, convention, declared or recognised), or
/// why it has none, for `funnel synth` and `funnel show`.
pub(crate) fn frame_text(system: &funnel_core::System) -> String {
    match (system.frame(), system.frame_error()) {
        (Some(f), _) => f.describe(&system.states),
        (None, Some(why)) => format!("none ({why})"),
        (None, None) => "none".into(),
    }
}
