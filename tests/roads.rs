//! Road scenarios on the reference model and the `honker terrain` command.

use std::path::Path;
mod common;
use common::honker_cli as run_cli;

use honker::scenario::Scenario;

fn scenario(name: &str) -> Scenario {
    Scenario::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/scenarios")
            .join(name),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn offroad_presets_give_the_paper_field_w_with_stock_dampers() {
    for (name, paper) in [("offroad-1.toml", 0.068), ("offroad-2.toml", 0.0554)] {
        let s = scenario(name);
        assert_eq!(
            s.damper_names[1], "stock",
            "{name}: the rear axle keeps its stock dampers"
        );
        let r = honker::jobs::run(&s, "passive", "reference", None, None).unwrap();
        let rel = (r.ride.w_mean - paper).abs() / paper;
        assert!(
            rel < 0.05,
            "{name}: stock mean W {:.4}, paper field {paper} ({:.1} %)",
            r.ride.w_mean,
            rel * 100.0
        );
        assert!(
            r.ride.lift_off_s.iter().all(|t| *t == 0.0),
            "{name}: lift-off {:?}",
            r.ride.lift_off_s
        );
        let c = honker::jobs::run(&s, "wheel-load", "reference", None, None).unwrap();
        assert!(
            c.ride.w_mean.is_finite() && c.faults == 0,
            "{name}: wheel-load {c:?}"
        );
    }
}

#[test]
fn a_class_c_road_at_60_kmh_runs() {
    let s = scenario("class-c-60kmh.toml");
    let r = honker::jobs::run(&s, "wheel-load", "reference", None, None).unwrap();
    assert!(
        r.ride.w_mean > 0.02 && r.ride.w_mean < 0.3,
        "class C at 60 km/h: mean W {}",
        r.ride.w_mean
    );
}

#[test]
fn road_scenario_errors_name_the_key() {
    let d = std::env::temp_dir().join(format!("honker-roads-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/class-c-60kmh.toml"),
    )
    .unwrap();
    for (tag, text, needle) in [
        (
            "class",
            base.replace("class = \"C\"", "class = \"Z\""),
            "excitation.terrain.class",
        ),
        (
            "short",
            base.replace("length_m = 720.0", "length_m = 100.0"),
            "excitation.terrain",
        ),
        (
            "speed",
            base.replace("speed_mps = 16.6667", "speed_mps = -2.0"),
            "excitation.speed_mps",
        ),
        (
            "nyquist",
            base.replace("seed = 3", "seed = 3\ndx_m = 0.25"),
            "band_cpm",
        ),
    ] {
        let f = d.join(format!("{tag}.toml"));
        std::fs::write(&f, text).unwrap();
        common::expect_one_line_error(
            tag,
            &[
                "run",
                "--scenario",
                f.to_str().unwrap(),
                "--out",
                d.join("o").to_str().unwrap(),
            ],
            &[needle, &format!("{tag}.toml")],
        );
    }
}

#[test]
fn terrain_command_writes_csv_crg_png_and_plots() {
    let d = std::env::temp_dir().join(format!("honker-terrain-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let csv = d.join("d.csv");
    let (ok, err) = run_cli(&[
        "terrain",
        "--class",
        "D",
        "--length-m",
        "300",
        "--dx-m",
        "0.05",
        "--seed",
        "11",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("x_m,z_left_m,z_right_m\n"),
        "{}",
        &text[..40]
    );
    assert_eq!(
        text.lines().count(),
        6002,
        "rows of a 300 m profile at 5 cm"
    );
    assert!(d.join("d_psd.png").exists() && d.join("d_psd.svg").exists());
    let again = d.join("again.csv");
    assert!(
        run_cli(&[
            "terrain",
            "--class",
            "D",
            "--length-m",
            "300",
            "--seed",
            "11",
            "--out",
            again.to_str().unwrap()
        ])
        .0
    );
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        std::fs::read(&again).unwrap(),
        "same seed, different bytes"
    );
    for ext in ["crg", "png"] {
        let f = d.join(format!("o.{ext}"));
        let (ok, err) = run_cli(&[
            "terrain",
            "--preset",
            "offroad-2",
            "--out",
            f.to_str().unwrap(),
        ]);
        assert!(
            ok && std::fs::metadata(&f).unwrap().len() > 1000,
            "{ext}: {err}"
        );
    }
    let (ok, err) = run_cli(&[
        "terrain",
        "--class",
        "Q",
        "--out",
        d.join("q.csv").to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("--class") && err.lines().count() == 1,
        "{err}"
    );
    let (ok, err) = run_cli(&[
        "terrain",
        "--class",
        "C",
        "--length-m",
        "-3",
        "--out",
        d.join("q.csv").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("--length-m"), "{err}");
}

/// Files written by the ASAM reference writer (`pycrg.write`, LRFI, LDFI, KRBI, KDBI, long
/// sections at v = -0.815 / +0.815 m) drive a run to the mean W of the same road as CSV within
/// 0.5 % (the single-precision formats round heights to 1e-7 m or float precision).
#[test]
fn reference_written_opencrg_files_drive_runs_like_their_csv() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("terrain/tests/data/opencrg");
    let d = std::env::temp_dir().join(format!("honker-crg-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let ldfi = terrain::crg::read(&data.join("reference_ldfi.crg")).unwrap();
    let csv = d.join("road.csv");
    terrain::io::write_csv(&ldfi.tracks(1.63), &csv).unwrap();
    let w = |file: &Path, controller: &str| {
        let sets = [
            honker::scenario::parse_set(&format!(
                "excitation.terrain={{ file = \"{}\" }}",
                file.display()
            ))
            .unwrap(),
            honker::scenario::parse_set("duration_s=20.0").unwrap(),
        ];
        let s = Scenario::load_with(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/offroad-1.toml"),
            &sets,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        honker::jobs::run(&s, controller, "reference", None, None)
            .unwrap()
            .ride
            .w_mean
    };
    for controller in ["passive", "wheel-load"] {
        let base = w(&csv, controller);
        for f in ["lrfi", "ldfi", "krbi", "kdbi"] {
            let x = w(&data.join(format!("reference_{f}.crg")), controller);
            let rel = (x - base).abs() / base;
            assert!(
                rel < 0.005,
                "{controller}, {f}: mean W {x:.5} against the CSV's {base:.5} ({:.3} %)",
                rel * 100.0
            );
        }
    }
}
