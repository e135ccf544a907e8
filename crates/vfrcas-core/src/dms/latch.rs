//! The memory of each encounter: its type and the ownship's duty (give way or stand on) are
//! latched when the first advisory is given against an intruder and kept until that intruder
//! is resolved (RF seen, or gone from the picture past the coast time). A manoeuvre that swings
//! the ownship's nose changes the fresh geometry (a head-on intruder turns into converging
//! traffic from the left, a give-way target passes to the left), but not the encounter that is
//! being resolved, nor the side of the first turn given for it.

use super::advise::{Ra, Rule};
use super::assess::{Assessment, Encounter, RightOfWay};
use super::{IntruderReport, Side};
use crate::traffic::{Category, Intruder};
use std::collections::BTreeMap;

/// What is kept for one intruder.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Latch {
    encounter: Encounter,
    right_of_way: RightOfWay,
    /// The side and the rule of the first turn given for it.
    turn: Option<(Side, Rule)>,
    /// The ownship's and the intruder's categories for the rules when it was latched: when
    /// either changes (a tow is recognised, or breaks up), the right of way is judged afresh.
    categories: (Category, Category),
}

/// The latched encounters, by intruder id.
#[derive(Clone, Debug, Default)]
pub(super) struct Latches {
    by_id: BTreeMap<String, Latch>,
}

impl Latches {
    fn get(&self, id: &str) -> Option<&Latch> {
        self.by_id.get(id)
    }

    /// The assessment layer 3 works from: the fresh one, with the latched encounter type and
    /// right of way while the intruder is in conflict (a fresh `Encounter::None`, not closing,
    /// stays: there is nothing to advise against).
    pub(super) fn assessment(
        &self,
        id: &str,
        fresh: Assessment,
        categories: (Category, Category),
    ) -> Assessment {
        match self.get(id) {
            Some(l) if fresh.encounter != Encounter::None && l.categories == categories => {
                Assessment {
                    encounter: l.encounter,
                    right_of_way: l.right_of_way,
                    ..fresh
                }
            }
            _ => fresh,
        }
    }

    /// The advisory for a latched intruder: a turn keeps the side (and the rule) of the first
    /// turn given for it.
    pub(super) fn advisory(
        &self,
        id: &str,
        ra: Ra,
        rule: Rule,
        categories: (Category, Category),
    ) -> (Ra, Rule) {
        let latched = self.get(id).filter(|l| l.categories == categories);
        match (latched.and_then(|l| l.turn), Side::of(ra)) {
            (Some((side, first)), Some(now)) if now != side => {
                (Ra::turn(side.sign(), ra.is_double()), first)
            }
            _ => (ra, rule),
        }
    }

    /// Takes the cycle's layers 1-3 in (`picture` is the cycle's picture, its first `seen` the
    /// input): a latch is set at an intruder's first advisory, the side at its first turn, and
    /// cleared once it is resolved (RF while seen) or gone from the picture.
    /// `ids` are the picture's; `categories` the ownship's category for the rules and each
    /// picture intruder's.
    pub(super) fn update(
        &mut self,
        (picture, ids): (&[Intruder], &super::tracking::Ids),
        seen: usize,
        reports: &[IntruderReport],
        (own, categories): (Category, &[Category]),
    ) {
        self.by_id.retain(|id, _| ids.contains(id.as_str()));
        for r in reports {
            let id = &picture[r.index].id;
            if r.index < seen && r.assessment.rf {
                self.by_id.remove(id);
                continue;
            }
            let turn = Side::of(r.ra).map(|s| (s, r.rule));
            let cats = (own, categories[r.index]);
            let latch = Latch {
                encounter: r.assessment.encounter,
                right_of_way: r.assessment.right_of_way,
                turn,
                categories: cats,
            };
            match self.by_id.get_mut(id) {
                // the categories changed: the duty is the fresh one, latched again
                Some(l) if l.categories != cats => *l = latch,
                Some(l) if l.turn.is_none() => l.turn = turn,
                Some(_) => {}
                None if r.ra != Ra::None => {
                    self.by_id.insert(id.clone(), latch);
                }
                None => {}
            }
        }
    }
}
