//! Bevy integration (see `MrdPlugin`).
