//! Vehicles from URDF, as `assets/honker.urdf` describes the Honker: standard URDF through urdf-rs, the `honker:` extension
//! (leaf springs, dampers, tyres) through an XML parser on the same file, checked against each
//! other. The extension is documented in the file's own comments:
//!
//! ```text
//! <honker:leaf_spring corner joint rate_npm seat_y_m [friction_n friction_decay_m]/>
//! <honker:damper corner joint [file] stock body_mount="x y z" axle_mount="x y z"/>
//! <honker:tyre corner joint radius_m rate_npm damping_nspm
//!     [slip_stiffness_n cornering_stiffness_nprad mu relaxation_length_m rolling_resistance]/>
//! <honker:drive [driven steered drive_torque_nm brake_torque_nm brake_front_share max_steer_rad]/>
//! ```
//!
//! One of each per corner (FL FR RL RR), and at most one `drive` for the vehicle. A tyre's grip
//! ([`crate::tyre::TyreGrip`]) takes [`TyreGrip::default`]'s value for each attribute left out;
//! without a `drive` element the vehicle has no drive, brakes or steering. `joint` names the axle's heave joint (springs, dampers)
//! or the wheel's spin joint (tyres); damper files are relative to the URDF. The links follow from
//! those joints, whatever their names: the body is the heave joints' parent (one prismatic joint
//! per axle along z, its limits the rebound and bump stops), each axle is the parent of its two
//! wheels' spin joints (continuous) and hangs from its heave joint through a revolute roll joint
//! (the Honker has a massless carrier between the two), each wheel is a spin joint's child; all of
//! them need inertials. The axles' masses in the 7-DOF model include their wheels.
//!
//! Every problem is one [`UrdfError`] line naming the file and the element.

use std::path::{Path, PathBuf};

use crate::tyre::{Drivetrain, TyreGrip};
use crate::vehicle::VehicleParams;
use fieldcheck::check::num;

/// The shipped URDF, embedded so that runs need no file.
pub const HONKER_URDF: &str = include_str!("../../assets/honker.urdf");

/// The lightest link mass a URDF may give, kg (a gram).
pub const MIN_MASS_KG: f64 = 1e-3;
/// The heaviest link mass a URDF may give, kg.
pub const MAX_MASS_KG: f64 = 1e6;
/// The stiffest spring or tyre rate a URDF may give, N/m.
pub const MAX_RATE_NPM: f64 = 1e9;

/// A URDF that could not be used: the file and the element.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {element}: {message}")]
pub struct UrdfError {
    /// The file.
    pub file: String,
    /// The element, as `<link name="body">`.
    pub element: String,
    /// What is wrong.
    pub message: String,
}

/// A visual shape of a link, for drawing. Lengths in m, frames as URDF gives them.
#[derive(Clone, Debug, PartialEq)]
pub struct VisualShape {
    /// The link it belongs to.
    pub link: String,
    /// Origin in the link frame: xyz (m) and rpy (rad).
    pub origin: [[f64; 3]; 2],
    /// `Box([x, y, z])`, `Cylinder(radius, length)` (along z) or `Sphere(radius)`.
    pub geometry: Geometry,
    /// RGBA colour.
    pub rgba: [f64; 4],
}

/// Visual geometry.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// Box of full sizes, m.
    Box([f64; 3]),
    /// Cylinder radius and length along its z, m.
    Cylinder(f64, f64),
    /// Sphere radius, m.
    Sphere(f64),
}

