//! The local frames of interface.md (x north, y east, z altitude, metres) about an origin,
//! with positions that carry their frame in their type, as the sguaba crate does: a
//! [`Local<F>`] is only ever made by, and given to, a [`Frame<F>`] of the same kind `F`, so a
//! position measured about one origin cannot be handed to a frame about another.
//!
//! Three kinds of frame are used:
//! - [`Anchored`]: the DMS's frame. It is centred on the ownship's position of the cycle,
//!   except while the DMS holds a manoeuvre, the wait for its return, the return or the capture
//!   of the original track: then it stays where it was when the manoeuvre began, because the
//!   DMS keeps the original track in it ([`vfrcas_core::dms::Dms::is_idle`]). [`Anchor`] keeps
//!   it from one cycle to the next.
//! - [`Centred`]: centred on the ownship's position of this cycle, whatever the DMS holds
//!   (the guidance setpoint is placed ahead of the ownship in it).
//! - [`Plot`]: the replay's drawing frame, about the ownship's first position.

use std::marker::PhantomData;

use vfrcas_core::dms::Dms;

use crate::geodesy::Geodetic;

/// The DMS's frame: about the ownship, held fixed while the DMS holds a manoeuvre.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchored {}

/// About the ownship's position of the cycle, always.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Centred {}

/// The replay's drawing frame, about the ownship's first position.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Plot {}

/// A local frame of kind `F`: the tangent plane about `origin` (see [`crate::geodesy`]).
#[derive(Debug, PartialEq)]
pub struct Frame<F> {
    origin: Geodetic,
    kind: PhantomData<F>,
}

// Not derived: the derive would ask `F: Clone`, and the kinds are never values.
impl<F> Clone for Frame<F> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<F> Copy for Frame<F> {}

impl<F> Frame<F> {
    /// The frame about `origin`.
    pub fn at(origin: Geodetic) -> Self {
        Self {
            origin,
            kind: PhantomData,
        }
    }

    /// Its origin.
    pub fn origin(&self) -> Geodetic {
        self.origin
    }

    /// `g` in this frame.
    pub fn to_local(&self, g: Geodetic) -> Local<F> {
        Local::new(g.to_local(self.origin))
    }

    /// The WGS84 position of `p`, a position in this frame.
    pub fn to_geodetic(&self, p: Local<F>) -> Geodetic {
        Geodetic::from_local(p.m, self.origin)
    }
}

/// A position in a local frame of kind `F`: `[north, east, altitude]`, m.
#[derive(Debug, PartialEq)]
pub struct Local<F> {
    m: [f64; 3],
    kind: PhantomData<F>,
}

impl<F> Clone for Local<F> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<F> Copy for Local<F> {}

impl<F> Local<F> {
    /// The position `[north, east, altitude]`, m, in a frame of kind `F`.
    pub fn new(m: [f64; 3]) -> Self {
        Self {
            m,
            kind: PhantomData,
        }
    }

    /// `[north, east, altitude]`, m: for the DMS's own types, which know no frames.
    pub fn to_array(self) -> [f64; 3] {
        self.m
    }

    /// North, m.
    pub fn north_m(self) -> f64 {
        self.m[0]
    }

    /// East, m.
    pub fn east_m(self) -> f64 {
        self.m[1]
    }

    /// `(north, east)`, m.
    pub fn north_east_m(self) -> (f64, f64) {
        (self.m[0], self.m[1])
    }

    /// The horizontal distance to `other`, a position in the same frame, m.
    pub fn horizontal_distance_m(self, other: Local<F>) -> f64 {
        (self.m[0] - other.m[0]).hypot(self.m[1] - other.m[1])
    }
}

impl Frame<Plot> {
    /// `p`, a position in the DMS's frame `dms`, placed in this one for drawing: the DMS
    /// frame's origin in this frame plus `p`'s north and east offsets, the two tangent planes'
    /// axes taken as parallel (they turn apart by about 0.01 degree per km between the
    /// origins). The altitude is `p`'s.
    pub fn place(&self, dms: Frame<Anchored>, p: Local<Anchored>) -> Local<Plot> {
        let o = self.to_local(dms.origin());
        Local::new([o.m[0] + p.m[0], o.m[1] + p.m[1], p.m[2]])
    }
}

/// The origin of the DMS's frame from one cycle to the next.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Anchor {
    frame: Option<Frame<Anchored>>,
}

impl Anchor {
    /// No frame yet: the first cycle centres it on the ownship.
    pub fn new() -> Self {
        Self::default()
    }

    /// The DMS's frame for a cycle with the ownship at `ownship`. The frame moves with the
    /// ownship while the DMS holds nothing tied to it; during a manoeuvre, its return and the
    /// capture it stays where the manoeuvre began, so that the original track the DMS keeps in
    /// it stays put.
    pub fn frame(&mut self, ownship: Geodetic, dms: &Dms) -> Frame<Anchored> {
        if self.frame.is_none() || dms.is_idle() {
            self.frame = Some(Frame::at(ownship));
        }
        self.frame.unwrap_or(Frame::at(ownship))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vfrcas_core::dms::DmsConfig;

    #[test]
    fn an_idle_dms_lets_the_frame_follow_the_ownship() {
        let dms = Dms::new(DmsConfig::default()).unwrap();
        let mut anchor = Anchor::new();
        let a = Geodetic::new(48.0, 2.0, 1000.0).unwrap();
        let b = Geodetic::new(48.01, 2.0, 1000.0).unwrap();
        assert_eq!(anchor.frame(a, &dms).origin(), a);
        assert_eq!(anchor.frame(b, &dms).origin(), b);
        let f = Frame::<Centred>::at(a);
        let p = f.to_local(b);
        assert!((p.north_m() - 1112.0).abs() < 5.0 && p.east_m().abs() < 1e-6);
        let back = f.to_geodetic(p);
        assert!((back.lat_deg - b.lat_deg).abs() < 1e-9);
    }
}
