//! `vfrcas replay`: the DMS run over recorded traffic, as if it had been on board one of the
//! aircraft, and the search for close pairs in a recording (`--pairs`).
//!
//! A recording is a list of timed reports ([`vfrcas_formats::recording::Row`]): ADS-B JSON rows,
//! or a DAIDALUS `.daa` file turned into rows. The rows go through the same track table as the
//! live service (`vfrcas serve`), so that the same rules hold: out-of-order and duplicated
//! reports are dropped and counted, a track is used only while it is fresh, and the ownship's
//! own address is never an intruder. A DMS cycle runs at each time the ownship reports, with
//! the local frame centred on the ownship (interface.md) while the DMS holds no manoeuvre, and
//! fixed while it does, as in `serve`.
//!
//! The parts: [`timeline`] (the replay itself, and `.daa` files as rows), [`pairs`] (the
//! encounter episodes of pairs), [`window`] (a time window of a recording), [`plot`] (the
//! plots) and [`output`] (the files a replay writes). The cycle itself is
//! [`crate::cycle`], in the frame of [`crate::frame`], as in `serve`.

pub mod output;
pub mod pairs;
pub mod plot;
pub mod timeline;
pub mod window;

pub use output::{timeline_csv, timeline_summary, write_timeline};
pub use pairs::{advise_pairs, find_pairs, pair_svg, pairs_table, Pair, PairConfig, SideReport};
pub use plot::{advisory_episodes, encounter_svg, episode_svgs, traffic_svg, Episode, PlotConfig};
pub use timeline::{
    daa_rows, find_aircraft, replay, AdvisoryEvent, CycleRecord, OwnshipKind, PathPoint,
    ReplayConfig, ReplayError, Skipped, Timeline,
};
pub use window::{cut, parse_time};
