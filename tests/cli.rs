//! The `honker` command line: outputs of `run` and `compare`, one-line errors for bad input.

use std::path::{Path, PathBuf};
mod common;
use common::{expect_one_line_error, honker, honker_cli};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("honker-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const GOOD: &str = r#"duration_s = 3.0
settle_s = 1.0
dt_s = 0.0005
[excitation]
kind = "sine"
amplitude_m = 0.05
frequency_hz = 2.25
phase_rad = [0.0, 3.14159265, -1.5707963, 1.5707963]
[dampers]
front = "paper-sim"
rear = "paper-sim"
"#;

fn expect_error(dir: &Path, name: &str, text: &str, args: &[&str], needles: &[&str]) {
    let file = dir.join(name);
    std::fs::write(&file, text).unwrap();
    let (file, out) = (file.to_str().unwrap(), dir.join("o"));
    let mut all = vec!["run", "--scenario", file, "--out", out.to_str().unwrap()];
    all.extend_from_slice(args);
    expect_one_line_error(name, &all, needles);
}

#[test]
fn bad_scenarios_get_one_line_errors_naming_file_and_key() {
    let d = tmp("bad");
    // a file `name`, the good scenario with `from` made `to`: its error names the file and `needles`
    let edited = |name: &str, from: &str, to: &str, needles: &[&str]| {
        expect_error(&d, name, &GOOD.replace(from, to), &[], &[&[name], needles].concat())
    };
    edited("unknown.toml", "settle_s", "gravel = 1\nsettle_s", &["gravel"]);
    edited("negdt.toml", "dt_s = 0.0005", "dt_s = -0.001", &["`dt_s`"]);
    edited("settle.toml", "settle_s = 1.0", "settle_s = 9.0", &["`settle_s`"]);
    let phase = "[0.0, 3.14159265, -1.5707963, 1.5707963]";
    edited("phase.toml", phase, "[0.0, 3.14, 1.57]", &["`excitation.phase_rad`", "found 3"]);
    let (bad, needles) =
        (["--controller", "clairvoyant"], ["--controller", "clairvoyant", "wheel-load"]);
    expect_error(&d, "ctrl.toml", GOOD, &bad, &needles);
    expect_error(&d, "model.toml", GOOD, &["--model", "abacus"], &["--model", "abacus"]);
    let damper = ["`dampers.front`", "nope.toml"];
    edited("damper.toml", "front = \"paper-sim\"", "front = \"nope.toml\"", &damper);
    edited("kind.toml", "kind = \"sine\"", "kind = \"earthquake\"", &["`excitation.kind`"]);
    let friction = "[vehicle]\nleaf_friction_n = 400.0\n[excitation]";
    edited("halffriction.toml", "[excitation]", friction, &["`vehicle.leaf_friction_decay_m`"]);
    let friction = "[vehicle]\nleaf_friction_n = -1.0\nleaf_friction_decay_m = 0.005\n[excitation]";
    edited("negfriction.toml", "[excitation]", friction, &["`vehicle.leaf_friction_n`"]);
    expect_error(&d, "syntax.toml", "duration_s = = 3", &[], &["syntax.toml", "line 1"]);
    let out = honker().args(["run", "--scenario", "/no/such/scenario.toml"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/scenario.toml"));
}

#[test]
fn run_writes_summary_and_time_series() {
    let d = tmp("run");
    let file = d.join("s.toml");
    std::fs::write(&file, GOOD).unwrap();
    let out_dir = d.join("out");
    let (f, o) = (file.to_str().unwrap(), out_dir.to_str().unwrap());
    let (ok, err) = honker_cli(&[
        "run",
        "--scenario",
        f,
        "--controller",
        "wheel-load",
        "--model",
        "reference",
        "--out",
        o,
    ]);
    assert!(ok, "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    // every field `honker ci` may gate, and what says which run it was
    let more = ["solver_failures", "sim_s", "wall_s", "steps", "scenario", "controller"];
    for key in honker::app::ci::GATED.iter().chain(&more).chain(&["model", "version"]) {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}: {summary}");
    }
    assert_eq!(summary["steps"], 6000, "{summary}");
    assert_eq!(summary["controller"], "wheel-load");
    assert_eq!(summary["dlc"].as_array().unwrap().len(), 4);
    let w = summary["w_mean"].as_f64().unwrap();
    assert!(w > 0.01 && w < 0.5, "w_mean {w}");
    let csv = std::fs::read_to_string(out_dir.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    for col in ["t_s", "w", "w_hat", "dn_fl_n", "v_rr_mps", "f_fr_n", "i_rl_a"] {
        assert!(header.split(',').any(|h| h == col), "CSV header lacks {col}: {header}");
    }
    assert_eq!(lines.count(), 6000, "CSV rows");
}

#[test]
fn compare_draws_every_controller() {
    let d = tmp("compare");
    let file = d.join("s.toml");
    std::fs::write(&file, GOOD).unwrap();
    let out_dir = d.join("out");
    let (f, o) = (file.to_str().unwrap(), out_dir.to_str().unwrap());
    let out = honker()
        .args(["compare", "--scenario", f, "--controllers", "passive,skyhook,wheel-load"])
        .args(["--out", o])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for c in ["passive", "skyhook", "wheel-load"] {
        assert!(stdout.contains(c), "table lacks {c}: {stdout}");
        assert!(out_dir.join(c).join("summary.json").exists(), "{c}/summary.json missing");
    }
    for f in ["w.png", "w.svg", "currents.png", "currents.svg"] {
        let len = std::fs::metadata(out_dir.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 5000, "{f}: {len} bytes");
    }
}

/// Every file under `dir` (relative path, bytes), JSON files with their wall-clock fields
/// (`wall_s`, `real_time_factor`, `peak_rss_mb`) taken out, which no two runs share.
fn outputs_but_for_the_clock(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                for k in ["wall_s", "real_time_factor", "peak_rss_mb"] {
                    m.remove(k);
                }
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut files = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
                continue;
            }
            let mut bytes = std::fs::read(&p).unwrap();
            if p.extension().is_some_and(|x| x == "json") {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                strip(&mut v);
                bytes = v.to_string().into_bytes();
            }
            files.push((p.strip_prefix(dir).unwrap().to_path_buf(), bytes));
        }
    }
    files.sort();
    files
}

/// Run `honker` with `args` and `--out out_dir` on a thread pool of `threads`, and expect it to
/// succeed.
fn on_threads(threads: &str, args: &[&[&str]], out_dir: &Path) {
    let out = honker()
        .env("RAYON_NUM_THREADS", threads)
        .args(args.concat())
        .args(["--out", out_dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{threads} threads: {}", String::from_utf8_lossy(&out.stderr));
}

/// `compare` runs its controllers, the stock damper and the bound side by side on the thread
/// pool. What it writes (each controller's time series and summary, compare.json, the figures
/// in PNG and SVG) is what one thread, running them one at a time, writes, to the byte but for
/// the wall-clock fields; and two runs on two threads write the same bytes (the bar chart's SVG
/// once listed its bars in a hash map's order, different from run to run).
#[test]
fn compare_side_by_side_writes_what_one_at_a_time_writes() {
    let d = tmp("compare-threads");
    let file = d.join("s.toml");
    std::fs::write(&file, GOOD).unwrap();
    let write = |threads: &str, name: &str| {
        let out_dir = d.join(name);
        let scenario = ["--scenario", file.to_str().unwrap()];
        let controllers = ["--controllers", "skyhook,wheel-load,clipped-lq"];
        on_threads(threads, &[&["compare"], &scenario, &controllers], &out_dir);
        outputs_but_for_the_clock(&out_dir)
    };
    let one = write("1", "one");
    let names: Vec<_> = one.iter().map(|(p, _)| p.display().to_string()).collect();
    for want in ["compare.json", "w_bars.svg", "wheel-load/timeseries.csv"] {
        assert!(names.iter().any(|n| n == want), "{want} not in {names:?}");
    }
    for run in ["two", "two-again"] {
        let two = write("2", run);
        assert_eq!(
            two.iter().map(|(p, _)| p).collect::<Vec<_>>(),
            one.iter().map(|(p, _)| p).collect::<Vec<_>>(),
            "{run}: the files written"
        );
        for ((p, a), (_, b)) in one.iter().zip(&two) {
            assert!(a == b, "{run}: {} differs from one thread's", p.display());
        }
    }
}

/// `bound` with a second thread runs its two searches side by side: each is the same sequence of
/// runs whatever the thread, so `bound.json` and `commands.csv` are the same to the byte.
#[test]
fn bound_on_two_threads_writes_what_one_writes() {
    let d = tmp("bound-threads");
    let file = d.join("s.toml");
    std::fs::write(&file, GOOD).unwrap();
    let write = |threads: &str| {
        let out_dir = d.join(threads);
        let scenario = ["--scenario", file.to_str().unwrap(), "--iterations", "20"];
        on_threads(threads, &[&["bound"], &scenario], &out_dir);
        (
            std::fs::read_to_string(out_dir.join("bound.json")).unwrap(),
            std::fs::read_to_string(out_dir.join("commands.csv")).unwrap(),
        )
    };
    let one = write("1");
    assert!(one.0.contains("\"optimum_upper_w_mean\""), "{}", one.0);
    assert!(write("2") == one, "bound.json or commands.csv on two threads");
}

/// Numbers above their physical range, and runs too long to finish, are refused before any work
/// or output with exit code 2 (bad input), naming the file and the key.
#[test]
fn out_of_range_numbers_exit_2_before_any_output() {
    let d = tmp("ranges");
    let paper = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/paper.toml");
    for set in [
        "duration_s=1e12",
        "dt_s=1e-300",
        "excitation.amplitude_m=1e300",
        "controller.passive_c_nspm=1e300",
        "sensors.noise_accel_mps2=1e300",
        "sensors.noise_velocity_mps=inf",
        "rapier.solver_iterations=1000000000",
    ] {
        // the error names the key set
        let key = set.split('=').next().unwrap();
        let out = d.join("o");
        let args = ["run", "--scenario", paper, "--out", out.to_str().unwrap(), "--set", set];
        expect_one_line_error(set, &args, &["paper.toml", key]);
        let code = honker().args(args).output().unwrap().status.code();
        assert_eq!(code, Some(2), "{set}: exit code");
        assert!(!out.exists(), "{set}: output written before the error");
    }
}

/// A key given by `--set` that the scenario refuses is said to come from `--set`, and the
/// error names no line: the lines would be those of the file with the keys written in, not the
/// user's.
#[test]
fn a_bad_set_key_is_named_as_set_without_a_line() {
    let d = tmp("set-keys");
    let paper = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios/paper.toml");
    for (set, key) in [
        ("speed_mps=8", "field `speed_mps`: unknown field"),
        ("excitation.kind=\"bump\"", "field `excitation.kind`"),
        ("excitation.amplitude_m=-1", "field `excitation.amplitude_m`"),
    ] {
        let out = d.join("o");
        let args = ["run", "--scenario", paper, "--out", out.to_str().unwrap()];
        let args = [&args[..], &["--set", set]].concat();
        expect_one_line_error(set, &args, &["paper.toml", key, "(set by --set)"]);
        let (_, err) = honker_cli(&args);
        assert!(!err.contains("line "), "{set}: {err}");
        assert!(!out.exists(), "{set}: output written before the error");
    }
}

/// An output that cannot be written is a failure while running (exit 1), one line naming the
/// path; bad input stays exit 2. The output folder here sits under a regular file.
#[test]
fn an_output_that_cannot_be_written_exits_1_naming_the_path() {
    let d = tmp("unwritable");
    let scenario = d.join("good.toml");
    std::fs::write(&scenario, GOOD).unwrap();
    let blocker = d.join("a-file");
    std::fs::write(&blocker, "").unwrap();
    let out = blocker.join("out");
    let args = [
        "run",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-timeseries",
    ];
    expect_one_line_error("unwritable", &args, &["a-file"]);
    let code = honker().args(args).output().unwrap().status.code();
    assert_eq!(code, Some(1), "an unwritable output folder: exit code");
    let terrain = ["terrain", "--class", "C", "--length-m", "50", "--out", out.to_str().unwrap()];
    let code = honker().args(terrain).output().unwrap().status.code();
    assert_eq!(code, Some(2), "an unknown --out extension is bad usage: exit code");
}

/// `honker run --help` names every controller and vehicle model the command accepts, so that
/// the help is the list a user chooses from (the names from the crates' own lists).
#[test]
fn the_run_help_names_every_controller_and_model() {
    let out = honker().args(["run", "--help"]).output().unwrap();
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout).replace(char::is_whitespace, " ");
    let missing: Vec<&str> = mrd::control::CONTROLLER_NAMES
        .iter()
        .chain(honker::app::jobs::MODELS.iter())
        .copied()
        .filter(|n| !help.contains(n))
        .collect();
    assert!(missing.is_empty(), "not in `run --help`: {missing:?}\n{help}");
}

/// Extreme numbers keep their error on one short line, the number in exponent form (a `{}` of
/// `1e300` alone is 301 digits); a key that a preset terrain would ignore is refused, and so
/// is an `mpc` plan too large to solve at every block.
#[test]
fn extreme_values_give_short_one_line_errors() {
    let cases: [(&str, &str, &[&str]); 8] = [
        ("paper", "dt_s=1e300", &["`dt_s`", "1e300 s"]),
        ("paper", "duration_s=-1e300", &["`duration_s`", "-1e300"]),
        ("paper", "excitation.frequency_hz=1e300", &["1e300 Hz", "2.5e-301 s"]),
        ("paper", "metrics.seat_x_m=1e300", &["`metrics.seat_x_m`", "1e300"]),
        ("offroad-1", "excitation.speed_mps=1e300", &["`excitation.speed_mps`", "1e300"]),
        ("offroad-1", "excitation.terrain.seed=1e300", &["`excitation.terrain.seed`", "`1e300`"]),
        (
            "offroad-1",
            "excitation.terrain.length_m=5.0",
            &["`excitation.terrain.length_m`", "preset"],
        ),
        (
            "paper",
            "controller.mpc_constrained_blocks=21",
            &["`controller.mpc_constrained_blocks`", "at most 20"],
        ),
    ];
    let out = tmp("extreme");
    for (scenario, set, needles) in cases {
        let file = format!("{}/assets/scenarios/{scenario}.toml", env!("CARGO_MANIFEST_DIR"));
        let args = ["run", "--scenario", &file, "--set", set, "--no-timeseries", "--out"];
        let mut args = args.to_vec();
        args.push(out.to_str().unwrap());
        expect_one_line_error(set, &args, needles);
        let (_, err) = honker_cli(&args);
        // The message beside the file's path, which depends on where the project is.
        let len = err.len() - file.len();
        assert!(len < 180, "{set}: {len} characters beside the path: {err}");
        assert!(!out.join("summary.json").exists(), "{set}: a summary was written");
    }
}

/// `honker ... | head`: a reader that closes its end stops the run quietly (the process ends on
/// SIGPIPE, as `cat` does), without a panic's message.
#[test]
fn a_closed_stdout_pipe_ends_the_run_without_a_panic() {
    use std::process::Stdio;
    let file = format!("{}/assets/scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"));
    let out = tmp("pipe");
    let mut child = honker()
        .args(["run", "--scenario", &file, "--no-timeseries", "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before the run prints its table.
    drop(child.stdout.take());
    let done = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&done.stderr);
    assert!(!err.contains("panicked"), "{err}");
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert!(
            done.status.success() || done.status.signal() == Some(13),
            "status {:?}: {err}",
            done.status
        );
    }
}

/// `compare` names its own flag in its errors, and refuses a controller listed twice (the second
/// run would overwrite the first's folder and draw its bar twice).
#[test]
fn compare_refuses_a_controller_twice_and_names_its_flag() {
    let file = format!("{}/assets/scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"));
    let out = tmp("compare-bad");
    for (list, needle) in [("passive,passive", "twice"), ("passive,zz", "`zz`")] {
        let o = out.join(list.replace(',', "-"));
        expect_one_line_error(
            list,
            &["compare", "--scenario", &file, "--controllers", list, "--out"]
                .into_iter()
                .chain([o.to_str().unwrap()])
                .collect::<Vec<_>>(),
            &["--controllers:", needle],
        );
        assert!(!o.exists(), "{list}: wrote {}", o.display());
    }
}

