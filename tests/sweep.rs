//! Sweeps: deterministic whatever the threads and the sharding; bad sweep files named.

use std::path::{Path, PathBuf};
mod common;
use common::honker_cli as honker;

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("honker-sweep-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_sweep(d: &Path, vary: &str) -> PathBuf {
    let scen = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper.toml");
    let f = d.join("sweep.toml");
    std::fs::write(
        &f,
        format!(
            "scenario = \"{}\"\ncontrollers = [\"passive\", \"wheel-load\"]\nmodel = \"reference\"\n[vary]\n{vary}\n",
            scen.display()
        ),
    )
    .unwrap();
    f
}

const VARY: &str = "\"excitation.frequency_hz\" = { from = 1.0, to = 4.0, step = 1.0 }\n\"excitation.amplitude_m\" = [0.01, 0.03]\n\"duration_s\" = [6.0]\n\"settle_s\" = [2.0]";

#[test]
fn sharded_and_merged_equals_unsharded_and_threads_do_not_matter() {
    let d = dir("same");
    let f = write_sweep(&d, VARY);
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (full, one, a, b, m) =
        (d.join("full"), d.join("one"), d.join("a"), d.join("b"), d.join("m"));
    assert!(honker(&["sweep", &s(&f), "--out", &s(&full), "--threads", "2"]).0);
    assert!(honker(&["sweep", &s(&f), "--out", &s(&one), "--threads", "1"]).0);
    assert!(honker(&["sweep", &s(&f), "--out", &s(&a), "--shard", "1/3"]).0);
    let c = d.join("c");
    assert!(honker(&["sweep", &s(&f), "--out", &s(&b), "--shard", "2/3"]).0);
    assert!(honker(&["sweep", &s(&f), "--out", &s(&c), "--shard", "3/3"]).0);
    let (ok, err) = honker(&["sweep", "merge", &s(&a), &s(&b), &s(&c), "--out", &s(&m)]);
    assert!(ok, "{err}");
    let full_csv = std::fs::read(full.join("runs.csv")).unwrap();
    assert_eq!(
        full_csv,
        std::fs::read(one.join("runs.csv")).unwrap(),
        "1 thread and 2 threads differ"
    );
    assert_eq!(
        full_csv,
        std::fs::read(m.join("runs.csv")).unwrap(),
        "sharded and merged differs from unsharded"
    );
    let text = String::from_utf8(full_csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 4 * 2 * 2, "rows: {text}");
    assert!(full.join("sweep_w.png").exists() && full.join("sweep_w.svg").exists());
    // A missing shard is refused.
    let (ok, err) = honker(&["sweep", "merge", &s(&a), &s(&c), "--out", &s(&d.join("bad"))]);
    assert!(!ok && err.contains("missing"), "{err}");
}

#[test]
fn bad_sweep_files_get_one_line_errors() {
    for (tag, vary, needle) in [
        ("unknown", "\"excitation.frequencyhz\" = [1.0]", "vary.excitation.frequencyhz"),
        (
            "empty",
            "\"excitation.frequency_hz\" = { from = 3.0, to = 1.0, step = 0.5 }",
            "empty range",
        ),
        ("zero", "\"excitation.frequency_hz\" = { from = 1.0, to = 3.0, step = 0.0 }", "step"),
        ("list", "\"excitation.frequency_hz\" = []", "empty list"),
    ] {
        let d = dir(tag);
        let f = write_sweep(&d, vary);
        common::expect_one_line_error(
            tag,
            &["sweep", f.to_str().unwrap(), "--out", d.join("o").to_str().unwrap()],
            &[needle, "sweep.toml"],
        );
    }
    let (ok, err) = honker(&["sweep", "x.toml", "--shard", "3/2"]);
    assert!(!ok && err.contains("--shard"), "{err}");
    // No pool at all, and one whose threads would not start in a minute (100 000 did not).
    let d = dir("threads");
    let f = write_sweep(&d, "\"excitation.frequency_hz\" = [1.0]");
    for n in ["0", "100000"] {
        let o = d.join(format!("o{n}"));
        common::expect_one_line_error(
            n,
            &["sweep", f.to_str().unwrap(), "--threads", n, "--out", o.to_str().unwrap()],
            &["--threads", "1 to 1024"],
        );
        assert!(!o.exists(), "--threads {n}: wrote {}", o.display());
    }
}

/// Varied values are judged by the runs they make: a `duration_s` shorter than the base case's
/// `settle_s` is valid beside a `settle_s` shorter still (the paper case settles for 4 s), a
/// combination that is not valid is named by its run's values, and a value invalid in every run
/// (it fails alone as in the run) by its key.
#[test]
fn varied_values_are_checked_together_not_alone() {
    let d = dir("together");
    let f = write_sweep(&d, "\"duration_s\" = [0.05]\n\"settle_s\" = [0.01]");
    let out = d.join("o");
    let (ok, err) = honker(&["sweep", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(ok, "a short run with a shorter settling time was refused: {err}");
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 2, "one row a controller: {runs}");
    for (tag, vary, needles) in [
        (
            "combination",
            "\"duration_s\" = [0.05, 6.0]\n\"settle_s\" = [0.01, 5.0]",
            &["vary", "run 2", "duration_s = 0.05, settle_s = 5", "settle_s"][..],
        ),
        (
            "value",
            "\"excitation.frequency_hz\" = [1.0, -2.0]\n\"duration_s\" = [6.0, 8.0]",
            &["vary.excitation.frequency_hz", "value -2"][..],
        ),
    ] {
        let d = dir(tag);
        let f = write_sweep(&d, vary);
        let o = d.join("o");
        common::expect_one_line_error(
            tag,
            &["sweep", f.to_str().unwrap(), "--out", o.to_str().unwrap()],
            needles,
        );
        assert!(!o.exists(), "{tag}: wrote {}", o.display());
    }
}

/// Time series kept for a sweep whose runs together would write more than the 2 GB one run may:
/// refused in one line naming the flag, before any output; the same runs without time series,
/// or fewer of them with, go ahead.
#[test]
fn a_sweep_whose_time_series_would_fill_the_disk_is_refused() {
    let d = dir("ts-size");
    // 20 runs of 4 hours at 0.5 ms: 28.8 M steps of some 500 bytes a run, 290 GB in all.
    let f = write_sweep(
        &d,
        "\"excitation.frequency_hz\" = { from = 1.0, to = 10.0, step = 1.0 }\n\"duration_s\" = [14400.0]",
    );
    let o = d.join("o");
    common::expect_one_line_error(
        "20 x 4 h",
        &["sweep", f.to_str().unwrap(), "--timeseries", "--out", o.to_str().unwrap()],
        &["sweep.toml", "--timeseries", "20 runs", "GB", "limit 2 GB"],
    );
    assert!(!o.exists(), "wrote {}", o.display());
    // Two runs of 6 s with their time series: 12 000 steps each, well inside the limit.
    let f = write_sweep(&d, "\"excitation.frequency_hz\" = [1.0]\n\"duration_s\" = [6.0]");
    let (ok, err) =
        honker(&["sweep", f.to_str().unwrap(), "--timeseries", "--out", o.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(
        o.join("runs/00000/timeseries.csv").exists()
            && o.join("runs/00001/timeseries.csv").exists(),
        "no time series under {}",
        o.display()
    );
}