/// Everything the simulators take from the URDF.
#[derive(Clone, Debug)]
pub struct HonkerUrdf {
    /// Where it came from.
    pub file: String,
    /// The 7-DOF parameters.
    pub params: VehicleParams,
    /// Body yaw inertia, kg m².
    pub body_yaw_inertia_kgm2: f64,
    /// Axle (with wheels) pitch and yaw inertias, kg m², front and rear.
    pub axle_pitch_yaw_inertia_kgm2: [[f64; 2]; 2],
    /// Axle centre below (negative) the body's centre of mass at static ride height, m.
    pub axle_z_m: [f64; 2],
    /// Free tyre radius per wheel, m.
    pub wheel_radius_m: [f64; 4],
    /// Suspension travel stops per axle: [rebound (negative), bump (positive)] of the axle
    /// relative to the body, m.
    pub travel_limits_m: [[f64; 2]; 2],
    /// Damper mounts on the body (body frame) per corner, m.
    pub body_mount_m: [[f64; 3]; 4],
    /// Damper mounts on the axle (axle frame) per corner, m.
    pub axle_mount_m: [[f64; 3]; 4],
    /// MR damper file per corner (`None`: the stock damper stays).
    pub damper_file: [Option<String>; 4],
    /// Stock damper file per corner.
    pub stock_file: [String; 4],
    /// Visual shapes.
    pub visuals: Vec<VisualShape>,
    /// The standard part as urdf-rs reads it (links, inertials, joints, limits), for spawning the
    /// links as rigid bodies.
    pub robot: urdf_rs::Robot,
    /// Per corner, the joint its leaf spring and damper name (the axle's heave joint).
    pub suspension_joint: [String; 4],
    /// Per corner, the joint its tyre names (the wheel's spin joint).
    pub tyre_joint: [String; 4],
    /// Per corner, the spring seat's lateral position in the axle frame, m.
    pub seat_y_m: [f64; 4],
    /// Where the damper files are relative to (the URDF's directory; `None` for the shipped one,
    /// whose dampers are the shipped names).
    pub base_dir: Option<PathBuf>,
    /// The body's link name (the heave joints' parent).
    pub body_link: String,
    /// Each leaf spring's interleaf friction, `[friction N, decay length m]`
    /// ([`crate::leaf_spring`]), FL FR RL RR; `None`: a linear spring.
    pub leaf_friction: [Option<(f64, f64)>; 4],
    /// Each tyre's grip on the ground, FL FR RL RR.
    pub grip: [TyreGrip; 4],
    /// The drive, brakes and steering.
    pub drive: Drivetrain,
}

/// A damper element: MR file, stock file, body mount (m), axle mount (m).
type DamperEntry = (Option<String>, String, [f64; 3], [f64; 3]);

const CORNERS: [&str; 4] = ["FL", "FR", "RL", "RR"];
const NS: &str = "urn:honker:suspension:1";

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, element: impl Into<String>, message: impl Into<String>) -> UrdfError {
        UrdfError { file: self.file.to_string(), element: element.into(), message: message.into() }
    }
}

fn attr_num(ctx: &Ctx, node: roxmltree::Node, el: &str, name: &str) -> Result<f64, UrdfError> {
    let raw =
        node.attribute(name).ok_or_else(|| ctx.err(el, format!("attribute `{name}` missing")))?;
    let v: f64 = raw
        .trim()
        .parse()
        .map_err(|_| ctx.err(el, format!("`{name}` is not a number: `{raw}`")))?;
    if !v.is_finite() {
        return Err(ctx.err(el, format!("`{name}` is not finite")));
    }
    Ok(v)
}

fn attr_vec3(
    ctx: &Ctx,
    node: roxmltree::Node,
    el: &str,
    name: &str,
) -> Result<[f64; 3], UrdfError> {
    let raw =
        node.attribute(name).ok_or_else(|| ctx.err(el, format!("attribute `{name}` missing")))?;
    let v: Vec<f64> = raw
        .split_whitespace()
        .map(|s| s.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| ctx.err(el, format!("`{name}` is not three numbers: `{raw}`")))?;
    if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
        return Err(ctx.err(el, format!("`{name}` is not three finite numbers: `{raw}`")));
    }
    Ok([v[0], v[1], v[2]])
}

impl HonkerUrdf {
    /// The shipped `assets/honker.urdf`.
    pub fn shipped() -> Self {
        // Read once per process: a sweep asks for it once per run.
        static SHIPPED: std::sync::OnceLock<HonkerUrdf> = std::sync::OnceLock::new();
        SHIPPED
            .get_or_init(|| {
                Self::parse("assets/honker.urdf", HONKER_URDF).expect("the shipped URDF is valid")
            })
            .clone()
    }

