//! vfrcas-live: the decision-making system on real traffic, live or recorded.
//!
//! - [`track`]: the track table every feed's reports go into, one track per address;
//! - [`geodesy`]: WGS84 positions and the local tangent plane the DMS works in;
//! - [`serve`]: the live service: feed threads, sockets, the 5 Hz cycle and MAVLink out;
//! - [`replay`]: the same cycle over a recording's timeline, and the close pairs in it.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod geodesy;
pub mod replay;
pub mod serve;
pub mod track;
