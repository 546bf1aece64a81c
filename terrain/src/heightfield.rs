//! 2-D heightfields: generated with an isotropic ISO-8608-like spectrum, or extruded from a
//! two-track profile, for rapier (feature `parry`) and for drawing.

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use crate::iso::IsoProfile;
use crate::{Profile, TerrainError};
use fieldcheck::check::num;

/// The most points a heightfield may have (8-byte heights: 800 MB), for every way one is made:
/// from a profile, an ISO spectrum or a PNG.
pub const MAX_POINTS: usize = 100_000_000;

/// A regular grid of heights over x (driving direction, `nx` samples every `dx_m`) and y
/// (lateral, `ny` samples every `dy_m`, centred on y = 0). Heights in metres, z up.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    /// Samples along x.
    pub nx: usize,
    /// Samples along y.
    pub ny: usize,
    /// Spacing along x, m.
    pub dx_m: f64,
    /// Spacing along y, m.
    pub dy_m: f64,
    /// x of the first column, m.
    pub x0_m: f64,
    /// Heights, row-major by x: `heights[ix * ny + iy]`, m.
    pub heights_m: Vec<f64>,
}

/// Triangle mesh of a heightfield, z up, with per-vertex normals.
#[derive(Clone, Debug, Default)]
pub struct MeshData {
    /// Vertex positions (x, y, z), m.
    pub positions: Vec<[f32; 3]>,
    /// Unit normals.
    pub normals: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise seen from above.
    pub indices: Vec<u32>,
}

impl HeightField {
    /// Width, m.
    pub fn width_m(&self) -> f64 {
        (self.ny - 1) as f64 * self.dy_m
    }

    /// The centre of the grid's extent, x and y (z up, the field's own frame; z is 0), m: where
    /// [`HeightField::shape`] puts the shape's origin.
    pub fn centre_m(&self) -> [f64; 3] {
        let len_x = (self.nx.max(1) - 1) as f64 * self.dx_m;
        [self.x0_m + 0.5 * len_x, self.y_of(0) + 0.5 * self.width_m(), 0.0]
    }

    /// y of row `iy`, m.
    pub fn y_of(&self, iy: usize) -> f64 {
        iy as f64 * self.dy_m - 0.5 * self.width_m()
    }

    /// Height at grid point, m.
    pub fn at(&self, ix: usize, iy: usize) -> f64 {
        self.heights_m[ix * self.ny + iy]
    }