    /// Read and check a URDF file.
    pub fn load(path: &Path) -> Result<Self, UrdfError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| UrdfError {
            file: file.clone(),
            element: "-".into(),
            message: format!("cannot read: {e}"),
        })?;
        let mut h = Self::parse(&file, &text)?;
        // Damper files must load (relative to the URDF).
        let base = path.parent().unwrap_or(Path::new("."));
        h.base_dir = Some(base.to_path_buf());
        for (i, (f, s)) in h.damper_file.iter().zip(&h.stock_file).enumerate() {
            for (attr, name) in [("file", f.as_deref()), ("stock", Some(s.as_str()))] {
                if let Some(n) = name {
                    crate::damper::DamperFile::load(base.join(n)).map_err(|e| UrdfError {
                        file: file.clone(),
                        element: format!("<honker:damper corner=\"{}\"> `{attr}`", CORNERS[i]),
                        message: e.to_string(),
                    })?;
                }
            }
        }
        Ok(h)
    }

    /// Check a URDF's text; `file` names it in errors. Damper files are not opened here.
    ///
    /// Three steps, as rapier3d-urdf reads a robot: the text into XML and into urdf-rs's
    /// [`urdf_rs::Robot`], the `honker:` extension into an `Extension`, then the vehicle from
    /// both (`from_robot`).
    pub fn parse(file: &str, text: &str) -> Result<Self, UrdfError> {
        let ctx = Ctx { file };
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| ctx.err("-", format!("not valid XML: {e}")))?;
        let root = doc.root_element();
        // urdf-rs names no element for a number it cannot read: find it first.
        if let Some((el, attr, value)) = first_bad_number(root) {
            return Err(ctx.err(el, format!("`{attr}` is not a number: `{value}`")));
        }
        let robot = urdf_rs::read_from_string(text).map_err(|e| {
            ctx.err("<robot>", e.to_string().split_whitespace().collect::<Vec<_>>().join(" "))
        })?;
        let ext = Extension::read(&ctx, root, &robot)?;
        Self::from_robot(&ctx, root, robot, ext)
    }

    /// The vehicle from the standard part and the extension: its links found from the
    /// extension's joints, their inertials lumped into the 7-DOF parameters.
    fn from_robot(
        ctx: &Ctx,
        root: roxmltree::Node,
        robot: urdf_rs::Robot,
        ext: Extension,
    ) -> Result<Self, UrdfError> {
        let links = Links::find(ctx, &robot, &ext.joint_of)?;
        let (fh, rh) = (links.front_heave, links.rear_heave);
        let (mb, jb) = inertial(ctx, root, links.body)?;
        let front_axle = inertial(ctx, root, links.axle[0])?;
        let rear_axle = inertial(ctx, root, links.axle[1])?;
        let mut wheels = [(0.0, [0.0; 3]); 4];
        for i in 0..4 {
            wheels[i] = inertial(ctx, root, &links.spin[i].child.link)?;
        }
        // Lump wheels into their axles (heave mass, roll inertia with the wheels at +-y).
        let lump = |(mut m, mut j): (f64, [f64; 3]), w: [usize; 2]| {
            for &k in &w {
                let y = links.spin[k].origin.xyz.0[1];
                let (mw, jw) = wheels[k];
                m += mw;
                j[0] += jw[0] + mw * y * y;
                j[1] += jw[1];
                j[2] += jw[2] + mw * y * y;
            }
            (m, j)
        };
        let (m01, j01) = lump(front_axle, [0, 1]);
        let (m02, j02) = lump(rear_axle, [2, 3]);
        let (spring, tyre, damper) = (ext.spring, ext.tyre.map(|t| t.0), ext.damper);
        let grip = ext.tyre.map(|t| t.1);
        let b = spring[0].1.abs();
        if spring.iter().any(|s| (s.1.abs() - b).abs() > 1e-9) {
            return Err(ctx.err(
                "<honker:leaf_spring>",
                "all seats must share one |seat_y_m| (the 7-DOF model's b)",
            ));
        }
        let params = VehicleParams {
            body_mass_kg: mb,
            body_roll_inertia_kgm2: jb[0],
            body_pitch_inertia_kgm2: jb[1],
            front_axle_mass_kg: m01,
            rear_axle_mass_kg: m02,
            front_axle_roll_inertia_kgm2: j01[0],
            rear_axle_roll_inertia_kgm2: j02[0],
            spring_rate_npm: spring.map(|s| s.0),
            tyre_rate_npm: tyre.map(|t| t.1),
            tyre_damping_nspm: tyre.map(|t| t.2),
            front_axle_offset_m: fh.origin.xyz.0[0],
            rear_axle_offset_m: -rh.origin.xyz.0[0],
            seat_half_spacing_m: b,
            half_track_m: links.spin[0].origin.xyz.0[1].abs(),
            gravity_mps2: crate::metrics::G_MPS2,
        };
        params.check().map_err(|e| ctx.err("<robot>", format!("derived parameters: {e}")))?;
        let lim = |j: &urdf_rs::Joint| [j.limit.lower, j.limit.upper];
        let (travel_limits_m, axle_z_m) =
            ([lim(fh), lim(rh)], [fh.origin.xyz.0[2], rh.origin.xyz.0[2]]);
        let body_link = links.body.to_string();
        Ok(HonkerUrdf {
            file: ctx.file.to_string(),
            params,
            body_yaw_inertia_kgm2: jb[2],
            axle_pitch_yaw_inertia_kgm2: [[j01[1], j01[2]], [j02[1], j02[2]]],
            axle_z_m,
            wheel_radius_m: tyre.map(|t| t.0),
            travel_limits_m,
            body_mount_m: damper.clone().map(|d| d.2),
            axle_mount_m: damper.clone().map(|d| d.3),
            damper_file: damper.clone().map(|d| d.0),
            stock_file: damper.map(|d| d.1),
            visuals: visuals(&robot),
            robot,
            suspension_joint: ext.joint_of.clone().map(|j| j[0].clone()),
            tyre_joint: ext.joint_of.map(|j| j[1].clone()),
            seat_y_m: spring.map(|s| s.1),
            base_dir: None,
            body_link,
            grip,
            drive: ext.drive,
            leaf_friction: ext.friction,
        })
    }

    /// Corner `i`'s MR damper as [`crate::damper::DamperFile::named_or_file`] takes it (the
    /// stock damper's where the corner has no MR file): a path resolved against the URDF's
    /// directory, or for the shipped URDF the shipped damper of that file's name.
    pub fn damper_spec(&self, i: usize) -> String {
        let f = self.damper_file[i].clone().unwrap_or_else(|| self.stock_file[i].clone());
        match &self.base_dir {
            Some(dir) => dir.join(&f).display().to_string(),
            None => {
                Path::new(&f).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or(f)
            }
        }
    }

    /// The URDF a scenario names, or the shipped one.
    pub fn for_scenario(urdf: Option<&PathBuf>) -> Result<Self, UrdfError> {
        match urdf {
            Some(p) => Self::load(p),
            None => Ok(Self::shipped()),
        }
    }
}

