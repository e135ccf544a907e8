//! vfrcas-sim: closed-loop encounters with the decision-making system in the loop, the
//! shipped scenario files, their checks, `summary.json`, CSV histories and the SVG plots of the
//! paper's Figures 19-30.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod checks;
pub mod flight;
pub mod output;
pub mod pilot;
pub mod planner_run;
pub mod results;
pub mod run;
pub mod scenario;
pub mod simulation;
