//! Import and export: CSV profiles, 16-bit PNG heightmaps, ASAM OpenCRG (ASCII).
//!
//! - CSV: header `x_m,z_left_m,z_right_m`, one row per sample, evenly spaced in x.
//! - PNG: 16-bit greyscale; columns are x (driving direction), rows are y from the left edge
//!   (top) to the right edge (bottom). The scale is recorded in `tEXt` chunks `x0_m`, `dx_m`,
//!   `dy_m`, `z_min_m`, `z_max_m`: height = z_min + pixel / 65535 (z_max - z_min).
//! - OpenCRG: the ASCII forms LRFI (10-character reals, 8 a record) and LDFI (20-character
//!   doubles, 4 a record), with the `$CT`, `$ROAD_CRG` and `$KD_Definition` blocks, a straight
//!   reference line along x, and long sections on a regular lateral grid (right to left).
//!   Written files use LRFI and two long sections at the wheel tracks.

use std::path::Path;

use crate::{HeightField, Profile, TerrainError};

fn file_err(path: &Path, field: &str, msg: impl Into<String>) -> TerrainError {
    TerrainError::new(format!("{}: {field}", path.display()), msg)
}

/// Write a profile as CSV.
pub fn write_csv(p: &Profile, path: &Path) -> Result<(), TerrainError> {
    let mut w = csv::Writer::from_path(path).map_err(|e| file_err(path, "-", e.to_string()))?;
    let io = |e: csv::Error| file_err(path, "-", e.to_string());
    w.write_record(["x_m", "z_left_m", "z_right_m"])
        .map_err(io)?;
    for k in 0..p.len() {
        let x = p.x0_m + k as f64 * p.dx_m;
        w.write_record([
            format!("{x:.6}"),
            format!("{:.9}", p.left_m[k]),
            format!("{:.9}", p.right_m[k]),
        ])
        .map_err(io)?;
    }
    w.flush().map_err(|e| file_err(path, "-", e.to_string()))
}

/// Read a CSV profile (`x_m,z_left_m,z_right_m`, evenly spaced).
pub fn read_csv(path: &Path, track_width_m: f64) -> Result<Profile, TerrainError> {
    let mut r = csv::Reader::from_path(path).map_err(|e| file_err(path, "-", e.to_string()))?;
    let headers = r
        .headers()
        .map_err(|e| file_err(path, "header", e.to_string()))?
        .clone();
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
            if v.is_finite() {
                Ok(v)
            } else {
                Err(file_err(
                    path,
                    &format!("row {} `{}`", i + 2, want[c]),
                    "not finite",
                ))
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
                format!("samples must be evenly spaced ({dx} m)"),
            ));
        }
    }
    Ok(Profile {
        dx_m: dx,
        x0_m: xs[0],
        track_width_m,
        left_m: l,
        right_m: rt,
    })
}