/// `honker ARGS --out OUT` with a progress line every half second: its stderr, once it has
/// succeeded.
fn stderr_of_a_logged_run(args: &[&str], out: &Path) -> String {
    let done = honker()
        .env("HONKER_PROGRESS_EVERY_S", "0.5")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&done.stderr).into_owned();
    assert!(done.status.success(), "{args:?}: {err}");
    err
}

/// The whole process's seconds below which a logged run may rightly show nothing: the delay
/// before anything is shown ([`honker::app::progress::DELAY_S`]), two half-second intervals and
/// the process's start and end.
const PAST_THE_DELAY_S: f64 = honker::app::progress::DELAY_S + 1.0;

/// [`stderr_of_a_logged_run`] of `args` with `--set duration_s=D` added, `D` `duration_s` or a
/// whole multiple of it (the step counts stay whole), the shortest tried whose progress printed a
/// line before its last: how long a given duration takes is the machine's (the paper case's bound
/// of 300 s took 4 s on one and under 2 s on another), work that ends inside the delay rightly
/// shows nothing, and what follows the runs (a comparison's drawing) is not theirs to count, so
/// the whole process's time alone does not say. Returns the stderr and `D`.
fn stderr_of_a_run_past_the_delay(args: &[&str], duration_s: u64, out: &Path) -> (String, u64) {
    let mut d = duration_s;
    let mut tried = Vec::new();
    for _ in 0..4 {
        let set = format!("duration_s={d}");
        let t0 = std::time::Instant::now();
        let err = stderr_of_a_logged_run(&[args, &["--set", &set]].concat(), out);
        let wall_s = t0.elapsed().as_secs_f64();
        if err.lines().count() >= 2 {
            return (err, d);
        }
        tried.push(format!("{d} s simulated in {wall_s:.1} s"));
        // (half as long again as the time wanted, judged by this run's pace, and at least twice)
        d *= (1.5 * PAST_THE_DELAY_S / wall_s.max(0.05)).ceil().max(2.0) as u64;
    }
    panic!("{args:?}: no progress line before the last: {tried:?}");
}

