//! The Honker on its terrain, rendered: two vehicles on parallel identical lanes (stock dampers
//! beside the wheel-load controller by default), with a live HUD.
//!
//!     cargo run --release --features render --example render -- --scenario assets/scenarios/offroad-1.toml
//!     cargo run --release --features render --example render -- --screenshot docs/offroad-1.png --frames 120
//!
//! Keys: Space pause, S step one tick, R reset, C switch the right vehicle's controller, +/- speed,
//! P next preset, arrows orbit the chase camera, PageUp/PageDown zoom.
//!
//! Physics is the headless run loop ([`honker::sim::Runner`]) stepped once per tick of bevy's
//! fixed schedule at the scenario's step: drawing reads the vehicles' poses and never feeds back.
//! On exit the program steps fresh headless runners over the same number of steps and checks
//! that the mean W agrees to the last digit (exit code 3 if not).

use std::path::PathBuf;

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::view::screenshot::{save_to_disk, Screenshot};
use clap::Parser;
use honker::plant::Plant;
use honker::rapier_model::{RapierHonker, RapierOptions};
use honker::scenario::{Excitation, Scenario};
use honker::sim::Runner;
use honker::urdf::{Geometry, HonkerUrdf};
use mrd::control::{Controller, CONTROLLER_NAMES, CORNER_NAMES};

#[derive(Parser, Clone)]
struct Args {
    /// Scenario file.
    #[arg(long, default_value = "assets/scenarios/offroad-1.toml")]
    scenario: PathBuf,
    /// Controllers of the left and right vehicles.
    #[arg(long, value_delimiter = ',', default_value = "passive,wheel-load")]
    controllers: Vec<String>,
    /// Write a screenshot after --frames frames, then exit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Frames before the screenshot (or before exiting when --record is given).
    #[arg(long, default_value_t = 120)]
    frames: u32,
    /// Write every frame to DIR/frame_NNNNN.png.
    #[arg(long)]
    record: Option<PathBuf>,
}

type HonkerRunner = Runner<RapierHonker, Box<dyn Controller>>;

#[derive(Resource)]
struct Sim {
    args: Args,
    scenario: Scenario,
    urdf: HonkerUrdf,
    runners: Vec<HonkerRunner>,
    names: Vec<String>,
    paused: bool,
    step_once: bool,
    history: Vec<Vec<f32>>,
    w_sum: Vec<f64>,
    w_n: Vec<u64>,
    frames: u32,
}

/// Lateral distance between the lanes, m (the terrain strip is 8 m wide).
const LANE_GAP_M: f32 = 8.5;

fn build_runner(s: &Scenario, u: &HonkerUrdf, controller: &str) -> HonkerRunner {
    let ctrl = honker::jobs::make_controller(controller, s, &u.params).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let (road, hf) = honker::road_and_ground(s, &u.params, true).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let plant = RapierHonker::new(
        u,
        road,
        s.dt_s,
        [s.seat_x_m, s.seat_y_m],
        RapierOptions::default(),
        hf.as_ref(),
    );
    Runner::new(plant, &u.params, s, ctrl, "rapier")
}

fn heightfield(s: &Scenario) -> Option<terrain::HeightField> {
    match &s.excitation {
        Excitation::Road { terrain, .. } => {
            let p = terrain.profile().ok()?;
            terrain.heightfield(&p).ok()
        }
        _ => None,
    }
}

/// Terrain (x forward, y left, z up) to bevy (x, y up, z = -y).
fn to_bevy(p: [f32; 3]) -> Vec3 {
    Vec3::new(p[0], p[2], -p[1])
}

fn quat_to_bevy(q: [f32; 4]) -> Quat {
    Quat::from_xyzw(q[0], q[2], -q[1], q[3])
}

fn main() {
    let args = Args::parse();
    let scenario = Scenario::load(&args.scenario).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let urdf = HonkerUrdf::for_scenario(scenario.urdf.as_ref()).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let names = args.controllers.clone();
    let runners = names
        .iter()
        .map(|c| build_runner(&scenario, &urdf, c))
        .collect();
    let n = names.len();
    let dt = scenario.dt_s;
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: "Honker 2000: MR dampers".into(),
            resolution: (1280u32, 720u32).into(),
            ..default()
        }),
        ..default()
    }))
    .insert_resource(Time::<Fixed>::from_seconds(dt))
    .insert_resource(ClearColor(Color::srgb(0.62, 0.74, 0.86)))
    .insert_resource(Sim {
        args,
        scenario,
        urdf,
        runners,
        names,
        paused: false,
        step_once: false,
        history: vec![Vec::new(); n],
        w_sum: vec![0.0; n],
        w_n: vec![0; n],
        frames: 0,
    })
    .add_systems(Startup, setup)
    .add_systems(FixedUpdate, physics)
    .add_systems(Update, (keys, draw_vehicles, camera, hud, capture).chain());
    app.run();
}

