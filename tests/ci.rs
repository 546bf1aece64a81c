//! `honker ci`: the shipped suite against a fresh baseline passes; a worse controller in one case
//! fails that case only, naming the metric and both values; bad input exits 2.

use std::path::{Path, PathBuf};

mod common;
use common::honker;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("honker-ci-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn suite_text() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("assets/ci/suite.toml"))
        .unwrap()
        .replace("\"../scenarios/", &format!("\"{}/assets/scenarios/", root.display()))
}

fn ci(args: &[&str]) -> (i32, String, String) {
    let out = honker().arg("ci").args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_suite_passes_against_its_own_baseline_and_a_worse_controller_fails_its_case() {
    let d = tmp("suite");
    let suite = d.join("suite.toml");
    std::fs::write(&suite, suite_text()).unwrap();
    let base = d.join("baseline");
    let (s, b) = (suite.to_str().unwrap(), base.to_str().unwrap());
    let (code, out, err) = ci(&[s, "--baseline", b, "--update-baseline"]);
    assert_eq!(code, 0, "{out}{err}");
    let junit = d.join("junit.xml");
    let summary = d.join("summary.md");
    let (code, out, err) = ci(&[
        s,
        "--baseline",
        b,
        "--junit",
        junit.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let x = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(x.matches("<testcase ").count(), 6, "{x}");
    assert!(x.contains("failures=\"0\"") && !x.contains("<failure"), "{x}");
    assert!(std::fs::read_to_string(&summary).unwrap().contains("| paper-wheel-load | pass |"));

    // the paper case's controller at 2 A instead of the wheel-load law
    let worse = suite_text();
    let i = worse.find("name = \"paper-wheel-load\"").unwrap();
    let j = i + worse[i..].find("controller = \"wheel-load\"").unwrap();
    let worse = format!(
        "{}controller = \"firm\"{}",
        &worse[..j],
        &worse[j + "controller = \"wheel-load\"".len()..]
    );
    std::fs::write(&suite, worse).unwrap();
    let (code, out, err) = ci(&[s, "--baseline", b, "--junit", junit.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}{err}");
    let x = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(x.matches("<failure").count(), 1, "{x}");
    let case = &x[x.find("name=\"paper-wheel-load\"").unwrap()..];
    let case = &case[..case.find("</testcase>").unwrap()];
    // the figure the failure quotes is the baseline's own, as the suite wrote it
    let stored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(base.join("paper-wheel-load.json")).unwrap())
            .unwrap();
    let w = stored["w_mean"].as_f64().unwrap();
    let quoted = format!("baseline&apos;s {w:.6}");
    assert!(
        case.contains("w_mean regressed") && case.contains(&quoted),
        "{case} (wanted `{quoted}`)"
    );
}

#[test]
fn bad_input_exits_2_before_running() {
    let d = tmp("bad");
    let base = d.join("none");
    let b = base.to_str().unwrap();
    let edit = |from: &str, to: &str| suite_text().replace(from, to);
    let passive = "controller = \"passive\"";
    for (tag, text, needle) in [
        ("no baseline", suite_text(), "--update-baseline"),
        ("metric", edit("a_w_mps2 =", "comfort ="), "unknown metric `comfort`"),
        ("wall time", edit("a_w_mps2 =", "wall_s ="), "never gated"),
        ("key", edit(passive, "controler = \"passive\""), "controler"),
        ("controller", edit(passive, "controller = \"bogus\""), "bogus"),
        ("tolerance", edit("relative = 0.03", "relative = -1.0"), ">= 0"),
        // no run has fewer than zero faults: a gate every case would fail
        ("bound", edit("faults = { max = 0 }", "faults = { max = -1 }"), "`gate.faults`"),
        // one baseline file for two cases
        (
            "same file",
            edit("name = \"paper-passive\"", "name = \"paper-wheel/load\"")
                .replace("name = \"paper-wheel-load\"", "name = \"paper-wheel_load\""),
            "share the baseline file",
        ),
    ] {
        let f = d.join(format!("{}.toml", tag.replace(' ', "-")));
        std::fs::write(&f, text).unwrap();
        let (code, out, err) = ci(&[f.to_str().unwrap(), "--baseline", b]);
        assert_eq!(code, 2, "{tag}: {out}{err}");
        assert!(err.contains(needle) && err.trim_end().lines().count() == 1, "{tag}: {err}");
        assert!(!base.exists(), "{tag}: wrote a baseline");
    }
}

#[test]
fn a_sweep_counts_as_many_cases() {
    let d = tmp("sweep");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sweep = d.join("s.toml");
    std::fs::write(
        &sweep,
        format!(
            "scenario = \"{}/assets/scenarios/paper.toml\"\ncontrollers = [\"passive\", \"wheel-load\"]\n\
             model = \"reference\"\n[vary]\n\"excitation.frequency_hz\" = [1.5, 2.25]\n",
            root.display()
        ),
    )
    .unwrap();
    let suite = d.join("suite.toml");
    std::fs::write(
        &suite,
        "[gate]\nw_mean = { relative = 0.0 }\n[[case]]\nname = \"rig\"\nsweep = \"s.toml\"\n",
    )
    .unwrap();
    let junit = d.join("j.xml");
    let b = d.join("base");
    let args = [
        suite.to_str().unwrap(),
        "--baseline",
        b.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ];
    let (code, out, err) = ci(&[&args[..], &["--update-baseline"]].concat());
    assert_eq!(code, 0, "{out}{err}");
    // a zero tolerance on a deterministic run still passes
    let (code, out, err) = ci(&args);
    assert_eq!(code, 0, "{out}{err}");
    let x = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(x.matches("<testcase ").count(), 4, "{x}");
}
