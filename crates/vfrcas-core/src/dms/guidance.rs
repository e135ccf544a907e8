//! The guidance rate `commanded_heading_rate_rad_s` for an ownship that flies the published
//! commands after a known response delay `tau` (a remote pilot, an autopilot behind a lagging
//! link).
//!
//! Fed back on the heading now, `r = psi_dot_plan + K wrap_pi(psi_plan - psi)`, a follower
//! that flies `r` after `tau` closes the heading loop through that delay: the open loop from
//! the heading error to the heading is
//!
//! ```text
//! L(s) = K e^(-tau s) / s
//! ```
//!
//! Its gain crosses 1 at `omega_c = K`, where the phase is `-pi/2 - K tau`: the phase margin is
//! `PM = pi/2 - K tau`, and the loop is unstable for `K tau > pi/2`. The default `K = 0.5 1/s`
//! behind 5 s gives `K tau = 2.5 > pi/2`: the heading swings with a growing amplitude.
//!
//! So the feedback is on the heading the follower will have when the command reaches it (a
//! Smith predictor): the heading now plus what it has still to fly of the rates published over
//! the last `tau` ([`PublishedRates::pending_rad`]),
//!
//! ```text
//! r = psi_dot_plan + K_0 wrap_pi(psi_plan - (psi + integral of r over [t - tau, t]))
//! ```
//!
//! For a follower that flies the rates the prediction is exact, the delay is outside the loop
//! (`L(s) = K_0 / s`), and the nominal gain `K_0` (`manoeuvre.heading_gain_1_s`) holds behind
//! any delay. What the prediction misses (the bank lag's shortfall on a short turn) is seen in
//! the heading and corrected `tau` later. A plan started behind a delay starts from the
//! predicted heading, and the verification flies the pending rates
//! ([`PublishedRates::pipeline`]) before any new plan. The plan's own rate and heading
//! (`plan_heading_rate_rad_s`, `commanded_heading_rad`) are published unchanged, so a follower
//! that steers to the heading itself is not affected.
//!
//! The not-flown check (dms/following.rs) models a follower whose own heading error is fed
//! back through the delay; it corrects its model at the capped gain `min(K_0, 1 / (4 tau))`
//! ([`heading_gain_1_s`]), which keeps `K tau <= 1/4`: a phase margin of at least
//! `pi/2 - 1/4` = 75.7 deg.

use super::manoeuvre::Segment;

/// The track capture's look-ahead for a follower `response_delay_s` behind, s. The capture
/// heading `track - atan(e / (V t_L))` closes a second loop through the cross-track error `e`,
/// which the predictor does not predict: `e` answers the heading flown, `tau` after the
/// command, `L(s) = e^(-tau s) (t_L s + 1) / (t_L s^2)` times the heading loop. Its phase
/// margin is about `atan(omega t_L) - omega tau`, negative whenever `tau > t_L`, so the
/// look-ahead grows with the delay: `t_L = max(t_L0, 8 tau)`, the nominal `t_L0` (8 s) without
/// a delay.
pub(super) fn capture_lookahead_s(nominal_s: f64, response_delay_s: f64) -> f64 {
    nominal_s.max(8.0 * response_delay_s.max(0.0))
}

/// Largest `K tau`, the loop's phase lag at crossover, rad (phase margin `pi/2 - 1/4`).
pub(super) const MAX_GAIN_DELAY_PRODUCT: f64 = 0.25;

/// The gain of a heading loop closed through a delay `response_delay_s`, 1/s:
/// `min(nominal_gain_1_s, 1 / (4 tau))`, the nominal gain without a delay (the not-flown
/// check's model follower).
pub(super) fn heading_gain_1_s(nominal_gain_1_s: f64, response_delay_s: f64) -> f64 {
    if response_delay_s > 0.0 {
        nominal_gain_1_s.min(MAX_GAIN_DELAY_PRODUCT / response_delay_s)
    } else {
        nominal_gain_1_s
    }
}