#[derive(Component)]
struct Part {
    vehicle: usize,
    /// 0 body, 1 front axle, 2 rear axle.
    body: usize,
    offset: Transform,
}

#[derive(Component)]
struct Wheel {
    vehicle: usize,
    index: usize,
}

#[derive(Component)]
struct HudText;

#[derive(Component)]
struct Bar(usize, usize);

#[derive(Component)]
struct Spark(usize, usize);

#[derive(Component)]
struct ChaseCamera {
    yaw: f32,
    pitch: f32,
    distance: f32,
}

fn terrain_mesh(hf: &terrain::HeightField) -> Mesh {
    let stride = ((hf.nx * hf.ny) / 120_000).max(1);
    let m = hf.mesh(stride);
    let mut mesh = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    );
    let pos: Vec<[f32; 3]> = m.positions.iter().map(|p| to_bevy(*p).to_array()).collect();
    let nor: Vec<[f32; 3]> = m.normals.iter().map(|n| to_bevy(*n).to_array()).collect();
    // Shade by height so that the road's shape shows.
    let (lo, hi) = m
        .positions
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p[2]), b.max(p[2])));
    let col: Vec<[f32; 4]> = m
        .positions
        .iter()
        .map(|p| {
            let t = ((p[2] - lo) / (hi - lo).max(1e-6)).clamp(0.0, 1.0);
            [0.35 + 0.3 * t, 0.30 + 0.25 * t, 0.20 + 0.15 * t, 1.0]
        })
        .collect();
    // (x, y, z) -> (x, z, -y) is a rotation: the triangles keep their winding.
    let idx = m.indices.clone();
    mesh.insert_attribute(Mesh::ATTRIBUTE_POSITION, pos);
    mesh.insert_attribute(Mesh::ATTRIBUTE_NORMAL, nor);
    mesh.insert_attribute(Mesh::ATTRIBUTE_COLOR, col);
    mesh.insert_indices(Indices::U32(idx));
    mesh
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut mats: ResMut<Assets<StandardMaterial>>,
    sim: Res<Sim>,
) {
    let n = sim.runners.len();
    // Ground: the very heightfield rapier uses, once per lane; a plane with posts on the rig.
    let ground_mat = mats.add(StandardMaterial {
        base_color: Color::WHITE,
        perceptual_roughness: 0.95,
        ..default()
    });
    match heightfield(&sim.scenario) {
        Some(hf) => {
            let mesh = meshes.add(terrain_mesh(&hf));
            for v in 0..n {
                commands.spawn((
                    Mesh3d(mesh.clone()),
                    MeshMaterial3d(ground_mat.clone()),
                    Transform::from_xyz(0.0, 0.0, v as f32 * LANE_GAP_M),
                ));
            }
        }
        None => {
            let plane = meshes.add(Plane3d::default().mesh().size(60.0, 30.0));
            let m = mats.add(StandardMaterial {
                base_color: Color::srgb(0.45, 0.45, 0.42),
                ..default()
            });
            commands.spawn((
                Mesh3d(plane),
                MeshMaterial3d(m),
                Transform::from_xyz(1.45, -0.3, 0.0),
            ));
        }
    }
    // Vehicles from the URDF's visuals.
    let u = &sim.urdf;
    let link_body = |l: &str| match l {
        "body" => Some(0),
        "front_axle" => Some(1),
        "rear_axle" => Some(2),
        _ => None,
    };
    for v in 0..n {
        for vis in &u.visuals {
            let [r, g, b, a] = vis.rgba;
            let mat = mats.add(StandardMaterial {
                base_color: Color::srgba(r as f32, g as f32, b as f32, a as f32),
                ..default()
            });
            let mesh = match vis.geometry {
                Geometry::Box(s) => meshes.add(Cuboid::new(s[0] as f32, s[2] as f32, s[1] as f32)),
                Geometry::Cylinder(rad, len) => meshes.add(Cylinder::new(rad as f32, len as f32)),
                Geometry::Sphere(rad) => meshes.add(Sphere::new(rad as f32)),
            };
            let [o, rpy] = vis.origin;
            let offset =
                Transform::from_translation(to_bevy([o[0] as f32, o[1] as f32, o[2] as f32]));
            if let Some(body) = link_body(&vis.link) {
                // Cylinders in URDF run along z and are turned by rpy; the axle's (rpy x = pi/2)
                // runs along y, which in bevy is z.
                let rot = if matches!(vis.geometry, Geometry::Cylinder(..)) && rpy[0].abs() > 1.0 {
                    Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)
                } else {
                    Quat::IDENTITY
                };
                commands.spawn((
                    Mesh3d(mesh),
                    MeshMaterial3d(mat),
                    Transform::default(),
                    Part {
                        vehicle: v,
                        body,
                        offset: offset.with_rotation(rot),
                    },
                ));
            } else if let Some(w) = vis.link.strip_prefix("wheel_") {
                let index = ["fl", "fr", "rl", "rr"]
                    .iter()
                    .position(|c| *c == w)
                    .unwrap_or(0);
                commands.spawn((
                    Mesh3d(mesh),
                    MeshMaterial3d(mat),
                    Transform::default(),
                    Wheel { vehicle: v, index },
                ));
            }
        }
    }
    commands.spawn((
        DirectionalLight {
            illuminance: 12_000.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(-20.0, 40.0, 25.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(-8.0, 4.0, 8.0).looking_at(Vec3::ZERO, Vec3::Y),
        ChaseCamera {
            yaw: -0.6,
            pitch: 0.35,
            distance: 13.0,
        },
    ));
    // HUD: text, four current bars per vehicle, and a scrolling W plot per vehicle.
    commands.spawn((
        Text::new(""),
        TextFont {
            font_size: 16.0.into(),
            ..default()
        },
        TextColor(Color::BLACK),
        Node {
            position_type: PositionType::Absolute,
            top: Val::Px(10.0),
            left: Val::Px(10.0),
            ..default()
        },
        HudText,
    ));
    for v in 0..n {
        for i in 0..4 {
            commands.spawn((
                Node {
                    position_type: PositionType::Absolute,
                    left: Val::Px(10.0 + 20.0 * i as f32 + 110.0 * v as f32),
                    bottom: Val::Px(150.0),
                    width: Val::Px(14.0),
                    height: Val::Px(1.0),
                    ..default()
                },
                BackgroundColor(Color::srgb(0.9, 0.4 + 0.4 * v as f32, 0.1)),
                Bar(v, i),
            ));
        }
        for k in 0..100 {
            commands.spawn((
                Node {
                    position_type: PositionType::Absolute,
                    left: Val::Px(300.0 + 4.0 * k as f32),
                    bottom: Val::Px(20.0 + 130.0 * v as f32),
                    width: Val::Px(3.0),
                    height: Val::Px(1.0),
                    ..default()
                },
                BackgroundColor(if v == 0 {
                    Color::srgb(0.8, 0.2, 0.1)
                } else {
                    Color::srgb(0.1, 0.3, 0.8)
                }),
                Spark(v, k),
            ));
        }
    }
}

fn physics(mut sim: ResMut<Sim>) {
    if sim.paused && !sim.step_once {
        return;
    }
    sim.step_once = false;
    let settle = sim.scenario.settle_s;
    let steps_max = (sim.scenario.duration_s / sim.scenario.dt_s).round() as u64;
    let Sim {
        runners,
        history,
        w_sum,
        w_n,
        ..
    } = &mut *sim;
    for (v, r) in runners.iter_mut().enumerate() {
        if r.steps() >= steps_max {
            continue;
        }
        let row = r.step();
        if row.t_s >= settle {
            w_sum[v] += row.w;
            w_n[v] += 1;
        }
        if r.steps() % 20 == 0 {
            history[v].push(row.w as f32);
            if history[v].len() > 100 {
                history[v].remove(0);
            }
        }
    }
}

fn draw_vehicles(
    sim: Res<Sim>,
    mut parts: Query<(&Part, &mut Transform), Without<Wheel>>,
    mut wheels: Query<(&Wheel, &mut Transform), Without<Part>>,
) {
    let u = &sim.urdf;
    for (part, mut t) in &mut parts {
        let Some(r) = sim.runners.get(part.vehicle) else {
            continue;
        };
        let (p, q) = r.plant.poses()[part.body];
        let lane = Vec3::new(0.0, 0.0, part.vehicle as f32 * LANE_GAP_M);
        let base = Transform::from_translation(to_bevy(p) + lane).with_rotation(quat_to_bevy(q));
        *t = base * part.offset;
    }
    for (w, mut t) in &mut wheels {
        let Some(r) = sim.runners.get(w.vehicle) else {
            continue;
        };
        let (p, q) = r.plant.poses()[1 + w.index / 2];
        let y = if w.index % 2 == 0 {
            u.params.half_track_m
        } else {
            -u.params.half_track_m
        } as f32;
        let axle = Transform::from_translation(
            to_bevy(p) + Vec3::new(0.0, 0.0, w.vehicle as f32 * LANE_GAP_M),
        )
        .with_rotation(quat_to_bevy(q));
        // Wheel spin: distance driven over the radius, about the axle (bevy z).
        let spin = -(p[0] / u.wheel_radius_m[w.index] as f32);
        let local = Transform::from_translation(to_bevy([0.0, y, 0.0])).with_rotation(
            Quat::from_rotation_z(spin) * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
        );
        *t = axle * local;
    }
}

fn camera(
    keys: Res<ButtonInput<KeyCode>>,
    sim: Res<Sim>,
    mut cam: Query<(&mut ChaseCamera, &mut Transform)>,
) {
    let Ok((mut c, mut t)) = cam.single_mut() else {
        return;
    };
    if keys.pressed(KeyCode::ArrowLeft) {
        c.yaw -= 0.03;
    }
    if keys.pressed(KeyCode::ArrowRight) {
        c.yaw += 0.03;
    }
    if keys.pressed(KeyCode::ArrowUp) {
        c.pitch = (c.pitch + 0.02).min(1.4);
    }
    if keys.pressed(KeyCode::ArrowDown) {
        c.pitch = (c.pitch - 0.02).max(0.05);
    }
    if keys.pressed(KeyCode::PageUp) {
        c.distance = (c.distance * 0.98).max(3.0);
    }
    if keys.pressed(KeyCode::PageDown) {
        c.distance = (c.distance * 1.02).min(80.0);
    }
    let Some(r) = sim.runners.first() else { return };
    let (p, _) = r.plant.poses()[0];
    let n = sim.runners.len() as f32;
    let target = to_bevy(p) + Vec3::new(0.0, 0.0, 0.5 * (n - 1.0) * LANE_GAP_M);
    let dir = Vec3::new(
        -c.yaw.cos() * c.pitch.cos(),
        c.pitch.sin(),
        c.yaw.sin() * c.pitch.cos(),
    );
    *t = Transform::from_translation(target + dir * c.distance).looking_at(target, Vec3::Y);
}

fn keys(keys: Res<ButtonInput<KeyCode>>, mut sim: ResMut<Sim>, mut time: ResMut<Time<Virtual>>) {
    if keys.just_pressed(KeyCode::Space) {
        sim.paused = !sim.paused;
    }
    if keys.just_pressed(KeyCode::KeyS) {
        sim.step_once = true;
    }
    let speed = time.relative_speed();
    if keys.just_pressed(KeyCode::Equal) || keys.just_pressed(KeyCode::NumpadAdd) {
        time.set_relative_speed((speed * 2.0).min(8.0));
    }
    if keys.just_pressed(KeyCode::Minus) || keys.just_pressed(KeyCode::NumpadSubtract) {
        time.set_relative_speed((speed / 2.0).max(1.0 / 16.0));
    }
    let mut rebuild = keys.just_pressed(KeyCode::KeyR);
    if keys.just_pressed(KeyCode::KeyC) && sim.names.len() > 1 {
        let last = sim.names.len() - 1;
        let k = CONTROLLER_NAMES
            .iter()
            .position(|c| *c == sim.names[last])
            .unwrap_or(0);
        sim.names[last] = CONTROLLER_NAMES[(k + 1) % CONTROLLER_NAMES.len()].to_string();
        rebuild = true;
    }
    if keys.just_pressed(KeyCode::KeyP) {
        if let Excitation::Road { terrain, .. } = &mut sim.scenario.excitation {
            let next = match &terrain.source {
                terrain::spec::TerrainSource::Preset(p) if p == "offroad-1" => "offroad-2",
                _ => "offroad-1",
            };
            terrain.source = terrain::spec::TerrainSource::Preset(next.into());
            rebuild = true;
        }
    }
    if rebuild {
        let s = sim.scenario.clone();
        let u = sim.urdf.clone();
        let runners = sim.names.iter().map(|c| build_runner(&s, &u, c)).collect();
        let n = sim.names.len();
        sim.runners = runners;
        sim.history = vec![Vec::new(); n];
        sim.w_sum = vec![0.0; n];
        sim.w_n = vec![0; n];
    }
}

fn hud(
    sim: Res<Sim>,
    mut text: Query<&mut Text, With<HudText>>,
    mut bars: Query<(&Bar, &mut Node), Without<Spark>>,
    mut sparks: Query<(&Spark, &mut Node), Without<Bar>>,
    time: Res<Time<Virtual>>,
) {
    let Ok(mut t) = text.single_mut() else { return };
    let mut s = format!(
        "{}   t = {:.2} s   speed x{:.2}{}\n",
        sim.scenario.name,
        sim.runners.first().map(|r| r.plant.time_s()).unwrap_or(0.0),
        time.relative_speed(),
        if sim.paused { "   PAUSED" } else { "" }
    );
    let speed = match &sim.scenario.excitation {
        Excitation::Road { speed_mps, .. } => format!("{:.1} km/h", speed_mps * 3.6),
        Excitation::Sine { frequency_hz, .. } => format!("rig {frequency_hz} Hz"),
    };
    s += &format!("{speed}\n");
    for (v, r) in sim.runners.iter().enumerate() {
        let ride = r.ride();
        let mean = if sim.w_n[v] > 0 {
            sim.w_sum[v] / sim.w_n[v] as f64
        } else {
            0.0
        };
        s += &format!(
            "{} ({}): W {:.4} (mean {:.4})  W_hat {:.4}\n",
            if v == 0 { "left " } else { "right" },
            sim.names[v],
            sim.history[v].last().copied().unwrap_or(0.0),
            mean,
            ride.w_hat_mean
        );
    }
    s += "currents (bars, 0..2 A): FL FR RL RR per vehicle";
    t.0 = s;
    let _ = CORNER_NAMES;
    for (b, mut node) in &mut bars {
        let i = sim
            .runners
            .get(b.0)
            .map(|r| r.last_current_a()[b.1])
            .unwrap_or(0.0);
        node.height = Val::Px(1.0 + 50.0 * i as f32);
    }
    for (sp, mut node) in &mut sparks {
        let h = sim
            .history
            .get(sp.0)
            .and_then(|h| h.get(sp.1))
            .copied()
            .unwrap_or(0.0);
        node.height = Val::Px(1.0 + 400.0 * h);
    }
}

fn capture(mut commands: Commands, mut sim: ResMut<Sim>, mut exit: MessageWriter<AppExit>) {
    sim.frames += 1;
    let f = sim.frames;
    if let Some(dir) = sim.args.record.clone() {
        let _ = std::fs::create_dir_all(&dir);
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(dir.join(format!("frame_{f:05}.png"))));
    }
    if let Some(path) = sim.args.screenshot.clone() {
        if f == sim.args.frames {
            commands
                .spawn(Screenshot::primary_window())
                .observe(save_to_disk(path));
        }
    }
    let done = sim.args.screenshot.is_some() || sim.args.record.is_some();
    if done && f >= sim.args.frames + 10 {
        // Rendering must not change the physics: the same steps headless give the same W.
        let mut same = true;
        for (v, r) in sim.runners.iter().enumerate() {
            let steps = r.steps();
            let mut fresh = build_runner(&sim.scenario, &sim.urdf, &sim.names[v]);
            let (mut sum, mut n) = (0.0, 0u64);
            for _ in 0..steps {
                let row = fresh.step();
                if row.t_s >= sim.scenario.settle_s {
                    sum += row.w;
                    n += 1;
                }
            }
            let headless = if n > 0 { sum / n as f64 } else { 0.0 };
            let rendered = if sim.w_n[v] > 0 {
                sim.w_sum[v] / sim.w_n[v] as f64
            } else {
                0.0
            };
            println!(
                "{}: {steps} steps, mean W rendered {rendered:.17e}, headless {headless:.17e}",
                sim.names[v]
            );
            same &= rendered.to_bits() == headless.to_bits();
        }
        if !same {
            eprintln!("error: the rendered run's W differs from the headless run's");
            exit.write(AppExit::from_code(3));
        } else {
            exit.write(AppExit::Success);
        }
    }
}
