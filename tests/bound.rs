//! `honker bound`: the best admissible command found with the whole road known, and its replay
//! through `honker run --controller replay`.

use std::path::{Path, PathBuf};
mod common;
use common::{expect_one_line_error, honker};

const OFFROAD_1: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/offroad-1-paper-sim.toml");
const CLASS_C: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/class-c-60kmh-paper-sim.toml");

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("honker-bound-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_ok(args: &[&str]) -> String {
    let out = honker().args(args).output().expect("honker runs");
    assert!(out.status.success(), "honker {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `honker bound` on `scenario` with `sets`, `iterations` from each start: its bound.json.
fn bound(dir: &Path, scenario: &str, sets: &[&str], iterations: usize) -> serde_json::Value {
    let it = iterations.to_string();
    let mut args =
        vec!["bound", "--scenario", scenario, "--out", dir.to_str().unwrap(), "--iterations", &it];
    for s in sets {
        args.extend(["--set", s]);
    }
    run_ok(&args);
    json(&dir.join("bound.json"))
}

/// Mean W of `controller` on `scenario` with `sets` (and `extra` flags).
fn w_of(dir: &Path, scenario: &str, sets: &[&str], controller: &str, extra: &[&str]) -> f64 {
    let out = dir.join(format!("run-{controller}"));
    let mut args = vec![
        "run",
        "--scenario",
        scenario,
        "--controller",
        controller,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    for s in sets {
        args.extend(["--set", s]);
    }
    run_ok(&args);
    json(&out.join("summary.json"))["w_mean"].as_f64().unwrap()
}

/// The bound's commands replayed through `honker run` give its mean W (to 1e-9: the same run
/// loop, the same bits), stay inside each damper's current range, keep every force inside the
/// allowed set (between the 0 A and 2 A forces of paper-sim at each step's velocity) and never
/// add energy (force times velocity never negative); the bound lies below the stock damper and
/// every shipped controller on the same window; the search improved on both starts.
#[test]
fn the_bound_replays_stays_admissible_and_beats_every_controller() {
    let d = tmp("replay");
    // 7 s of offroad-1: the road starts after its 20 m run-in (4.8 s), W from 5.5 s.
    let sets = ["duration_s=7.0", "settle_s=5.5"];
    let b = bound(&d.join("b"), OFFROAD_1, &sets, 60);
    let w_bound = b["optimum_upper_w_mean"].as_f64().unwrap();
    let commands = d.join("b/commands.csv");
    let ts = d.join("replay.csv");
    let w_replay = w_of(
        &d,
        OFFROAD_1,
        &sets,
        "replay",
        &["--commands", commands.to_str().unwrap(), "--timeseries", ts.to_str().unwrap()],
    );
    assert!(
        (w_replay - w_bound).abs() <= 1e-9 * w_bound,
        "replayed W {w_replay}, the bound's {w_bound}"
    );
    for st in b["starts"].as_array().unwrap() {
        let (w0, w1) = (st["w_mean_start"].as_f64().unwrap(), st["w_mean"].as_f64().unwrap());
        assert!(w1 < w0, "no improvement from a start: {st}");
    }
    let text = std::fs::read_to_string(&commands).unwrap();
    for line in text.lines().skip(1) {
        for c in line.split(',').skip(1) {
            let c: f64 = c.parse().unwrap();
            assert!((0.0..=2.0).contains(&c), "a command outside 0..2 A: {line}");
        }
    }
    // the replay's time series: per corner velocity, force and current
    let mut r = csv::Reader::from_path(&ts).unwrap();
    let head = r.headers().unwrap().clone();
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    let corners = ["fl", "fr", "rl", "rr"];
    let v_col = corners.map(|c| col(&format!("v_{c}_mps")));
    let f_col = corners.map(|c| col(&format!("f_{c}_n")));
    let mut rows = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        for i in 0..4 {
            let v: f64 = rec[v_col[i]].parse().unwrap();
            let f: f64 = rec[f_col[i]].parse().unwrap();
            // paper-sim: rebound 1107..66 450 N s/m, compression 221.4..13 290 N s/m
            let (lo, hi) =
                if v >= 0.0 { (1107.0 * v, 66_450.0 * v) } else { (13_290.0 * v, 221.4 * v) };
            let tol = 1e-9 * hi.abs().max(1e-9);
            assert!(
                f >= lo - tol && f <= hi + tol,
                "corner {i}: force {f} N outside the allowed set [{lo}, {hi}] at v {v} m/s"
            );
            assert!(f * v >= -1e-12, "corner {i}: power {} W into the vehicle", -f * v);
        }
        rows += 1;
    }
    assert_eq!(rows, 14_000, "rows of the replay");
    for c in [
        "passive",
        "soft",
        "firm",
        "skyhook",
        "groundhook",
        "hybrid",
        "wheel-load",
        "clipped-lq",
        "mpc",
    ] {
        let w = w_of(&d, OFFROAD_1, &sets, c, &["--no-timeseries"]);
        assert!(w_bound < w, "the bound {w_bound} is not below {c}'s {w}");
    }
}

/// The bound on the windows users compare (offroad-1's first 22 s with and without the coil
/// lag, class C's first 12 s), at the default 800 iterations, against passive and clipped-lq.
/// Pinned at the figures measured (0.610, 0.568, 0.667 x passive) within 1 % either way: the
/// searches are deterministic, the 1 % is for another core's last bits in the solver's line
/// search; a slide (or a gain, which should move the pin on purpose) of more shows. A
/// whole-road optimisation written apart from the project found 0.590, 0.565 and 0.651.
#[test]
fn the_bound_on_the_compared_windows() {
    let d = tmp("windows");
    for (name, scenario, sets, pinned) in [
        ("offroad-1, lag", OFFROAD_1, &["duration_s=22.0"][..], 0.610),
        ("offroad-1, no lag", OFFROAD_1, &["duration_s=22.0", "dampers.lag=false"][..], 0.568),
        ("class C", CLASS_C, &["duration_s=12.0"][..], 0.667),
    ] {
        let dir = d.join(name.replace([' ', ','], ""));
        let b = bound(&dir, scenario, sets, 800);
        let w = b["optimum_upper_w_mean"].as_f64().unwrap();
        let passive = w_of(&dir, scenario, sets, "passive", &["--no-timeseries"]);
        let lq = w_of(&dir, scenario, sets, "clipped-lq", &["--no-timeseries"]);
        let ratio = w / passive;
        assert!(
            (ratio / pinned - 1.0).abs() <= 0.01,
            "{name}: the bound {w:.5} is {ratio:.4} x passive {passive:.5}; pinned at {pinned} (1 %)"
        );
        assert!(w < lq, "{name}: the bound {w} is not below clipped-lq's {lq}");
    }
}

/// Bad input to `bound` and `replay`: one line naming the flag or file, exit 2, no output.
#[test]
fn bad_bound_and_replay_input_is_refused_in_one_line() {
    let d = tmp("bad");
    let out = d.join("o");
    let out = out.to_str().unwrap();
    for it in ["0", "1000000"] {
        expect_one_line_error(
            it,
            &["bound", "--scenario", OFFROAD_1, "--out", out, "--iterations", it],
            &["--iterations"],
        );
    }
    for (tag, ms, needle) in [("zero", "0", "--block-ms"), ("nan", "NaN", "--block-ms")] {
        expect_one_line_error(
            tag,
            &["bound", "--scenario", OFFROAD_1, "--out", out, "--block-ms", ms],
            &[needle],
        );
    }
    for (tag, set, needles) in [
        (
            "too long",
            "duration_s=3600",
            &["offroad-1-paper-sim.toml", "`duration_s`", "at most"][..],
        ),
        ("hysteresis", "dampers.front=\"spencer-bouc-wen\"", &["`dampers`", "hysteresis"][..]),
        ("a delay", "plant.command_delay_s=0.02", &["`plant.command_delay_s`"][..]),
    ] {
        let args = ["bound", "--scenario", OFFROAD_1, "--out", out, "--set", set];
        expect_one_line_error(tag, &args, needles);
    }
    expect_one_line_error(
        "a bad start",
        &["bound", "--scenario", OFFROAD_1, "--out", out, "--start", "/nonexistent/c.csv"],
        &["/nonexistent/c.csv"],
    );
    expect_one_line_error(
        "replay without a file",
        &["run", "--scenario", OFFROAD_1, "--controller", "replay", "--out", out],
        &["--commands"],
    );
    let bad = d.join("bad.csv");
    std::fs::write(
        &bad,
        "t_s,current_fl_a,current_fr_a,current_rl_a,current_rr_a\n0,0,0,0,0\n0.01,1,inf,1,1\n",
    )
    .unwrap();
    let bad = bad.to_str().unwrap();
    expect_one_line_error(
        "bad file",
        &[
            "run",
            "--scenario",
            OFFROAD_1,
            "--controller",
            "replay",
            "--commands",
            bad,
            "--out",
            out,
        ],
        &["bad.csv", "line 3", "current_fr_a"],
    );
    expect_one_line_error(
        "commands for another controller",
        &[
            "run",
            "--scenario",
            OFFROAD_1,
            "--controller",
            "passive",
            "--commands",
            bad,
            "--out",
            out,
        ],
        &["--commands", "replay"],
    );
    assert!(!Path::new(out).exists(), "an output folder was made");
}

/// `compare --bound` puts the bound beside the controllers: its figure in compare.json is the
/// one `honker bound` writes for the same window, and each controller's ratio to it is printed.
#[test]
fn compare_with_the_bound_gives_bounds_figure() {
    let d = tmp("compare");
    let sets = ["duration_s=7.0", "settle_s=5.5"];
    let b = bound(&d.join("b"), OFFROAD_1, &sets, 800);
    let out = d.join("c");
    let mut args = vec![
        "compare",
        "--scenario",
        OFFROAD_1,
        "--controllers",
        "passive,clipped-lq",
        "--no-timeseries",
        "--bound",
        "--out",
        out.to_str().unwrap(),
    ];
    for s in &sets {
        args.extend(["--set", s]);
    }
    let printed = run_ok(&args);
    let c = json(&out.join("compare.json"));
    assert_eq!(
        c["bound"]["optimum_upper_w_mean"], b["optimum_upper_w_mean"],
        "compare's bound against honker bound's"
    );
    assert!(printed.contains("x bound"), "{printed}");
}
