//! Robustness of the controllers (the paper's future work: time delay and stability): mean W
//! against a pure sensing-to-command delay of 0 to 40 ms, and against the body mass, the tyre rate
//! and the damper force off their design values by up to +-20 %, the controllers designed on the
//! nominal values (scenario `[plant]`), on the three judged roads (`paper-sim` on all four
//! corners, the coil lag on). A Markdown table to stdout and the figure
//!
//!     cargo run --release --example robustness -- docs/robustness
//!
//! (`docs/robustness.png` and `.svg`: one panel per departure, mean W over the three roads as a
//! fraction of the stock damper's on the same plant, one line per controller).

mod common;

use std::path::Path;

use honker::input::scenario::{parse_set, Scenario};
use rayon::prelude::*;

const ROADS: [&str; 3] = ["offroad-1", "offroad-2", "class-c-60kmh"];
const CONTROLLERS: [&str; 5] = ["wheel-load", "skyhook", "hybrid", "clipped-lq", "mpc"];

/// A departure: its `[plant]` key, the axis label, the values swept.
const DEPARTURES: [(&str, &str, &[f64]); 4] = [
    ("command_delay_s", "sensing-to-command delay [ms]", &[0.0, 0.005, 0.01, 0.02, 0.03, 0.04]),
    ("body_mass_scale", "body mass / design value", &[0.8, 0.9, 1.0, 1.1, 1.2]),
    ("tyre_rate_scale", "tyre rate / design value", &[0.8, 0.9, 1.0, 1.1, 1.2]),
    ("damper_force_scale", "damper force / its law's", &[0.8, 0.9, 1.0, 1.1, 1.2]),
];

fn w_mean(root: &Path, road: &str, key: &str, v: f64, controller: &str) -> f64 {
    let sets = [parse_set(&format!("plant.{key}={v:?}")).expect("a key")];
    let s =
        Scenario::load_with(root.join(format!("assets/scenarios/{road}-paper-sim.toml")), &sets)
            .expect("the road's scenario");
    honker::app::jobs::summary(&s, controller, "reference")
        .map(|r| r.ride.w_mean)
        .unwrap_or(f64::NAN)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (out, root) = common::out_and_root("out/robustness");
    let mut titles = Vec::new();
    let mut panels = Vec::new();
    println!("mean W / passive on the same plant, per road (offroad-1, offroad-2, class C)");
    for (key, label, values) in DEPARTURES {
        println!("\n| {key} | {} |", CONTROLLERS.join(" | "));
        println!("|---|{}", "---|".repeat(CONTROLLERS.len()));
        // (value, controller) -> ratio per road
        let cells: Vec<Vec<[f64; 3]>> = values
            .par_iter()
            .map(|&v| {
                let passive = ROADS.map(|r| w_mean(root, r, key, v, "passive"));
                CONTROLLERS
                    .iter()
                    .map(|c| {
                        let mut x = [0.0; 3];
                        for (k, r) in ROADS.iter().enumerate() {
                            x[k] = w_mean(root, r, key, v, c) / passive[k];
                        }
                        x
                    })
                    .collect()
            })
            .collect();
        for (v, row) in values.iter().zip(&cells) {
            let shown = if key == "command_delay_s" { v * 1e3 } else { *v };
            let text: Vec<String> =
                row.iter().map(|x| format!("{:.3} / {:.3} / {:.3}", x[0], x[1], x[2])).collect();
            println!("| {shown} | {} |", text.join(" | "));
        }
        let series: Vec<(String, Vec<(f64, f64)>)> = CONTROLLERS
            .iter()
            .enumerate()
            .map(|(ci, c)| {
                let pts = values
                    .iter()
                    .zip(&cells)
                    .map(|(v, row)| {
                        let x = if key == "command_delay_s" { v * 1e3 } else { *v };
                        (x, row[ci].iter().sum::<f64>() / 3.0)
                    })
                    .collect();
                (c.to_string(), pts)
            })
            .collect();
        titles.push(format!("mean W / passive over the three roads: {label}"));
        panels.push(series);
    }
    let mut passive_lines = Vec::new();
    for (key, _, values) in DEPARTURES {
        let scale = if key == "command_delay_s" { 1e3 } else { 1.0 };
        let (a, b) = (values[0] * scale, values[values.len() - 1] * scale);
        passive_lines.push(vec![(a, 1.0), (b, 1.0)]);
    }
    let groups: Vec<Vec<honker::app::plots::Series>> = panels
        .iter()
        .zip(&passive_lines)
        .map(|(p, flat)| {
            let mut g: Vec<honker::app::plots::Series> = p
                .iter()
                .map(|(l, pts)| honker::app::plots::Series { label: l.clone(), points: pts })
                .collect();
            g.push(honker::app::plots::Series { label: "passive".into(), points: flat });
            g
        })
        .collect();
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    honker::app::plots::panels(&out, &titles, "departure", "mean W / passive", &groups)?;
    eprintln!("wrote {}.png and .svg", out.display());
    Ok(())
}
