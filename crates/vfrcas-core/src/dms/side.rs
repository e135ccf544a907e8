//! A side of the ownship, in place of a sign: the side of a turn, of a beam.

use super::advise::Ra;
use serde::{Deserialize, Serialize};

/// A side of the ownship: the side of a turn, of a beam.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// To the left (a left turn, 9 o'clock).
    Left,
    /// To the right (a right turn, 3 o'clock).
    Right,
}

impl Side {
    /// The side of a sign: positive right, negative left, `None` for 0.
    pub fn from_sign(sign: i8) -> Option<Side> {
        match sign.signum() {
            1 => Some(Side::Right),
            -1 => Some(Side::Left),
            _ => None,
        }
    }

    /// The side an advisory turns to, `None` when it does not turn.
    pub fn of(ra: Ra) -> Option<Side> {
        Side::from_sign(ra.turn_sign())
    }

    /// +1 right, -1 left.
    pub fn sign(self) -> i8 {
        match self {
            Side::Left => -1,
            Side::Right => 1,
        }
    }

    /// +1.0 right, -1.0 left.
    pub fn factor(self) -> f64 {
        f64::from(self.sign())
    }
}
