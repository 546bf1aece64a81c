//! Structure-aware fuzzing of every input parser: the shipped files (scenarios, damper files, the
//! URDF, terrain files, sweeps) and generated CSV, PNG and OpenCRG roads, mutated where their
//! structure is (a TOML value, an XML attribute, a CSV cell, a CRG header line or channel, a PNG's
//! size and scale chunks), must give `Ok` or a one-line `Err`, never a panic; and what is `Ok` must
//! build (a scenario's vehicle, controller and road) or hold finite heights (a road file).
//!
//! A fixed seed and a fixed number of cases per target in CI. Longer runs:
//! `HONKER_FUZZ_CASES=20000 HONKER_FUZZ_SEED=7 cargo test --release --test fuzz`
//! (`HONKER_FUZZ_SECONDS` bounds each target's time, 20 s by default). A failing case is written
//! to `target/fuzz-failures/` to be replayed.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn env_or(key: &str, default: u64) -> u64 {
    std::env::var(key).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Cases per target, the seed, and the time bound of one target.
fn budget() -> (u64, u64, Duration) {
    (
        env_or("HONKER_FUZZ_CASES", 300),
        env_or("HONKER_FUZZ_SEED", 1),
        Duration::from_secs(env_or("HONKER_FUZZ_SECONDS", 20)),
    )
}

/// Run `check` on `cases` mutated inputs; a panic, a multi-line error or a failed check writes the
/// input to `target/fuzz-failures/` and fails the test naming it.
fn fuzz(
    target: &str,
    mut make: impl FnMut(&mut ChaCha8Rng) -> Vec<u8>,
    check: impl Fn(&[u8]) -> Result<(), String>,
) {
    let (cases, seed, limit) = budget();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let started = Instant::now();
    let mut done = 0;
    for case in 0..cases {
        if started.elapsed() > limit {
            break;
        }
        let input = make(&mut rng);
        let verdict = catch_unwind(AssertUnwindSafe(|| check(&input)));
        let problem = match verdict {
            Ok(Ok(())) => None,
            Ok(Err(m)) => Some(m),
            Err(p) => Some(format!(
                "panicked: {}",
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default()
            )),
        };
        if let Some(m) = problem {
            let dir = root().join("target/fuzz-failures");
            std::fs::create_dir_all(&dir).unwrap();
            let f = dir.join(format!("{target}-seed{seed}-case{case}"));
            std::fs::write(&f, &input).unwrap();
            panic!("{target}, case {case} (seed {seed}): {m}; input in {}", f.display());
        }
        done += 1;
    }
    assert!(done > 0, "{target}: no case ran");
}

/// An error must be one line, and a readable one: no number of more than 24 digits in it (a
/// `{}` of `1e300` is 301).
fn one_line(e: impl std::fmt::Display) -> Result<(), String> {
    let s = e.to_string();
    let longest = s.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0);
    if s.contains('\n') || s.trim().is_empty() {
        Err(format!("error is not one line: {s:?}"))
    } else if longest > 24 {
        Err(format!("a number of {longest} digits in the error: {s:?}"))
    } else {
        Ok(())
    }
}

const NUMBERS: [f64; 12] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    -1.0,
    0.0,
    1e300,
    -1e300,
    1e-300,
    1e9,
    0.5,
    3.0,
    -0.0,
];

fn pool_value(rng: &mut ChaCha8Rng) -> toml::Value {
    use toml::Value::*;
    match rng.random_range(0..8) {
        0..=2 => Float(NUMBERS[rng.random_range(0..NUMBERS.len())]),
        3 => Integer([0, -1, 1, i64::MAX, i64::MIN, 1_000_000_000][rng.random_range(0..6)]),
        4 => String(
            ["", "x", "FL", "stock", "exact", "sine", "road", "../nope.toml"]
                [rng.random_range(0..8)]
            .into(),
        ),
        5 => Array(match rng.random_range(0..3) {
            0 => vec![],
            1 => vec![Float(1.0), Float(2.0), Float(3.0)],
            _ => vec![Float(f64::NAN); 5],
        }),
        6 => Boolean(rng.random_bool(0.5)),
        _ => Table(toml::Table::new()),
    }
}

