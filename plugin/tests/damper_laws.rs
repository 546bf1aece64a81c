//! The damper laws: continuity, allowed set, monotonicity, semi-activity, inverse, lag, Bouc-Wen
//! convergence, data-file checks.

use std::f64::consts::PI;
use std::path::Path;

use mrd::damper::{
    AnyDamper, BoucWen, BoucWenParams, DamperFile, DamperLaw, FieldLag, TwoParameterLaw,
};

fn load(name: &str) -> AnyDamper {
    DamperFile::load(format!("{}/../assets/dampers/{name}.toml", env!("CARGO_MANIFEST_DIR")))
        .unwrap_or_else(|e| panic!("{e}"))
        .law
}

fn two_parameter(name: &str) -> TwoParameterLaw {
    match load(name) {
        AnyDamper::TwoParameter(l) => l,
        other => panic!("{name} is not a two-parameter law: {other:?}"),
    }
}

fn velocities() -> Vec<f64> {
    (-200..=200).map(|k| k as f64 * 0.005).collect()
}

fn currents() -> Vec<f64> {
    (0..=40).map(|k| k as f64 * 0.05).collect()
}

#[test]
fn two_parameter_law_is_continuous_at_the_boundary_velocity() {
    let law = two_parameter("hardware-like");
    for &i in &currents() {
        for sign in [1.0, -1.0] {
            let vgr = law.boundary_velocity(sign, i);
            assert!(vgr * sign > 0.0, "Vgr {vgr} at {i} A has the wrong sign");
            let eps = 1e-9;
            let below = law.force(vgr - sign * eps, i);
            let above = law.force(vgr + sign * eps, i);
            assert!(
                (below - above).abs() < 1e-3,
                "jump at Vgr = {vgr} m/s, {i} A: {below} N vs {above} N"
            );
            // The steep branch meets the outer one exactly there.
            let steep = law.c0_nspm * vgr;
            assert!(
                (law.force(vgr, i) - steep).abs() < 1e-6 * steep.abs().max(1.0),
                "F(Vgr) = {} N, C0 Vgr = {steep} N at {i} A",
                law.force(vgr, i)
            );
        }
    }
}

#[test]
fn force_lies_in_the_allowed_set_and_grows_with_current() {
    for name in ["paper-sim", "hardware-like", "bingham", "paper-sim-map"] {
        let law = load(name);
        for &v in &velocities() {
            let omega = law.allowed(v);
            let mut last = None;
            for &i in &currents() {
                let f = law.force(v, i);
                assert!(
                    omega.min_n - 1e-9 <= f && f <= omega.max_n + 1e-9,
                    "{name}: F({v}, {i}) = {f} N outside Omega [{}, {}]",
                    omega.min_n,
                    omega.max_n
                );
                if let Some(prev) = last {
                    let grows = if v >= 0.0 { f >= prev - 1e-9 } else { f <= prev + 1e-9 };
                    assert!(
                        grows,
                        "{name}: |F| falls with current at v = {v}: {prev} -> {f} N at {i} A"
                    );
                }
                last = Some(f);
            }
        }
    }
}

#[test]
fn memoryless_laws_only_dissipate() {
    for name in ["paper-sim", "hardware-like", "bingham", "stock", "paper-sim-map"] {
        let law = load(name);
        for &v in &velocities() {
            for &i in &currents() {
                let p = law.force(v, i) * v;
                assert!(p >= 0.0, "{name}: power F v = {p} W < 0 at v = {v} m/s, I = {i} A");
            }
        }
    }
}

/// Energy absorbed over the last of `cycles` sine cycles of stroke amplitude `amp` (m) at `f`
/// (Hz), stepping the law by `dt` (s) with the force sampled at mid-step.
fn cycle_energy(
    law: &mut AnyDamper,
    amp: f64,
    f: f64,
    current: f64,
    dt: f64,
    cycles: usize,
) -> f64 {
    let w = 2.0 * PI * f;
    let period = 1.0 / f;
    let steps = (period / dt).round() as usize;
    let mut energy = 0.0;
    for c in 0..cycles {
        for k in 0..steps {
            let t = (c * steps + k) as f64 * dt;
            let v0 = amp * w * (w * t).cos();
            let v1 = amp * w * (w * (t + dt)).cos();
            let f0 = law.force(v0, current);
            law.advance(dt, 0.5 * (v0 + v1), current);
            let f1 = law.force(v1, current);
            if c + 1 == cycles {
                // Work done on the damper by the stroke: trapezoid over the step.
                let dx = amp * ((w * (t + dt)).sin() - (w * t).sin());
                energy += 0.5 * (f0 + f1) * dx;
            }
        }
    }
    energy
}