/// A long run whose stderr is a log, not a terminal (as in CI), says how far it is in plain
/// lines and that it is done; an interval that is not a number of seconds is refused in one
/// line, exit 2, before anything is written.
#[test]
fn a_long_run_in_a_log_says_how_far_it_is() {
    let file = format!("{}/assets/scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"));
    let out = tmp("progress");
    // 24 million steps or more (12 000 s at 0.5 ms): past the 2 s before which nothing is shown.
    let run = ["run", "--scenario", &file, "--no-timeseries"];
    let (err, d) = stderr_of_a_run_past_the_delay(&run, 12_000, &out);
    let steps = d * 2000;
    let lines: Vec<&str> = err.lines().collect();
    let (last, during) = lines.split_last().expect("progress lines");
    assert!(
        !during.is_empty()
            && during.iter().all(|l| l.starts_with("paper wheel-load reference: ")
                && l.contains(&format!("/{steps} steps ("))),
        "progress lines of {steps} steps: {err}"
    );
    assert!(
        last.contains(&format!("{steps}/{steps} steps done in")),
        "last line of {steps} steps: {err}"
    );
    // The Honker in a bevy app (some 35x to 70x real time): 150 s simulated or more.
    let bevy = [&run[..], &["--model", "bevy"]].concat();
    let (err, d) = stderr_of_a_run_past_the_delay(&bevy, 150, &out);
    let steps = d * 2000;
    assert!(
        err.lines().any(|l| l.starts_with("paper wheel-load bevy: ")
            && l.contains(&format!("/{steps} steps (")))
            && err.trim_end().ends_with(" s")
            && err.contains(&format!("{steps}/{steps} steps done in")),
        "bevy progress lines of {steps} steps: {err}"
    );

    let bad = tmp("progress-bad").join("out");
    for v in ["ten", "-1", "nan"] {
        let o = honker()
            .env("HONKER_PROGRESS_EVERY_S", v)
            .args(["run", "--scenario", &file, "--out"])
            .arg(&bad)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{v}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{v}: {err}");
        assert!(err.contains("HONKER_PROGRESS_EVERY_S"), "{v}: {err}");
        assert!(!bad.exists(), "{v}: wrote {}", bad.display());
    }
}