    /// Bilinear height at (x, y), m; clamped at the edges.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let sx = ((x - self.x0_m) / self.dx_m).clamp(0.0, (self.nx - 1) as f64);
        let sy = ((y + 0.5 * self.width_m()) / self.dy_m).clamp(0.0, (self.ny - 1) as f64);
        let (ix, iy) =
            ((sx.floor() as usize).min(self.nx - 2), (sy.floor() as usize).min(self.ny - 2));
        let (fx, fy) = (sx - ix as f64, sy - iy as f64);
        let h00 = self.at(ix, iy);
        let h10 = self.at(ix + 1, iy);
        let h01 = self.at(ix, iy + 1);
        let h11 = self.at(ix + 1, iy + 1);
        h00 * (1.0 - fx) * (1.0 - fy)
            + h10 * fx * (1.0 - fy)
            + h01 * (1.0 - fx) * fy
            + h11 * fx * fy
    }

    /// The line along x at lateral position `y_m` (interpolated between rows), m.
    pub fn line(&self, y_m: f64) -> Vec<f64> {
        (0..self.nx).map(|ix| self.height(self.x0_m + ix as f64 * self.dx_m, y_m)).collect()
    }

    /// The two wheel tracks at `y = ±track_width/2` as a profile (left is +y).
    pub fn tracks(&self, track_width_m: f64) -> Profile {
        Profile {
            dx_m: self.dx_m,
            x0_m: self.x0_m,
            track_width_m,
            left_m: self.line(0.5 * track_width_m),
            right_m: self.line(-0.5 * track_width_m),
        }
    }

    /// Extrude a two-track profile laterally: linear between the tracks, constant outside them.
    /// The lateral spacing is adjusted (to at most `dy_m`) so that both wheel tracks lie on grid
    /// rows: the heightfield then carries exactly the profile's heights under the wheels.
    pub fn from_profile(p: &Profile, width_m: f64, dy_m: f64) -> Result<Self, TerrainError> {
        check_grid(width_m, dy_m)?;
        let half = 0.5 * p.track_width_m;
        let k = (half / dy_m).ceil().max(1.0);
        let dy = half / k;
        let half_rows = ((0.5 * width_m / dy).round() as usize).max(k as usize);
        let ny = 2 * half_rows + 1;
        let nx = p.len();
        if (nx as f64) * (ny as f64) > MAX_POINTS as f64 {
            return Err(TerrainError::new(
                "width_m",
                format!(
                    "a heightfield {width_m:?} m wide at dy_m = {dy:?} m over {nx} samples is \
                     {:.3e} points, above the limit of {MAX_POINTS:.0e} (800 MB); narrow width_m, \
                     lengthen dy_m or shorten the route",
                    nx as f64 * ny as f64
                ),
            ));
        }
        let mut h = vec![0.0; nx * ny];
        for iy in 0..ny {
            let y = (iy as f64 - half_rows as f64) * dy;
            let t = ((y + half) / (2.0 * half)).clamp(0.0, 1.0); // 0 at right, 1 at left
            for ix in 0..nx {
                h[ix * ny + iy] = p.right_m[ix] * (1.0 - t) + p.left_m[ix] * t;
            }
        }
        Ok(Self { nx, ny, dx_m: p.dx_m, dy_m: dy, x0_m: p.x0_m, heights_m: h })
    }

    /// A random heightfield whose lines along x have the one-sided PSD `Gd(n)` of `iso`.
    ///
    /// 2-D white noise is shaped laterally like an isotropic field, `S2(nx, ny) ∝ |kappa|^-3`
    /// (amplitude `|kappa|^-1.5`), and each driving-direction frequency `nx` is normalised so that
    /// the sum over the lateral frequencies the grid holds gives exactly the line PSD:
    /// `sum_ny S2(nx, ny) dny = Gd(|nx|) / 2` (two-sided). On an unbounded grid the isotropic field
    /// gives a line PSD `4 K / n²` by itself; a finite lateral grid (its Nyquist limit `1 / 2 dy`)
    /// cannot hold the whole integral, and the normalisation restores what it cuts off, which
    /// would otherwise steepen the line spectrum near the band's top. The band applies to `nx`.
    pub fn iso(iso: &IsoProfile, width_m: f64, dy_m: f64) -> Result<Self, TerrainError> {
        iso.check()?;
        check_grid(width_m, dy_m)?;
        let (nx_f, ny_f) =
            ((iso.length_m / iso.dx_m).round() + 1.0, (width_m / dy_m).round() + 1.0);
        // Complex 16-byte cells for the spectrum: half the points of a profile's heightfield.
        if !(nx_f * ny_f <= (MAX_POINTS / 2) as f64) {
            return Err(TerrainError::new(
                "width_m",
                format!(
                    "{:.3e} points, above the limit of {:.0e} for a spectral heightfield",
                    nx_f * ny_f,
                    (MAX_POINTS / 2) as f64
                ),
            ));
        }
        let (nx, ny) = (nx_f as usize, ny_f as usize);
        let (dnx, dny) = (1.0 / (nx as f64 * iso.dx_m), 1.0 / (ny as f64 * dy_m));
        let mut rng = ChaCha8Rng::seed_from_u64(iso.seed);
        let mut grid = vec![Complex::new(0.0, 0.0); nx * ny];
        let fys: Vec<f64> = (0..ny)
            .map(|iy| if iy <= ny / 2 { iy as f64 } else { iy as f64 - ny as f64 } * dny)
            .collect();
        let mut w = vec![0.0; ny];
        for ix in 0..nx {
            let fx = if ix <= nx / 2 { ix as f64 } else { ix as f64 - nx as f64 } * dnx;
            let phases: Vec<f64> = (0..ny).map(|_| rng.random::<f64>() * 2.0 * PI).collect();
            let a = fx.abs();
            if a < iso.n_min_cpm || a > iso.n_max_cpm {
                continue;
            }
            let mut total = 0.0;
            for iy in 0..ny {
                w[iy] = (fx * fx + fys[iy] * fys[iy]).powf(-1.5);
                total += w[iy] * dny;
            }
            let s1 = 0.5 * iso.gd(a);
            for iy in 0..ny {
                let s2 = s1 * w[iy] / total;
                // The real part of random-phase components halves the variance: sqrt(2 S2 dA).
                grid[ix * ny + iy] = Complex::from_polar((2.0 * s2 * dnx * dny).sqrt(), phases[iy]);
            }
        }
        let mut planner = FftPlanner::new();
        // Along y (contiguous rows), then along x (strided columns).
        let fy = planner.plan_fft_inverse(ny);
        for row in grid.chunks_mut(ny) {
            fy.process(row);
        }
        let fx = planner.plan_fft_inverse(nx);
        let mut col = vec![Complex::new(0.0, 0.0); nx];
        for iy in 0..ny {
            for ix in 0..nx {
                col[ix] = grid[ix * ny + iy];
            }
            fx.process(&mut col);
            for ix in 0..nx {
                grid[ix * ny + iy] = col[ix];
            }
        }
        Ok(Self {
            nx,
            ny,
            dx_m: iso.dx_m,
            dy_m,
            x0_m: 0.0,
            heights_m: grid.iter().map(|c| c.re).collect(),
        })
    }

    /// A triangle mesh with smooth normals, every `stride` grid points (1 = full resolution).
    pub fn mesh(&self, stride: usize) -> MeshData {
        let s = stride.max(1);
        let xs: Vec<usize> = (0..self.nx).step_by(s).collect();
        let ys: Vec<usize> = (0..self.ny).step_by(s).collect();
        let mut m = MeshData::default();
        for &ix in &xs {
            for &iy in &ys {
                let x = self.x0_m + ix as f64 * self.dx_m;
                let y = self.y_of(iy);
                m.positions.push([x as f32, y as f32, self.at(ix, iy) as f32]);
                // Central differences for the normal (-dh/dx, -dh/dy, 1).
                let (a, b) = (ix.saturating_sub(1), (ix + 1).min(self.nx - 1));
                let (c, d) = (iy.saturating_sub(1), (iy + 1).min(self.ny - 1));
                let dhdx = (self.at(b, iy) - self.at(a, iy)) / ((b - a).max(1) as f64 * self.dx_m);
                let dhdy = (self.at(ix, d) - self.at(ix, c)) / ((d - c).max(1) as f64 * self.dy_m);
                let n = (dhdx * dhdx + dhdy * dhdy + 1.0).sqrt();
                m.normals.push([(-dhdx / n) as f32, (-dhdy / n) as f32, (1.0 / n) as f32]);
            }
        }
        let w = ys.len() as u32;
        for i in 0..xs.len() as u32 - 1 {
            for j in 0..w - 1 {
                let a = i * w + j;
                let b = (i + 1) * w + j;
                // x forward, y left: (a, b, a+1) is counter-clockwise seen from +z.
                m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
            }
        }
        m
    }
}

