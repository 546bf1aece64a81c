//! `honker damper`: bench records from a damper file, a law fitted to them and measured on strokes
//! left out, a force map in a run, plots, and bad bench and map files refused in one line.

use std::path::{Path, PathBuf};

mod common;
use common::{expect_one_line_error, honker_cli};

use mrd::damper::{DamperFile, DamperLaw};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("honker-damper-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(args: &[&str]) -> String {
    let (ok, out) = honker_cli(args);
    assert!(ok, "{args:?}: {out}");
    out
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Bench records of `damper` with 1 % force noise to fit, and noiseless ones of other strokes
/// to hold out (so the hold-out error is the fitted law's against the generating law's).
fn benches(d: &Path, damper: &str) -> (String, String) {
    let (fit, hold) = (d.join("fit.csv"), d.join("hold.csv"));
    let (f, h) = (fit.to_str().unwrap(), hold.to_str().unwrap());
    ok(&["damper", "bench", damper, "--out", f, "--noise", "0.01", "--seed", "7"]);
    let other = ["--amplitudes-mm", "15,40", "--frequencies-hz", "1,2.5"];
    ok(&[&["damper", "bench", damper, "--out", h][..], &other].concat());
    (f.to_string(), h.to_string())
}

/// A law fitted to its own law's records with 1 % force noise comes back within 1 % RMS of the
/// generating law on strokes left out (the noise is what the fit cannot see through; the issue
/// allows 3 %), and says it describes them. Measured: 0.01 % (Bingham), 0.2 % (two-parameter),
/// 0.3 % (Bouc-Wen, from a start read off a Bingham fit, not from the generating values).
#[test]
fn a_law_fitted_to_its_own_records_gives_the_generating_force_on_strokes_left_out() {
    let laws = [
        ("bingham", "bingham"),
        ("hardware-like", "two-parameter"),
        ("spencer-bouc-wen", "bouc-wen"),
    ];
    for (damper, law) in laws {
        let d = tmp(damper);
        let (fit, hold) = benches(&d, damper);
        let out = d.join("fitted.toml");
        let printed = ok(&[
            "damper",
            "fit",
            &fit,
            "--law",
            law,
            "--hold-out",
            &hold,
            "--out",
            out.to_str().unwrap(),
        ]);
        let r = json(&d.join("fit.json"));
        let held_out = r["holdout_rms_rel"].as_f64().unwrap();
        assert!(held_out < 0.01, "{damper} as {law}: hold-out RMS {held_out}: {printed}");
        // the fitted records carry the noise: their error is the noise's 1 %, give or take
        let fitted = r["fit_rms_rel"].as_f64().unwrap();
        assert!((0.008..0.015).contains(&fitted), "{damper}: fit RMS {fitted}");
        assert!(r["verdict"].as_str().unwrap().contains("describes"), "{r}");
        DamperFile::load(&out).unwrap_or_else(|e| panic!("{damper}: the fitted file: {e}"));
    }
}

/// A law fitted to another law's records says plainly that it does not describe them, and the
/// report's error is the one recomputed here from the written file and the records.
#[test]
fn a_law_fitted_to_another_laws_records_says_so_with_the_files_own_error() {
    let d = tmp("cross");
    let (fit, _) = benches(&d, "hardware-like");
    let out = d.join("bingham-of-hardware.toml");
    ok(&["damper", "fit", &fit, "--law", "bingham", "--out", out.to_str().unwrap()]);
    let r = json(&d.join("fit.json"));
    assert!(r["verdict"].as_str().unwrap().contains("does not describe"), "{r}");
    // recomputed: the written file's force at each bench row (a memoryless law)
    let law = DamperFile::load(&out).unwrap().law;
    let mut rdr = csv::Reader::from_path(&fit).unwrap();
    let (mut e2, mut f2) = (0.0, 0.0);
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let x = |k: usize| rec[k].parse::<f64>().unwrap();
        let (current, force, v) = (x(2), x(3), x(4));
        e2 += (law.force(v, current) - force).powi(2);
        f2 += force * force;
    }
    let recomputed = (e2 / f2).sqrt();
    let reported = r["fit_rms_rel"].as_f64().unwrap();
    assert!(reported > 0.05, "a symmetric law on asymmetric data: {reported}");
    assert!(
        (reported - recomputed).abs() < 1e-9 * recomputed,
        "report {reported}, file {recomputed}"
    );
}

