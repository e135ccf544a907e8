//! What the DMS commands each cycle: the guidance an autopilot or a pilot follows.

use serde::{Deserialize, Serialize};

/// What the manoeuvre in progress commands this cycle (its plan is [`Dms::plan`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Which segment of the plan is flown (0-based).
    pub segment: usize,
    /// The plan's heading rate now (its feed-forward), rad/s, positive right.
    pub heading_rate_rad_s: f64,
    /// The guidance rate for an autopilot that follows a heading rate: the plan's rate plus
    /// `heading_gain_1_s` times the heading error, within the maximum rate (eq. 4), rad/s.
    pub guidance_rate_rad_s: f64,
    /// The heading the plan says the aircraft should have now, rad in `[0, 2 pi)`.
    pub heading_rad: f64,
    /// Time since the plan started, s.
    pub elapsed_s: f64,
    /// The plan started this cycle.
    pub started: bool,
    /// The original track's heading, rad.
    pub track_heading_rad: f64,
    /// Cross-track distance from the original track, m, positive to the right.
    pub cross_track_m: f64,
    /// What the command is: a plan's segment, the parallel hold before the return, or the
    /// capture of the original track after it.
    pub guidance: Guidance,
}

impl Command {
    /// A command with no plan behind it (the parallel hold or the track capture): hold
    /// `heading_rad`, turning at `guidance_rate_rad_s` towards it.
    pub(super) fn steady(
        guidance: Guidance,
        heading_rad: f64,
        guidance_rate_rad_s: f64,
        track_heading_rad: f64,
        cross_track_m: f64,
    ) -> Self {
        Self {
            segment: 0,
            heading_rate_rad_s: 0.0,
            guidance_rate_rad_s,
            heading_rad: crate::geometry::wrap_two_pi(heading_rad),
            elapsed_s: 0.0,
            started: false,
            track_heading_rad,
            cross_track_m,
            guidance,
        }
    }
}

/// The phases of the guidance a [`Command`] gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Guidance {
    /// A segment of the plan in [`Dms::plan`].
    Plan,
    /// The avoidance manoeuvre has ended; a heading parallel to the original track is held
    /// until the return is clear of traffic.
    Parallel,
    /// The return has ended; the original track is captured (heading
    /// `track - atan(e / (V t_L))`, `t_L` = 8 s) until within the return tolerance and aligned,
    /// so that an autopilot that only follows the commands ends on the track.
    Capture,
}