/// The `honker:` extension as read: per corner the joints it names (heave, spin), the leaf
/// spring (rate N/m, seat y m), the damper and the tyre (radius m, rate N/m, damping N s/m).
struct Extension {
    joint_of: [[String; 2]; 4],
    spring: [(f64, f64); 4],
    friction: [Option<(f64, f64)>; 4],
    damper: [DamperEntry; 4],
    tyre: [((f64, f64, f64), TyreGrip); 4],
    drive: Drivetrain,
}

impl Extension {
    /// One spring, damper and tyre per corner, each naming a joint of the URDF; a spring and a
    /// damper name their axle's heave joint, a tyre its wheel's spin joint.
    fn read(ctx: &Ctx, root: roxmltree::Node, robot: &urdf_rs::Robot) -> Result<Self, UrdfError> {
        let mut joint_of: [[String; 2]; 4] = Default::default();
        let mut spring = [None::<(f64, f64)>; 4];
        let mut friction = [None::<(f64, f64)>; 4];
        let mut damper: [Option<DamperEntry>; 4] = Default::default();
        let mut tyre = [None::<((f64, f64, f64), TyreGrip)>; 4];
        let mut drive = None;
        let ext =
            root.children().filter(|n| n.is_element() && n.tag_name().namespace() == Some(NS));
        for n in ext {
            let tag = n.tag_name().name();
            if tag == "drive" {
                if drive.replace(drive_entry(ctx, n)?).is_some() {
                    return Err(ctx.err("<honker:drive>", "given twice"));
                }
                continue;
            }
            let corner = n.attribute("corner").unwrap_or("");
            let el = format!("<honker:{tag} corner=\"{corner}\">");
            let i = CORNERS
                .iter()
                .position(|c| *c == corner)
                .ok_or_else(|| ctx.err(&el, "`corner` must be FL, FR, RL or RR"))?;
            let jn =
                n.attribute("joint").ok_or_else(|| ctx.err(&el, "attribute `joint` missing"))?;
            if !robot.joints.iter().any(|j| j.name == jn) {
                return Err(ctx.err(&el, format!("joint `{jn}` does not exist in this URDF")));
            }
            let slot = &mut joint_of[i][(tag == "tyre") as usize];
            if !slot.is_empty() && slot != jn {
                return Err(ctx.err(
                    &el,
                    format!("joint `{jn}`: this corner's other element names `{slot}`"),
                ));
            }
            *slot = jn.to_string();
            let taken = match tag {
                "leaf_spring" => {
                    friction[i] = leaf_friction(ctx, n, &el)?;
                    spring[i].replace(leaf_spring(ctx, n, &el)?).is_some()
                }
                "damper" => damper[i].replace(damper_entry(ctx, n, &el)?).is_some(),
                "tyre" => {
                    tyre[i].replace((tyre_entry(ctx, n, &el)?, grip_entry(ctx, n, &el)?)).is_some()
                }
                other => {
                    return Err(ctx.err(&el, format!("unknown extension element `honker:{other}`")))
                }
            };
            if taken {
                return Err(ctx.err(&el, "given twice for this corner"));
            }
        }
        for i in 0..4 {
            for (what, given) in [
                ("leaf_spring", spring[i].is_some()),
                ("damper", damper[i].is_some()),
                ("tyre", tyre[i].is_some()),
            ] {
                if !given {
                    return Err(
                        ctx.err(format!("<honker:{what} corner=\"{}\">", CORNERS[i]), "missing")
                    );
                }
            }
        }
        Ok(Self {
            joint_of,
            spring: spring.map(|s| s.expect("checked above")),
            friction,
            damper: damper.map(|d| d.expect("checked above")),
            tyre: tyre.map(|t| t.expect("checked above")),
            drive: drive.unwrap_or_default(),
        })
    }
}

