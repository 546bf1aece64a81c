//! A controller step allocates nothing: counted with a global allocator. `mpc` included: its
//! plans here all settle by an active set (`mrd::control::mpc`); its interior-point solver
//! (Clarabel), called only when no active set it tries passes, would re-create the map of its
//! own sub-timers at each solve, one small allocation freed in the same step.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use mrd::control::{
    controller_by_name, Command, ControllerConfig, CornerSensors, Sensors, CONTROLLER_NAMES,
};
use mrd::damper::DamperFile;

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Only this test thread's allocations count (the harness's other threads allocate too).
    static COUNTING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn a_controller_step_does_not_allocate() {
    let dir = format!("{}/../assets/dampers", env!("CARGO_MANIFEST_DIR"));
    let laws: Vec<_> = ["paper-sim", "hardware-like", "bingham", "spencer-bouc-wen"]
        .iter()
        .map(|n| DamperFile::load(format!("{dir}/{n}.toml")).unwrap().law)
        .collect();
    let cfg = ControllerConfig::default();
    for law in &laws {
        for name in CONTROLLER_NAMES {
            let mut ctrl = controller_by_name(name, &cfg).unwrap();
            let mut out = Command::default();
            let d = [law.clone(), law.clone(), law.clone(), law.clone()];
            let sensors: Vec<Sensors> = (0..1000)
                .map(|k| {
                    let x = k as f64 * 0.001;
                    let c = CornerSensors {
                        damper_velocity_mps: (x * 7.0).sin(),
                        spring_deflection_m: 0.01 * x.cos(),
                        spring_force_n: 520.0 * x.cos(),
                        seat_accel_mps2: 3.0 * (x * 11.0).sin(),
                        body_velocity_mps: 0.2 * x.sin(),
                        axle_velocity_mps: -0.3 * x.cos(),
                    };
                    let mut s = Sensors { dt_s: 0.0005, corners: [c; 4], road_ahead_m: None };
                    if k % 100 == 0 {
                        s.corners[2].seat_accel_mps2 = f64::NAN;
                    }
                    s
                })
                .collect();
            let before = ALLOCS.load(Ordering::SeqCst);
            COUNTING.with(|c| c.set(true));
            for s in &sensors {
                ctrl.step(s, &d, &mut out);
            }
            COUNTING.with(|c| c.set(false));
            let after = ALLOCS.load(Ordering::SeqCst);
            // nmpc: optimization_engine's PANOC allocates its Lipschitz estimate's workspace
            // once a solve, one plan in 20 steps; nothing else allocates
            let allowed = if name == "nmpc" { 1000 / 20 } else { 0 };
            assert!(
                after - before <= allowed,
                "{name} allocated {} times in 1000 steps (at most {allowed})",
                after - before
            );
        }
    }
}