/// `compare` and `bound` are several runs each (the bound's starts, its searches' iterations, its
/// replay and the active law): in a log, one progress over all of them, named by the command and
/// the scenario, whose last line has every step it finally counted done (a search that converges
/// early does less than the bar allowed for, so that total may shrink, never grow).
#[test]
fn compare_and_bound_in_a_log_say_how_far_they_are() {
    let file = format!("{}/assets/scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"));
    // Past the 2 s before which nothing is shown: 360 s simulated or more for `compare` (no time
    // series, which a longer run would make large), for `bound` with three iterations a start
    // the case's 12 s lengthened as far as it takes.
    for (cmd, extra, duration) in [
        ("compare", &["--controllers", "wheel-load", "--no-timeseries"][..], 360),
        ("bound", &["--iterations", "3"][..], 12),
    ] {
        let out = tmp(&format!("progress-{cmd}"));
        let args = [&[cmd, "--scenario", &file], extra].concat();
        let (err, _) = stderr_of_a_run_past_the_delay(&args, duration, &out);
        let lines: Vec<&str> = err.lines().collect();
        let (last, during) = lines.split_last().expect("progress lines");
        let label = format!("{cmd} paper: ");
        let totals: Vec<u64> = during
            .iter()
            .map(|l| {
                assert!(l.starts_with(&label) && l.contains(" steps ("), "{cmd}: {err}");
                let of = l[label.len()..].split(' ').next().unwrap();
                of.split('/').nth(1).unwrap().parse().unwrap()
            })
            .collect();
        assert!(!totals.is_empty(), "{cmd}: no progress lines: {err}");
        assert!(totals.windows(2).all(|w| w[1] <= w[0]), "{cmd}: the total grew: {err}");
        // `N/N steps done in T s`, N at most the last line's total
        let end = last.strip_prefix(label.as_str()).unwrap_or_default();
        let (pos, total) = end.split(' ').next().unwrap().split_once('/').unwrap();
        assert!(
            pos == total
                && total.parse::<u64>().unwrap() <= *totals.last().unwrap()
                && end.contains(" steps done in "),
            "{cmd}: last line: {err}"
        );
    }
}