/// `<honker:leaf_spring rate_npm seat_y_m>`: a positive rate up to [`MAX_RATE_NPM`], the seat
/// within 5 m of the axle's centre.
fn leaf_spring(ctx: &Ctx, n: roxmltree::Node, el: &str) -> Result<(f64, f64), UrdfError> {
    let k = attr_num(ctx, n, el, "rate_npm")?;
    if !(k > 0.0 && k <= MAX_RATE_NPM) {
        return Err(ctx.err(
            el,
            format!("`rate_npm` must be positive, at most {MAX_RATE_NPM:?}, found {k:?}"),
        ));
    }
    let y = attr_num(ctx, n, el, "seat_y_m")?;
    if y.abs() > 5.0 {
        return Err(ctx.err(el, format!("`seat_y_m` {y:?} is more than 5 m off the axle's centre")));
    }
    Ok((k, y))
}

/// The interleaf friction of `<honker:leaf_spring>`: `friction_n` (N, 0 to 1e5) and
/// `friction_decay_m` (m, above 0 and at most 0.5), both or neither.
fn leaf_friction(ctx: &Ctx, n: roxmltree::Node, el: &str) -> Result<Option<(f64, f64)>, UrdfError> {
    match (attr_opt(ctx, n, el, "friction_n")?, attr_opt(ctx, n, el, "friction_decay_m")?) {
        (None, None) => Ok(None),
        (Some(fc), Some(beta)) => {
            if !(0.0..=1e5).contains(&fc) {
                return Err(
                    ctx.err(el, format!("`friction_n` must be in [0, 1e5] N, found {}", num(fc)))
                );
            }
            if !(beta > 0.0 && beta <= 0.5) {
                return Err(ctx.err(
                    el,
                    format!(
                        "`friction_decay_m` must be above 0 and at most 0.5 m, found {}",
                        num(beta)
                    ),
                ));
            }
            Ok(Some((fc, beta)))
        }
        _ => Err(ctx.err(el, "give `friction_n` and `friction_decay_m` together")),
    }
}

/// `<honker:damper [file] stock body_mount axle_mount>`.
fn damper_entry(ctx: &Ctx, n: roxmltree::Node, el: &str) -> Result<DamperEntry, UrdfError> {
    let stock = n.attribute("stock").ok_or_else(|| ctx.err(el, "attribute `stock` missing"))?;
    Ok((
        n.attribute("file").map(str::to_string),
        stock.to_string(),
        attr_vec3(ctx, n, el, "body_mount")?,
        attr_vec3(ctx, n, el, "axle_mount")?,
    ))
}