/// Write a heightfield as a 16-bit PNG with its scale in text chunks.
pub fn write_png(h: &HeightField, path: &Path) -> Result<(), TerrainError> {
    let (zmin, zmax) = h
        .heights_m
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| {
            (a.min(z), b.max(z))
        });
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
        enc.add_text_chunk(k.to_string(), format!("{v:.12e}"))
            .map_err(e)?;
    }
    let mut w = enc.write_header().map_err(e)?;
    let mut data = Vec::with_capacity(h.nx * h.ny * 2);
    for r in 0..h.ny {
        let iy = h.ny - 1 - r;
        for ix in 0..h.nx {
            let p = (((h.at(ix, iy) - zmin) / span) * 65535.0)
                .round()
                .clamp(0.0, 65535.0) as u16;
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
    let mut reader = dec
        .read_info()
        .map_err(|e| file_err(path, "-", e.to_string()))?;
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
    let (x0, dx, dy, zmin, zmax) = (
        text("x0_m")?,
        text("dx_m")?,
        text("dy_m")?,
        text("z_min_m")?,
        text("z_max_m")?,
    );
    let mut buf = vec![0; reader.output_buffer_size()];
    reader
        .next_frame(&mut buf)
        .map_err(|e| file_err(path, "-", e.to_string()))?;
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
    Ok(HeightField {
        nx,
        ny,
        dx_m: dx,
        dy_m: dy,
        x0_m: x0,
        heights_m: heights,
    })
}

/// Write a profile as an OpenCRG file (LRFI), its two tracks as long sections at
/// `v = ∓track_width/2`.
pub fn write_crg(p: &Profile, path: &Path, comment: &str) -> Result<(), TerrainError> {
    use std::fmt::Write;
    let half = 0.5 * p.track_width_m;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "$CT                                                 ! comment text block"
    );
    for line in comment.lines() {
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(
        s,
        "$ROAD_CRG                                          ! crg road parameters"
    );
    let end = p.x0_m + p.length_m();
    for (k, v) in [
        ("REFERENCE_LINE_START_U", p.x0_m),
        ("REFERENCE_LINE_END_U", end),
        ("REFERENCE_LINE_START_X", p.x0_m),
        ("REFERENCE_LINE_START_Y", 0.0),
        ("REFERENCE_LINE_START_PHI", 0.0),
        ("REFERENCE_LINE_END_X", end),
        ("REFERENCE_LINE_END_Y", 0.0),
        ("REFERENCE_LINE_END_PHI", 0.0),
        ("REFERENCE_LINE_INCREMENT", p.dx_m),
        ("LONG_SECTION_V_RIGHT", -half),
        ("LONG_SECTION_V_LEFT", half),
        ("LONG_SECTION_V_INCREMENT", 2.0 * half),
    ] {
        let _ = writeln!(s, "{k:<24} = {v:.9}");
    }
    let _ = writeln!(
        s,
        "$KD_Definition                        ! sequential data definition block"
    );
    let _ = writeln!(s, "#:LRFI");
    let _ = writeln!(
        s,
        "D:long section 1,m                        ! right wheel track"
    );
    let _ = writeln!(
        s,
        "D:long section 2,m                        ! left wheel track"
    );
    let _ = writeln!(
        s,
        "$$$$$$$$10$$$$$$$$20$$$$$$$$30$$$$$$$$40$$$$$$$$50$$$$$$$$60$$$$$$$$70$$$$$$$$80"
    );
    for k in 0..p.len() {
        let _ = writeln!(s, "{}{}", lrfi(p.right_m[k]), lrfi(p.left_m[k]));
    }
    std::fs::write(path, s).map_err(|e| file_err(path, "-", e.to_string()))
}

fn lrfi(v: f64) -> String {
    if v.abs() < 9.999_999 {
        format!("{v:10.7}")
    } else {
        format!("{v:10.3e}")
    }
}

/// A road read from an OpenCRG file: the long sections on their lateral grid.
#[derive(Clone, Debug, PartialEq)]
pub struct CrgRoad {
    /// u of the first row, m.
    pub u0_m: f64,
    /// Row spacing along the reference line, m.
    pub du_m: f64,
    /// Lateral positions of the long sections, m (right to left, increasing).
    pub v_m: Vec<f64>,
    /// Heights: `rows[k][j]` at `u0 + k du` and `v_m[j]`, m (missing values filled laterally).
    pub rows: Vec<Vec<f64>>,
}

impl CrgRoad {
    /// Height at row `k` and lateral position `v` (m), interpolated between long sections.
    pub fn height(&self, k: usize, v: f64) -> f64 {
        let row = &self.rows[k];
        if self.v_m.len() == 1 {
            return row[0];
        }
        let j = self
            .v_m
            .partition_point(|&x| x < v)
            .clamp(1, self.v_m.len() - 1);
        let (a, b) = (self.v_m[j - 1], self.v_m[j]);
        let t = ((v - a) / (b - a)).clamp(0.0, 1.0);
        row[j - 1] * (1.0 - t) + row[j] * t
    }

    /// The wheel tracks at `v = ±track_width/2` as a profile.
    pub fn tracks(&self, track_width_m: f64) -> Profile {
        let h = 0.5 * track_width_m;
        Profile {
            dx_m: self.du_m,
            x0_m: self.u0_m,
            track_width_m,
            left_m: (0..self.rows.len()).map(|k| self.height(k, h)).collect(),
            right_m: (0..self.rows.len()).map(|k| self.height(k, -h)).collect(),
        }
    }
}

/// Read an OpenCRG file in an ASCII form (LRFI or LDFI). Errors name the file and block.
pub fn read_crg(path: &Path) -> Result<CrgRoad, TerrainError> {
    let text = std::fs::read(path).map_err(|e| file_err(path, "-", e.to_string()))?;
    // ISO-8859-1: every byte is one character.
    let text: String = text.iter().map(|&b| b as char).collect();
    parse_crg(path, &text)
}

/// Parse OpenCRG text; `path` names it in errors.
pub fn parse_crg(path: &Path, text: &str) -> Result<CrgRoad, TerrainError> {
    let mut block = String::new();
    let mut road: Vec<(String, f64)> = Vec::new();
    let mut format: Option<String> = None;
    let mut channels: Vec<String> = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    let mut data_start = None;
    let lines: Vec<&str> = text.lines().collect();
    for (i, raw) in lines.iter().enumerate() {
        if raw.starts_with("$$$$") {
            data_start = Some(i + 1);
            break;
        }
        if raw.starts_with('*') {
            continue;
        }
        let line = match raw.find('!') {
            Some(k) => &raw[..k],
            None => raw,
        }
        .trim_end();
        if let Some(name) = line.strip_prefix('$') {
            let name = name.trim();
            if name.is_empty() {
                block.clear();
            } else {
                block = name.to_string();
                seen.insert(block.clone());
            }
            continue;
        }
        match block.as_str() {
            "ROAD_CRG" => {
                if let Some((k, v)) = line.split_once('=') {
                    let key = k.trim().to_string();
                    let val: f64 = v.trim().parse().map_err(|_| {
                        file_err(
                            path,
                            &format!("$ROAD_CRG {key}"),
                            format!("not a number: `{}`", v.trim()),
                        )
                    })?;
                    road.push((key, val));
                }
            }
            "KD_Definition" => {
                let l = line.trim();
                if let Some(f) = l.strip_prefix("#:") {
                    format = Some(f.trim().to_string());
                } else if let Some(d) = l.strip_prefix("D:") {
                    channels.push(d.trim().to_string());
                }
            }
            _ => {}
        }
    }
    for b in ["ROAD_CRG", "KD_Definition"] {
        if !seen.contains(b) {
            return Err(file_err(path, &format!("${b}"), "block missing"));
        }
    }
    let data_start =
        data_start.ok_or_else(|| file_err(path, "$$$$", "no data separator line: no data"))?;
    let get = |k: &str| road.iter().find(|(n, _)| n == k).map(|(_, v)| *v);
    let width = match format.as_deref() {
        Some("LRFI") => 10,
        Some("LDFI") => 20,
        Some(other) => {
            return Err(file_err(
                path,
                "$KD_Definition #:",
                format!("format `{other}` is binary; only LRFI and LDFI (ASCII) are read"),
            ))
        }
        None => return Err(file_err(path, "$KD_Definition #:", "format line missing")),
    };
    if channels.is_empty() {
        return Err(file_err(path, "$KD_Definition D:", "no data channels"));
    }
    let explicit_u = channels[0]
        .to_ascii_lowercase()
        .starts_with("reference line u");
    let n_sections = channels.len() - explicit_u as usize;
    // Lateral grid: from LONG_SECTION_V_* or from "at v = ..." in the channel names.
    let v_m: Vec<f64> = match (get("LONG_SECTION_V_RIGHT"), get("LONG_SECTION_V_LEFT")) {
        (Some(r), Some(l)) => {
            if n_sections == 1 {
                vec![r]
            } else {
                (0..n_sections)
                    .map(|j| r + (l - r) * j as f64 / (n_sections - 1) as f64)
                    .collect()
            }
        }
        _ => channels[explicit_u as usize..]
            .iter()
            .map(|c| {
                c.split("v =")
                    .nth(1)
                    .and_then(|s| s.split(',').next())
                    .and_then(|s| s.trim().parse::<f64>().ok())
                    .ok_or_else(|| {
                        file_err(
                            path,
                            &format!("$KD_Definition D:{c}"),
                            "no lateral position (give LONG_SECTION_V_RIGHT/LEFT or `at v = ...`)",
                        )
                    })
            })
            .collect::<Result<_, _>>()?,
    };
    // Values: fixed-width fields; each row starts a new record (long formats).
    let per_record = 80 / width;
    let mut values: Vec<f64> = Vec::new();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let ncol = channels.len();
    let mut current: Vec<f64> = Vec::with_capacity(ncol);
    for (li, line) in lines[data_start..].iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let bytes: Vec<char> = line.chars().collect();
        let fields = bytes.len().div_ceil(width).min(per_record);
        for f in 0..fields {
            if current.len() == ncol {
                break;
            }
            let s: String = bytes[f * width..((f + 1) * width).min(bytes.len())]
                .iter()
                .collect();
            let t = s.trim();
            if t.is_empty() {
                continue;
            }
            let v = if t.starts_with('*') {
                f64::NAN
            } else {
                t.parse::<f64>().map_err(|_| {
                    file_err(
                        path,
                        &format!("data line {}", data_start + li + 1),
                        format!("not a number: `{t}`"),
                    )
                })?
            };
            current.push(v);
        }
        if current.len() == ncol {
            rows.push(std::mem::take(&mut current));
        }
    }
    values.clear();
    if !current.is_empty() {
        return Err(file_err(
            path,
            "data",
            format!("last row has {} of {} values", current.len(), ncol),
        ));
    }
    if rows.len() < 2 {
        return Err(file_err(path, "data", "needs at least two rows"));
    }
    let (u0, du) = if explicit_u {
        let u0 = rows[0][0];
        let du = (rows[rows.len() - 1][0] - u0) / (rows.len() - 1) as f64;
        (u0, du)
    } else {
        let u0 = get("REFERENCE_LINE_START_U").unwrap_or(0.0);
        let du = match (get("REFERENCE_LINE_INCREMENT"), get("REFERENCE_LINE_END_U")) {
            (Some(d), _) => d,
            (None, Some(e)) => (e - u0) / (rows.len() - 1) as f64,
            _ => {
                return Err(file_err(
                    path,
                    "$ROAD_CRG REFERENCE_LINE_INCREMENT",
                    "missing (and no REFERENCE_LINE_END_U)",
                ))
            }
        };
        (u0, du)
    };
    if !(du > 0.0) {
        return Err(file_err(
            path,
            "$ROAD_CRG REFERENCE_LINE_INCREMENT",
            format!("must be > 0, found {du}"),
        ));
    }
    let mut out_rows: Vec<Vec<f64>> = rows
        .into_iter()
        .map(|r| r[explicit_u as usize..].to_vec())
        .collect();
    for r in out_rows.iter_mut() {
        fill_missing(r);
    }
    Ok(CrgRoad {
        u0_m: u0,
        du_m: du,
        v_m,
        rows: out_rows,
    })
}

/// Replace NaN (missing) values by linear interpolation between valid neighbours in the row,
/// or the nearest valid value at the ends; a row with none becomes 0.
fn fill_missing(row: &mut [f64]) {
    let valid: Vec<usize> = (0..row.len()).filter(|&j| row[j].is_finite()).collect();
    if valid.is_empty() {
        row.iter_mut().for_each(|v| *v = 0.0);
        return;
    }
    for j in 0..row.len() {
        if row[j].is_finite() {
            continue;
        }
        let lo = valid.iter().rev().find(|&&k| k < j).copied();
        let hi = valid.iter().find(|&&k| k > j).copied();
        row[j] = match (lo, hi) {
            (Some(a), Some(b)) => row[a] + (row[b] - row[a]) * (j - a) as f64 / (b - a) as f64,
            (Some(a), None) => row[a],
            (None, Some(b)) => row[b],
            (None, None) => 0.0,
        };
    }
}