/// `compare` writes one time series per controller: runs each inside the 2 GB a run may write
/// (1500 s at 0.5 ms, 3 M steps, some 1.5 GB) but past it together are refused before any run.
#[test]
fn compare_refuses_time_series_that_together_would_fill_the_disk() {
    let file = format!("{}/assets/scenarios/paper.toml", env!("CARGO_MANIFEST_DIR"));
    let out = tmp("compare-big").join("out");
    expect_one_line_error(
        "2 x 1500 s",
        &[
            "compare",
            "--scenario",
            &file,
            "--controllers",
            "passive,wheel-load",
            "--set",
            "duration_s=1500",
            "--out",
            out.to_str().unwrap(),
        ],
        &["--controllers", "2 runs", "limit 2 GB", "--record-every", "duration_s"],
    );
    assert!(!out.exists(), "wrote {}", out.display());
}

/// The `[plant]` table: departures out of their range, and departures a model does not simulate,
/// are refused in one line naming the file and the key, before any output.
#[test]
fn plant_departures_out_of_range_or_unsimulated_are_refused() {
    let d = tmp("plant");
    let file = d.join("s.toml");
    std::fs::write(&file, GOOD).unwrap();
    let (file, out) = (file.to_str().unwrap(), d.join("o"));
    let out = out.to_str().unwrap();
    for (set, model, needles) in [
        ("plant.command_delay_s=0.6", "reference", &["`plant.command_delay_s`", "0.5"][..]),
        ("plant.body_mass_scale=3.0", "reference", &["`plant.body_mass_scale`", "2"][..]),
        ("plant.tyre_rate_scale=nan", "reference", &["`plant.tyre_rate_scale`"][..]),
        ("plant.damper_force_scale=-1.0", "reference", &["`plant.damper_force_scale`"][..]),
        (
            "plant.body_mass_scale=1.2",
            "rapier",
            &["s.toml", "plant.body_mass_scale", "reference"][..],
        ),
        ("plant.command_delay_s=0.02", "bevy", &["s.toml", "`[plant]`", "bevy"][..]),
    ] {
        let args = ["run", "--scenario", file, "--model", model, "--set", set, "--out", out];
        expect_one_line_error(set, &args, needles);
    }
    assert!(!Path::new(out).exists(), "an output folder was made");
}

