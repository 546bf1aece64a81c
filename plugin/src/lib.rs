//! # mrd: magnetorheological dampers for semi-active suspensions
//!
//! The pure core (no bevy) of the Honker project, after Makowski & Knap, "Investigation of an
//! off-road vehicle equipped with magnetorheological dampers", Advances in Mechanical Engineering
//! (2018):
//!
//! - [`damper`]: damper laws (the paper's two-parameter law, Bingham, modified Bouc-Wen, linear,
//!   measured force maps), the allowed set Omega(v), the inverse characteristic, the coil field
//!   lag, data files;
//! - [`leaf_spring`]: a multi-leaf spring's interleaf friction (Fancher et al.'s envelopes);
//! - [`control`]: controllers behind one trait: the paper's wheel-load controller, the
//!   baselines (passive, soft, firm, skyhook, groundhook, hybrid), and the model-based
//!   `clipped-lq` (Kalman estimator, the coil lag in the design, rear preview) and `mpc`;
//! - [`metrics`]: W and W_hat, DLC, ISO 2631-1 Wk and a_w, suspension travel;
//! - [`monitor`]: damper-failure detection from the body's momentum balance (a coil that gives no
//!   field, a damper without oil), and failures to inject;
//! - [`suspension`]: one suspension step (sensor model, controller, coil lag, damper law,
//!   wheel-load estimate), called by every vehicle model and by the plugin;
//! - [`tyre`]: the tyre in the ground plane (brush model, relaxation length, rolling
//!   resistance) for vehicles that drive;
//! - [`urdf`]: vehicles from URDF with the `honker:` suspension extension;
//! - [`vehicle`]: the 7-DOF vehicle's parameters and linear model (the model-based controllers'
//!   design model).
//!
//! With the default `bevy` feature, `bevy` adds `MrdPlugin` for any bevy_rapier3d vehicle.
//!
//! Sign conventions: z up, x forward, y left; deflections and damper velocities positive in
//! extension; damper and spring forces positive in tension; tyre-load changes positive in
//! compression. Corners in the order FL, FR, RL, RR.
#![warn(missing_docs)]
// Corner loops index several per-corner arrays at once; `for i in 0..CORNERS` reads best.
#![allow(clippy::needless_range_loop)]

pub mod control;
mod error;
pub use error::Error;
pub mod damper;
pub mod leaf_spring;
pub mod metrics;
pub mod monitor;
pub mod origin;
pub mod rigid;
mod select;
pub mod suspension;
pub mod tyre;
pub mod urdf;
pub mod vehicle;

#[cfg(feature = "bevy")]
pub mod bevy;