/// The guidance rates published over the last response delay: what a rate follower `tau`
/// behind has still to fly. Its heading when the command published now takes effect is the
/// heading now plus the integral of these rates over the last `tau` (each held until the next
/// cycle's). Every phase's feedback compares its heading with that predicted heading (the
/// Smith predictor of the module's doc), so that it can use the nominal gain behind any delay:
/// a large heading error is turned out at the usable rate, not at the capped gain's
/// `1 / (4 tau)` (a 50 s time constant behind 12.5 s).
#[derive(Clone, Debug, Default)]
pub(super) struct PublishedRates {
    /// What each cycle published, oldest first.
    rates: std::collections::VecDeque<Published>,
}

/// One cycle's published command.
#[derive(Clone, Copy, Debug)]
struct Published {
    /// The cycle time, s.
    t_s: f64,
    /// The guidance rate (0 without a command), rad/s.
    rate_rad_s: f64,
    /// The commanded heading (`None`: no command), rad.
    heading_rad: Option<f64>,
    /// A new plan started with this command (its heading starts afresh from the aircraft's).
    started: bool,
}

impl PublishedRates {
    /// Records the rate published at `t_s` (0 without a command) and the commanded heading
    /// published with it, keeping what lies within `delay_s` of it.
    pub(super) fn push_command(
        &mut self,
        t_s: f64,
        (rate_rad_s, started): (f64, bool),
        heading_rad: Option<f64>,
        delay_s: f64,
    ) {
        self.rates.push_back(Published {
            t_s,
            rate_rad_s,
            heading_rad,
            started,
        });
        // the oldest entry still in the window starts at or before `t_s - delay_s`
        while self.rates.len() > 1 && self.rates[1].t_s <= t_s - delay_s {
            self.rates.pop_front();
        }
    }

    /// The command that a follower `delay_s` behind flies at `t_s` (before this cycle's
    /// command is recorded): the rate and commanded heading published at `t_s - delay_s`, or
    /// the last ones without a delay. `None` when no command was in force then.
    pub(super) fn flown(&self, t_s: f64, delay_s: f64) -> Option<(f64, f64)> {
        let from = t_s - delay_s.max(0.0);
        let p = self.rates.iter().rev().find(|p| p.t_s <= from)?;
        p.heading_rad.map(|h| (p.rate_rad_s, h))
    }

    /// Whether one of the commands published after `after_s` (the time of the command looked
    /// at last), up to the one a follower `delay_s` behind flies at `t_s`, started a new plan
    /// (cycles may be irregular: every command in between counts), and that command's time;
    /// `None` when none is in force at `t_s`.
    pub(super) fn started_flown(
        &self,
        after_s: Option<f64>,
        t_s: f64,
        delay_s: f64,
    ) -> Option<(bool, f64)> {
        let to = t_s - delay_s.max(0.0);
        let p = self.rates.iter().rev().find(|p| p.t_s <= to)?;
        p.heading_rad?;
        let started = self
            .rates
            .iter()
            .filter(|q| q.t_s <= p.t_s && after_s.is_none_or(|a| q.t_s > a))
            .any(|q| q.started);
        Some((started, p.t_s))
    }

    /// The heading change a follower `delay_s` behind has still to fly at `t_s` (before this
    /// cycle's command is recorded), rad.
    pub(super) fn pending_rad(&self, t_s: f64, delay_s: f64) -> f64 {
        if delay_s <= 0.0 {
            return 0.0;
        }
        self.integral_rad(t_s - delay_s, t_s, t_s)
    }

    /// The published rates integrated over `[from_s, to_s]`, each held until the next one's
    /// time (the last until `t_s`), rad.
    fn integral_rad(&self, from_s: f64, to_s: f64, t_s: f64) -> f64 {
        let mut sum = 0.0;
        for (k, p) in self.rates.iter().enumerate() {
            let end = self.rates.get(k + 1).map_or(t_s, |e| e.t_s).min(to_s);
            let start = p.t_s.max(from_s);
            if end > start {
                sum += p.rate_rad_s * (end - start);
            }
        }
        sum
    }

