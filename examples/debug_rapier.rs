use honker::plant::{Plant, Road};
use honker::rapier_model::{RapierHonker, RapierOptions};
use honker::urdf::HonkerUrdf;
fn main() {
    let u = HonkerUrdf::shipped();
    let dt = 0.0005;
    let mut m = RapierHonker::new(
        &u,
        Road::sine(0.0, 1.0, [0.0; 4], 0.0),
        dt,
        [0.3, 0.35],
        RapierOptions::default(),
        None,
    );
    m.kick_axle_roll(0.5);
    for k in 0..400 {
        m.step(&[0.0; 4], dt);
        if k % 10 == 0 {
            let po = m.poses();
            println!(
                "k {k} axle qx {:.6} body qx {:.6} loads {:.0?}",
                po[1].1[0],
                po[0].1[0],
                m.tyre_loads_n()
            );
        }
    }
}
