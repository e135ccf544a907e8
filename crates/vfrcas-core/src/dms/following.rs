//! Is the plan flown? In a replay the aircraft flies its recorded path, and a pilot may not
//! follow an advisory: a plan that nobody flies must not be held for hours, its frame fixed,
//! waiting for a return that never comes. The check keeps the heading a follower of the
//! published commands would have: from the ownship's heading when the commands begin, each
//! cycle it turns at the guidance rate published `response_delay_s` earlier, corrected for its
//! own heading: that rate carries the feedback `K (commanded - flown)` on the heading the
//! aircraft flew, so the model turns at it plus `K (flown - model)`, which is the rate a
//! follower on the model's heading would have been given (`K` the guidance gain). A rate
//! follower flies the model; one that steers to the commanded heading, more slowly than the
//! plan (an autopilot's own bank limit, ArduPlane's GUIDED_CHANGE_HEADING), lags it only by
//! its lag, and is not taken for one that does not fly: integrating the published rates alone
//! ran the model past the commanded heading by the feedback meant to bring the slow aircraft
//! round. The model runs across plan revisions, so that a chain of plans each
//! started afresh from an aircraft that flies none of them is still seen. When the ownship's
//! heading is off the model by more than `manoeuvre.not_flown_heading_rad` for
//! `manoeuvre.not_flown_time_s` without a break, the plan is dropped and the traffic is judged
//! afresh from the present state.

use super::manoeuvre::ManoeuvreKind;
use super::{Dms, Guidance, State};
use crate::geometry::wrap_pi;
use crate::traffic::AircraftState;

/// A plan dropped because the ownship did not fly it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotFlown {
    /// What was being flown: a plan, the parallel leg or the track capture.
    pub guidance: Guidance,
    /// The manoeuvre dropped, when it was a plan.
    pub kind: Option<ManoeuvreKind>,
    /// The heading error when it was dropped, rad: the heading less the model follower's, in
    /// (-pi, pi], or for a chain of unflown plans the heading change flown less the change
    /// asked for (unwrapped: it may exceed pi).
    pub heading_error_rad: f64,
    /// How long the heading had been off, s.
    pub for_s: f64,
}

/// The running check.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct FollowCheck {
    /// The model follower's heading, rad, and the time and rate it was last advanced with.
    model: Option<(f64, f64, f64)>,
    /// Since the commands began: the heading change flown and the change the commanded
    /// headings ask for (summed across revisions, a new plan's start not counted), unwrapped,
    /// rad; the last heading flown and the last commanded.
    turned: Option<(f64, f64, f64, f64)>,
    off_since_s: Option<f64>,
    /// The time of the published command looked at last, s.
    last_command_s: Option<f64>,
}

impl FollowCheck {
    /// Takes this cycle in: the ownship's heading, and the command a follower flies now (its
    /// guidance rate, its commanded heading and whether a new plan started with it, published
    /// `response_delay_s` ago; `None` when none is in force). Returns the heading error and how
    /// long it has been off without a break: off the model follower by more than
    /// `tolerance_rad`, or (an aircraft that flies none of a chain of revised plans, each
    /// started afresh from its present heading, so that the model is brought back to it each
    /// time) off the commanded headings' summed changes by more than that while it has turned
    /// less than half of what they asked for.
    pub(super) fn update(
        &mut self,
        t_s: f64,
        heading_rad: f64,
        flown_command: Option<(f64, f64, bool)>,
        (gain_1_s, tolerance_rad): (f64, f64),
    ) -> Option<(f64, f64)> {
        let Some((rate, commanded_rad, started)) = flown_command else {
            self.reset();
            return None;
        };
        let (prev, prev_t, prev_rate) = *self.model.get_or_insert((heading_rad, t_s, rate));
        let dt = t_s - prev_t;
        let model = prev + prev_rate * dt;
        // the rate the model itself would have been given
        let model_rate = rate + gain_1_s * wrap_pi(heading_rad - model);
        self.model = Some((model, t_s, model_rate));
        let (flown, asked, last, last_commanded) =
            self.turned
                .unwrap_or((0.0, 0.0, heading_rad, commanded_rad));
        // the commanded heading's changes, but for its jump to a new plan's start (a plan
        // revised from the aircraft's present heading starts there)
        let asked = match started {
            true => asked,
            false => asked + wrap_pi(commanded_rad - last_commanded),
        };
        let flown = flown + wrap_pi(heading_rad - last);
        self.turned = Some((flown, asked, heading_rad, commanded_rad));
        let e = wrap_pi(heading_rad - model);
        let none_flown = (flown - asked).abs() > tolerance_rad && flown.abs() < 0.5 * asked.abs();
        if e.abs() <= tolerance_rad && !none_flown {
            self.off_since_s = None;
            return None;
        }
        let since = *self.off_since_s.get_or_insert(t_s);
        let error = if e.abs() > tolerance_rad {
            e
        } else {
            flown - asked
        };
        Some((error, t_s - since))
    }

