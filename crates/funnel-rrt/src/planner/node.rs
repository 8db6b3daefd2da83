//! A node of a reference path: the RRT's tree nodes, the shortcutter's join points and the
//! assembler's input share it.

use crate::model::Phase;

/// A reference state with its plan time and generator, and the edge that reached it.
#[derive(Clone, Debug)]
pub(crate) struct Node {
    pub state: Vec<f64>,
    pub time: f64,
    /// The node the edge starts from (in the tree; `None` on a path).
    pub parent: Option<usize>,
    pub generator: usize,
    /// The edge from the parent.
    pub phases: Vec<Phase>,
}
