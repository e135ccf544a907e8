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
//! the last `tau` ([`PublishedRates::pending_rad`]), with `psi_m` the heading of a model of
//! the follower fed with the published rates,
//!
//! ```text
//! r = psi_dot_plan + K_0 wrap_pi(psi_plan - (psi + psi_m(t) - psi_m(t - tau)))
//! ```
//!
//! The integral is the one the follower's roll response makes of the rates: a model follower
//! with the configured bank lag and roll-rate limit flies the published rates, and the
//! prediction is its heading change over the last `tau` (a short turn is flown short by the
//! bank lag; the pure integral would call it done and its shortfall would be corrected only
//! `tau` later). For a follower like the model the prediction is exact, the delay is outside
//! the loop (`L(s) = K_0 / s`), and the nominal gain `K_0` (`manoeuvre.heading_gain_1_s`)
//! holds behind any delay; what the model misses is seen in the heading and corrected `tau`
//! later. A plan started behind a delay starts from the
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
use crate::aircraft::{bank_for_heading_rate_rad, heading_rate_rad_s, AircraftLimits, BankLag};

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
/// heading now plus the heading change that these commands still make (each held until the
/// next cycle's). Every phase's feedback compares its heading with that predicted heading (the
/// Smith predictor of the module's doc), so that it can use the nominal gain behind any delay:
/// a large heading error is turned out at the usable rate, not at the capped gain's
/// `1 / (4 tau)` (a 50 s time constant behind 12.5 s).
///
/// The heading change is the one the follower's roll response makes of the commands, not
/// their integral: each rate is flown by a model of the follower (the configured
/// `ownship.limits`: the bank for the rate, eq. 4 inverted, within the usable bank, reached
/// through the first-order lag and the roll-rate limit of [`crate::aircraft::bank_step`],
/// then eq. 4 at that bank), fed with the commands as published. A short turn (a revision of
/// 20 degrees at 23 deg/s is a 1 s pulse) is flown short by the bank lag: the pure integral would call it done,
/// and the shortfall would be corrected a delay later. The model's heading at the start of
/// every cycle is kept with its command; between two it is interpolated linearly.
#[derive(Clone, Debug, Default)]
pub(super) struct PublishedRates {
    /// What each cycle published, oldest first.
    rates: std::collections::VecDeque<Published>,
    /// The follower's limits (the last ones published with).
    limits: AircraftLimits,
    /// The model follower held from the last command until a time (`held` of it), kept for
    /// the cycle: the pipeline, the feedback and the next record all ask for it at the cycle's
    /// time. Cleared with every record.
    last_held: std::cell::Cell<Option<(f64, Roll)>>,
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
    /// The model follower at `t_s` (before this command acts): its bank and its heading, rad
    /// (the heading counted from the first command kept, continuous).
    model: Roll,
    /// The speed the turn is flown at, m/s.
    speed_m_s: f64,
}

/// The model follower's bank and heading, rad.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Roll {
    bank_rad: f64,
    heading_rad: f64,
}

/// Longest step of the model follower, s.
const MODEL_STEP_S: f64 = 0.05;

/// The model follower's roll is flown step by step for at most this long after a command; it
/// has settled by then (a bank lag of 0.3 s, a full bank reversal at 0.7 rad/s in 3 s) and
/// turns at its last rate after it, s.
const MODEL_SETTLE_S: f64 = 6.0;

/// The model follower from `from` after `dt_s` of the guidance rate `rate_rad_s` at
/// `speed_m_s`: the bank for the rate within the usable bank (eq. 4 inverted, eq. 6), reached
/// by [`crate::aircraft::bank_step`] (one [`BankLag`] for the equal steps), and the heading
/// rate of eq. 4 at the step's mean of its two banks' rates.
fn fly_rate(
    limits: &AircraftLimits,
    speed_m_s: f64,
    from: Roll,
    rate_rad_s: f64,
    dt_s: f64,
) -> Roll {
    if dt_s <= 0.0 {
        return from;
    }
    let usable = limits.usable_bank_rad(speed_m_s);
    let bank_cmd = bank_for_heading_rate_rad(speed_m_s, rate_rad_s).clamp(-usable, usable);
    let turn = |bank: f64| {
        if speed_m_s > 0.1 {
            heading_rate_rad_s(speed_m_s, bank)
        } else {
            0.0
        }
    };
    let stepped = dt_s.min(MODEL_SETTLE_S);
    let n = (stepped / MODEL_STEP_S).ceil().max(1.0);
    let h = stepped / n;
    let lag = BankLag::new(limits, h);
    let mut r = from;
    let mut rate = turn(r.bank_rad);
    for _ in 0..n as usize {
        let bank = lag.step(r.bank_rad, bank_cmd);
        // settled on the command (no command at all, most cycles): the same bank turns at the
        // same rate, without eq. 4's tangent again
        let after = if bank == r.bank_rad { rate } else { turn(bank) };
        r.bank_rad = bank;
        r.heading_rad += 0.5 * (rate + after) * h;
        rate = after;
    }
    r.heading_rad += rate * (dt_s - stepped);
    r
}