/// `<honker:tyre radius_m rate_npm damping_nspm>`: radius up to 3 m, rate up to
/// [`MAX_RATE_NPM`], damping up to 1e7 N s/m.
fn tyre_entry(ctx: &Ctx, n: roxmltree::Node, el: &str) -> Result<(f64, f64, f64), UrdfError> {
    let r = attr_num(ctx, n, el, "radius_m")?;
    let k = attr_num(ctx, n, el, "rate_npm")?;
    let c = attr_num(ctx, n, el, "damping_nspm")?;
    if r <= 0.0 || k <= 0.0 || c < 0.0 {
        return Err(ctx.err(
            el,
            format!(
                "radius_m and rate_npm must be positive, damping_nspm >= 0 (found {}, {}, {})",
                num(r),
                num(k),
                num(c)
            ),
        ));
    }
    if r > 3.0 || k > MAX_RATE_NPM || c > 1e7 {
        return Err(ctx.err(el, format!("radius_m at most 3 m, rate_npm at most {MAX_RATE_NPM:?} N/m, damping_nspm at most 1e7 N s/m (found {r:?}, {k:?}, {c:?})")));
    }
    Ok((r, k, c))
}

/// A number attribute that may be left out.
fn attr_opt(ctx: &Ctx, n: roxmltree::Node, el: &str, name: &str) -> Result<Option<f64>, UrdfError> {
    n.attribute(name).map(|_| attr_num(ctx, n, el, name)).transpose()
}

/// Each named attribute that is given into its slot; the others keep theirs.
fn attrs_into<const N: usize>(
    ctx: &Ctx,
    n: roxmltree::Node,
    el: &str,
    slots: [(&str, &mut f32); N],
) -> Result<(), UrdfError> {
    for (name, slot) in slots {
        if let Some(v) = attr_opt(ctx, n, el, name)? {
            *slot = v as f32;
        }
    }
    Ok(())
}

/// The grip attributes of `<honker:tyre>`, each defaulting to [`TyreGrip::default`]'s.
fn grip_entry(ctx: &Ctx, n: roxmltree::Node, el: &str) -> Result<TyreGrip, UrdfError> {
    let mut g = TyreGrip::default();
    attrs_into(
        ctx,
        n,
        el,
        [
            ("slip_stiffness_n", &mut g.slip_stiffness_n),
            ("cornering_stiffness_nprad", &mut g.cornering_stiffness_nprad),
            ("mu", &mut g.mu),
            ("relaxation_length_m", &mut g.relaxation_length_m),
            ("rolling_resistance", &mut g.rolling_resistance),
        ],
    )?;
    g.check().map_err(|m| ctx.err(el, m))?;
    Ok(g)
}

/// `<honker:drive>`: which corners are driven and steered (corner names, space separated), the
/// drive and brake torques (N m, all wheels together), the front brakes' share and the largest
/// steering angle (rad).
fn drive_entry(ctx: &Ctx, n: roxmltree::Node) -> Result<Drivetrain, UrdfError> {
    let el = "<honker:drive>";
    let corners = |name: &str| -> Result<[bool; 4], UrdfError> {
        let mut set = [false; 4];
        for c in n.attribute(name).unwrap_or("").split_whitespace() {
            let i = CORNERS.iter().position(|k| *k == c).ok_or_else(|| {
                ctx.err(el, format!("`{name}`: `{c}` is not a corner (FL, FR, RL, RR)"))
            })?;
            set[i] = true;
        }
        Ok(set)
    };
    let mut d = Drivetrain {
        driven: corners("driven")?,
        steered: corners("steered")?,
        ..Default::default()
    };
    attrs_into(
        ctx,
        n,
        el,
        [
            ("drive_torque_nm", &mut d.drive_torque_nm),
            ("brake_torque_nm", &mut d.brake_torque_nm),
            ("brake_front_share", &mut d.brake_front_share),
            ("max_steer_rad", &mut d.max_steer_rad),
        ],
    )?;
    d.check().map_err(|m| ctx.err(el, m))?;
    Ok(d)
}

