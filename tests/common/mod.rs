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

/// Run `honker` with `args` and expect it to fail with a single line on stderr, no panic, that
/// holds every one of `needles`; `tag` names the case in the messages.
pub fn expect_one_line_error(tag: &str, args: &[&str], needles: &[&str]) {
    let (ok, err) = honker_cli(args);
    assert!(!ok, "{tag}: exited 0; stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{tag}: error is not one line: {err}"
    );
    assert!(!err.contains("panicked"), "{tag}: panicked: {err}");
    for n in needles {
        assert!(err.contains(n), "{tag}: `{n}` not in: {err}");
    }
}
