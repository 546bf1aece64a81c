//! What the integration tests share: running the `honker` binary, comparing figures.
#![allow(dead_code)]

use std::process::Command;

/// The `honker` binary built for these tests, to add arguments to.
pub fn honker() -> Command {
    Command::new(env!("CARGO_BIN_EXE_honker"))
}

/// Run `honker` with `args`: whether it exited successfully, and what it wrote to stderr.
pub fn honker_cli(args: &[&str]) -> (bool, String) {
    let out = honker().args(args).output().expect("the honker binary runs");
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Run `honker` with `args` and expect it to fail with a single line on stderr, no panic, that
/// holds every one of `needles`; `tag` names the case in the messages.
pub fn expect_one_line_error(tag: &str, args: &[&str], needles: &[&str]) {
    let (ok, err) = honker_cli(args);
    assert!(!ok, "{tag}: exited 0; stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{tag}: error is not one line: {err}");
    assert!(!err.contains("panicked"), "{tag}: panicked: {err}");
    for n in needles {
        assert!(err.contains(n), "{tag}: `{n}` not in: {err}");
    }
}

/// A road scenario as the long-route tests drive it: 15 km/h, a 1 ms step, `paper-sim` dampers
/// on both axles, a field 4 m wide at 0.2 m across (seed 5), the road made of `sections` (TOML
/// `[[excitation.terrain.section]]` tables), `duration_s` (s) long.
pub fn road_at_15_kmh(duration_s: f64, sections: &str) -> String {
    format!(
        r#"name = "route"
duration_s = {duration_s:?}
settle_s = 2.0
dt_s = 0.001
[excitation]
kind = "road"
speed_mps = 4.1667
[excitation.terrain]
seed = 5
width_m = 4.0
dy_m = 0.2
{sections}
[dampers]
front = "paper-sim"
rear = "paper-sim"
"#
    )
}

/// The scenario of a TOML text, read as if from the shipped scenarios' folder.
pub fn scenario_of(text: &str) -> honker::input::scenario::Scenario {
    let base = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    honker::input::scenario::Scenario::parse("route.toml", text, &base).expect("the scenario reads")
}

/// `got` within a fraction `tol` of `want`; the message names `what`, both values and the gap.
#[track_caller]
pub fn assert_within(got: f64, want: f64, tol: f64, what: &str) {
    let rel = (got - want).abs() / want.abs();
    assert!(
        rel < tol,
        "{what}: {got:.6} against {want:.6} ({:.3} %; at most {:.3} %)",
        100.0 * rel,
        100.0 * tol
    );
}
