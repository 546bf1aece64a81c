//! `honker tune`: a tuning run writes a `[controller]` table that a scenario includes, and bad tune
//! files are one-line errors.

use std::path::Path;

mod common;
use common::{expect_one_line_error, honker_cli};

fn tmp(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("honker-tune-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn assets() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// Hybrid's two gains on one training road: the tuned training figure is no worse than the
/// defaults' (the search starts there and keeps its best), the file it writes is taken by a
/// scenario's `[controller] include` and gives the same run as setting the values by hand.
#[test]
fn a_tuned_table_is_what_an_including_scenario_runs() {
    let d = tmp("hybrid");
    let a = assets();
    let file = d.join("hybrid.toml");
    std::fs::write(
        &file,
        format!(
            "controller = \"hybrid\"\ntrain = [\"{}\"]\nvalidate = [\"{}\"]\nmax_evaluations = 8\n\
             [parameters]\nhybrid_c_nspm = {{ min = 500.0, max = 60000.0, start = 11000.0 }}\n\
             hybrid_alpha = {{ min = 0.01, max = 1.0, start = 0.5 }}\n",
            a.join("tune/train-e-10kmh.toml").display(),
            a.join("tune/train-c-45kmh.toml").display()
        ),
    )
    .unwrap();
    let out = d.join("out");
    let (ok, err) = honker_cli(&["tune", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tune.json")).unwrap()).unwrap();
    let (def, tuned) =
        (result["train_default"][0].as_f64().unwrap(), result["train_tuned"][0].as_f64().unwrap());
    assert!(tuned <= def + 1e-12, "training W/passive: default {def}, tuned {tuned}");
    let table = std::fs::read_to_string(out.join("tuned.toml")).unwrap();
    let value = |key: &str| -> f64 {
        let t: toml::Table = toml::from_str(&table).unwrap();
        t["controller"][key].as_float().unwrap()
    };
    let (c, alpha) = (value("hybrid_c_nspm"), value("hybrid_alpha"));
    let base = std::fs::read_to_string(a.join("tune/train-e-10kmh.toml")).unwrap();
    let inc = d.join("with-include.toml");
    std::fs::write(
        &inc,
        format!("{base}\n[controller]\ninclude = \"{}\"\n", out.join("tuned.toml").display()),
    )
    .unwrap();
    let s_inc = honker::input::scenario::Scenario::load(&inc).unwrap();
    assert_eq!(s_inc.controller.hybrid_c_nspm, c);
    assert_eq!(s_inc.controller.hybrid_alpha, alpha);
    let by_hand = honker::input::scenario::Scenario::load_with(
        a.join("tune/train-e-10kmh.toml"),
        &[
            ("controller.hybrid_c_nspm".into(), toml::Value::Float(c)),
            ("controller.hybrid_alpha".into(), toml::Value::Float(alpha)),
        ],
    )
    .unwrap();
    let w = |s: &honker::input::scenario::Scenario| {
        honker::app::jobs::w_mean(s, "hybrid", "reference").unwrap()
    };
    assert_eq!(w(&s_inc), w(&by_hand));
}

#[test]
fn bad_tune_files_are_one_line_errors() {
    let d = tmp("bad");
    let train = assets().join("tune/train-e-10kmh.toml");
    let good = format!(
        "controller = \"clipped-lq\"\ntrain = [\"{}\"]\nvalidate = []\n\
         [parameters]\nlq_force_weight = {{ min = 1e-3, max = 1.0, start = 0.03 }}\n",
        train.display()
    );
    for (tag, text, needle) in [
        ("key", good.replace("validate", "validat"), "validat"),
        ("range", good.replace("min = 1e-3", "min = -1.0"), "parameters.lq_force_weight"),
        ("controller", good.replace("clipped-lq", "clairvoyant"), "controller"),
        ("param", good.replace("lq_force_weight", "lq_force_wieght"), "lq_force_wieght"),
        ("train", good.replace(&train.display().to_string(), "nope.toml"), "train"),
        (
            // a range past the key's own (hybrid_alpha is a weight in [0, 1])
            "range-end",
            good.replace("clipped-lq", "hybrid").replace(
                "lq_force_weight = { min = 1e-3, max = 1.0, start = 0.03 }",
                "hybrid_alpha = { min = 0.1, max = 7.0, start = 0.5 }",
            ),
            "parameters.hybrid_alpha.max",
        ),
    ] {
        let f = d.join(format!("{tag}.toml"));
        std::fs::write(&f, text).unwrap();
        expect_one_line_error(
            tag,
            &["tune", f.to_str().unwrap(), "--out", d.join("o").to_str().unwrap()],
            &[needle],
        );
    }
    let f = d.join("good.toml");
    std::fs::write(&f, &good).unwrap();
    expect_one_line_error(
        "objective",
        &["tune", f.to_str().unwrap(), "--objective", "w+aw=-1"],
        &["--objective"],
    );
}
