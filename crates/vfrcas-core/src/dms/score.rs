//! How a candidate path of the verified resolution (dms/verify.rs) does against every intruder
//! that counts, and when one is better than another: by its margin from what must be kept, and
//! for a vertical escape (dms/vertical.rs) by how far it comes into the NMAC volume.

use super::clearance::{now_of, predict, Requirement};
use super::volume::Volume;
use super::{Dms, IntruderReport};
use crate::geometry::Vec3;
use crate::traffic::Intruder;

impl Dms {
    /// How far `path` (every `VERIFY_STEP_S`) comes into the NMAC volume at worst against
    /// `reports`, m: 0 when it keeps out of it. Counted from the end of the response delay's
    /// pipeline (which every candidate flies alike) and graded by the vertical distance, so
    /// that a climb or descent counts for how far it takes the path from the NMAC volume's
    /// top or bottom (see `Requirement::from` and `Requirement::graded`).
    pub(super) fn near_miss_m<'a>(
        &self,
        path: &[Vec3],
        intruders: &[Intruder],
        reports: impl Iterator<Item = &'a IntruderReport>,
    ) -> f64 {
        let delay = self.cfg.ownship.response_delay_s;
        let mut worst = f64::INFINITY;
        for r in reports {
            let req = Requirement::new(Volume::nmac_with_margin(0.0), None, now_of(&r.relative))
                .from(delay)
                .graded();
            let track = self.track_of(intruders, r.index);
            worst = worst.min(predict(path, &track, &req).margin_m);
        }
        worst.min(0.0)
    }
}

/// How a path does against every intruder that counts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Score {
    /// Worst margin from what must be kept, m: positive when kept. Not kept, it is exact
    /// unless the path was known to do worse than the best so far (then some value below 0).
    pub margin_m: f64,
    /// Not kept, and asked for: how far the path comes into the NMAC volume at worst, m (0 or
    /// less; 0 when it keeps out of it, or when not asked for; see [`Dms::near_miss_m`]).
    pub shortfall_m: f64,
}

/// A revision replaces the path flown only when it keeps the volume, or improves the worst
/// margin by at least this fraction of the volume's radius.
pub(super) const REVISION_GAIN: f64 = 0.1;

/// A vertical escape is flown when it keeps out of the NMAC volume where the turn alone does
/// not, or comes this much less far into it, m (or as far, and with a margin better by
/// [`REVISION_GAIN`]).
const NEAR_MISS_GAIN_M: f64 = 30.0;

impl Score {
    pub(super) fn keeps(&self) -> bool {
        self.margin_m >= 0.0
    }

    /// A better margin.
    pub(super) fn better_than(&self, other: &Score) -> bool {
        self.margin_m > other.margin_m
    }

    /// Kept, or a margin better by `gain_m`: what replaces a plan in progress.
    pub(super) fn clearly_better_than(&self, other: &Score, gain_m: f64) -> bool {
        self.keeps() || self.margin_m >= other.margin_m + gain_m
    }

    /// Kept where the other is not; or neither kept, and less far into the NMAC volume, or as
    /// far and with a better margin.
    pub(super) fn nearer_miss_than(&self, other: &Score) -> bool {
        if other.keeps() || self.keeps() {
            return !other.keeps();
        }
        self.shortfall_m > other.shortfall_m
            || (self.shortfall_m == other.shortfall_m && self.margin_m > other.margin_m)
    }

    /// Kept; or neither kept, and out of the NMAC volume where the other is not, or clearly
    /// less far into it, or as far and with a margin better by `gain_m`: what a vertical
    /// escape must be to be flown.
    pub(super) fn clearly_nearer_miss_than(&self, other: &Score, gain_m: f64) -> bool {
        self.keeps()
            || (!other.keeps()
                && ((self.shortfall_m >= 0.0 && other.shortfall_m < 0.0)
                    || self.shortfall_m >= other.shortfall_m + NEAR_MISS_GAIN_M
                    || (self.shortfall_m >= other.shortfall_m
                        && self.margin_m >= other.margin_m + gain_m)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(margin_m: f64, shortfall_m: f64) -> Score {
        Score {
            margin_m,
            shortfall_m,
        }
    }

    #[test]
    fn a_revision_must_keep_or_gain_clearly() {
        let gain = 60.0;
        assert!(s(0.0, 0.0).clearly_better_than(&s(-10.0, 0.0), gain));
        assert!(!s(-50.0, 0.0).clearly_better_than(&s(-100.0, 0.0), gain));
        assert!(s(-40.0, 0.0).clearly_better_than(&s(-100.0, 0.0), gain));
        // a candidate that does not keep never replaces one that does
        assert!(!s(-1.0, 0.0).clearly_better_than(&s(5.0, 0.0), gain));
        assert!(s(-1.0, 0.0).better_than(&s(-2.0, 0.0)));
    }

    #[test]
    fn a_vertical_escape_is_judged_by_the_near_miss_first() {
        let gain = 60.0;
        // out of the NMAC volume where the turn alone is not: flown, even with the same margin
        assert!(s(-170.0, 0.0).clearly_nearer_miss_than(&s(-170.0, -4.0), gain));
        // a little less far into it: not enough
        assert!(!s(-170.0, -20.0).clearly_nearer_miss_than(&s(-170.0, -40.0), gain));
        assert!(s(-170.0, -10.0).clearly_nearer_miss_than(&s(-170.0, -40.0), gain));
        // as far, and a margin better by the gain
        assert!(s(-100.0, 0.0).clearly_nearer_miss_than(&s(-170.0, 0.0), gain));
        assert!(!s(-150.0, 0.0).clearly_nearer_miss_than(&s(-170.0, 0.0), gain));
        // the ranking: kept, then the nearer miss, then the margin
        assert!(s(1.0, 0.0).nearer_miss_than(&s(-1.0, 0.0)));
        assert!(s(-300.0, -1.0).nearer_miss_than(&s(-100.0, -2.0)));
        assert!(s(-100.0, -2.0).nearer_miss_than(&s(-300.0, -2.0)));
        assert!(!s(-1.0, 0.0).nearer_miss_than(&s(1.0, 0.0)));
    }
}
