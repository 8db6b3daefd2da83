//! Which state is a reference's height: the third position state of its frame.

use funnel_core::System;

/// The third position state of `system`'s frame (the height a 3D scene's `z` is), or `None`
/// for a system whose position is planar. The frame is recognised or declared once for the
/// system (`funnel_core::Frame`): a third translation-free state named like `z`, or the third
/// state of a declared position.
pub(crate) fn height_state(system: &System) -> Option<usize> {
    system.frame().and_then(|f| f.position.get(2).copied())
}
