//! OpenCRG against the ASAM reference library: the ASAM sample files and files written by the
//! reference writer in the four data formats give, read here, the heights the reference library
//! gives at a recorded table of (u, v) points (`tests/data/opencrg/reference_heights.csv`, see its
//! NOTICE.md for how it was made and how to make it again); what is written here reads back.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use terrain::crg::{self, CrgFormat};
use terrain::{IsoProfile, RoadClass};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/opencrg")
}

/// Every recorded point of every file within 1e-6 m of the reference library's height. The files
/// hold single-precision heights (the library keeps them so); 1e-6 m is above their rounding at
/// these heights (< 1 m: 6e-8 m) and far below anything a tyre feels.
#[test]
fn sample_and_reference_written_files_give_the_reference_heights() {
    let text = std::fs::read_to_string(data().join("reference_heights.csv")).unwrap();
    let mut roads: BTreeMap<String, crg::Crg> = BTreeMap::new();
    let mut worst: (f64, String) = (0.0, String::new());
    let mut n = 0;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (file, u, v, z): (&str, f64, f64, f64) =
            (f[0], f[1].parse().unwrap(), f[2].parse().unwrap(), f[3].parse().unwrap());
        let road = roads.entry(file.to_string()).or_insert_with(|| {
            crg::read(&data().join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
        });
        let ours = road.height_uv(u, v);
        let d = (ours - z).abs();
        if d > worst.0 {
            worst = (d, format!("{file} at u {u}, v {v}: ours {ours}, reference {z}"));
        }
        n += 1;
    }
    assert!(n >= 350 && roads.len() >= 11, "{n} points in {} files", roads.len());
    assert!(worst.0 <= 1e-6, "worst difference {} m: {}", worst.0, worst.1);
    for f in
        ["reference_lrfi.crg", "reference_ldfi.crg", "reference_krbi.crg", "reference_kdbi.crg"]
    {
        let r = &roads[f];
        assert_eq!(r.v_m, vec![-0.815, 0.815], "{f}: long sections");
        assert_eq!(r.len(), 2401, "{f}: cross sections");
    }
    assert!(roads["handmade_curved.crg"].curved, "handmade_curved's reference line curves");
}

/// `belgian_block.crg` as the OpenCRG repository holds it is damaged: its binary data section has
/// 67 bytes more than its 1001 records of 342 channels, and decodes (here and in the reference
/// library alike: -1.05e34 m at u = 731.85 m, v = -1.05 m) to heights up to 1e35 m. It is refused
/// with a one-line error naming the file and the cross section.
#[test]
fn the_damaged_sample_is_refused() {
    let e = crg::read(&data().join("belgian_block.crg")).unwrap_err().to_string();
    assert!(
        e.contains("belgian_block.crg: data")
            && e.contains("beyond 10 km")
            && e.lines().count() == 1,
        "{e}"
    );
}

#[test]
fn what_is_written_reads_back() {
    let p = IsoProfile::class(RoadClass::D, 100.0, 0.05, 2).generate().unwrap();
    let d = std::env::temp_dir().join(format!("terrain-crg-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    for (fmt, tol) in [(CrgFormat::Lrfi, 1e-7), (CrgFormat::Krbi, 1e-7)] {
        let path = d.join(format!("road-{fmt:?}.crg"));
        crg::write(&p, &path, fmt, "class D test road").unwrap();
        let back = crg::read(&path).unwrap().tracks(p.track_width_m);
        assert_eq!(back.len(), p.len(), "{fmt:?}");
        let worst = p
            .left_m
            .iter()
            .zip(&back.left_m)
            .chain(p.right_m.iter().zip(&back.right_m))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // LRFI keeps 7 decimals, KRBI single precision (heights below 0.2 m: 1.5e-8 m)
        assert!(worst < tol, "{fmt:?}: round trip error {worst} m");
    }
}

/// Written by hand after the specification's example: 3 numbered long sections, a missing value
/// at the border, lower-case keys and tags; and bad files, one-line errors naming file and block.
#[test]
fn hand_written_and_broken_files() {
    let text = "$ct\nhand-written test road\n$\n$road_crg\nreference_line_start_u = 0.0\nreference_line_end_u = 3.0\nreference_line_increment = 1.0\nlong_section_v_right = -1.0\nlong_section_v_left = 1.0\nlong_section_v_increment = 1.0\n$\n$kd_definition\n#:LRFI\nD:long section 1,m\nD:long section 2,m\nD:long section 3,m\n$\n* a comment\n$$$$\n 0.0000000 0.0000000 0.0000000\n 0.0100000 0.0200000 0.0300000\n *missing* 0.0200000 0.0400000\n-0.0100000-0.0200000-0.0300000\n";
    let road = crg::parse(Path::new("hand.crg"), text.as_bytes()).unwrap();
    assert_eq!(road.len(), 4);
    assert_eq!(road.v_m, vec![-1.0, 0.0, 1.0]);
    assert!((road.height(2, -1.0) - 0.02).abs() < 1e-12, "missing value: {}", road.height(2, -1.0));
    let tr = road.tracks(1.0);
    assert!((tr.left_m[1] - 0.025).abs() < 1e-9, "left track at v = 0.5: {}", tr.left_m[1]);
    for (tag, broken, needle) in [
        ("no definition", text.replace("$kd_definition\n#:LRFI\n", ""), "$KD_DEFINITION"),
        ("unknown block", text.replace("$road_crg", "$ROAD"), "$ROAD"),
        ("no increment", text.replace("reference_line_increment = 1.0\n", ""), "$ROAD_CRG"),
        (
            "bad number",
            text.replace("long_section_v_left = 1.0", "long_section_v_left = x"),
            "$ROAD_CRG",
        ),
        ("cut short", format!("{text} 0.0100000"), "data"),
        ("no data", text.replace("$$$$", "$"), "$$$$"),
        ("one section", text[..text.find(" 0.0100000").unwrap()].to_string(), "data"),
    ] {
        let e = crg::parse(Path::new("broken.crg"), broken.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("broken.crg") && e.contains(needle), "{tag}: {e}");
        assert_eq!(e.lines().count(), 1, "{tag}: {e}");
    }
    // truncated binary data
    let bin = std::fs::read(data().join("reference_krbi.crg")).unwrap();
    let e = crg::parse(Path::new("short.crg"), &bin[..bin.len() - 100]).unwrap_err().to_string();
    assert!(e.contains("short.crg: data") && e.contains("truncated"), "{e}");
}
