//! `view`: the Honker on its ground, rendered, driven by `MrdPlugin`: the very path a bevy
//! developer embeds. Two Honkers (by default the stock dampers on the left lane, `clipped-lq`,
//! the controller that beats them on roads, on the right) are spawned from the URDF into one bevy_rapier world, each over its own copy of the
//! scenario's ground, and a HUD draws W against time and the coil currents of every corner.
//!
//!     cargo run --release --features render --bin view -- --scenario assets/scenarios/offroad-1.toml
//!     cargo run --release --features render --bin view -- --screenshot docs/offroad-1.png --frames 120
//!
//! Keys: Space pause, R reset, C next controller on the right lane, +/- speed, P next off-road
//! preset, arrows orbit the chase camera, PageUp/PageDown zoom.
//!
//! With `--drive` you drive (a road scenario): Up throttle, Down brake, Left and Right steer, the
//! camera behind the first lane's Honker. Every lane gets the same inputs, on its own copy of the
//! road (made 24 m wide), so the controllers are compared on one drive.
//!
//!     cargo run --release --features render --bin view -- --drive --scenario assets/scenarios/class-c-60kmh.toml
//!
//! With `--screenshot` or `--record` the program exits after the frames and then builds the same
//! world headless (no renderer), steps it as many physics steps, and checks that every lane's
//! mean W is the same to the last bit (exit code 3 if not).

use std::path::PathBuf;

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::view::screenshot::{save_to_disk, Screenshot};
use clap::Parser;
use honker::input::scenario::{Excitation, Scenario};
use honker::input::urdf::{Geometry, HonkerUrdf};
use honker::model::bevy_model::{self, Lane, RunRecord};
use mrd::bevy::VehicleTelemetry;
use mrd::control::{CONTROLLER_NAMES, CORNER_NAMES};

/// The system's allocator, with mimalloc for over-aligned blocks ([`honker::allocator`]).
#[global_allocator]
static ALLOCATOR: honker::allocator::Allocator = honker::allocator::Allocator;

#[derive(Parser, Clone)]
struct Args {
    /// Scenario file.
    #[arg(long, default_value = "assets/scenarios/offroad-1.toml")]
    scenario: PathBuf,
    /// Controllers of the lanes, left to right.
    #[arg(long, value_delimiter = ',', default_value = "passive,clipped-lq")]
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
    /// Drive with the keyboard (arrows), tyres that grip and steer, a chase camera.
    #[arg(long)]
    drive: bool,
}

/// Lateral distance between the lanes, m (the terrain strip is 8 m wide).
const LANE_GAP_M: f32 = 8.5;
/// The road's width when driving, m (the lanes are this and half a metre apart).
const DRIVE_WIDTH_M: f64 = 24.0;
/// The steering angle the arrows reach (rad) and how fast (rad/s).
const STEER_MAX_RAD: f32 = 0.45;
const STEER_RATE_RADPS: f32 = 0.8;
/// Samples of the W plot, one every 100 ms: the last 10 s.
const PLOT_SAMPLES: usize = 100;
const PLOT_W: f32 = 420.0;
const PLOT_H: f32 = 140.0;
/// The plot's line width, px.
const LINE_W: f32 = 2.0;
/// Each sample's width on the plot, px (a step reaches the next).
const STEP_W: f32 = PLOT_W / PLOT_SAMPLES as f32 + 0.5;

#[derive(Resource)]
struct View {
    args: Args,
    scenario: Scenario,
    urdf: HonkerUrdf,
    names: Vec<String>,
    lanes: Vec<Lane>,
    history: Vec<Vec<f32>>,
    next_sample_tick: u64,
    frames: u32,
    rebuild: bool,
    /// Lateral distance between the lanes, m.
    gap_m: f32,
    /// The driver's steering angle, rad (with `--drive`).
    steer_rad: f32,
}

/// What the rendered run measured per lane (physics steps, mean W over them), handed from the
/// app to `main` for the headless check once the app has exited.
static RENDERED: std::sync::Mutex<Vec<(u64, f64)>> = std::sync::Mutex::new(Vec::new());

fn die(e: impl std::fmt::Display) -> ! {
    eprintln!("error: {e}");
    std::process::exit(2)
}

