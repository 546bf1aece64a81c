//! What the figure examples share: where a figure goes and where the shipped files are.

use std::path::{Path, PathBuf};

/// The figure's path without extension (the first argument, else `default`) and the project's
/// root, where `assets/` is.
pub fn out_and_root(default: &str) -> (PathBuf, &'static Path) {
    let out = std::env::args().nth(1).map(PathBuf::from).unwrap_or_else(|| PathBuf::from(default));
    (out, Path::new(env!("CARGO_MANIFEST_DIR")))
}