/// `honker field` runs the four calibrated sections with the stock vehicle and the two MR-damper
/// predictions, prints each beside the paper's figures and draws the figure.
#[test]
fn field_predicts_the_four_sections_and_draws_them() {
    let d = tmp("field");
    let out = honker().args(["field", "--out", d.to_str().unwrap()]).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for name in ["field-1 ", "field-1-leaf", "field-2 ", "field-2-leaf"] {
        for c in ["passive", "wheel-load", "clipped-lq"] {
            assert!(
                text.lines().any(|l| l.starts_with(name) && l.contains(c)),
                "no {name} {c} row in:\n{text}"
            );
        }
    }
    assert!(text.contains("-21.5 %") && text.contains("0.45 -> 0.22"), "{text}");
    for ext in ["png", "svg"] {
        let f = d.join(format!("field-tests.{ext}"));
        let n = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
        assert!(n > 10_000, "{}: {n} bytes", f.display());
    }
}

/// `honker fmu controller` refuses an output that is not an FMU and a controller it does not
/// know, in one line, before writing.
#[test]
fn fmu_refuses_a_bad_output_or_controller() {
    let d = tmp("fmu");
    let zip = d.join("mrd.zip");
    common::expect_one_line_error(
        "zip",
        &[
            "fmu",
            "controller",
            "--scenario",
            "assets/scenarios/paper.toml",
            "--out",
            zip.to_str().unwrap(),
        ],
        &["mrd.zip", ".fmu"],
    );
    let fmu = d.join("mrd.fmu");
    common::expect_one_line_error(
        "controller",
        &[
            "fmu",
            "controller",
            "--scenario",
            "assets/scenarios/paper.toml",
            "--controller",
            "oracle",
            "--out",
            fmu.to_str().unwrap(),
        ],
        &["--controller", "oracle"],
    );
    assert!(!zip.exists() && !fmu.exists(), "a refused FMU was written");
}
