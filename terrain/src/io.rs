//! Import and export: CSV profiles, 16-bit PNG heightmaps (OpenCRG in [`crate::crg`]).
//!
//! - CSV: header `x_m,z_left_m,z_right_m`, one row per sample, evenly spaced in x; written in
//!   each number's shortest exact decimal, so that a profile read back is the same to the bit.
//! - PNG: 16-bit greyscale; columns are x (driving direction), rows are y from the left edge
//!   (top) to the right edge (bottom). The scale is recorded in `tEXt` chunks `x0_m`, `dx_m`,
//!   `dy_m`, `z_min_m`, `z_max_m`: height = z_min + pixel / 65535 (z_max - z_min).
//! - OpenCRG: see [`crate::crg`].

use std::path::Path;

use crate::{HeightField, Profile, TerrainError};
use fieldcheck::check::num;

fn file_err(path: &Path, field: &str, msg: impl Into<String>) -> TerrainError {
    TerrainError::new(format!("{}: {field}", path.display()), msg)
}

/// Write a profile as CSV.
pub fn write_csv(p: &Profile, path: &Path) -> Result<(), TerrainError> {
    let mut w = csv::Writer::from_path(path).map_err(|e| file_err(path, "-", e.to_string()))?;
    let io = |e: csv::Error| file_err(path, "-", e.to_string());
    w.write_record(["x_m", "z_left_m", "z_right_m"]).map_err(io)?;
    for k in 0..p.len() {
        let x = p.x0_m + k as f64 * p.dx_m;
        w.write_record([format!("{x}"), format!("{}", p.left_m[k]), format!("{}", p.right_m[k])])
            .map_err(io)?;
    }
    w.flush().map_err(|e| file_err(path, "-", e.to_string()))
}

/// Read a CSV profile (`x_m,z_left_m,z_right_m`, evenly spaced).
pub fn read_csv(path: &Path, track_width_m: f64) -> Result<Profile, TerrainError> {
    let mut r = csv::Reader::from_path(path).map_err(|e| file_err(path, "-", e.to_string()))?;
    let headers = r.headers().map_err(|e| file_err(path, "header", e.to_string()))?.clone();
    let want = ["x_m", "z_left_m", "z_right_m"];
    if headers.len() != 3 || headers.iter().zip(want).any(|(h, w)| h.trim() != w) {
        return Err(file_err(
            path,
            "header",
            format!(
                "expected `x_m,z_left_m,z_right_m`, found `{}`",
                headers.iter().collect::<Vec<_>>().join(",")
            ),
        ));
    }
    let (mut xs, mut l, mut rt) = (Vec::new(), Vec::new(), Vec::new());
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| file_err(path, &format!("row {}", i + 2), e.to_string()))?;
        let num = |c: usize| -> Result<f64, TerrainError> {
            let v: f64 = rec.get(c).unwrap_or("").trim().parse().map_err(|_| {
                file_err(
                    path,
                    &format!("row {} `{}`", i + 2, want[c]),
                    format!("not a number: `{}`", rec.get(c).unwrap_or("")),
                )
            })?;
            // Positions and heights within 10 km, as the OpenCRG reader takes them.
            if v.is_finite() && (c == 0 || v.abs() <= 1e4) {
                Ok(v)
            } else if v.is_finite() {
                Err(file_err(
                    path,
                    &format!("row {} `{}`", i + 2, want[c]),
                    format!("a height beyond 10 km: {v:?}"),
                ))
            } else {
                Err(file_err(path, &format!("row {} `{}`", i + 2, want[c]), "not finite"))
            }
        };
        xs.push(num(0)?);
        l.push(num(1)?);
        rt.push(num(2)?);
    }
    if xs.len() < 2 {
        return Err(file_err(path, "rows", "needs at least two samples"));
    }
    let dx = (xs[xs.len() - 1] - xs[0]) / (xs.len() - 1) as f64;
    if dx <= 0.0 {
        return Err(file_err(path, "x_m", "must increase"));
    }
    for (i, w) in xs.windows(2).enumerate() {
        if ((w[1] - w[0]) - dx).abs() > 1e-3 * dx {
            return Err(file_err(
                path,
                &format!("row {} `x_m`", i + 3),
                format!("samples must be evenly spaced ({} m)", num(dx)),
            ));
        }
    }
    Ok(Profile { dx_m: dx, x0_m: xs[0], track_width_m, left_m: l, right_m: rt })
}

