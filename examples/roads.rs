//! Every controller on the three judged roads (offroad-1, offroad-2, class-c-60kmh; `paper-sim`
//! MR dampers on all four corners), with the coil lag and without, beside the stock passive damper
//! and the bound of `honker bound` (the best admissible command found with the whole road known):
//! a Markdown table to stdout and the figure
//!
//!     cargo run --release --example roads -- docs/roads-w
//!
//! (`docs/roads-w.png` and `.svg`: mean W per controller per road, lag on, passive and the bound
//! dashed).

mod common;

use honker::input::scenario::{parse_set, Scenario};
use rayon::prelude::*;

const ROADS: [&str; 3] = ["offroad-1", "offroad-2", "class-c-60kmh"];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (out, root) = common::out_and_root("out/roads-w");
    let controllers = mrd::control::CONTROLLER_NAMES;
    let mut titles = Vec::new();
    let mut groups = Vec::new();
    let mut marks = Vec::new();
    println!("| road | lag | {} | bound | active LQ |", controllers.join(" | "));
    println!("|---|---|{}---|---|", "---|".repeat(controllers.len()));
    for road in ROADS {
        for lag in [true, false] {
            let set = parse_set(&format!("dampers.lag={lag}"))?;
            let s = Scenario::load_with(
                root.join(format!("assets/scenarios/{road}-paper-sim.toml")),
                &[set],
            )?;
            let p = honker::app::jobs::vehicle_params(&s)?;
            let runs: Vec<f64> = controllers
                .par_iter()
                .map(|c| {
                    honker::app::jobs::summary(&s, c, "reference")
                        .map(|r| r.ride.w_mean)
                        .unwrap_or(f64::NAN)
                })
                .collect();
            let b =
                honker::app::bound::bound(&s, &p, &honker::app::bound::BoundOptions::default())?;
            let passive = runs[0];
            let cells: Vec<String> =
                runs.iter().map(|w| format!("{w:.4} ({:.2})", w / passive)).collect();
            println!(
                "| {road} | {} | {} | {:.4} ({:.2}) | {:.4} ({:.2}) |",
                if lag { "on" } else { "off" },
                cells.join(" | "),
                b.optimum_upper_w_mean,
                b.optimum_upper_w_mean / passive,
                b.active_lq_w_mean,
                b.active_lq_w_mean / passive
            );
            if lag {
                titles.push(format!("mean W: {road}, paper-sim, lag on"));
                groups.push(
                    controllers
                        .iter()
                        .zip(&runs)
                        .map(|(c, w)| honker::app::plots::Bar {
                            label: c.to_string(),
                            left: *w,
                            right: *w,
                        })
                        .collect::<Vec<_>>(),
                );
                marks.push(vec![
                    ("passive".to_string(), passive),
                    ("bound".to_string(), b.optimum_upper_w_mean),
                ]);
            }
        }
    }
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    honker::app::plots::bar_panels(&out, &titles, &groups, &marks)?;
    eprintln!("wrote {}.png and .svg", out.display());
    Ok(())
}