fn check_grid(width_m: f64, dy_m: f64) -> Result<(), TerrainError> {
    if !(dy_m.is_finite() && dy_m > 0.0) {
        return Err(TerrainError::new(
            "dy_m",
            format!("must be a positive number, found {}", num(dy_m)),
        ));
    }
    if !(width_m.is_finite() && width_m >= dy_m) {
        return Err(TerrainError::new(
            "width_m",
            format!("must be at least dy_m = {} m, found {}", num(dy_m), num(width_m)),
        ));
    }
    Ok(())
}

#[cfg(feature = "parry")]
impl HeightField {
    /// This heightfield as a parry shape in its local y-up frame, and where its centre goes in a
    /// y-up world (m): the terrain's (x forward, y left, z up) maps to (x, z = -y, y). parry's
    /// rows advance along its local z and its columns along x, both spanning `[-0.5, 0.5]` of the
    /// scale: row `i` holds terrain row `ny - 1 - i` (local z = -terrain y), column `j` terrain
    /// column `j`.
    pub fn shape(&self) -> (bevy_rapier3d::rapier::parry::shape::SharedShape, [f32; 3]) {
        use bevy_rapier3d::rapier::math::Vector;
        use bevy_rapier3d::rapier::parry::{shape::SharedShape, utils::Array2};
        let (nx, ny) = (self.nx, self.ny);
        let heights = Array2::from_fn(ny, nx, |i, j| self.at(j, ny - 1 - i) as f32);
        let len_x = (nx - 1) as f64 * self.dx_m;
        let scale = Vector::new(len_x as f32, 1.0, self.width_m() as f32);
        (SharedShape::heightfield(heights, scale), self.collider_translation())
    }

    /// Where [`HeightField::shape`]'s collider goes in bevy's y-up world (x forward, y up, z
    /// right): the field's centre, m.
    pub fn collider_translation(&self) -> [f32; 3] {
        let [x, y, _] = self.centre_m();
        [x as f32, 0.0, -y as f32]
    }

    /// A bevy_rapier collider of [`HeightField::shape`], and its translation in bevy's y-up
    /// world (m).
    pub fn to_collider(&self) -> (bevy_rapier3d::prelude::Collider, [f32; 3]) {
        let (shape, centre) = self.shape();
        (shape.into(), centre)
    }
}