#[test]
fn bingham_and_bouc_wen_absorb_energy_every_cycle() {
    for (name, amp) in [("bingham", 0.03), ("spencer-bouc-wen", 0.01)] {
        for current in [0.0, 1.0, 2.0] {
            let mut law = load(name);
            let e = cycle_energy(&mut law, amp, 2.0, current, 0.0005, 3);
            assert!(e > 0.0, "{name} at {current} A absorbs {e} J per cycle");
        }
    }
}

#[test]
fn bouc_wen_cycle_energy_converges_as_the_step_halves() {
    // Outer step only (no substeps), to show the integrator itself converges.
    let coarse = |dt: f64| {
        let p = BoucWenParams { max_substep_s: 1.0, ..Default::default() };
        let mut law = AnyDamper::BoucWen(BoucWen::new(p));
        cycle_energy(&mut law, 0.01, 2.0, 1.0, dt, 3)
    };
    let e: Vec<f64> = [2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4].iter().map(|&dt| coarse(dt)).collect();
    for w in e.windows(3) {
        let d1 = (w[1] - w[0]).abs();
        let d2 = (w[2] - w[1]).abs();
        assert!(d2 < 0.75 * d1, "no convergence: energies {e:?} J");
    }
    assert!(e.iter().all(|x| x.is_finite() && *x > 0.0), "energies {e:?} J");
    // The project's default (0.5 ms step, 0.1 ms substeps) within 1 % of a fine reference.
    let mut fine = AnyDamper::BoucWen(BoucWen::new(BoucWenParams {
        max_substep_s: 1e-6,
        ..Default::default()
    }));
    let reference = cycle_energy(&mut fine, 0.01, 2.0, 1.0, 1e-5, 3);
    let mut dflt = AnyDamper::BoucWen(BoucWen::new(BoucWenParams::default()));
    let ours = cycle_energy(&mut dflt, 0.01, 2.0, 1.0, 5e-4, 3);
    let rel = (ours - reference).abs() / reference;
    assert!(
        rel < 0.01,
        "default step energy {ours} J vs reference {reference} J ({:.3} %)",
        rel * 100.0
    );
    // Stable at a step far above the hysteresis time scale.
    let mut big = AnyDamper::BoucWen(BoucWen::new(BoucWenParams {
        max_substep_s: 1.0,
        ..Default::default()
    }));
    let e_big = cycle_energy(&mut big, 0.01, 2.0, 2.0, 5e-3, 5);
    assert!(
        e_big.is_finite() && e_big > 0.0 && e_big < 10.0 * reference,
        "5 ms step energy {e_big} J"
    );
}

#[test]
fn inverse_round_trips_inside_omega_and_gives_the_nearer_bound_outside() {
    for name in ["paper-sim", "hardware-like", "bingham", "paper-sim-map"] {
        let law = load(name);
        for &v in &velocities() {
            if v.abs() < 0.01 {
                continue;
            }
            let omega = law.allowed(v);
            for k in 0..=20 {
                let wanted = omega.min_n + (omega.max_n - omega.min_n) * k as f64 / 20.0;
                let i = law.current_for(v, wanted, 1.0);
                let got = law.force(v, i);
                let tol = 1e-3 * wanted.abs().max(1.0);
                assert!(
                    (got - wanted).abs() <= tol,
                    "{name}: v = {v}, wanted {wanted} N, I = {i} A gives {got} N"
                );
            }
            let above = law.current_for(v, omega.max_n + 1000.0, 1.0);
            let below = law.current_for(v, omega.min_n - 1000.0, 1.0);
            let (i_min_mag, i_max_mag) = (0.0, 2.0);
            let (at_top, at_bottom) =
                if v > 0.0 { (i_max_mag, i_min_mag) } else { (i_min_mag, i_max_mag) };
            assert_eq!(above, at_top, "{name}: above Omega at v = {v} gives {above} A");
            assert_eq!(below, at_bottom, "{name}: below Omega at v = {v} gives {below} A");
        }
        // Too slow to tell: the last current is held.
        assert_eq!(law.current_for(1e-6, 100.0, 1.3), 1.3, "{name} does not hold at rest");
        assert_eq!(law.current_for(1e-6, 100.0, 7.0), 2.0, "{name} does not clip the held current");
    }
}