fn main() {
    sigpipe::reset();
    let args = Args::parse();
    let mut scenario = Scenario::load(&args.scenario).unwrap_or_else(|e| die(e));
    let gap_m = if args.drive { take_the_road(&mut scenario) } else { LANE_GAP_M };
    let urdf = HonkerUrdf::for_scenario(scenario.urdf.as_ref()).unwrap_or_else(|e| die(e));
    for c in &args.controllers {
        honker::app::jobs::make_controller(c, &scenario, &urdf.params)
            .unwrap_or_else(|e| die(format!("--controllers: {e}")));
    }
    // winit panics when it finds no display to open a window on: say so in one line instead.
    #[cfg(target_os = "linux")]
    if ["DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"]
        .iter()
        .all(|v| std::env::var_os(v).is_none_or(|x| x.is_empty()))
    {
        die("no display to draw on (DISPLAY and WAYLAND_DISPLAY are unset): run under \
             `xvfb-run -a` for screenshots, or headless with `honker run`");
    }
    let dt = scenario.dt_s;
    let mut app = App::new();
    app.add_plugins(DefaultPlugins.set(WindowPlugin {
        primary_window: Some(Window {
            title: "Honker 2000: MR dampers".into(),
            resolution: (1280u32, 720u32).into(),
            ..default()
        }),
        ..default()
    }));
    bevy_model::add_physics(&mut app, dt);
    app.insert_resource(ClearColor(Color::srgb(0.62, 0.74, 0.86)))
        .insert_resource(View {
            names: args.controllers.clone(),
            args,
            scenario,
            urdf,
            lanes: Vec::new(),
            history: Vec::new(),
            next_sample_tick: 0,
            frames: 0,
            rebuild: true,
            gap_m,
            steer_rad: 0.0,
        })
        .add_systems(Startup, (setup_scene, setup_hud))
        .add_systems(
            Update,
            (populate_lanes, keys, drive_keys, sample, follow_posts, camera, hud, capture).chain(),
        );
    let check = {
        let v = app.world().resource::<View>();
        v.args.screenshot.is_some() || v.args.record.is_some()
    };
    let (s, urdf, names, gap) = {
        let v = app.world().resource::<View>();
        (v.scenario.clone(), v.urdf.clone(), v.names.clone(), v.gap_m)
    };
    app.run();
    if check {
        let rendered = RENDERED.lock().map(|r| r.clone()).unwrap_or_default();
        if !same_headless(&s, &urdf, &names, gap, &rendered) {
            eprintln!("error: the rendered run's W differs from the headless run's");
            std::process::exit(3);
        }
    }
}

/// Rendering must not change the physics: the same world without the renderer, the same number
/// of physics steps, the same mean W to the last bit.
fn same_headless(
    s: &Scenario,
    u: &HonkerUrdf,
    names: &[String],
    gap_m: f32,
    rendered: &[(u64, f64)],
) -> bool {
    let mut app =
        bevy_model::headless_app(s.dt_s, u.params.gravity_mps2, s.rapier_solver_iterations);
    let lanes =
        bevy_model::populate_lanes(app.world_mut(), s, names, gap_m).unwrap_or_else(|e| die(e));
    hand_over(app.world_mut(), &lanes);
    let steps = rendered.first().map(|r| r.0).unwrap_or(0);
    for _ in 0..steps {
        app.update();
    }
    let mut same = rendered.len() == lanes.len();
    for (k, lane) in lanes.iter().enumerate() {
        let r = app.world().get::<RunRecord>(lane.vehicle.vehicle).expect("record");
        let (n, w) = rendered.get(k).copied().unwrap_or((0, f64::NAN));
        println!(
            "{}: {n} steps, mean W rendered {w:.17e}, headless {:.17e} ({} steps)",
            names[k],
            r.mean_w_all(),
            r.ticks()
        );
        same &= n == r.ticks() && w.to_bits() == r.mean_w_all().to_bits();
    }
    same
}

/// Make the scenario one to drive on: tyres that grip and steer (a straight `[drive]` at the
/// road's speed, whose driver [`hand_over`] then removes), on a road 24 m wide; the lanes' gap,
/// m.
fn take_the_road(s: &mut Scenario) -> f32 {
    let Excitation::Road { speed_mps, terrain } = &mut s.excitation else {
        die("--drive: the scenario is a rig, not a road (`excitation.kind = \"road\"`)");
    };
    terrain.width_m = terrain.width_m.max(DRIVE_WIDTH_M);
    s.drive = Some(honker::model::manoeuvre::Drive {
        manoeuvre: honker::model::manoeuvre::Manoeuvre::Straight,
        speed_mps: *speed_mps,
    });
    terrain.width_m as f32 + 0.5
}

