//! vfrcas-formats: the wire and file formats, as pure functions and types (no threads, no
//! sockets, no clocks).
//!
//! - [`advise`]: the `advise` JSON Lines contract of `docs/interface.md`, and the session that
//!   answers it line by line;
//! - [`config`]: the DMS configuration file (TOML);
//! - [`feed`]: the one form every traffic feed's news takes ([`feed::Update`]);
//! - [`mavlink`], [`sbs`], [`beast`] and [`modes`]: MAVLink v1/v2, SBS-1 BaseStation, the Beast
//!   binary framing and the Mode S / ADS-B messages inside it;
//! - [`aircraft_json`]: readsb / tar1090 / dump1090-fa `aircraft.json` snapshots;
//! - [`recording`]: ADS-B recordings (OpenSky / `traffic` JSON rows, SBS-1 logs, Beast captures);
//! - [`daa`]: DAIDALUS `.daa` encounter files (and MIT Lincoln Laboratory's tables).
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod advise;
pub mod aircraft_json;
pub mod beast;
pub mod config;
pub mod daa;
pub mod feed;
pub mod mavlink;
pub mod modes;
pub mod recording;
pub mod sbs;
