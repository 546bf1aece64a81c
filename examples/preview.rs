//! What a look-ahead road sensor is worth: `clipped-lq`'s and `nmpc`'s mean W against its range
//! ahead of the front axle (0, 1, 2, 5, 10 m; 2 mm of noise), on the three judged roads with
//! `paper-sim` dampers on all four corners and the coil lag, beside the stock damper and the
//! bound of `honker bound` (the best admissible command found with the whole road known). A
//! Markdown table to stdout and the figure
//!
//!     cargo run --release --example preview -- docs/preview
//!
//! (`docs/preview.png` and `.svg`: mean W as a fraction of passive against the range, the bound
//! of each road dashed). The rear axle is previewed from the front's road in every run; with a
//! sensor `clipped-lq`'s preview reaches over the sensor's whole range (`lq_preview_s`), and
//! `nmpc`'s horizon over it (up to 1.5 s).

mod common;

use std::path::Path;

use honker::input::scenario::{parse_set, Scenario};
use rayon::prelude::*;

const ROADS: [&str; 3] = ["offroad-1", "offroad-2", "class-c-60kmh"];
/// Look-ahead ranges, m.
const RANGES_M: [f64; 5] = [0.0, 1.0, 2.0, 5.0, 10.0];
/// The controllers that use a look-ahead sensor.
const CONTROLLERS: [&str; 2] = ["clipped-lq", "nmpc"];
/// The sensor's noise, m.
const NOISE_M: f64 = 0.002;

fn scenario(
    root: &Path,
    road: &str,
    sets: &[String],
) -> Result<Scenario, Box<dyn std::error::Error>> {
    let sets = sets.iter().map(|s| parse_set(s)).collect::<Result<Vec<_>, _>>()?;
    Ok(Scenario::load_with(root.join(format!("assets/scenarios/{road}-paper-sim.toml")), &sets)?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (out, root) = common::out_and_root("out/preview");
    println!(
        "| road | controller | passive | {} | bound |",
        RANGES_M.map(|r| format!("{r} m")).join(" | ")
    );
    println!("|---|---|---|{}---|", "---|".repeat(RANGES_M.len()));
    let mut lines = Vec::new();
    for road in ROADS {
        let base = scenario(root, road, &[])?;
        let speed = match &base.excitation {
            honker::input::scenario::Excitation::Road { speed_mps, .. } => *speed_mps,
            _ => unreachable!("a road scenario"),
        };
        let p = honker::app::jobs::vehicle_params(&base)?;
        let passive = honker::app::jobs::w_mean(&base, "passive", "reference")?;
        let cases: Vec<(&str, f64)> =
            CONTROLLERS.iter().flat_map(|&c| RANGES_M.iter().map(move |&r| (c, r))).collect();
        let (runs, bound) = rayon::join(
            || {
                cases
                    .par_iter()
                    .map(|&(c, r)| {
                        let sets = if r > 0.0 {
                            vec![
                                format!("sensors.look_ahead_m={r:?}"),
                                format!("sensors.look_ahead_noise_m={NOISE_M:?}"),
                                format!("controller.lq_preview_s={:?}", (r / speed).max(0.1)),
                            ]
                        } else {
                            Vec::new()
                        };
                        let s = scenario(root, road, &sets).expect("the road's scenario");
                        honker::app::jobs::summary(&s, c, "reference")
                            .map(|r| r.ride.w_mean)
                            .unwrap_or(f64::NAN)
                    })
                    .collect::<Vec<f64>>()
            },
            || honker::app::bound::bound(&base, &p, &honker::app::bound::BoundOptions::default()),
        );
        let bound = bound?.optimum_upper_w_mean;
        for (ci, c) in CONTROLLERS.iter().enumerate() {
            let runs = &runs[ci * RANGES_M.len()..(ci + 1) * RANGES_M.len()];
            let cells: Vec<String> =
                runs.iter().map(|w| format!("{w:.4} ({:.3})", w / passive)).collect();
            println!(
                "| {road} | {c} | {passive:.4} | {} | {bound:.4} ({:.3}) |",
                cells.join(" | "),
                bound / passive
            );
            let pts: Vec<(f64, f64)> =
                RANGES_M.iter().zip(runs).map(|(&r, w)| (r, w / passive)).collect();
            lines.push((format!("{c}, {road}"), pts));
        }
        let flat = vec![(0.0, bound / passive), (10.0, bound / passive)];
        lines.push((format!("bound, {road}"), flat));
    }
    lines.push(("stock damper".to_string(), vec![(0.0, 1.0), (10.0, 1.0)]));
    let series: Vec<honker::app::plots::Series> = lines
        .iter()
        .map(|(label, pts)| honker::app::plots::Series { label: label.clone(), points: pts })
        .collect();
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    honker::app::plots::line_chart(
        &out,
        "mean W against look-ahead range (paper-sim, lag on, 2 mm sensor noise)",
        "look-ahead sensor range ahead of the front axle [m]",
        "mean W / passive",
        &series,
        false,
    )?;
    eprintln!("wrote {}.png and .svg", out.display());
    Ok(())
}