/// The lanes' vehicles from the scripted driver to the keyboard's: no path, no held speed.
fn hand_over(world: &mut World, lanes: &[Lane]) {
    for lane in lanes {
        world
            .entity_mut(lane.vehicle.vehicle)
            .remove::<(bevy_model::Driver, mrd::bevy::SpeedHold)>();
    }
}

/// `--drive`: the arrows' throttle, brake and steering to every lane's vehicle.
fn drive_keys(
    keys: Res<ButtonInput<KeyCode>>,
    time: Res<Time>,
    mut view: ResMut<View>,
    mut inputs: Query<&mut mrd::bevy::DriveInput>,
) {
    if !view.args.drive {
        return;
    }
    let key = |k| keys.pressed(k) as i32 as f32;
    let turn = key(KeyCode::ArrowLeft) - key(KeyCode::ArrowRight);
    let step = STEER_RATE_RADPS * time.delta_secs();
    // The wheel turns at a steady rate, and returns when let go.
    let target = turn * STEER_MAX_RAD;
    view.steer_rad += (target - view.steer_rad).clamp(-step, step);
    let input = mrd::bevy::DriveInput {
        throttle: key(KeyCode::ArrowUp),
        brake: key(KeyCode::ArrowDown),
        steering_rad: view.steer_rad,
    };
    for lane in &view.lanes {
        if let Ok(mut d) = inputs.get_mut(lane.vehicle.vehicle) {
            *d = input;
        }
    }
}

/// Everything a lane spawned, for a reset.
#[derive(Component)]
struct LaneVisual;

/// The drawing of a rig post (the post entity).
#[derive(Component)]
struct PostDrawing(Entity);

/// Move each post's drawing to its post (top face at the collider's top).
fn follow_posts(
    posts: Query<&Transform, Without<PostDrawing>>,
    mut drawings: Query<(&PostDrawing, &mut Transform)>,
) {
    for (d, mut t) in &mut drawings {
        if let Ok(p) = posts.get(d.0) {
            *t = Transform::from_translation(p.translation + Vec3::Y * (0.05 - 0.5));
        }
    }
}

/// Spawn (or respawn) the lanes: physics through the bevy model, visuals as children.
fn populate_lanes(world: &mut World) {
    if !world.resource::<View>().rebuild {
        return;
    }
    bevy_model::configure_physics(
        world,
        world.resource::<View>().urdf.params.gravity_mps2,
        world.resource::<View>().scenario.rapier_solver_iterations,
    );
    let old: Vec<Lane> = std::mem::take(&mut world.resource_mut::<View>().lanes);
    for lane in old {
        let mut all: Vec<Entity> = lane.vehicle.links.values().copied().collect();
        all.extend(lane.vehicle.corners);
        all.push(lane.vehicle.vehicle);
        all.extend(lane.posts.into_iter().flatten());
        all.extend(lane.terrain);
        for e in all {
            world.despawn(e);
        }
    }
    let visuals: Vec<Entity> =
        world.query_filtered::<Entity, With<LaneVisual>>().iter(world).collect();
    for e in visuals {
        world.despawn(e);
    }
    let (s, u, names) = {
        let v = world.resource::<View>();
        (v.scenario.clone(), v.urdf.clone(), v.names.clone())
    };
    let gap = world.resource::<View>().gap_m;
    let lanes = bevy_model::populate_lanes(world, &s, &names, gap).unwrap_or_else(|e| die(e));
    hand_over(world, &lanes);
    for (k, lane) in lanes.iter().enumerate() {
        spawn_visuals(world, &u, &s, lane, Vec3::Z * k as f32 * gap);
    }
    let mut v = world.resource_mut::<View>();
    v.history = vec![Vec::new(); lanes.len()];
    v.lanes = lanes;
    v.next_sample_tick = 0;
    v.rebuild = false;
}