/// The vehicle's links, found from the extension's joints: the body is the heave joints'
/// parent, each axle the parent of its wheels' spin joints, each wheel a spin joint's child.
struct Links<'r> {
    front_heave: &'r urdf_rs::Joint,
    rear_heave: &'r urdf_rs::Joint,
    /// Spin joints FL FR RL RR.
    spin: [&'r urdf_rs::Joint; 4],
    body: &'r str,
    /// Front and rear axle links.
    axle: [&'r str; 2],
}

impl<'r> Links<'r> {
    fn find(
        ctx: &Ctx,
        robot: &'r urdf_rs::Robot,
        joint_of: &[[String; 2]; 4],
    ) -> Result<Self, UrdfError> {
        use urdf_rs::JointType;
        let joint = |name: &str, kind: JointType| -> Result<&'r urdf_rs::Joint, UrdfError> {
            let el = format!("<joint name=\"{name}\">");
            let j = robot
                .joints
                .iter()
                .find(|j| j.name == name)
                .ok_or_else(|| ctx.err(&el, "missing"))?;
            if std::mem::discriminant(&j.joint_type) != std::mem::discriminant(&kind) {
                return Err(ctx.err(&el, format!("must be {kind:?}, found {:?}", j.joint_type)));
            }
            Ok(j)
        };
        for (l, r) in [(0, 1), (2, 3)] {
            if joint_of[l][0] != joint_of[r][0] {
                return Err(ctx.err(
                    format!("<honker:leaf_spring corner=\"{}\">", CORNERS[r]),
                    format!(
                        "names `{}` but {} names `{}`: a rigid axle has one heave joint",
                        joint_of[r][0], CORNERS[l], joint_of[l][0]
                    ),
                ));
            }
        }
        let fh = joint(&joint_of[0][0], JointType::Prismatic)?;
        let rh = joint(&joint_of[2][0], JointType::Prismatic)?;
        for j in [fh, rh] {
            travel_stops(ctx, j)?;
        }
        let body = fh.parent.link.as_str();
        if rh.parent.link != body {
            return Err(ctx.err(
                format!("<joint name=\"{}\">", rh.name),
                format!("parent must be `{body}`, the front heave joint's"),
            ));
        }
        let spin = [
            joint(&joint_of[0][1], JointType::Continuous)?,
            joint(&joint_of[1][1], JointType::Continuous)?,
            joint(&joint_of[2][1], JointType::Continuous)?,
            joint(&joint_of[3][1], JointType::Continuous)?,
        ];
        let mut axle = ["", ""];
        for (a, heave) in [(0, fh), (1, rh)] {
            let (l, r) = (spin[2 * a], spin[2 * a + 1]);
            if l.parent.link != r.parent.link {
                return Err(ctx.err(
                    format!("<joint name=\"{}\">", r.name),
                    format!("parent must be `{}`, the other wheel's axle", l.parent.link),
                ));
            }
            axle[a] = l.parent.link.as_str();
            hangs_by_roll(ctx, robot, heave, axle[a])?;
        }
        Ok(Self { front_heave: fh, rear_heave: rh, spin, body, axle })
    }
}

/// The travel stops of a heave joint: rebound below the static position, bump above it, at
/// most 2 m apart.
fn travel_stops(ctx: &Ctx, j: &urdf_rs::Joint) -> Result<(), UrdfError> {
    let (lo, hi) = (j.limit.lower, j.limit.upper);
    if !(lo.is_finite() && hi.is_finite() && lo < 0.0 && 0.0 < hi && hi - lo <= 2.0) {
        return Err(ctx.err(
            format!("<joint name=\"{}\"> <limit>", j.name),
            format!(
                "`lower` must be below 0 and `upper` above it (the rebound and bump stops \
                 about the static position, at most 2 m apart), found {lo:?} and {hi:?}"
            ),
        ));
    }
    Ok(())
}

/// Between a heave joint and its axle, the axle's roll: a chain of joints with a revolute one.
fn hangs_by_roll(
    ctx: &Ctx,
    robot: &urdf_rs::Robot,
    heave: &urdf_rs::Joint,
    axle: &str,
) -> Result<(), UrdfError> {
    let mut link = heave.child.link.as_str();
    let mut rolls = false;
    for _ in 0..robot.joints.len() {
        if link == axle {
            break;
        }
        let Some(j) = robot.joints.iter().find(|j| j.parent.link == link) else {
            break;
        };
        rolls |= matches!(j.joint_type, urdf_rs::JointType::Revolute);
        link = j.child.link.as_str();
    }
    if link != axle || !rolls {
        return Err(ctx.err(
            format!("<joint name=\"{}\">", heave.name),
            format!("the axle `{axle}` must hang from it through a revolute (roll) joint"),
        ));
    }
    Ok(())
}

/// The standard URDF attributes that hold numbers (one or several, space-separated).
const NUMERIC_ATTRIBUTES: [&str; 17] = [
    "value", "ixx", "ixy", "ixz", "iyy", "iyz", "izz", "xyz", "rpy", "lower", "upper", "effort",
    "velocity", "size", "radius", "length", "rgba",
];