/// A map of `paper-sim` (linear in velocity) is paper-sim: in a run on offroad-1 on all four
/// corners it gives paper-sim's mean W, and `clipped-lq` beats passive with it; so does a
/// two-parameter law fitted to paper-sim's bench records.
#[test]
fn a_map_of_paper_sim_runs_as_paper_sim_and_clipped_lq_beats_passive_with_it() {
    let scenario =
        concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/offroad-1-paper-sim.toml");
    let map = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/dampers/paper-sim-map.toml");
    let d = tmp("map-run");
    let w = |controller: &str, damper: &str| {
        let out = d.join(format!("{controller}-{}", damper.len()));
        let set = |axle: &str| format!("dampers.{axle}=\"{damper}\"");
        let (front, rear) = (set("front"), set("rear"));
        let o = out.to_str().unwrap();
        ok(&[
            "run",
            "--scenario",
            scenario,
            "--controller",
            controller,
            "--set",
            &front,
            "--set",
            &rear,
            "--set",
            "duration_s=30",
            "--no-timeseries",
            "--out",
            o,
        ]);
        json(&out.join("summary.json"))["w_mean"].as_f64().unwrap()
    };
    let (passive, clipped) = (w("passive", map), w("clipped-lq", map));
    assert!(clipped < 0.9 * passive, "clipped-lq {clipped} against passive {passive} with the map");
    let own = w("clipped-lq", "paper-sim");
    assert!((clipped - own).abs() <= 1e-6 * own, "map {clipped}, paper-sim {own}");
    // a fitted file runs as it is written: paper-sim fitted as a two-parameter law from its
    // bench records gives paper-sim's W (1e-3: the fit's own error on noiseless records)
    let (fit, _) = benches(&d, "paper-sim");
    let fitted = d.join("paper-sim-fitted.toml");
    ok(&["damper", "fit", &fit, "--law", "two-parameter", "--out", fitted.to_str().unwrap()]);
    let f = fitted.to_str().unwrap();
    let (passive_fit, clipped_fit) = (w("passive", f), w("clipped-lq", f));
    assert!(
        clipped_fit < 0.9 * passive_fit,
        "fitted: clipped-lq {clipped_fit}, passive {passive_fit}"
    );
    assert!((clipped_fit - own).abs() <= 1e-3 * own, "fitted {clipped_fit}, paper-sim {own}");
}

/// `damper plot` draws force against velocity and displacement, over bench records when given.
#[test]
fn plot_draws_both_figures_over_the_records() {
    let d = tmp("plot");
    let (fit, _) = benches(&d, "bingham");
    let out = d.join("fig");
    ok(&["damper", "plot", "spencer-bouc-wen", "--bench", &fit, "--out", out.to_str().unwrap()]);
    for f in [
        "force_velocity.png",
        "force_velocity.svg",
        "force_displacement.png",
        "force_displacement.svg",
    ] {
        let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 5000, "{f}: {len} bytes");
    }
}

/// Bad bench files and maps: one line naming the file and the line or column, exit 2, nothing
/// written.
#[test]
fn bad_bench_files_and_maps_are_refused_in_one_line() {
    let d = tmp("bad");
    let out = d.join("out").join("x.toml");
    let o = out.to_str().unwrap();
    let good: String = (0..50)
        .map(|k| {
            format!(
                "{},{},{},{}\n",
                k as f64 * 0.01,
                0.01 * (k as f64).sin(),
                k / 25,
                100.0 * (k as f64).cos()
            )
        })
        .collect();
    let header = "t_s,x_m,current_a,force_n\n";
    for (tag, text, needle) in [
        ("column", format!("t_s,x_m,force_n\n{good}"), "no column `current_a`"),
        ("nan", format!("{header}{good}0.6,0.0,1,NaN\n"), "line 52"),
        ("time", format!("{header}{good}0.1,0.0,1,1\n"), "does not follow"),
        (
            "still",
            format!(
                "{header}{}",
                good.lines()
                    .map(|l| {
                        let c: Vec<&str> = l.split(',').collect();
                        format!("{},0.0,{},{}\n", c[0], c[2], c[3])
                    })
                    .collect::<String>()
            ),
            "constant",
        ),
        ("one current", format!("{header}{}", good.replace(",1,", ",0,")), "two or more"),
    ] {
        let f = d.join(format!("{}.csv", tag.replace(' ', "-")));
        std::fs::write(&f, text).unwrap();
        let name = f.to_str().unwrap();
        expect_one_line_error(
            tag,
            &["damper", "fit", name, "--law", "bingham", "--out", o],
            &[needle],
        );
        assert!(!out.exists(), "{tag}: wrote {o}");
    }
    // a current that changes every row: a panel each would be hundreds of panels
    let drifting: String = (0..200)
        .map(|k| {
            format!("{},{},{},{}\n", k as f64 * 0.01, 0.01 * (k as f64).sin(), k as f64 * 0.01, 1.0)
        })
        .collect();
    let f = d.join("drifting.csv");
    std::fs::write(&f, format!("{header}{drifting}")).unwrap();
    let plot_out = d.join("plot");
    let plot = [
        "damper",
        "plot",
        "bingham",
        "--bench",
        f.to_str().unwrap(),
        "--out",
        plot_out.to_str().unwrap(),
    ];
    expect_one_line_error("drifting", &plot, &["200 currents", "at most 16"]);
    assert!(!plot_out.exists(), "the plot wrote its folder before refusing");
    let map_toml = d.join("m.toml");
    std::fs::write(&map_toml, "name = \"m\"\ntype = \"map\"\ntable_csv = \"m.csv\"\n").unwrap();
    let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/paper.toml");
    let set = format!("dampers.front=\"{}\"", map_toml.display());
    for (tag, csv, needle) in [
        (
            "push",
            "velocity_mps,current_a,force_n\n-0.1,0,-5\n0.1,0,-5\n-0.1,2,-9\n0.1,2,9\n",
            "line 3",
        ),
        (
            "gap",
            "velocity_mps,current_a,force_n\n-0.1,0,-5\n0.1,0,5\n-0.1,2,-9\n",
            "no row for velocity_mps 0.1 at current_a 2",
        ),
        (
            "falls",
            "velocity_mps,current_a,force_n\n-0.1,0,-5\n0.1,0,5\n-0.1,2,-9\n0.1,2,4\n",
            "line 5",
        ),
    ] {
        std::fs::write(d.join("m.csv"), csv).unwrap();
        let run = ["run", "--scenario", scenario, "--set", &set, "--out", o];
        expect_one_line_error(tag, &run, &["m.csv", needle]);
    }
}