    /// Starts afresh (no command in force, or a plan dropped).
    pub(super) fn reset(&mut self) {
        *self = Self::default();
    }
}

impl Dms {
    /// Drops the plan (or the parallel leg, or the capture) when the ownship has not flown it
    /// for `manoeuvre.not_flown_time_s`: the phase goes back to idle and the original track is
    /// forgotten, so the next judgement starts from the present state (and a live frame
    /// re-anchors on the ownship).
    pub(super) fn drop_unflown(&mut self, t_s: f64, own: &AircraftState) -> Option<NotFlown> {
        let (guidance, kind) = match &self.state {
            State::Avoiding(a) | State::Returning(a) => (Guidance::Plan, Some(a.plan.kind)),
            State::AwaitingReturn => (Guidance::Parallel, None),
            State::Capturing => (Guidance::Capture, None),
            State::Idle | State::Holding => {
                self.follow.reset();
                return None;
            }
        };
        let delay = self.cfg.ownship.response_delay_s;
        let started = match (self.published).started_flown(self.follow.last_command_s, t_s, delay) {
            Some((started, at)) => {
                self.follow.last_command_s = Some(at);
                started
            }
            None => false,
        };
        let flown =
            (self.published.flown(t_s, delay)).map(|(rate, heading)| (rate, heading, started));
        let m = &self.cfg.manoeuvre;
        let gain = super::guidance::heading_gain_1_s(m.heading_gain_1_s, delay);
        let (error, off_s) = self.follow.update(
            t_s,
            own.heading_rad(),
            flown,
            (gain, m.not_flown_heading_rad),
        )?;
        if off_s < m.not_flown_time_s {
            return None;
        }
        self.state = State::Idle;
        self.track = None;
        self.follow.reset();
        // the dropped plan's commands are not what a new plan's follower will fly
        self.published = super::guidance::PublishedRates::default();
        Some(NotFlown {
            guidance,
            kind,
            heading_error_rad: error,
            for_s: off_s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_model_follows_the_rates_and_only_an_unbroken_error_counts() {
        let mut c = FollowCheck::default();
        // a follower that turns at the published 0.1 rad/s: no error
        for k in 0..100 {
            let t = k as f64 * 0.2;
            assert_eq!(
                c.update(t, 0.1 * t, Some((0.1, 0.1 * t, k == 0)), (0.5, 0.6)),
                None,
                "{t}"
            );
        }
        // one that stays on 0 while 0.1 rad/s is published: off from 6 s on
        let mut c = FollowCheck::default();
        let mut first_off = None;
        for k in 0..100 {
            let t = k as f64 * 0.2;
            if let Some((e, for_s)) = c.update(t, 0.0, Some((0.1, 0.1 * t, k == 0)), (0.0, 0.6)) {
                let t0 = *first_off.get_or_insert(t);
                assert!(e < -0.6 && (for_s - (t - t0)).abs() < 1e-9);
            }
        }
        // off once the heading asked for is 0.6 rad away: 6 s (the commanded headings), 6.2 s
        // (the model, a cycle behind)
        let first = first_off.unwrap();
        assert!((6.0 - 1e-9..=6.2 + 1e-9).contains(&first), "{first}");
        // no command: the model starts again from the heading flown
        assert_eq!(c.update(30.0, 2.0, None, (0.5, 0.6)), None);
        assert_eq!(
            c.update(30.2, 2.0, Some((0.0, 2.0, true)), (0.5, 0.6)),
            None
        );
    }
}