/// Write a heightfield as a 16-bit PNG with its scale in text chunks.
pub fn write_png(h: &HeightField, path: &Path) -> Result<(), TerrainError> {
    let (zmin, zmax) = h
        .heights_m
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| (a.min(z), b.max(z)));
    let span = if zmax > zmin { zmax - zmin } else { 1.0 };
    let f = std::fs::File::create(path).map_err(|e| file_err(path, "-", e.to_string()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), h.nx as u32, h.ny as u32);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Sixteen);
    let e = |e: png::EncodingError| file_err(path, "-", e.to_string());
    for (k, v) in [
        ("x0_m", h.x0_m),
        ("dx_m", h.dx_m),
        ("dy_m", h.dy_m),
        ("z_min_m", zmin),
        ("z_max_m", zmin + span),
    ] {
        enc.add_text_chunk(k.to_string(), format!("{v:.12e}")).map_err(e)?;
    }
    let mut w = enc.write_header().map_err(e)?;
    let mut data = Vec::with_capacity(h.nx * h.ny * 2);
    for r in 0..h.ny {
        let iy = h.ny - 1 - r;
        for ix in 0..h.nx {
            let p = (((h.at(ix, iy) - zmin) / span) * 65535.0).round().clamp(0.0, 65535.0) as u16;
            data.extend_from_slice(&p.to_be_bytes());
        }
    }
    w.write_image_data(&data).map_err(e)?;
    Ok(())
}

/// Read a 16-bit PNG heightmap written by [`write_png`] (or any with the same text chunks).
pub fn read_png(path: &Path) -> Result<HeightField, TerrainError> {
    let f = std::fs::File::open(path).map_err(|e| file_err(path, "-", e.to_string()))?;
    let dec = png::Decoder::new(std::io::BufReader::new(f));
    let mut reader = dec.read_info().map_err(|e| file_err(path, "-", e.to_string()))?;
    let info = reader.info().clone();
    if info.bit_depth != png::BitDepth::Sixteen || info.color_type != png::ColorType::Grayscale {
        return Err(file_err(path, "format", "expected a 16-bit greyscale PNG"));
    }
    let text = |k: &str| -> Result<f64, TerrainError> {
        info.uncompressed_latin1_text
            .iter()
            .find(|c| c.keyword == k)
            .ok_or_else(|| file_err(path, k, "missing text chunk (the heightmap's scale)"))?
            .text
            .trim()
            .parse()
            .map_err(|_| file_err(path, k, "not a number"))
    };
    let (x0, dx, dy, zmin, zmax) =
        (text("x0_m")?, text("dx_m")?, text("dy_m")?, text("z_min_m")?, text("z_max_m")?);
    for (k, v) in [("x0_m", x0), ("z_min_m", zmin), ("z_max_m", zmax)] {
        if !(v.is_finite() && v.abs() <= 1e6) {
            return Err(file_err(
                path,
                k,
                format!("must be a finite number within 1e6 m, found {}", num(v)),
            ));
        }
    }
    for (k, v) in [("dx_m", dx), ("dy_m", dy)] {
        if !(v.is_finite() && v > 0.0 && v <= 100.0) {
            return Err(file_err(
                path,
                k,
                format!("must be above 0 and at most 100 m, found {}", num(v)),
            ));
        }
    }
    if zmax < zmin {
        return Err(file_err(
            path,
            "z_max_m",
            format!("below z_min_m ({} < {})", num(zmax), num(zmin)),
        ));
    }
    if info.width < 2 || info.height < 2 {
        return Err(file_err(
            path,
            "size",
            format!("{} x {} pixels: at least 2 x 2 are needed", info.width, info.height),
        ));
    }
    if (info.width as u64) * (info.height as u64) > crate::heightfield::MAX_POINTS as u64 {
        return Err(file_err(
            path,
            "size",
            format!(
                "{} x {} pixels, above the limit of {} points",
                info.width,
                info.height,
                crate::heightfield::MAX_POINTS
            ),
        ));
    }
    let mut buf = vec![0; reader.output_buffer_size()];
    reader.next_frame(&mut buf).map_err(|e| file_err(path, "-", e.to_string()))?;
    let (nx, ny) = (info.width as usize, info.height as usize);
    let mut heights = vec![0.0; nx * ny];
    for r in 0..ny {
        let iy = ny - 1 - r;
        for ix in 0..nx {
            let o = 2 * (r * nx + ix);
            let p = u16::from_be_bytes([buf[o], buf[o + 1]]) as f64;
            heights[ix * ny + iy] = zmin + p / 65535.0 * (zmax - zmin);
        }
    }
    Ok(HeightField { nx, ny, dx_m: dx, dy_m: dy, x0_m: x0, heights_m: heights })
}
