//! vfrcas-io: the machine interfaces of `docs/interface.md` — the `advise` JSON Lines
//! contract — and the TOML configuration files.
#![deny(missing_docs)]

pub mod advise;
pub mod beast;
pub mod config;
pub mod daa;
pub mod feed;
pub mod fuzzing;
pub mod geodesy;
pub mod mavlink;
pub mod modes;
pub mod recording;
pub mod sbs;
pub mod serve;
pub mod track;
