//! A run's memory does not grow with its length: the time series streams to disk.

mod common;

fn peak_mb(duration_s: f64) -> f64 {
    peak_mb_on("reference", duration_s)
}

/// Peak RSS (MB) of a paper-case run of `duration_s` on `model` with its whole time series.
fn peak_mb_on(model: &str, duration_s: f64) -> f64 {
    let d = std::env::temp_dir()
        .join(format!("honker-mem-{}-{model}-{duration_s}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/paper.toml"
    ))
    .unwrap();
    let f = d.join("s.toml");
    std::fs::write(&f, base.replace("duration_s = 12.0", &format!("duration_s = {duration_s}")))
        .unwrap();
    let (ok, err) = common::honker_cli(&[
        "run",
        "--scenario",
        f.to_str().unwrap(),
        "--controller",
        "wheel-load",
        "--model",
        model,
        "--out",
        d.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let rows = std::fs::read_to_string(d.join("timeseries.csv")).unwrap().lines().count() - 1;
    assert_eq!(rows as f64, (duration_s / 0.0005).round(), "time series rows");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    s["peak_rss_mb"].as_f64().expect("peak_rss_mb in summary.json (Linux)")
}

#[test]
fn memory_stays_flat_as_the_duration_doubles() {
    let a = peak_mb(60.0);
    let b = peak_mb(120.0);
    assert!(
        b < a * 1.15 + 1.0,
        "peak RSS {a:.1} MB for 60 s, {b:.1} MB for 120 s: it grows with the run"
    );
}

/// The bevy model hands its rows to the time series as it goes: it kept every row of the run
/// until its end (240 bytes a step: 1.7 GB for an hour at the paper case's 2 kHz; measured
/// before: 21.9 MB for 20 s, 36.4 MB for 60 s; now 14.0 and 14.2 MB).
#[test]
fn on_bevy_memory_stays_flat_as_the_duration_triples() {
    let a = peak_mb_on("bevy", 20.0);
    let b = peak_mb_on("bevy", 60.0);
    // 40 s more of rows kept would be 19 MB; the allowance is the reference test's.
    assert!(
        b < a * 1.15 + 1.0,
        "bevy: peak RSS {a:.1} MB for 20 s, {b:.1} MB for 60 s: it grows with the run"
    );
}
