//! vfrcas-core: the visual-flight-rules collision avoidance system of the paper "Visual Flight
//! Rules-Based Collision Avoidance Systems for UAV Flying in Civil Aerospace", without I/O.
//!
//! - [`geometry`]: the local frame, angles and constants;
//! - [`aircraft`]: the coordinated turn (eq. 1-6) and performance limits;
//! - [`traffic`]: states, categories, relative geometry and the closest point of approach;
//! - [`class`]: the aircraft class of ADS-B emitter categories, MAVLink and FLARM types;
//! - [`bezier`]: Bernstein basis, derivatives, integrals, least-squares fit (eq. 15-26, A1-A7);
//! - [`dms`]: the four-layer decision-making system (Section 4) and its manoeuvres (Section 5).
//!
//! Everything a sensor or a user can get wrong returns a `Result`; nothing panics on input.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod aircraft;
pub mod bezier;
pub mod class;
pub mod dms;
pub mod geometry;
pub mod pointmass;
pub mod separation;
pub mod traffic;
