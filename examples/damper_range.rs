//! What allowed set a semi-active damper of the Honker needs for control to pay: `clipped-lq`'s
//! mean W on offroad-1 (all four corners, 7.5 ms coil lag) as a fraction of the stock passive
//! damper's, over pure viscous MR dampers whose rebound coefficient spans 1107 N s/m (0 A) to a
//! maximum, with compression a given fraction of rebound.
//!
//!     cargo run --release --example damper_range -- docs/damper-range
//!
//! draws `docs/damper-range.png` and `.svg` and prints the table.

mod common;

use std::path::Path;

use honker::input::scenario::Scenario;
use mrd::damper::DamperFile;
use rayon::prelude::*;

const REBOUND_MAX_NSPM: [f64; 6] = [4500.0, 6645.0, 10_000.0, 20_000.0, 40_000.0, 66_450.0];
const COMPRESSION_RATIO: [f64; 5] = [0.2, 0.35, 0.5, 0.75, 1.0];

/// A pure viscous MR damper file: rebound 1107 N s/m at 0 A up to `c_max` at 2 A, linear in
/// current; compression `ratio` of rebound.
fn damper(c_max: f64, ratio: f64) -> String {
    let c: Vec<f64> = (0..5).map(|k| 1107.0 + (c_max - 1107.0) * k as f64 / 4.0).collect();
    let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:.1}")).collect::<Vec<_>>().join(", ");
    let cc: Vec<f64> = c.iter().map(|x| x * ratio).collect();
    format!(
        "name = \"range\"\ntype = \"two-parameter\"\nfail_safe_current_a = 0.0\nlag_tau_s = 0.0075\n\
         c0_nspm = 400000.0\ncurrent_a = [0.0, 0.5, 1.0, 1.5, 2.0]\n\
         t0_rebound_n = [0.0, 0.0, 0.0, 0.0, 0.0]\nc_rebound_nspm = [{}]\n\
         t0_compression_n = [0.0, 0.0, 0.0, 0.0, 0.0]\nc_compression_nspm = [{}]\n",
        fmt(&c),
        fmt(&cc)
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (out, root) = common::out_and_root("out/damper-range");
    let base = Scenario::load(root.join("assets/scenarios/offroad-1-paper-sim.toml"))?;
    let passive = honker::app::jobs::w_mean(&base, "passive", "reference")?;
    let cases: Vec<(f64, f64)> = COMPRESSION_RATIO
        .iter()
        .flat_map(|&r| REBOUND_MAX_NSPM.iter().map(move |&c| (c, r)))
        .collect();
    let ratios: Vec<f64> = cases
        .par_iter()
        .map(|&(c, r)| {
            let file = DamperFile::parse(Path::new("range.toml"), &damper(c, r))
                .unwrap_or_else(|e| panic!("{e}"));
            let mut s = base.clone();
            s.dampers = [file.law.clone(), file.law];
            let w = honker::app::jobs::summary(&s, "clipped-lq", "reference")
                .map(|r| r.ride.w_mean)
                .unwrap_or(f64::NAN);
            w / passive
        })
        .collect();
    println!("clipped-lq mean W / passive ({passive:.4}) on offroad-1, rebound 1107 N s/m .. max");
    print!("{:>22}", "compression / rebound");
    for c in REBOUND_MAX_NSPM {
        print!(" {:>8.0}", c);
    }
    println!();
    let mut curves = Vec::new();
    for (k, r) in COMPRESSION_RATIO.iter().enumerate() {
        print!("{r:>22.2}");
        let row = &ratios[k * REBOUND_MAX_NSPM.len()..(k + 1) * REBOUND_MAX_NSPM.len()];
        for x in row {
            print!(" {x:>8.3}");
        }
        println!();
        let pts: Vec<(f64, f64)> =
            REBOUND_MAX_NSPM.iter().zip(row).map(|(c, x)| (*c, *x)).collect();
        curves.push((format!("compression {r:.2} x rebound"), pts));
    }
    let mut series: Vec<honker::app::plots::Series> = curves
        .iter()
        .map(|(l, p)| honker::app::plots::Series { label: l.clone(), points: p })
        .collect();
    let parity = [(4500.0, 1.0), (66_450.0, 1.0)];
    series
        .push(honker::app::plots::Series { label: "stock passive damper".into(), points: &parity });
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    honker::app::plots::line_chart(
        &out,
        "clipped-lq on offroad-1: mean W / stock damper's, by the MR damper's range",
        "largest rebound coefficient at 2 A [N s/m] (1107 at 0 A)",
        "mean W / passive [-]",
        &series,
        false,
    )?;
    println!("wrote {}.png and .svg", out.display());
    Ok(())
}