/// The URDF's visuals on the lane's link bodies, the posts or the terrain under them.
fn spawn_visuals(world: &mut World, u: &HonkerUrdf, s: &Scenario, lane: &Lane, offset: Vec3) {
    let mut parts = Vec::new();
    for vis in &u.visuals {
        let Some(&body) = lane.vehicle.links.get(&vis.link) else {
            continue;
        };
        let [r, g, b, a] = vis.rgba.map(|x| x as f32);
        let (mesh, turn): (Mesh, Quat) = match vis.geometry {
            // The link's local frame is the URDF's: boxes keep their sizes, bevy's cylinders run
            // along y where URDF's run along z.
            Geometry::Box(d) => {
                (Cuboid::new(d[0] as f32, d[1] as f32, d[2] as f32).into(), Quat::IDENTITY)
            }
            Geometry::Cylinder(rad, len) => (
                Cylinder::new(rad as f32, len as f32).into(),
                Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
            ),
            Geometry::Sphere(rad) => (Sphere::new(rad as f32).into(), Quat::IDENTITY),
        };
        let [o, rpy] = vis.origin;
        let rot = Quat::from_euler(EulerRot::ZYX, rpy[2] as f32, rpy[1] as f32, rpy[0] as f32);
        let tf =
            Transform::from_xyz(o[0] as f32, o[1] as f32, o[2] as f32).with_rotation(rot * turn);
        parts.push((body, mesh, Color::srgba(r, g, b, a), tf));
    }
    if let Some(posts) = lane.posts {
        // A post: its top is the collider's top face; drawn 1 m deep so that it reads as a post.
        // The drawing follows the post (`follow_posts`) rather than hanging from it: a child
        // under a kinematic body was seen to change bevy_rapier's steps of the rig.
        let mesh = world.resource_mut::<Assets<Mesh>>().add(Cuboid::new(0.8, 1.0, 0.6));
        let mat = world
            .resource_mut::<Assets<StandardMaterial>>()
            .add(StandardMaterial { base_color: Color::srgb(0.75, 0.55, 0.15), ..default() });
        for p in posts {
            world.spawn((
                Mesh3d(mesh.clone()),
                MeshMaterial3d(mat.clone()),
                Transform::default(),
                PostDrawing(p),
                LaneVisual,
            ));
        }
    }
    for (parent, mesh, color, tf) in parts {
        world.entity_mut(parent).insert(Visibility::default());
        let mesh = world.resource_mut::<Assets<Mesh>>().add(mesh);
        let mat = world
            .resource_mut::<Assets<StandardMaterial>>()
            .add(StandardMaterial { base_color: color, ..default() });
        world.spawn((Mesh3d(mesh), MeshMaterial3d(mat), tf, ChildOf(parent)));
    }
    spawn_ground_visual(world, s, lane, offset);
}

/// The ground's drawing: the terrain's mesh on its collider, or a plane under the rig's posts.
fn spawn_ground_visual(world: &mut World, s: &Scenario, lane: &Lane, offset: Vec3) {
    let ground_mat = world.resource_mut::<Assets<StandardMaterial>>().add(StandardMaterial {
        base_color: Color::WHITE,
        perceptual_roughness: 0.95,
        ..default()
    });
    match &s.excitation {
        Excitation::Road { terrain, .. } => {
            let hf = terrain.profile().ok().and_then(|p| terrain.heightfield(&p).ok());
            if let Some(hf) = hf {
                let mesh = world.resource_mut::<Assets<Mesh>>().add(terrain_mesh(&hf));
                // On the terrain's collider, so that it moves with it when the world's origin
                // follows the vehicle (the collider sits at the field's centre).
                let [x, y, z] = hf.collider_translation();
                let mut e = world.spawn((
                    Mesh3d(mesh),
                    MeshMaterial3d(ground_mat),
                    Transform::from_translation(-Vec3::new(x, y, z)),
                    LaneVisual,
                ));
                if let Some(collider) = lane.terrain {
                    e.insert(ChildOf(collider));
                } else {
                    e.insert(Transform::from_translation(offset));
                }
            }
        }
        _ => {
            let plane =
                world.resource_mut::<Assets<Mesh>>().add(Plane3d::default().mesh().size(12.0, 6.0));
            let m = world
                .resource_mut::<Assets<StandardMaterial>>()
                .add(StandardMaterial { base_color: Color::srgb(0.45, 0.45, 0.42), ..default() });
            world.spawn((
                Mesh3d(plane),
                MeshMaterial3d(m),
                Transform::from_translation(offset + Vec3::new(1.45, -0.95, 0.0)),
                LaneVisual,
            ));
        }
    }
}

