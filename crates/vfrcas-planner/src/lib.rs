//! vfrcas-planner: the local trajectory planner of Section 7 — a finite-horizon optimal control
//! problem in output space, the trajectory a 6th-order Bezier speed profile per axis (eq. 39),
//! the cost of eq. 41 with Yukawa penalties (eq. 40), the 27 candidates of eq. 42 to escape
//! local minima, an L-BFGS solver with an exact gradient, and the flatness inverse (eq. 32-38)
//! to turn the plan into bank, thrust and load-factor commands.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod cost;
pub mod dual;
pub mod planner;
pub mod solver;
pub mod trajectory;