impl PublishedRates {
    /// Records the rate published at `t_s` (0 without a command) and the commanded heading
    /// published with it, for a follower with `limits` that turns at `speed_m_s`, keeping what
    /// lies within `delay_s` of it.
    pub(super) fn push_command(
        &mut self,
        t_s: f64,
        (rate_rad_s, started): (f64, bool),
        heading_rad: Option<f64>,
        (limits, speed_m_s): (&AircraftLimits, f64),
        delay_s: f64,
    ) {
        let model = self
            .rates
            .back()
            .map_or(Roll::default(), |p| self.held_last(p, t_s));
        self.last_held.set(None);
        if self.limits != *limits {
            self.limits = limits.clone();
        }
        self.rates.push_back(Published {
            t_s,
            rate_rad_s,
            heading_rad,
            started,
            model,
            speed_m_s,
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
        let p = self.last_at(t_s - delay_s.max(0.0))?;
        p.heading_rad.map(|h| (p.rate_rad_s, h))
    }

    /// The index of the last command published at or before `at_s` (the times only grow: the
    /// DMS refuses a cycle that goes back).
    fn index_at(&self, at_s: f64) -> Option<usize> {
        self.rates.partition_point(|p| p.t_s <= at_s).checked_sub(1)
    }

    /// The last command published at or before `at_s`.
    fn last_at(&self, at_s: f64) -> Option<&Published> {
        self.index_at(at_s).map(|k| &self.rates[k])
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
        let p = self.last_at(t_s - delay_s.max(0.0))?;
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
        self.turned_rad(t_s - delay_s, t_s, t_s)
    }

    /// The model follower at `until_s` after `p`'s command, held since its time.
    fn held(&self, p: &Published, until_s: f64) -> Roll {
        fly_rate(
            &self.limits,
            p.speed_m_s,
            p.model,
            p.rate_rad_s,
            until_s - p.t_s,
        )
    }

    /// [`PublishedRates::held`] of the last command `p`, kept until the next record.
    fn held_last(&self, p: &Published, until_s: f64) -> Roll {
        match self.last_held.get() {
            Some((t, roll)) if t == until_s => roll,
            _ => {
                let roll = self.held(p, until_s);
                self.last_held.set(Some((until_s, roll)));
                roll
            }
        }
    }

    /// The model follower's heading at `at_s` (at most `t_s`, the cycle now, until which the
    /// last command is held), rad; `None` before the first command kept.
    fn model_heading_rad(&self, at_s: f64, t_s: f64) -> Option<f64> {
        let k = self.index_at(at_s)?;
        let p = &self.rates[k];
        let (end_t, end) = match self.rates.get(k + 1) {
            Some(q) => (q.t_s, q.model.heading_rad),
            None => (t_s, self.held_last(p, t_s).heading_rad),
        };
        let span = end_t - p.t_s;
        Some(if span > 0.0 {
            p.model.heading_rad + (end - p.model.heading_rad) * ((at_s - p.t_s) / span).min(1.0)
        } else {
            p.model.heading_rad
        })
    }

    /// The heading change the model follower makes of the published commands over
    /// `[from_s, to_s]` (the last held until `t_s`), rad: none before the first command kept.
    fn turned_rad(&self, from_s: f64, to_s: f64, t_s: f64) -> f64 {
        let Some(first) = self.rates.front() else {
            return 0.0;
        };
        let to = to_s.min(t_s);
        let from = from_s.max(first.t_s);
        if to <= from {
            return 0.0;
        }
        match (
            self.model_heading_rad(from, t_s),
            self.model_heading_rad(to, t_s),
        ) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// What a rate follower `delay_s` behind flies over the next `delay_s` from `t_s` (before
    /// this cycle's command is recorded): the commands published from `t_s - delay_s` up to
    /// `until_s` (at most `t_s`), in pieces of at most [`PIPELINE_PIECE_S`] at the model
    /// follower's mean rate over each (the heading at each piece's end is the model's),
    /// neighbours of one rate merged, straight where nothing was published yet. Written to
    /// `out` (cleared first); empty without a delay.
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
            let rate = self.turned_rad(a, b, t_s) / (b - a);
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

    /// The follower of the tests: it flies each published rate `tau` later, held for its
    /// cycle, through a roll response of its own, simulated at a step fifty times finer than
    /// the cycle (explicit Euler of `tau_b phi' = phi_cmd - phi` within the roll-rate limit,
    /// then `psi' = g tan(phi) / V`). Returns its heading after each cycle, from 0.
    fn follower(rates: &[f64], lag: usize, dt: f64, v: f64) -> Vec<f64> {
        let lim = AircraftLimits::default();
        let usable = lim.usable_bank_rad(v);
        let h = dt / 50.0;
        let (mut phi, mut psi) = (0.0_f64, 0.0_f64);
        let mut out = vec![0.0];
        for k in 0..rates.len() {
            let r = k.checked_sub(lag).map_or(0.0, |j| rates[j]);
            let cmd = (v * r / crate::geometry::G_M_S2)
                .atan()
                .clamp(-usable, usable);
            for _ in 0..50 {
                let p = ((cmd - phi) / lim.bank_time_constant_s)
                    .clamp(-lim.max_bank_rate_rad_s, lim.max_bank_rate_rad_s);
                phi += p * h;
                psi += crate::geometry::G_M_S2 * phi.tan() / v * h;
            }
            out.push(psi);
        }
        out
    }

    /// Rates with short pulses at the usable rate (the revisions that the bank lag flies
    /// short), long turns and small feedback rates.
    fn rates(n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| match k % 80 {
                10..=14 => 0.4,
                30..=49 => -0.25,
                60 => 0.4,
                _ => -0.03 * (k % 3) as f64,
            })
            .collect()
    }

    /// Behind a delay, the heading change still to come is what the follower, with its bank
    /// lag, will turn over the next delay: within 0.01 rad of the simulated follower at every
    /// cycle, where the integral of the rates (which the bank lag does not fly) is off by
    /// more than 0.1 rad after the pulses. With an irregular cycle a rate counts for the time
    /// it is held.
    #[test]
    fn the_pending_change_is_what_the_follower_still_flies() {
        let (tau, dt, v): (f64, f64, f64) = (5.0, 0.2, 40.0);
        let lag = (tau / dt).round() as usize;
        let n = 400;
        let r = rates(n);
        let psi = follower(&r, lag, dt, v);
        let lim = AircraftLimits::default();
        let mut p = PublishedRates::default();
        let (mut worst, mut worst_integral) = (0.0_f64, 0.0_f64);
        for k in 0..n {
            let t = k as f64 * dt;
            if k >= lag && k + lag < n {
                let ahead = psi[k + lag] - psi[k];
                let pending = p.pending_rad(t, tau);
                worst = worst.max((pending - ahead).abs());
                let integral: f64 = r[k - lag..k].iter().sum::<f64>() * dt;
                worst_integral = worst_integral.max((integral - ahead).abs());
            }
            p.push_command(t, (r[k], false), Some(0.0), (&lim, v), tau);
        }
        assert!(worst < 0.01, "model off by {worst} rad");
        assert!(worst_integral > 0.1, "integral off by {worst_integral} rad");
        assert!(p.rates.len() <= lag + 2, "kept {}", p.rates.len());
        assert_eq!(p.pending_rad(10.0, 0.0), 0.0);
        // a rate held over a long cycle counts for the part of it inside the window: a
        // standard-rate turn for 4 s, in force from 0 s, seen from 6 s 5 s behind
        let mut q = PublishedRates::default();
        q.push_command(0.0, (0.05, true), Some(1.0), (&lim, v), 5.0);
        q.push_command(4.0, (0.0, false), None, (&lim, v), 5.0);
        let pending = q.pending_rad(6.0, 5.0);
        assert!((pending - 0.05 * 3.0).abs() < 0.01, "{pending}");
        // the heading flown 5 s behind at 6 s is the one published at 1 s, in force from 0 s
        assert_eq!(q.flown(6.0, 5.0), Some((0.05, 1.0)));
        assert_eq!(q.started_flown(None, 6.0, 5.0), Some((true, 0.0)));
        assert_eq!(q.started_flown(Some(0.0), 6.0, 5.0), Some((false, 0.0)));
        assert_eq!(q.flown(9.5, 5.0), None);
    }

    /// The pipeline is what the follower flies next: flown at each piece's rate, its pieces
    /// put the heading within 0.01 rad of the simulated follower's at every piece's end,
    /// straight where nothing was published, and it ends at a plan's start.
    #[test]
    fn the_pipeline_is_the_next_delay_of_the_follower() {
        let (tau, dt, v): (f64, f64, f64) = (5.0, 0.2, 40.0);
        let lag = (tau / dt).round() as usize;
        let n = 200;
        let r: Vec<f64> = (0..n)
            .map(|k| match k {
                0..=9 => 0.0,
                10..=19 => 0.3,
                _ => -0.05 * (k % 4) as f64,
            })
            .collect();
        let psi = follower(&r, lag, dt, v);
        let lim = AircraftLimits::default();
        let mut p = PublishedRates::default();
        let mut out = Vec::new();
        let mut worst = 0.0_f64;
        for k in 0..n - lag {
            let t = k as f64 * dt;
            p.pipeline(t, tau, t, &mut out);
            let total: f64 = out.iter().map(|s| s.duration_s).sum();
            assert!((total - tau).abs() < 1e-9, "step {k}: {total}");
            let (mut elapsed, mut turned) = (0.0, 0.0);
            for s in &out {
                elapsed += s.duration_s;
                turned += s.heading_rate_rad_s * s.duration_s;
                let j = k + (elapsed / dt).round() as usize;
                worst = worst.max((turned - (psi[j] - psi[k])).abs());
            }
            assert!((p.pending_rad(t, tau) - turned).abs() < 1e-9);
            p.push_command(t, (r[k], false), Some(0.0), (&lim, v), tau);
        }
        assert!(worst < 0.01, "pipeline off by {worst} rad");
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