/// A height colour map (low blue-green, middle ochre, high white) on top of the lighting, so that
/// bumps and potholes read as colour as well as shade.
fn height_colour(t: f32) -> [f32; 4] {
    let stops = [
        (0.0, [0.10, 0.30, 0.45]),
        (0.35, [0.25, 0.50, 0.30]),
        (0.6, [0.70, 0.60, 0.30]),
        (0.85, [0.60, 0.40, 0.25]),
        (1.0, [0.95, 0.93, 0.90]),
    ];
    let t = t.clamp(0.0, 1.0);
    for w in stops.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let f = (t - t0) / (t1 - t0);
            return [
                c0[0] + f * (c1[0] - c0[0]),
                c0[1] + f * (c1[1] - c0[1]),
                c0[2] + f * (c1[2] - c0[2]),
                1.0,
            ];
        }
    }
    [0.95, 0.93, 0.90, 1.0]
}

fn terrain_mesh(hf: &terrain::HeightField) -> Mesh {
    let stride = ((hf.nx * hf.ny) / 150_000).max(1);
    let m = hf.mesh(stride);
    let to_bevy = |p: [f32; 3]| [p[0], p[2], -p[1]];
    let pos: Vec<[f32; 3]> = m.positions.iter().map(|p| to_bevy(*p)).collect();
    let nor: Vec<[f32; 3]> = m.normals.iter().map(|n| to_bevy(*n)).collect();
    // The colour scale spans the 2nd to 98th percentile of the heights, so that a few deep
    // potholes do not wash out the rest.
    let mut z: Vec<f32> = m.positions.iter().map(|p| p[2]).collect();
    z.sort_by(f32::total_cmp);
    let lo = z[z.len() / 50];
    let hi = z[z.len() - 1 - z.len() / 50];
    let col: Vec<[f32; 4]> =
        m.positions.iter().map(|p| height_colour((p[2] - lo) / (hi - lo).max(1e-6))).collect();
    let mut mesh = Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::default());
    mesh.insert_attribute(Mesh::ATTRIBUTE_POSITION, pos);
    mesh.insert_attribute(Mesh::ATTRIBUTE_NORMAL, nor);
    mesh.insert_attribute(Mesh::ATTRIBUTE_COLOR, col);
    mesh.insert_indices(Indices::U32(m.indices));
    mesh
}

#[derive(Component)]
struct ChaseCamera {
    yaw: f32,
    pitch: f32,
    distance: f32,
}

