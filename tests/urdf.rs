//! `assets/honker.urdf`: its parameters are MODEL.md's, and malformed files give one-line errors.

use std::path::Path;
mod common;

use honker::input::urdf::HonkerUrdf;
use honker::model::params::VehicleParams;

fn shipped_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/honker.urdf"))
        .unwrap()
}

#[test]
fn the_shipped_urdf_gives_the_papers_parameters() {
    let u = HonkerUrdf::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/honker.urdf"))
        .unwrap();
    let p = u.params;
    let d = VehicleParams::default();
    let pairs = [
        ("m", p.body_mass_kg, d.body_mass_kg),
        ("Jx", p.body_roll_inertia_kgm2, d.body_roll_inertia_kgm2),
        ("Jy", p.body_pitch_inertia_kgm2, d.body_pitch_inertia_kgm2),
        ("m01", p.front_axle_mass_kg, d.front_axle_mass_kg),
        ("m02", p.rear_axle_mass_kg, d.rear_axle_mass_kg),
        ("Jx01", p.front_axle_roll_inertia_kgm2, d.front_axle_roll_inertia_kgm2),
        ("Jx02", p.rear_axle_roll_inertia_kgm2, d.rear_axle_roll_inertia_kgm2),
        ("a1", p.front_axle_offset_m, d.front_axle_offset_m),
        ("a2", p.rear_axle_offset_m, d.rear_axle_offset_m),
        ("b", p.seat_half_spacing_m, d.seat_half_spacing_m),
        ("b0", p.half_track_m, d.half_track_m),
        ("k1", p.spring_rate_npm[0], d.spring_rate_npm[0]),
        ("k5", p.tyre_rate_npm[0], d.tyre_rate_npm[0]),
        ("c5", p.tyre_damping_nspm[0], d.tyre_damping_nspm[0]),
    ];
    for (name, got, want) in pairs {
        assert!(
            (got - want).abs() < 1e-6 * want.abs().max(1.0),
            "{name}: URDF gives {got}, MODEL.md {want}"
        );
    }
    assert!(u.visuals.len() >= 7, "visuals: {}", u.visuals.len());
    assert_eq!(u.damper_file[0].as_deref(), Some("dampers/paper-sim.toml"));
}

fn cli_error(name: &str, text: &str, needles: &[&str]) {
    let d = std::env::temp_dir().join(format!("honker-urdf-{}", std::process::id()));
    std::fs::create_dir_all(d.join("dampers")).unwrap();
    for f in ["paper-sim.toml", "stock.toml"] {
        std::fs::copy(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/dampers").join(f),
            d.join("dampers").join(f),
        )
        .unwrap();
    }
    let urdf = d.join(format!("{name}.urdf"));
    std::fs::write(&urdf, text).unwrap();
    let scen = d.join(format!("{name}.toml"));
    std::fs::write(
        &scen,
        format!(
            "duration_s = 1.0\nsettle_s = 0.5\ndt_s = 0.0005\n[excitation]\nkind = \"sine\"\namplitude_m = 0.01\nfrequency_hz = 2.0\n[vehicle]\nurdf = \"{name}.urdf\"\n"
        ),
    )
    .unwrap();
    let file = format!("{name}.urdf");
    let mut all = vec![file.as_str()];
    all.extend_from_slice(needles);
    common::expect_one_line_error(
        name,
        &["run", "--scenario", scen.to_str().unwrap(), "--out", d.join("o").to_str().unwrap()],
        &all,
    );
}