/// The first standard element with a numeric attribute that does not read as numbers: the
/// element (named by its link or joint), the attribute and its text.
fn first_bad_number(root: roxmltree::Node) -> Option<(String, &'static str, String)> {
    for n in root.descendants().filter(|n| n.is_element()) {
        if n.tag_name().namespace().is_some() {
            continue; // the extension is checked with its own messages
        }
        for attr in NUMERIC_ATTRIBUTES {
            let Some(v) = n.attribute(attr) else { continue };
            if v.split_whitespace().all(|t| t.parse::<f64>().is_ok()) && !v.trim().is_empty() {
                continue;
            }
            let owner = n
                .ancestors()
                .find(|a| matches!(a.tag_name().name(), "link" | "joint" | "material"))
                .map(|a| {
                    format!(
                        "<{} name=\"{}\">",
                        a.tag_name().name(),
                        a.attribute("name").unwrap_or("")
                    )
                })
                .unwrap_or_default();
            let el = if owner.is_empty()
                || n.tag_name().name() == "link"
                || n.tag_name().name() == "joint"
            {
                format!("<{}>", n.tag_name().name())
            } else {
                format!("{owner} <{}>", n.tag_name().name())
            };
            return Some((el, attr, v.to_string()));
        }
    }
    None
}

/// The first child element of `n` called `tag`.
fn child<'a, 'input>(
    n: roxmltree::Node<'a, 'input>,
    tag: &str,
) -> Option<roxmltree::Node<'a, 'input>> {
    n.children().find(|c| c.tag_name().name() == tag)
}

/// A link's mass (kg, from [`MIN_MASS_KG`] to [`MAX_MASS_KG`]) and principal inertias (kg m²,
/// >= 0), checked on the XML (urdf-rs fills a missing inertial with zeros).
fn inertial(ctx: &Ctx, root: roxmltree::Node, name: &str) -> Result<(f64, [f64; 3]), UrdfError> {
    let el = format!("<link name=\"{name}\">");
    let node = root
        .children()
        .find(|n| {
            n.is_element() && n.tag_name().name() == "link" && n.attribute("name") == Some(name)
        })
        .ok_or_else(|| ctx.err(&el, "missing"))?;
    let inn = child(node, "inertial").ok_or_else(|| ctx.err(&el, "missing <inertial>"))?;
    let mass = child(inn, "mass").ok_or_else(|| ctx.err(&el, "<inertial> has no <mass>"))?;
    let m = attr_num(ctx, mass, &format!("{el} <mass>"), "value")?;
    if !(MIN_MASS_KG..=MAX_MASS_KG).contains(&m) {
        return Err(ctx.err(
            format!("{el} <mass>"),
            format!(
                "`value` must be positive, from {MIN_MASS_KG:?} to {MAX_MASS_KG:?} kg, found {m:?}"
            ),
        ));
    }
    let ine = child(inn, "inertia").ok_or_else(|| ctx.err(&el, "<inertial> has no <inertia>"))?;
    let mut d = [0.0; 3];
    for (k, a) in ["ixx", "iyy", "izz"].iter().enumerate() {
        d[k] = attr_num(ctx, ine, &format!("{el} <inertia>"), a)?;
        if d[k] < 0.0 {
            return Err(ctx.err(
                format!("{el} <inertia>"),
                format!("`{a}` must be >= 0, found {}", num(d[k])),
            ));
        }
    }
    Ok((m, d))
}

/// The links' visual boxes, cylinders and spheres with their materials' colours (grey without).
fn visuals(robot: &urdf_rs::Robot) -> Vec<VisualShape> {
    let mut visuals = Vec::new();
    for link in &robot.links {
        for v in &link.visual {
            let geometry = match &v.geometry {
                urdf_rs::Geometry::Box { size } => Geometry::Box(size.0),
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    Geometry::Cylinder(*radius, *length)
                }
                urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere(*radius),
                _ => continue,
            };
            let name = v.material.as_ref().map(|m| m.name.clone()).unwrap_or_default();
            let rgba = robot
                .materials
                .iter()
                .find(|m| m.name == name)
                .and_then(|m| m.color.as_ref())
                .map(|c| c.rgba.0)
                .unwrap_or([0.6, 0.6, 0.6, 1.0]);
            visuals.push(VisualShape {
                link: link.name.clone(),
                origin: [v.origin.xyz.0, v.origin.rpy.0],
                geometry,
                rgba,
            });
        }
    }
    visuals
}