#[test]
fn field_lag_reaches_63_percent_at_one_time_constant() {
    for dt in [1e-4f64, 2.5e-4, 7.5e-4, 1.5e-3] {
        let mut lag = FieldLag::new(0.0075, true);
        let steps = (0.0075 / dt).round() as usize;
        let mut i = 0.0;
        for _ in 0..steps {
            i = lag.step(2.0, dt);
        }
        let frac = i / 2.0;
        assert!(
            (frac - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
            "dt {dt}: {frac} of the step at tau"
        );
    }
    // 20-25 ms from minimum to maximum, as the paper states (95 % taken as "reached").
    let mut lag = FieldLag::new(0.0075, true);
    let mut t = 0.0;
    while lag.step(2.0, 1e-4) < 0.95 * 2.0 {
        t += 1e-4;
    }
    assert!((0.020..=0.025).contains(&t), "95 % reached after {t} s");
    let mut off = FieldLag::new(0.0075, false);
    assert_eq!(off.step(1.7, 1e-3), 1.7, "a lag switched off must follow at once");
}

#[test]
fn zero_current_still_damps() {
    let law = load("hardware-like");
    assert_eq!(law.fail_safe_current(), 0.0);
    let f = law.force(0.5, law.fail_safe_current());
    assert!(f > 1500.0, "fail-safe force at 0.5 m/s is only {f} N");
}

fn bad(text: &str) -> String {
    let e = DamperFile::parse(Path::new("bad.toml"), text).expect_err("a bad file was accepted");
    let s = e.to_string();
    assert!(!s.contains('\n'), "error is not one line: {s}");
    assert!(s.starts_with("bad.toml: "), "error does not name the file: {s}");
    s
}

#[test]
fn malformed_damper_files_name_the_file_and_field() {
    let good = std::fs::read_to_string(format!(
        "{}/../assets/dampers/hardware-like.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let swap = |from: &str, to: &str| {
        assert!(good.contains(from), "test fixture lacks {from}");
        good.replace(from, to)
    };
    let cases = [
        (swap("[0.0, 0.5, 1.0, 1.5, 2.0]", "[0.0, 0.5, 0.5, 1.5, 2.0]"), "current_a[2]"),
        (swap("[0.0, 0.5, 1.0, 1.5, 2.0]", "[0.0, 0.5, 1.0, 1.5, 2.5]"), "current_a[4]"),
        (swap("[300.0, 800.0", "[-300.0, 800.0"), "t0_rebound_n[0]"),
        (swap("1250.0, 1600.0", "1250.0, 1200.0"), "t0_rebound_n[3]"),
        (swap("[3500.0, 3800.0", "[3500.0, 3400.0"), "c_rebound_nspm[1]"),
        (swap("[-60.0, -160.0", "[60.0, -160.0"), "t0_compression_n[0]"),
        (swap("c0_nspm = 60000.0", "c0_nspm = 4000.0"), "c0_nspm"),
        (swap("c0_nspm = 60000.0", "c0_nspm = 60000.0\nspring_npm = 3.0"), "spring_npm"),
        (swap("c0_nspm = 60000.0", ""), "c0_nspm"),
        (swap("type = \"two-parameter\"", "type = \"magic\""), "type"),
        (
            swap("[700.0, 760.0, 820.0, 870.0, 900.0]", "[700.0, 760.0, 820.0, 870.0]"),
            "c_compression_nspm",
        ),
        (swap("lag_tau_s = 0.0075", "lag_tau_s = -1.0"), "lag_tau_s"),
        (swap("c0_nspm = 60000.0", "c0_nspm = \"fast\""), "c0_nspm"),
    ];
    for (text, field) in cases {
        let msg = bad(&text);
        assert!(msg.contains(&format!("`{field}`")), "expected field {field} in: {msg}");
    }
    let msg = bad("name = [");
    assert!(msg.contains("not valid TOML"), "{msg}");
    let e = DamperFile::load("/no/such/damper.toml").expect_err("missing file accepted");
    assert!(e.to_string().contains("/no/such/damper.toml"), "{e}");
}

/// A coil current range that is empty, negative or beyond reason, and a Bouc-Wen substep so small
/// that a run would not end, are one-line errors naming the field (they were a panic in
/// `f64::clamp` and a hang).
#[test]
fn current_ranges_and_substeps_out_of_range_are_refused() {
    let dir = format!("{}/../assets/dampers", env!("CARGO_MANIFEST_DIR"));
    let bingham = std::fs::read_to_string(format!("{dir}/bingham.toml")).unwrap();
    let bw = std::fs::read_to_string(format!("{dir}/spencer-bouc-wen.toml")).unwrap();
    for (base, bad_line) in [
        (&bingham, "max_current_a = -1.0"),
        (&bingham, "max_current_a = 0.0"),
        (&bingham, "max_current_a = 1e9"),
        (&bw, "max_current_a = -1.0"),
    ] {
        let text = format!("{}\n{bad_line}\n", strip_key(base, "max_current_a"));
        let e = bad(&text);
        assert!(e.contains("max_current_a"), "{bad_line}: {e}");
    }
    let text = format!("{}\nmax_substep_s = 1e-12\n", strip_key(&bw, "max_substep_s"));
    assert!(bad(&text).contains("max_substep_s"));
    // Numbers beyond any damper's (1e9) and coil time constants beyond a second.
    let hw = std::fs::read_to_string(format!("{dir}/hardware-like.toml")).unwrap();
    for (base, key, bad_line) in [
        (&hw, "c0_nspm", "c0_nspm = 1e300"),
        (&hw, "lag_tau_s", "lag_tau_s = 1e3"),
        (&bw, "alpha_a_npm", "alpha_a_npm = -1e12"),
    ] {
        let text = format!("{}\n{bad_line}\n", strip_key(base, key));
        let e = bad(&text);
        assert!(e.contains(key) && !e.contains('\n'), "{bad_line}: {e}");
    }
}

/// `text` without the line that sets `key`.
fn strip_key(text: &str, key: &str) -> String {
    text.lines()
        .filter(|l| {
            !l.trim_start().starts_with(&format!("{key} "))
                && !l.trim_start().starts_with(&format!("{key}="))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `paper-sim-map` samples `paper-sim` (linear in velocity and in current): at its nodes it is
/// its table exactly, and between them and between its currents it is paper-sim's force to
/// rounding, monotone in velocity and in current.
#[test]
fn a_force_map_is_its_table_at_the_nodes_and_the_law_it_samples_between() {
    let (map, law) = (load("paper-sim-map"), load("paper-sim"));
    let AnyDamper::Map(m) = &map else { panic!("paper-sim-map is not a map: {map:?}") };
    let (v, i, f) = m.table();
    for (k, row) in f.iter().enumerate() {
        for (j, &x) in row.iter().enumerate() {
            assert_eq!(map.force(v[j], i[k]), x, "node {} m/s, {} A", v[j], i[k]);
        }
    }
    let mut last_v = f64::NEG_INFINITY;
    for s in -400..=400 {
        let vv = s as f64 * 0.0044;
        let mut last_i = None;
        for c in 0..=40 {
            let ii = c as f64 * 0.05;
            let (got, want) = (map.force(vv, ii), law.force(vv, ii));
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "{vv} m/s, {ii} A: map {got} N, law {want} N"
            );
            if let Some(p) = last_i {
                assert!(
                    if vv >= 0.0 { got >= p } else { got <= p },
                    "falls with current at {vv} m/s"
                );
            }
            last_i = Some(got);
        }
        let at_1a = map.force(vv, 1.0);
        assert!(at_1a >= last_v, "falls with velocity at {vv} m/s");
        last_v = at_1a;
    }
}
