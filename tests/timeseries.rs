//! `honker run`'s time series: CSV and Parquet hold the same numbers (the Parquet file read back
//! by the Apache `parquet` reader), decimation keeps one step in N, and a series that would fill
//! the disk is refused before anything is written.

use std::path::PathBuf;

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::RowAccessor;

mod common;
use common::{expect_one_line_error, honker_cli};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("honker-ts-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

const PAPER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/paper.toml");

fn run(out: &std::path::Path, extra: &[&str]) {
    let mut args = vec!["run", "--scenario", PAPER, "--out", out.to_str().unwrap()];
    args.extend_from_slice(&["--set", "duration_s=2.0", "--set", "settle_s=0.5"]);
    args.extend_from_slice(extra);
    let (ok, err) = honker_cli(&args);
    assert!(ok, "honker run {extra:?}: {err}");
}

fn csv_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect()
}

#[test]
fn csv_and_parquet_hold_the_same_numbers_and_decimation_keeps_one_step_in_n() {
    let d = tmp("formats");
    run(&d, &["--record-every", "10"]);
    let pq = d.join("ts.parquet");
    run(&d, &["--record-every", "10", "--timeseries", pq.to_str().unwrap()]);
    let csv = csv_rows(&d.join("timeseries.csv"));
    // 2 s at 0.5 ms is 4000 steps; one in ten, the first included.
    assert_eq!(csv.len(), 400, "rows kept");
    for (k, r) in csv.iter().enumerate() {
        let want = k as f64 * 10.0 * 0.0005;
        assert!((r[0] - want).abs() < 1e-9, "row {k}: t = {} s, want {want}", r[0]);
    }
    let reader = SerializedFileReader::new(std::fs::File::open(&pq).unwrap()).unwrap();
    let meta = reader.metadata().file_metadata();
    assert_eq!(meta.num_rows(), 400);
    let names: Vec<String> =
        meta.schema_descr().columns().iter().map(|c| c.name().to_string()).collect();
    assert_eq!(names, honker::app::record::CSV_HEADER.map(String::from).to_vec());
    for (k, row) in reader.get_row_iter(None).unwrap().enumerate() {
        let row = row.unwrap();
        for c in 0..23 {
            // The CSV's shortest decimal reads back to the very double Parquet stores.
            let (a, b) = (row.get_double(c).unwrap(), csv[k][c]);
            assert_eq!(a.to_bits(), b.to_bits(), "row {k} column {}: {a} vs {b}", names[c]);
        }
        assert_eq!(row.get_int(27).unwrap() as f64, csv[k][27]);
    }
}

#[test]
fn no_timeseries_writes_the_summary_alone() {
    let d = tmp("none");
    run(&d, &["--no-timeseries"]);
    assert!(d.join("summary.json").exists());
    assert!(!d.join("timeseries.csv").exists());
}

#[test]
fn a_series_that_would_fill_the_disk_is_refused_before_any_output() {
    let d = tmp("huge");
    let out = d.join("o");
    expect_one_line_error(
        "huge",
        &["run", "--scenario", PAPER, "--out", out.to_str().unwrap(), "--set", "duration_s=1e5"],
        &["paper.toml", "duration_s", "--record-every", "--no-timeseries"],
    );
    assert!(!out.exists(), "output written before the error");
    expect_one_line_error(
        "extension",
        &["run", "--scenario", PAPER, "--out", out.to_str().unwrap(), "--timeseries", "x.json"],
        &["x.json", ".csv or .parquet"],
    );
    assert!(!out.exists(), "output written before the error");
}

/// A disk that fills while the time series is written (Linux's `/dev/full`, behind a `.csv`
/// name) stops the run with one line naming the file, exit 1, and no summary: on the reference
/// model (whose rows are written in the loop's thread), the rapier Honker and the bevy model
/// (whose rows are written on a thread of their own beside the loop).
#[test]
fn a_disk_that_fills_while_the_series_is_written_stops_the_run_naming_the_file() {
    let full = std::path::Path::new("/dev/full");
    assert!(full.exists(), "this test needs Linux's /dev/full");
    let d = tmp("full");
    std::fs::create_dir_all(&d).unwrap();
    let ts = d.join("ts.csv");
    std::os::unix::fs::symlink(full, &ts).unwrap();
    for model in ["reference", "rapier", "bevy"] {
        let out = d.join(model);
        let args = [
            "run",
            "--scenario",
            PAPER,
            "--model",
            model,
            "--out",
            out.to_str().unwrap(),
            "--timeseries",
            ts.to_str().unwrap(),
        ];
        expect_one_line_error(model, &args, &["ts.csv", "time series", "No space left"]);
        assert!(
            !out.join("summary.json").exists(),
            "{model}: a summary written for a run whose series failed"
        );
    }
    std::fs::remove_dir_all(&d).ok();
}

/// `compare` writes each controller's time series as `honker run` would with the same flags:
/// as Parquet, one step in ten, the same bytes as the run's own file; with `--no-timeseries`,
/// the summaries alone.
#[test]
fn compare_writes_each_controllers_series_as_run_does() {
    let d = tmp("compare");
    let out = d.join("compare");
    let short = ["--set", "duration_s=2.0", "--set", "settle_s=0.5"];
    let mut args = vec!["compare", "--scenario", PAPER];
    args.extend_from_slice(&["--controllers", "passive,wheel-load"]);
    args.extend_from_slice(&short);
    args.extend_from_slice(&["--timeseries-format", "parquet", "--record-every", "10"]);
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let (ok, err) = honker_cli(&args);
    assert!(ok, "compare: {err}");
    for c in ["passive", "wheel-load"] {
        let pq = d.join(format!("{c}.parquet"));
        let run_dir = d.join(c);
        run(
            &run_dir,
            &["--controller", c, "--record-every", "10", "--timeseries", pq.to_str().unwrap()],
        );
        let mine = out.join(c).join("timeseries.parquet");
        let rows = SerializedFileReader::new(std::fs::File::open(&mine).unwrap())
            .unwrap()
            .metadata()
            .file_metadata()
            .num_rows();
        assert_eq!(rows, 400, "{c}: rows kept of 4000 steps, one in ten");
        assert!(
            std::fs::read(&mine).unwrap() == std::fs::read(&pq).unwrap(),
            "{c}: compare's series differs from `honker run`'s"
        );
        assert!(!out.join(c).join("timeseries.csv").exists(), "{c}: a CSV too");
    }
    let none = d.join("none");
    let mut args = vec!["compare", "--scenario", PAPER];
    args.extend_from_slice(&["--controllers", "wheel-load", "--no-timeseries"]);
    args.extend_from_slice(&short);
    args.extend_from_slice(&["--out", none.to_str().unwrap()]);
    let (ok, err) = honker_cli(&args);
    assert!(ok, "compare --no-timeseries: {err}");
    let files: Vec<_> = std::fs::read_dir(none.join("wheel-load"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(files, ["summary.json"], "--no-timeseries wrote {files:?}");
    assert!(none.join("compare.json").exists() && none.join("w.png").exists());
}
