//! # honker: the Honker 2000 with magnetorheological dampers
//!
//! The project's vehicle side, after Makowski & Knap (2018), in three layers:
//!
//! - [`model`]: the vehicle models (the 7-DOF [`reference`](model::reference) model, the
//!   [`rapier_model`](model::rapier_model), the [`bevy_model`](model::bevy_model) that runs the
//!   `mrd` plugin), the [`plant`](model::plant) interface, the vehicle's
//!   [`params`](model::params), the run loop ([`sim`](model::sim)) and the road a scenario
//!   drives on;
//! - [`input`]: the input formats ([`scenario`](input::scenario), [`sweep`](input::sweep),
//!   [`urdf`](input::urdf));
//! - [`app`]: one module a command ([`jobs`](app::jobs) a run, [`bound`](app::bound),
//!   [`tune`](app::tune), [`ci`](app::ci), ...), the figures ([`plots`](app::plots)) and the
//!   time-series [`record`](app::record)ers.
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

pub use error::Error;
