//! Road scenarios on the reference model and the `honker terrain` command.

use std::path::Path;
mod common;
use common::honker_cli as run_cli;

use honker::input::scenario::Scenario;

fn scenario(name: &str) -> Scenario {
    Scenario::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios").join(name))
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn offroad_presets_give_the_paper_field_w_with_stock_dampers() {
    for (name, paper) in [("offroad-1.toml", 0.068), ("offroad-2.toml", 0.0554)] {
        let s = scenario(name);
        assert_eq!(s.damper_names[1], "stock", "{name}: the rear axle keeps its stock dampers");
        let r = honker::app::jobs::summary(&s, "passive", "reference").unwrap();
        common::assert_within(
            r.ride.w_mean,
            paper,
            0.05,
            &format!("{name}: stock mean W, paper field"),
        );
        assert!(
            r.ride.lift_off_s.iter().all(|t| *t == 0.0),
            "{name}: lift-off {:?}",
            r.ride.lift_off_s
        );
        let c = honker::app::jobs::summary(&s, "wheel-load", "reference").unwrap();
        assert!(c.ride.w_mean.is_finite() && c.faults == 0, "{name}: wheel-load {c:?}");
    }
}

#[test]
fn a_class_c_road_at_60_kmh_runs() {
    let s = scenario("class-c-60kmh.toml");
    let r = honker::app::jobs::summary(&s, "wheel-load", "reference").unwrap();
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
        ("class", base.replace("class = \"C\"", "class = \"Z\""), "excitation.terrain.class"),
        ("short", base.replace("length_m = 720.0", "length_m = 100.0"), "excitation.terrain"),
        ("speed", base.replace("speed_mps = 16.6667", "speed_mps = -2.0"), "excitation.speed_mps"),
        ("nyquist", base.replace("seed = 3", "seed = 3\ndx_m = 0.25"), "band_cpm"),
    ] {
        let f = d.join(format!("{tag}.toml"));
        std::fs::write(&f, text).unwrap();
        common::expect_one_line_error(
            tag,
            &["run", "--scenario", f.to_str().unwrap(), "--out", d.join("o").to_str().unwrap()],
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
    assert!(text.starts_with("x_m,z_left_m,z_right_m\n"), "{}", &text[..40]);
    assert_eq!(
        text.lines().count(),
        6402,
        "rows of a 300 m profile at 5 cm after its 20 m run-in, and the header"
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
        let (ok, err) =
            run_cli(&["terrain", "--preset", "offroad-2", "--out", f.to_str().unwrap()]);
        assert!(ok && std::fs::metadata(&f).unwrap().len() > 1000, "{ext}: {err}");
    }
    let (ok, err) =
        run_cli(&["terrain", "--class", "Q", "--out", d.join("q.csv").to_str().unwrap()]);
    assert!(!ok && err.contains("--class") && err.lines().count() == 1, "{err}");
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
            honker::input::scenario::parse_set(&format!(
                "excitation.terrain={{ file = \"{}\" }}",
                file.display()
            ))
            .unwrap(),
            honker::input::scenario::parse_set("duration_s=20.0").unwrap(),
        ];
        let s = Scenario::load_with(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/offroad-1.toml"),
            &sets,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        honker::app::jobs::w_mean(&s, controller, "reference").unwrap()
    };
    for controller in ["passive", "wheel-load"] {
        let base = w(&csv, controller);
        for f in ["lrfi", "ldfi", "krbi", "kdbi"] {
            let x = w(&data.join(format!("reference_{f}.crg")), controller);
            let what = format!("{controller}, {f}: mean W against the CSV's");
            common::assert_within(x, base, 0.005, &what);
        }
    }
}

/// Terrains too large for memory are refused before any work or output, with the figure and the
/// key that lifts it: a route of 1e12 m or at 1e-9 m spacing (2e13 and 7e11 samples against the
/// 2e7 limit), a heightfield a thousand kilometres wide for rapier (1.6e11 points against 1e8), a
/// feature 1e300 m high, a CSV road with heights of 1e300 m. Each was an abort on a failed
/// allocation or a run with NaN metrics.
#[test]
fn terrains_beyond_memory_or_reason_are_refused_before_any_output() {
    let d = std::env::temp_dir().join(format!("honker-roads-big-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/class-c-60kmh.toml"),
    )
    .unwrap();
    let csv = d.join("tall.csv");
    std::fs::write(&csv, "x_m,z_left_m,z_right_m\n0,0,0\n1,1e300,0\n2,0,0\n").unwrap();
    let road_file =
        base.replace("class = \"C\"\nlength_m = 720.0", &format!("file = \"{}\"", csv.display()));
    assert_ne!(road_file, base, "test fixture lacks the class and length lines");
    for (tag, text, model, needles) in [
        (
            "long",
            base.replace("length_m = 720.0", "length_m = 1e12"),
            "reference",
            vec!["excitation.terrain.length_m", "2e7"],
        ),
        (
            "fine",
            base.replace("seed = 3", "seed = 3\ndx_m = 1e-9"),
            "reference",
            vec!["excitation.terrain", "dx_m"],
        ),
        (
            "wide",
            base.replace("seed = 3", "seed = 3\nwidth_m = 1e6"),
            "rapier",
            vec!["excitation.terrain.width_m", "1e8"],
        ),
        (
            "feature",
            base.replace(
                "seed = 3",
                "seed = 3\n[[excitation.terrain.feature]]\nkind = \"step\"\nat_m = 10.0\nheight_m = 1e300",
            ),
            "reference",
            vec!["excitation.terrain.feature[0].height_m"],
        ),
        ("csv", road_file, "reference", vec!["tall.csv", "row 3", "10 km"]),
    ] {
        let f = d.join(format!("{tag}.toml"));
        std::fs::write(&f, text).unwrap();
        let out = d.join(format!("out-{tag}"));
        let args = [
            "run",
            "--scenario",
            f.to_str().unwrap(),
            "--model",
            model,
            "--out",
            out.to_str().unwrap(),
        ];
        common::expect_one_line_error(tag, &args, &needles);
        let code = common::honker().args(args).output().unwrap().status.code();
        assert_eq!(code, Some(2), "{tag}: exit code");
        assert!(!out.exists(), "{tag}: {} was written before the error", out.display());
    }
    common::expect_one_line_error(
        "terrain command",
        &[
            "terrain",
            "--class",
            "C",
            "--length-m",
            "1e12",
            "--out",
            d.join("t.csv").to_str().unwrap(),
        ],
        &["--length-m", "2e7"],
    );
    assert!(!d.join("t.csv").exists(), "the terrain command wrote its output");
}

/// `honker terrain --preset` and `--class` write exactly the road a scenario with that terrain
/// drives, its flat run-in included: the scenario on the exported CSV gives the preset's mean W
/// to the bit (offroad-1's first 22 s, passive and clipped-lq; a class D road of 300 m).
#[test]
fn an_exported_terrain_is_the_road_its_scenario_drives() {
    let dir = std::env::temp_dir().join(format!("honker-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    let text = std::fs::read_to_string(base.join("offroad-1-paper-sim.toml")).unwrap();
    for (flags, terrain) in [
        (&["--preset", "offroad-1"][..], "preset = \"offroad-1\"\nseed = 1"),
        (
            &["--class", "D", "--length-m", "300", "--seed", "3"][..],
            "class = \"D\"\nlength_m = 300.0\nseed = 3",
        ),
    ] {
        let csv = dir.join(format!("{}.csv", flags[1]));
        let mut args = vec!["terrain", "--out", csv.to_str().unwrap()];
        args.extend_from_slice(flags);
        let (ok, err) = run_cli(&args);
        assert!(ok, "{err}");
        let own = text.replace("preset = \"offroad-1\"\nseed = 1", terrain);
        let from_file = text.replace(
            "preset = \"offroad-1\"\nseed = 1",
            &format!("file = {:?}", csv.to_str().unwrap()),
        );
        for controller in ["passive", "clipped-lq"] {
            let w = |t: &str| {
                let mut s =
                    honker::input::scenario::Scenario::parse("export.toml", t, &base).unwrap();
                s.duration_s = 22.0;
                honker::app::jobs::w_mean(&s, controller, "reference").unwrap()
            };
            let (a, b) = (w(&own), w(&from_file));
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{flags:?}, {controller}: mean W {a} from the terrain table, {b} from its export"
            );
        }
    }
}