#[test]
fn malformed_urdfs_name_the_file_and_element() {
    let good = shipped_text();
    cli_error("badxml", &good.replace("</robot>", "</robt>"), &["not valid XML"]);
    let no_inertial = {
        let start = good.find("<link name=\"rear_axle\">").unwrap();
        let a = good[start..].find("<inertial>").unwrap() + start;
        let b = good[start..].find("</inertial>").unwrap() + start + "</inertial>".len();
        format!("{}{}", &good[..a], &good[b..])
    };
    cli_error("noinertial", &no_inertial, &["<link name=\"rear_axle\">", "missing <inertial>"]);
    cli_error(
        "negmass",
        &good.replace("<mass value=\"2350.0\"/>", "<mass value=\"-2350.0\"/>"),
        &["<link name=\"body\"> <mass>", "positive"],
    );
    cli_error(
        "badjoint",
        &good.replacen(
            "<honker:tyre corner=\"FR\" joint=\"wheel_fr_spin\"",
            "<honker:tyre corner=\"FR\" joint=\"wheel_xx_spin\"",
            1,
        ),
        &["<honker:tyre corner=\"FR\">", "wheel_xx_spin", "does not exist"],
    );
    cli_error(
        "baddamper",
        &good.replacen("file=\"dampers/paper-sim.toml\"", "file=\"dampers/none.toml\"", 1),
        &["<honker:damper corner=\"FL\">", "none.toml"],
    );
    cli_error(
        "nospring",
        &good.replacen("<honker:leaf_spring corner=\"RR\"", "<honker:leaf_spring corner=\"RX\"", 1),
        &["corner=\"RX\""],
    );
}

/// Numbers out of their physical range in a URDF: one line naming the file and element.
#[test]
fn out_of_range_urdf_numbers_name_the_element() {
    let good = shipped_text();
    cli_error(
        "tinymass",
        &good.replace("<mass value=\"2350.0\"/>", "<mass value=\"1e-9\"/>"),
        &["<link name=\"body\"> <mass>", "0.001"],
    );
    cli_error(
        "stifftyre",
        &good.replacen("rate_npm=\"284000\"", "rate_npm=\"1e300\"", 1),
        &["<honker:tyre corner=\"FL\">", "rate_npm"],
    );
    let spring =
        "<honker:leaf_spring corner=\"FL\" joint=\"front_suspension_heave\" rate_npm=\"52000\"";
    let (half, neg) = (
        format!("{spring} friction_n=\"400\""),
        format!("{spring} friction_n=\"-4\" friction_decay_m=\"0.005\""),
    );
    let tyre = "<honker:tyre corner=\"FL\">";
    let leaf = "<honker:leaf_spring corner=\"FL\">";
    // (file, text replaced, by what, what the error names)
    for (name, from, to, needles) in [
        ("negmu", "mu=\"0.9\"", "mu=\"-0.9\"", vec![tyre, "`mu`", "-0.9"]),
        (
            "nanslip",
            "slip_stiffness_n=\"100000\"",
            "slip_stiffness_n=\"NaN\"",
            vec![tyre, "slip_stiffness_n"],
        ),
        (
            "baddrive",
            "driven=\"FL FR RL RR\"",
            "driven=\"FL XX\"",
            vec!["<honker:drive>", "`driven`", "XX"],
        ),
        (
            "hugesteer",
            "max_steer_rad=\"0.6\"",
            "max_steer_rad=\"3\"",
            vec!["<honker:drive>", "max_steer_rad", "1.2"],
        ),
        ("halffriction", spring, half.as_str(), vec![leaf, "friction_decay_m", "together"]),
        ("negfriction", spring, neg.as_str(), vec![leaf, "friction_n", "-4"]),
    ] {
        cli_error(name, &good.replacen(from, to, 1), &needles);
    }
    let drive = good.rfind("<honker:drive").unwrap();
    let line = &good[drive..drive + good[drive..].find('\n').unwrap()];
    cli_error(
        "twodrives",
        &good.replacen(line, &format!("{line}\n{line}"), 1),
        &["<honker:drive>", "twice"],
    );
    cli_error(
        "limits",
        &good.replacen(
            "<limit lower=\"-0.10\" upper=\"0.08\"",
            "<limit lower=\"0.08\" upper=\"-0.10\"",
            1,
        ),
        &["<joint name=\"front_suspension_heave\"> <limit>", "`lower`"],
    );
}

/// A standard attribute that is not a number names its element and attribute (urdf-rs would say
/// only "invalid float literal").
#[test]
fn a_word_where_a_number_belongs_names_the_element() {
    let text = mrd::urdf::HONKER_URDF.replacen("<mass value=\"", "<mass value=\"heavy", 1);
    let e = mrd::urdf::HonkerUrdf::parse("heavy.urdf", &text).unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("<mass>")
            && s.contains("`value`")
            && s.contains("heavy")
            && s.contains("<link name="),
        "{s}"
    );
}
