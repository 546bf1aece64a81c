//! Vehicle parameters of the 7-DOF model (docs: `mrd::vehicle`), shared by the reference model, the
//! rapier Honker and the model-based controllers (all read them from `assets/honker.urdf`).

pub use mrd::vehicle::VehicleParams;
