//! What one solve is asked for: the optimiser's options, the rule on switch steps, a schedule
//! (the generator sequence and its switch steps) and the side an obstacle is passed on.

/// Options of the trajectory optimiser.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajoptOptions {
    /// The step `h`, seconds.
    pub dt: f64,
    /// The number of steps `N`; default: the first `N` with `N h` in the goal's time range.
    pub steps: Option<usize>,
    /// Rules on the switch steps.
    pub switch_rule: SwitchRule,
    /// Spacing of the coarse grid of switch steps in the search; default `max(1, N/20)`.
    pub coarse_stride: Option<usize>,
}

impl Default for TrajoptOptions {
    fn default() -> Self {
        Self { dt: 0.05, steps: None, switch_rule: SwitchRule::default(), coarse_stride: None }
    }
}

/// Constraints between switch steps: the hook where the rule for switching back (a dwell time
/// in the new generator before the next switch) is imposed. Today: consecutive switch steps
/// (and the first one, counted from the start) at least `min_dwell_steps` apart.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SwitchRule {
    /// The least number of steps between two switches, `D` (0: no constraint).
    pub min_dwell_steps: usize,
}

impl SwitchRule {
    /// Whether the switch steps of a schedule over `n_steps` steps obey the rule; why not.
    pub fn admits(&self, switch_steps: &[usize], n_steps: usize) -> Result<(), String> {
        let mut prev = 0;
        for (j, &s) in switch_steps.iter().enumerate() {
            if s == 0 || s >= n_steps || (j > 0 && s <= prev) {
                return Err(format!(
                    "switch steps {switch_steps:?} must be increasing and inside 1..{n_steps} (a stretch has at least one step)"
                ));
            }
            if j > 0 && s - prev < self.min_dwell_steps {
                return Err(format!(
                    "switch steps {prev} and {s} are {} steps apart; the rule asks for at least {}",
                    s - prev,
                    self.min_dwell_steps
                ));
            }
            prev = s;
        }
        Ok(())
    }
}

/// A schedule: which generators, in order, and the steps where each stretch after the first
/// begins.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Schedule {
    /// Generator indices, in order (no two consecutive equal).
    pub sequence: Vec<usize>,
    /// `sequence.len() − 1` increasing switch steps in `1..N`.
    pub switch_steps: Vec<usize>,
}

/// The side of an obstacle the funnel passes on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Above its `y` range.
    Above,
    /// Below its `y` range.
    Below,
}