    /// What a rate follower `delay_s` behind flies over the next `delay_s` from `t_s` (before
    /// this cycle's command is recorded): the rates published from `t_s - delay_s` up to
    /// `until_s` (at most `t_s`), in pieces of at most [`PIPELINE_PIECE_S`] at each piece's
    /// mean rate (the heading at each piece's end is exact), neighbours of one rate merged,
    /// straight where nothing was published yet. Written to `out` (cleared first); empty
    /// without a delay.
    pub(super) fn pipeline(&self, t_s: f64, delay_s: f64, until_s: f64, out: &mut Vec<Segment>) {
        out.clear();
        if delay_s <= 0.0 {
            return;
        }
        let from = t_s - delay_s;
        let to = until_s.min(t_s);
        let mut a = from;
        while a < to - 1e-9 {
            let b = (a + PIPELINE_PIECE_S).min(to);
            let rate = self.integral_rad(a, b, t_s) / (b - a);
            match out.last_mut() {
                Some(s) if (s.heading_rate_rad_s - rate).abs() < 1e-9 => {
                    s.duration_s += b - a;
                    s.cap_s = s.duration_s;
                }
                _ => out.push(Segment::timed(rate, b - a)),
            }
            a = b;
        }
    }
}

/// The longest piece of [`PublishedRates::pipeline`], s.
pub(super) const PIPELINE_PIECE_S: f64 = 2.0;

#[cfg(test)]
mod tests {
    use super::*;

    /// A follower that flies each published rate `tau` later, held for its cycle: from now to
    /// `tau` ahead it flies the rates published over the last `tau`, so its heading then is
    /// the heading now plus the pending change; with an irregular cycle the pending change
    /// still counts each rate for the time it is held.
    #[test]
    fn the_pending_change_is_what_the_follower_still_flies() {
        let (tau, dt): (f64, f64) = (5.0, 0.2);
        let lag = (tau / dt).round() as usize;
        let rate_at = |k: usize| {
            if (20..60).contains(&k) {
                0.1
            } else {
                -0.03 * (k % 3) as f64
            }
        };
        let mut p = PublishedRates::default();
        let mut follower_psi = vec![0.0];
        for k in 0..200 {
            let t = k as f64 * dt;
            // from step k to k + 1 the follower flies the rate published at step k - lag
            let flown = if k >= lag { rate_at(k - lag) } else { 0.0 };
            follower_psi.push(follower_psi[k] + flown * dt);
            if k >= lag && k + lag < 200 {
                let pending = p.pending_rad(t, tau);
                // simulate on to k + lag with what is published already
                let mut psi = follower_psi[k];
                for j in k..k + lag {
                    psi += rate_at(j - lag) * dt;
                }
                let ahead = psi - follower_psi[k];
                assert!(
                    (pending - ahead).abs() < 1e-9,
                    "step {k}: {pending} vs {ahead}"
                );
            }
            p.push_command(t, (rate_at(k), false), Some(0.0), tau);
        }
        assert!(p.rates.len() <= lag + 2, "kept {}", p.rates.len());
        assert_eq!(p.pending_rad(10.0, 0.0), 0.0);
        // a rate held over a long cycle counts for the part of it inside the window
        let mut q = PublishedRates::default();
        q.push_command(0.0, (0.2, true), Some(1.0), 5.0);
        q.push_command(4.0, (0.0, false), None, 5.0);
        assert!((q.pending_rad(6.0, 5.0) - 0.2 * 3.0).abs() < 1e-12);
        // the heading flown 5 s behind at 6 s is the one published at 1 s, in force from 0 s
        assert_eq!(q.flown(6.0, 5.0), Some((0.2, 1.0)));
        assert_eq!(q.started_flown(None, 6.0, 5.0), Some((true, 0.0)));
        assert_eq!(q.started_flown(Some(0.0), 6.0, 5.0), Some((false, 0.0)));
        assert_eq!(q.flown(9.5, 5.0), None);
    }