fn setup_scene(mut commands: Commands) {
    commands.spawn((
        DirectionalLight { illuminance: 12_000.0, shadow_maps_enabled: true, ..default() },
        // Low sun from the side: the relief casts shade.
        Transform::from_xyz(-10.0, 12.0, 30.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(-8.0, 4.0, 8.0).looking_at(Vec3::ZERO, Vec3::Y),
        ChaseCamera { yaw: -0.6, pitch: 0.35, distance: 14.0 },
    ));
}

#[derive(Component)]
struct HudText;
/// A step of lane `.0`'s W plot, sample `.1`: from the sample before to this one, so that the
/// steps join into one line.
#[derive(Component)]
struct Dot(usize, usize);
/// The W plot's y-axis label at fraction `.0` of the scale.
#[derive(Component)]
struct YLabel(f32);
/// Current bar of lane `.0`, corner `.1`.
#[derive(Component)]
struct Bar(usize, usize);

const CURRENT_MAX_A: f32 = 2.0;
const BAR_H: f32 = 60.0;

fn rgb(label: &str, i: usize) -> Color {
    let [r, g, b] = honker::app::plots::series_rgb(label, i);
    Color::srgb_u8(r, g, b)
}

fn text(s: &str, size: f32) -> (Text, TextFont, TextColor) {
    (Text::new(s), TextFont { font_size: size.into(), ..default() }, TextColor(Color::BLACK))
}

fn abs_node(left: f32, bottom: f32, w: f32, h: f32) -> Node {
    Node {
        position_type: PositionType::Absolute,
        left: Val::Px(left),
        bottom: Val::Px(bottom),
        width: Val::Px(w),
        height: Val::Px(h),
        ..default()
    }
}

fn setup_hud(mut commands: Commands, view: Res<View>) {
    commands.spawn((
        text("", 16.0),
        Node {
            position_type: PositionType::Absolute,
            top: Val::Px(10.0),
            left: Val::Px(10.0),
            ..default()
        },
        HudText,
    ));
    // The W plot: a panel with axes, tick labels, a legend and one line per lane.
    let (x0, y0) = (60.0, 40.0);
    commands.spawn((
        abs_node(x0 - 50.0, y0 - 32.0, PLOT_W + 70.0, PLOT_H + 60.0),
        BackgroundColor(Color::srgba(1.0, 1.0, 1.0, 0.75)),
        GlobalZIndex(-1),
    ));
    commands.spawn((abs_node(x0, y0, 2.0, PLOT_H), BackgroundColor(Color::BLACK)));
    commands.spawn((abs_node(x0, y0, PLOT_W, 2.0), BackgroundColor(Color::BLACK)));
    for f in [0.0f32, 0.5, 1.0] {
        commands.spawn((
            text("", 12.0),
            abs_node(x0 - 44.0, y0 + f * PLOT_H - 7.0, 40.0, 14.0),
            YLabel(f),
        ));
        commands.spawn((
            abs_node(x0, y0 + f * PLOT_H, PLOT_W, 1.0),
            BackgroundColor(Color::srgba(0.0, 0.0, 0.0, 0.15)),
        ));
    }
    for (k, label) in ["-10 s", "-5 s", "now"].iter().enumerate() {
        commands.spawn((
            text(label, 12.0),
            abs_node(x0 + k as f32 * PLOT_W / 2.0 - 12.0, y0 - 18.0, 40.0, 14.0),
        ));
    }
    commands.spawn((
        text("W (wheel-load variation)", 13.0),
        abs_node(x0 + 8.0, y0 + PLOT_H + 6.0, 200.0, 16.0),
    ));
    for (v, name) in view.names.iter().enumerate() {
        let c = rgb(name, v);
        let lx = x0 + 220.0 + 100.0 * v as f32;
        commands.spawn((abs_node(lx, y0 + PLOT_H + 9.0, 12.0, 10.0), BackgroundColor(c)));
        commands.spawn((text(name, 13.0), abs_node(lx + 16.0, y0 + PLOT_H + 6.0, 90.0, 16.0)));
        for k in 0..PLOT_SAMPLES {
            commands.spawn((
                abs_node(x0 + PLOT_W * k as f32 / PLOT_SAMPLES as f32, y0, STEP_W, LINE_W),
                BackgroundColor(c),
                Visibility::Hidden,
                Dot(v, k),
            ));
        }
    }
    // Coil currents: per lane four labelled bars on a 0..2 A scale.
    let bx = x0 + PLOT_W + 60.0;
    for (v, name) in view.names.iter().enumerate() {
        let left = bx + 185.0 * v as f32;
        commands.spawn((
            abs_node(left - 36.0, y0 - 32.0, 175.0, BAR_H + 66.0),
            BackgroundColor(Color::srgba(1.0, 1.0, 1.0, 0.75)),
            GlobalZIndex(-1),
        ));
        commands.spawn((
            text(&format!("current, A: {name}"), 12.0),
            abs_node(left - 30.0, y0 + BAR_H + 10.0, 175.0, 16.0),
        ));
        for (f, label) in [(0.0, "0"), (1.0, "2")] {
            commands.spawn((
                text(label, 12.0),
                abs_node(left - 24.0, y0 + f * BAR_H - 7.0, 20.0, 14.0),
            ));
        }
        commands.spawn((abs_node(left - 2.0, y0, 2.0, BAR_H), BackgroundColor(Color::BLACK)));
        for (i, corner) in CORNER_NAMES.iter().enumerate() {
            let x = left + 4.0 + 28.0 * i as f32;
            commands.spawn((abs_node(x, y0, 18.0, 1.0), BackgroundColor(rgb(name, v)), Bar(v, i)));
            commands.spawn((text(corner, 12.0), abs_node(x - 1.0, y0 - 18.0, 24.0, 14.0)));
        }
    }
}

/// A W sample every 100 ms of simulated time for the plot.
fn sample(mut view: ResMut<View>, records: Query<&RunRecord>) {
    let dt = view.scenario.dt_s;
    let every = ((0.1 / dt).round() as u64).max(1);
    let lanes = view.lanes.clone();
    let Some(first) = lanes.first().and_then(|l| records.get(l.vehicle.vehicle).ok()) else {
        return;
    };
    if first.ticks() < view.next_sample_tick {
        return;
    }
    view.next_sample_tick = first.ticks() + every;
    for (v, lane) in lanes.iter().enumerate() {
        if let Ok(r) = records.get(lane.vehicle.vehicle) {
            let h = &mut view.history[v];
            h.push(r.last_w() as f32);
            if h.len() > PLOT_SAMPLES {
                h.remove(0);
            }
        }
    }
}

fn camera(
    keys: Res<ButtonInput<KeyCode>>,
    view: Res<View>,
    bodies: Query<&Transform, Without<ChaseCamera>>,
    mut cam: Query<(&mut ChaseCamera, &mut Transform)>,
) {
    let Ok((mut c, mut t)) = cam.single_mut() else {
        return;
    };
    let first_body = view
        .lanes
        .first()
        .and_then(|l| l.vehicle.links.get(&view.urdf.body_link))
        .and_then(|b| bodies.get(*b).ok());
    if view.args.drive {
        // Behind the first lane's Honker, along its heading on the ground.
        let Some(body) = first_body else {
            return;
        };
        let heading = (body.rotation * Vec3::X).reject_from(Vec3::Y).normalize_or(Vec3::X);
        let dir = -heading * c.pitch.cos() + Vec3::Y * c.pitch.sin();
        let target = body.translation;
        *t = Transform::from_translation(target + dir * c.distance.min(12.0))
            .looking_at(target, Vec3::Y);
        return;
    }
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
    let Some(body) = first_body else {
        return;
    };
    let n = view.lanes.len() as f32;
    let target = body.translation + Vec3::Z * 0.5 * (n - 1.0) * view.gap_m;
    let dir = Vec3::new(-c.yaw.cos() * c.pitch.cos(), c.pitch.sin(), c.yaw.sin() * c.pitch.cos());
    *t = Transform::from_translation(target + dir * c.distance).looking_at(target, Vec3::Y);
}

fn keys(keys: Res<ButtonInput<KeyCode>>, mut view: ResMut<View>, mut time: ResMut<Time<Virtual>>) {
    if keys.just_pressed(KeyCode::Space) {
        if time.is_paused() {
            time.unpause();
        } else {
            time.pause();
        }
    }
    let speed = time.relative_speed();
    if keys.just_pressed(KeyCode::Equal) || keys.just_pressed(KeyCode::NumpadAdd) {
        time.set_relative_speed((speed * 2.0).min(8.0));
    }
    if keys.just_pressed(KeyCode::Minus) || keys.just_pressed(KeyCode::NumpadSubtract) {
        time.set_relative_speed((speed / 2.0).max(1.0 / 16.0));
    }
    if keys.just_pressed(KeyCode::KeyR) {
        view.rebuild = true;
    }
    if keys.just_pressed(KeyCode::KeyC) && view.names.len() > 1 {
        let last = view.names.len() - 1;
        let k = CONTROLLER_NAMES.iter().position(|c| *c == view.names[last]).unwrap_or(0);
        view.names[last] = CONTROLLER_NAMES[(k + 1) % CONTROLLER_NAMES.len()].to_string();
        view.rebuild = true;
    }
    if keys.just_pressed(KeyCode::KeyP) {
        if let Excitation::Road { terrain, .. } = &mut view.scenario.excitation {
            let next = match &terrain.source {
                terrain::spec::TerrainSource::Preset(p) if p == "offroad-1" => "offroad-2",
                _ => "offroad-1",
            };
            terrain.source = terrain::spec::TerrainSource::Preset(next.into());
            view.rebuild = true;
        }
    }
}

#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn hud(
    view: Res<View>,
    time: Res<Time<Virtual>>,
    records: Query<(&RunRecord, &VehicleTelemetry)>,
    mut texts: Query<&mut Text, With<HudText>>,
    mut ylabels: Query<(&YLabel, &mut Text), Without<HudText>>,
    mut dots: Query<(&Dot, &mut Node, &mut Visibility), Without<Bar>>,
    mut bars: Query<(&Bar, &mut Node), Without<Dot>>,
    velocities: Query<&bevy_rapier3d::prelude::Velocity>,
) {
    let s = &view.scenario;
    let speed_kmh = view
        .lanes
        .first()
        .and_then(|l| l.vehicle.links.get(&view.urdf.body_link))
        .and_then(|b| velocities.get(*b).ok())
        .map_or(0.0, |v| 3.6 * v.linear.length());
    let mut line = format!(
        "{}   t = {:.2} s   speed x{:.2}{}\n",
        s.name,
        time.elapsed_secs_f64(),
        time.relative_speed(),
        if time.is_paused() { "   PAUSED" } else { "" }
    );
    line += &match &s.excitation {
        Excitation::Road { .. } if view.args.drive => format!(
            "{speed_kmh:.1} km/h, steering {:+.2} rad (Up throttle, Down brake, Left/Right)\n",
            view.steer_rad
        ),
        Excitation::Road { speed_mps, .. } => format!("{:.1} km/h on the road\n", speed_mps * 3.6),
        Excitation::Sine { frequency_hz, .. } => format!("four-post rig at {frequency_hz} Hz\n"),
    };
    for (v, lane) in view.lanes.iter().enumerate() {
        if let Ok((r, t)) = records.get(lane.vehicle.vehicle) {
            let ride = r.ride();
            line += &format!(
                "{} lane, {}: W {:.4}, mean W {:.4} (after {:.0} s), W_hat {:.4}, currents {}\n",
                if v == 0 { "left " } else { "right" },
                view.names[v],
                r.last_w(),
                ride.w_mean,
                s.settle_s,
                ride.w_hat_mean,
                CORNER_NAMES
                    .iter()
                    .zip(t.currents_a)
                    .map(|(c, i)| format!("{c} {i:.2} A"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
    }
    if let Ok(mut t) = texts.single_mut() {
        t.0 = line;
    }
    // The plot's scale: the next 0.05 above the largest W shown.
    let top = view.history.iter().flatten().fold(0.05f32, |a, b| a.max(*b));
    let scale = (top / 0.05).ceil() * 0.05;
    for (l, mut t) in &mut ylabels {
        t.0 = format!("{:.3}", l.0 * scale);
    }
    let y = |w: f32| PLOT_H * (w / scale).min(1.0);
    for (d, mut node, mut vis) in &mut dots {
        let at = |k: usize| {
            let h = view.history.get(d.0)?;
            k.checked_sub(PLOT_SAMPLES - h.len()).and_then(|k| h.get(k)).copied()
        };
        match at(d.1) {
            Some(w) => {
                // a vertical run from the sample before to this one, then along to the next
                let before = d.1.checked_sub(1).and_then(at).unwrap_or(w);
                let (lo, hi) = (y(w).min(y(before)), y(w).max(y(before)));
                node.bottom = Val::Px(40.0 + lo - LINE_W / 2.0);
                node.height = Val::Px(hi - lo + LINE_W);
                *vis = Visibility::Inherited;
            }
            None => *vis = Visibility::Hidden,
        }
    }
    for (b, mut node) in &mut bars {
        let i = view
            .lanes
            .get(b.0)
            .and_then(|l| records.get(l.vehicle.vehicle).ok())
            .map(|(_, t)| t.currents_a[b.1] as f32)
            .unwrap_or(0.0);
        node.height = Val::Px(1.0 + BAR_H * (i / CURRENT_MAX_A).clamp(0.0, 1.0));
    }
}

fn capture(
    mut commands: Commands,
    mut view: ResMut<View>,
    records: Query<&RunRecord>,
    mut exit: MessageWriter<AppExit>,
) {
    view.frames += 1;
    let f = view.frames;
    if let Some(dir) = view.args.record.clone() {
        let _ = std::fs::create_dir_all(&dir);
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(dir.join(format!("frame_{f:05}.png"))));
    }
    if let Some(path) = view.args.screenshot.clone() {
        if f == view.args.frames {
            commands.spawn(Screenshot::primary_window()).observe(save_to_disk(path));
        }
    }
    let done = view.args.screenshot.is_some() || view.args.record.is_some();
    if !(done && f >= view.args.frames + 10) {
        return;
    }
    // The headless check runs in `main` once the app has exited (an app cannot be stepped
    // inside another's system: they share the task pools).
    let rendered: Vec<(u64, f64)> = view
        .lanes
        .iter()
        .map(|l| {
            records
                .get(l.vehicle.vehicle)
                .map(|r| (r.ticks(), r.mean_w_all()))
                .unwrap_or((0, f64::NAN))
        })
        .collect();
    if let Ok(mut r) = RENDERED.lock() {
        *r = rendered;
    }
    exit.write(AppExit::Success);
}
