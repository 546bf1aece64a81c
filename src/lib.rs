//! # honker: the Honker 2000 with magnetorheological dampers
//!
//! The project's vehicle side, after Makowski & Knap (2018), in three layers:
//!
//! - [`model`]: the vehicle models (the 7-DOF [`reference`](mod@reference) model, the
//!   [`rapier_model`], the [`bevy_model`] that runs the `mrd` plugin), the [`plant`] interface,
//!   the vehicle's [`params`], the run loop ([`sim`]) and the road a scenario drives on;
//! - [`input`]: the input formats ([`scenario`], [`sweep`], [`urdf`]);
//! - [`app`]: the command line's [`jobs`], [`plots`], the [`bound`], [`tune`], [`ci`] suites and
//!   the time-series [`record`]ers.
//!
//! The damper laws, controllers, metrics and the suspension step live in the `mrd` crate
//! (`plugin/`), roads in the `terrain` crate. `docs/ARCHITECTURE.md` draws the whole.
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod allocator;
pub mod app;
mod error;
pub mod input;
pub mod model;

pub use app::{bound, ci, compare, jobs, paper, plots, progress, record, terrain_cmd, tune};
pub use error::Error;
pub use input::{scenario, sweep, urdf};
pub use model::{
    bevy_model, params, plant, rapier_model, reference, road_and_ground, road_for, sim,
};