    /// The pipeline is what the follower flies next: flown by a follower that turns at each
    /// published rate `tau` later, its pieces put the heading where that follower's is at
    /// every piece's end, straight where nothing was published, and it ends at a plan's start.
    #[test]
    fn the_pipeline_is_the_next_delay_of_the_follower() {
        let (tau, dt): (f64, f64) = (5.0, 0.2);
        let lag = (tau / dt).round() as usize;
        let rate_at = |k: usize| match k {
            0..=9 => 0.0,
            10..=19 => 0.3,
            _ => -0.05 * (k % 4) as f64,
        };
        let mut p = PublishedRates::default();
        let mut out = Vec::new();
        for k in 0..60 {
            let t = k as f64 * dt;
            p.pipeline(t, tau, t, &mut out);
            let total: f64 = out.iter().map(|s| s.duration_s).sum();
            assert!((total - tau).abs() < 1e-9, "step {k}: {total}");
            // the follower from now: at step k + j it flies the rate of step k + j - lag
            let mut psi = 0.0;
            let mut elapsed = 0.0;
            let mut j: usize = 0;
            for s in &out {
                elapsed += s.duration_s;
                while (j as f64) * dt < elapsed - 1e-9 {
                    psi += (k + j).checked_sub(lag).map_or(0.0, rate_at) * dt;
                    j += 1;
                }
                let piece: f64 = out
                    .iter()
                    .take_while(|q| !std::ptr::eq(*q, s))
                    .chain(std::iter::once(s))
                    .map(|q| q.heading_rate_rad_s * q.duration_s)
                    .sum();
                assert!((piece - psi).abs() < 1e-9, "step {k}: {piece} vs {psi}");
            }
            assert!((p.pending_rad(t, tau) - psi).abs() < 1e-9);
            p.push_command(t, (rate_at(k), false), Some(0.0), tau);
        }
        // cut at a plan's start: only what was published before it
        p.pipeline(12.0, tau, 9.0, &mut out);
        let total: f64 = out.iter().map(|s| s.duration_s).sum();
        assert!((total - 2.0).abs() < 1e-9, "{total}");
        // no delay, no pipeline
        p.pipeline(12.0, 0.0, 12.0, &mut out);
        assert!(out.is_empty());
    }

    /// The closed loop `e' = -K e(t - tau)` flown by Euler at a fine step from a unit heading
    /// error: the largest |e| after `after_s` (no test of the formula itself: the loop is
    /// simulated).
    fn residual_error(k: f64, tau: f64, after_s: f64, t_end: f64) -> f64 {
        let dt = tau.max(0.1) / 200.0;
        let lag = (tau / dt).round() as usize;
        let mut hist = vec![1.0; lag + 1];
        let mut worst: f64 = 0.0;
        let n = (t_end / dt) as usize;
        for i in 0..n {
            let e = *hist.last().unwrap();
            let delayed = hist[hist.len() - 1 - lag];
            hist.push(e - k * delayed * dt);
            if i as f64 * dt >= after_s {
                worst = worst.max(e.abs());
            }
        }
        worst
    }

    #[test]
    fn the_capped_gain_settles_a_delayed_loop_that_the_nominal_gain_does_not() {
        for tau in [1.0, 5.0, 12.5] {
            let k = heading_gain_1_s(0.5, tau);
            assert!(k <= 0.5 && k > 0.0);
            // settles: after 12 time constants of the capped loop the error is below 1e-3
            let settle = 12.0 / k;
            let e = residual_error(k, tau, settle, settle + 4.0 * tau);
            assert!(e < 1e-3, "tau {tau}: K {k} leaves {e}");
            // and without an undershoot worth the name (75 deg of phase margin)
            let min = {
                let dt = tau / 200.0;
                let lag = (tau / dt).round() as usize;
                let mut hist = vec![1.0; lag + 1];
                let mut lo: f64 = 1.0;
                for _ in 0..((settle / dt) as usize) {
                    let e = *hist.last().unwrap();
                    let next = e - k * hist[hist.len() - 1 - lag] * dt;
                    lo = lo.min(next);
                    hist.push(next);
                }
                lo
            };
            assert!(min > -0.05, "tau {tau}: undershoot {min}");
        }
        // the nominal gain behind 5 s: the error grows
        assert!(residual_error(0.5, 5.0, 100.0, 150.0) > 10.0);
        // no delay: the nominal gain
        assert_eq!(heading_gain_1_s(0.5, 0.0), 0.5);
        assert_eq!(heading_gain_1_s(0.1, 1.0), 0.1);
    }
}
