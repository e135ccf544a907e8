//! vfrcas-live: the decision-making system on real traffic, live or recorded.
//!
//! - [`track`]: the track table every feed's reports go into, one track per address;
//! - [`geodesy`]: WGS84 positions and the local tangent plane the DMS works in;
//! - [`frame`]: the local frames, with positions typed by frame, and the DMS frame's anchor;
//! - [`cycle`]: one DMS cycle over the track table: its typed result and its output line;
//! - [`serve`]: the live service: feed threads, sockets, the 5 Hz cycle and MAVLink out;
//! - [`replay`]: the same cycle over a recording's timeline, and the close pairs in it.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod cycle;
pub mod frame;
pub mod geodesy;
pub mod replay;
pub mod serve;
pub mod track;
