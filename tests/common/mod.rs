//! What the integration tests share: running the `honker` binary.
#![allow(dead_code)]

use std::process::Command;

/// The `honker` binary built for these tests, to add arguments to.
pub fn honker() -> Command {
    Command::new(env!("CARGO_BIN_EXE_honker"))
}

/// Run `honker` with `args`: whether it exited successfully, and what it wrote to stderr.
pub fn honker_cli(args: &[&str]) -> (bool, String) {
    let out = honker()
        .args(args)
        .output()
        .expect("the honker binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