/// Every value's path in a TOML table (keys and array indices).
fn paths(v: &toml::Value, here: &mut Vec<PathStep>, out: &mut Vec<Vec<PathStep>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                here.push(PathStep::Key(k.clone()));
                out.push(here.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                here.push(PathStep::Index(i));
                out.push(here.clone());
                paths(x, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

#[derive(Clone)]
enum PathStep {
    Key(String),
    Index(usize),
}

fn at<'a>(v: &'a mut toml::Value, path: &[PathStep]) -> Option<&'a mut toml::Value> {
    let mut cur = v;
    for p in path {
        cur = match (p, cur) {
            (PathStep::Key(k), toml::Value::Table(t)) => t.get_mut(k)?,
            (PathStep::Index(i), toml::Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// One to three mutations of a TOML document: a value replaced from the pool, a key removed, an
/// unknown key added, or a value moved to another key.
fn mutate_toml(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut doc = toml::Value::Table(text.parse().expect("a shipped file parses"));
    for _ in 0..rng.random_range(1..=3) {
        let mut all = Vec::new();
        paths(&doc, &mut Vec::new(), &mut all);
        if all.is_empty() {
            break;
        }
        let p = all[rng.random_range(0..all.len())].clone();
        match rng.random_range(0..10) {
            0..=5 => {
                if let Some(v) = at(&mut doc, &p) {
                    *v = pool_value(rng);
                }
            }
            6 | 7 => {
                let (last, parent) = p.split_last().expect("a path has a step");
                match (last, at(&mut doc, parent)) {
                    (PathStep::Key(k), Some(toml::Value::Table(t))) => {
                        t.remove(k);
                    }
                    (PathStep::Index(i), Some(toml::Value::Array(a))) => {
                        a.remove(*i);
                    }
                    _ => {}
                }
            }
            8 => {
                if let Some(toml::Value::Table(t)) = at(&mut doc, &p[..p.len() - 1]) {
                    t.insert("colour_m".into(), pool_value(rng));
                }
            }
            _ => {
                let q = all[rng.random_range(0..all.len())].clone();
                let moved = at(&mut doc, &q).map(|v| v.clone());
                if let (Some(m), Some(v)) = (moved, at(&mut doc, &p)) {
                    *v = m;
                }
            }
        }
    }
    toml::to_string(&doc).unwrap_or_default()
}

fn shipped(dir: &str) -> Vec<(PathBuf, String)> {
    let mut files: Vec<_> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let t = std::fs::read_to_string(&p).unwrap();
            (p, t)
        })
        .collect()
}

/// [`fuzz`] on the shipped TOML files of `dir`, mutated, handed to `check` as text.
fn fuzz_shipped_toml(target: &str, dir: &str, check: impl Fn(&str) -> Result<(), String>) {
    let files = shipped(dir);
    fuzz(
        target,
        |rng| mutate_toml(&files[rng.random_range(0..files.len())].1, rng).into_bytes(),
        |input| check(std::str::from_utf8(input).unwrap_or("")),
    );
}

#[test]
fn mutated_scenarios_parse_or_fail_in_one_line_and_what_parses_builds() {
    let base = root().join("assets/scenarios");
    fuzz_shipped_toml("scenario", "assets/scenarios", |text| {
        match honker::input::scenario::Scenario::parse("fuzz.toml", text, &base) {
            Err(e) => one_line(e),
            Ok(s) => {
                let params = honker::app::jobs::vehicle_params(&s).map_err(|e| e.to_string())?;
                for c in ["passive", "wheel-load", "clipped-lq"] {
                    if let Err(e) = honker::app::jobs::make_controller(c, &s, &params) {
                        one_line(e)?;
                    }
                }
                match honker::model::road_for(&s, &params) {
                    Err(e) => one_line(e),
                    Ok(_) => Ok(()),
                }
            }
        }
    });
}

#[test]
fn mutated_damper_files_parse_or_fail_in_one_line() {
    fuzz_shipped_toml("damper", "assets/dampers", |text| {
        match mrd::damper::DamperFile::parse(Path::new("fuzz.toml"), text) {
            Err(e) => one_line(e),
            Ok(d) => {
                use mrd::damper::DamperLaw;
                let [lo, hi] = d.law.current_range();
                for v in [-1.0, -0.01, 0.0, 0.01, 1.0] {
                    let f = d.law.force(v, 0.5 * (lo + hi));
                    if !f.is_finite() {
                        return Err(format!("a checked law gives {f} N at {v} m/s"));
                    }
                }
                Ok(())
            }
        }
    });
}

#[test]
fn mutated_terrain_files_parse_or_fail_in_one_line_and_what_parses_generates() {
    fuzz_shipped_toml("terrain", "assets/terrain", |text| {
        match terrain::TerrainSpec::from_toml("fuzz.toml", text, Path::new(".")) {
            Err(e) => one_line(e),
            Ok(spec) => match spec.profile() {
                Err(e) => one_line(e),
                Ok(p) if p.left_m.iter().chain(&p.right_m).all(|z| z.is_finite()) => Ok(()),
                Ok(_) => Err("a checked terrain has heights that are not finite".into()),
            },
        }
    });
}

#[test]
fn mutated_sweeps_load_or_fail_in_one_line() {
    let dir = std::env::temp_dir().join(format!("honker-fuzz-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(root().join("assets/scenarios/paper.toml"), dir.join("paper.toml")).unwrap();
    let text = std::fs::read_to_string(root().join("assets/sweeps/paper-frequency.toml"))
        .unwrap()
        .replace("../scenarios/paper.toml", "paper.toml");
    let file = dir.join("fuzz.toml");
    fuzz(
        "sweep",
        |rng| mutate_toml(&text, rng).into_bytes(),
        |input| {
            std::fs::write(&file, input).unwrap();
            match honker::input::sweep::Sweep::load(&file) {
                Err(e) => one_line(e),
                Ok(_) => Ok(()),
            }
        },
    );
}

/// An attribute value of the URDF replaced (a number that is not finite or out of range, a word,
/// a wrong count of numbers, another attribute's value), or a `honker:` element dropped.
fn mutate_urdf(text: &str, rng: &mut ChaCha8Rng) -> String {
    const WORDS: [&str; 12] =
        ["nan", "inf", "-1", "0", "1e300", "-1e300", "heavy", "", "1 2", "1 2 3 4", "XX", "1e-9"];
    let mut s = text.to_string();
    for _ in 0..rng.random_range(1..=3) {
        let values: Vec<(usize, usize)> = s
            .match_indices("=\"")
            .filter_map(|(i, _)| s[i + 2..].find('"').map(|j| (i + 2, i + 2 + j)))
            .collect();
        if rng.random_range(0..6) == 0 {
            let lines: Vec<&str> = s.lines().collect();
            let ext: Vec<usize> = (0..lines.len())
                .filter(|&i| lines[i].trim_start().starts_with("<honker:"))
                .collect();
            if let Some(&drop) = ext.get(rng.random_range(0..ext.len().max(1))) {
                s = lines
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != drop)
                    .map(|(_, l)| *l)
                    .collect::<Vec<_>>()
                    .join("\n");
            }
            continue;
        }
        let (a, b) = values[rng.random_range(0..values.len())];
        let new = if rng.random_bool(0.8) {
            WORDS[rng.random_range(0..WORDS.len())].to_string()
        } else {
            let (c, d) = values[rng.random_range(0..values.len())];
            s[c..d].to_string()
        };
        s.replace_range(a..b, &new);
    }
    s
}

#[test]
fn mutated_urdfs_parse_or_fail_in_one_line() {
    let text = std::fs::read_to_string(root().join("assets/honker.urdf")).unwrap();
    fuzz(
        "urdf",
        |rng| mutate_urdf(&text, rng).into_bytes(),
        |input| {
            let text = std::str::from_utf8(input).unwrap_or("");
            match mrd::urdf::HonkerUrdf::parse("fuzz.urdf", text) {
                Err(e) => one_line(e),
                Ok(u) => u.params.check().map_err(|e| format!("parsed, but: {e}")),
            }
        },
    );
}

#[test]
fn mutated_csv_roads_read_or_fail_in_one_line() {
    let mut base = String::from("x_m,z_left_m,z_right_m\n");
    for i in 0..40 {
        let x = i as f64 * 0.05;
        base += &format!("{x},{},{}\n", 0.01 * (3.0 * x).sin(), 0.01 * (2.0 * x).cos());
    }
    let file = std::env::temp_dir().join(format!("honker-fuzz-{}.csv", std::process::id()));
    fuzz(
        "csv",
        |rng| {
            let mut rows: Vec<Vec<String>> =
                base.lines().map(|l| l.split(',').map(str::to_string).collect()).collect();
            for _ in 0..rng.random_range(1..=3) {
                let r = rng.random_range(0..rows.len());
                match rng.random_range(0..5) {
                    0 => {
                        rows.remove(r);
                    }
                    1 => rows[r].push("1".into()),
                    2 => {
                        rows[r].pop();
                    }
                    _ => {
                        let c = rng.random_range(0..rows[r].len().max(1));
                        if let Some(cell) = rows[r].get_mut(c) {
                            *cell = ["nan", "inf", "1e300", "-1", "", "x", "1e-300", "0"]
                                [rng.random_range(0..8)]
                            .into();
                        }
                    }
                }
            }
            rows.iter().map(|r| r.join(",")).collect::<Vec<_>>().join("\n").into_bytes()
        },
        |input| {
            std::fs::write(&file, input).unwrap();
            match terrain::io::read_csv(&file, 1.63) {
                Err(e) => one_line(e),
                Ok(p)
                    if p.left_m.iter().chain(&p.right_m).all(|z| z.is_finite()) && p.dx_m > 0.0 =>
                {
                    Ok(())
                }
                Ok(_) => Err("a read road has heights that are not finite".into()),
            }
        },
    );
}

#[test]
fn mutated_opencrg_files_read_or_fail_in_one_line() {
    let dir = root().join("terrain/tests/data/opencrg");
    let mut files: Vec<Vec<u8>> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("crg"))
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    files.sort();
    fuzz(
        "opencrg",
        |rng| {
            let bytes = &files[rng.random_range(0..files.len())];
            let data = bytes.windows(4).position(|w| w == b"$$$$").unwrap_or(bytes.len());
            let head = String::from_utf8_lossy(&bytes[..data]).into_owned();
            let mut lines: Vec<String> = head.lines().map(str::to_string).collect();
            let mut tail = bytes[data..].to_vec();
            for _ in 0..rng.random_range(1..=3) {
                match rng.random_range(0..6) {
                    0 => {
                        // the data cut short (or gone)
                        let keep = rng.random_range(0..tail.len().max(1));
                        tail.truncate(keep);
                    }
                    1 if !lines.is_empty() => {
                        lines.remove(rng.random_range(0..lines.len()));
                    }
                    _ => {
                        let with_value: Vec<usize> = (0..lines.len())
                            .filter(|&i| lines[i].contains('=') || lines[i].contains(':'))
                            .collect();
                        if let Some(&i) =
                            with_value.get(rng.random_range(0..with_value.len().max(1)))
                        {
                            let sep = if lines[i].contains('=') { '=' } else { ':' };
                            let key = lines[i].split(sep).next().unwrap_or("").to_string();
                            let word = [
                                "nan",
                                "1e999",
                                "-1",
                                "0",
                                "1e300",
                                "x",
                                "",
                                "long section 1,m",
                                "reference line phi,rad",
                                "1e-300",
                            ][rng.random_range(0..10)];
                            lines[i] = format!("{key}{sep} {word}");
                        }
                    }
                }
            }
            let mut out = lines.join("\n").into_bytes();
            out.push(b'\n');
            out.extend_from_slice(&tail);
            out
        },
        |input| match terrain::crg::parse(Path::new("fuzz.crg"), input) {
            Err(e) => one_line(e),
            Ok(c) => {
                let p = c.tracks(1.63);
                if p.left_m.iter().chain(&p.right_m).all(|z| z.is_finite()) {
                    Ok(())
                } else {
                    Err("a read road has heights that are not finite".into())
                }
            }
        },
    );
}

#[test]
fn generated_png_heightmaps_read_or_fail_in_one_line() {
    let file = std::env::temp_dir().join(format!("honker-fuzz-{}.png", std::process::id()));
    fuzz(
        "png",
        |rng| {
            let (w, h) =
                ([1u32, 2, 3, 17][rng.random_range(0..4)], [1u32, 2, 5][rng.random_range(0..3)]);
            let sixteen = rng.random_bool(0.8);
            let mut buf = Vec::new();
            {
                let mut enc = png::Encoder::new(&mut buf, w, h);
                enc.set_color(png::ColorType::Grayscale);
                enc.set_depth(if sixteen { png::BitDepth::Sixteen } else { png::BitDepth::Eight });
                for k in ["x0_m", "dx_m", "dy_m", "z_min_m", "z_max_m"] {
                    if rng.random_range(0..8) == 0 {
                        continue; // a scale chunk missing
                    }
                    let v = if rng.random_bool(0.5) {
                        format!("{:e}", NUMBERS[rng.random_range(0..NUMBERS.len())])
                    } else {
                        ["0.05", "0.1", "-0.2", "1.5", "x", ""][rng.random_range(0..6)].to_string()
                    };
                    enc.add_text_chunk(k.into(), v).unwrap();
                }
                let mut wr = enc.write_header().unwrap();
                let n = (w * h) as usize * if sixteen { 2 } else { 1 };
                let data: Vec<u8> = (0..n).map(|_| rng.random()).collect();
                wr.write_image_data(&data).unwrap();
            }
            buf
        },
        |input| {
            std::fs::write(&file, input).unwrap();
            match terrain::io::read_png(&file) {
                Err(e) => one_line(e),
                Ok(hf) if hf.heights_m.iter().all(|z| z.is_finite()) => Ok(()),
                Ok(_) => Err("a read heightmap has heights that are not finite".into()),
            }
        },
    );
}
