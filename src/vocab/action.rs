//! What a policy's 9 action numbers command: the action modes, as the language, the plan
//! and the checker's model name them. The simulator (`sim::action`) maps each to joint
//! targets; the mode itself is a word of the plan, so it lives here and the plan carries no
//! simulator type.

use serde::{Deserialize, Serialize};

/// How an action maps to joint targets (`sim::action` has the mappings).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// Absolute joint targets over the action range (the benchmark's mode).
    #[default]
    JointPositions,
    JointDeltas,
    TipPositions,
    TipDeltas,
}

/// Default largest joint-target change per second in `joint_deltas` (rad/s).
pub const JOINT_DELTA_RATE: f64 = 3.0;
/// Default largest fingertip-target change per second and axis in `tip_deltas` (m/s).
pub const TIP_SPEED: f64 = 0.5;

impl ActionMode {
    pub const ALL: [ActionMode; 4] = [
        ActionMode::JointPositions,
        ActionMode::JointDeltas,
        ActionMode::TipPositions,
        ActionMode::TipDeltas,
    ];

    /// The names of [`ActionMode::ALL`], in order.
    pub const NAMES: [&'static str; 4] = [
        ActionMode::ALL[0].as_str(),
        ActionMode::ALL[1].as_str(),
        ActionMode::ALL[2].as_str(),
        ActionMode::ALL[3].as_str(),
    ];

    /// The name as the language and the plan write it.
    pub const fn as_str(self) -> &'static str {
        match self {
            ActionMode::JointPositions => "joint_positions",
            ActionMode::JointDeltas => "joint_deltas",
            ActionMode::TipPositions => "tip_positions",
            ActionMode::TipDeltas => "tip_deltas",
        }
    }

    pub fn from_name(name: &str) -> Option<ActionMode> {
        ActionMode::ALL.into_iter().find(|m| m.as_str() == name)
    }

    pub fn is_default(&self) -> bool {
        *self == ActionMode::JointPositions
    }

    /// Whether the mode commands changes (and so has a rate).
    pub fn is_delta(self) -> bool {
        matches!(self, ActionMode::JointDeltas | ActionMode::TipDeltas)
    }

    /// The default rate of a delta mode: rad/s for `joint_deltas`, m/s for `tip_deltas`.
    pub fn default_rate(self) -> Option<f64> {
        match self {
            ActionMode::JointDeltas => Some(JOINT_DELTA_RATE),
            ActionMode::TipDeltas => Some(TIP_SPEED),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in ActionMode::ALL {
            assert_eq!(ActionMode::from_name(m.as_str()), Some(m));
        }
        assert_eq!(ActionMode::from_name("joint"), None);
        assert_eq!(ActionMode::NAMES, ActionMode::ALL.map(ActionMode::as_str));
    }
}
