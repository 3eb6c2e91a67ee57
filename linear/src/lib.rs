//! Closed-loop linear analysis of a flexible rotor on active magnetic bearings with its sampled
//! digital controller, built from the same machine, modal basis and parameters as the two FMUs:
//!
//! - [`machine`]: the continuous-time linear plant of a machine at a spin speed (the modal rotor,
//!   the linearised magnets with their averaged current loops, the sensors) and its controller
//!   channels;
//! - [`plant`]: the continuous plant x' = A x + B I*, Ys = C x;
//! - [`sampled`]: the exact discrete-time loop over one sampling period T2 (zero-order hold, the
//!   PID's one-sample delay, each bearing's sampling offset t0 by lifting the period);
//! - [`modes`]: closed-loop eigenvalues as frequencies, damping ratios, log decrements, whirl;
//! - [`response`]: the ISO 14839-3 sensitivity of each channel and the dynamic compliance at each
//!   magnet section;
//! - [`map`]: the spectral radius over an A_pr-B_dif grid (the paper's Figure 4);
//! - [`study`]: all of it at one speed, with the ISO 14839-3 zones;
//! - [`parallel`]: independent speeds and grid points on the machine's cores.

pub mod describing;
pub mod machine;
pub mod map;
pub mod modes;
pub mod parallel;
pub mod plant;
pub mod response;
pub mod sampled;
pub mod study;
