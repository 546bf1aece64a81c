//! ASAM OpenCRG road files, read and written as the ASAM reference C library (`crgLoader.c`,
//! OpenCRG 1.2) reads them.
//!
//! **Reading.** A file is a header of ISO-8859-1 lines in blocks, then `$$$$` and the data.
//! Blocks open with a tag (`$CT`, `$ROAD_CRG`, `$ROAD_CRG_OPTS`, `$ROAD_CRG_MODS`,
//! `$KD_DEFINITION`, matched without regard to case) and close with a line starting with `$`; a
//! line whose first non-blank character is `*` is a comment, `!` starts an in-line comment, keys
//! are case-insensitive. `$KD_DEFINITION` names the data format (`#:LRFI`, `#:LDFI`, `#:KRBI`,
//! `#:KDBI`: L long records padded to 80 bytes / K compact; R single / D double precision;
//! F formatted text, 10 or 20 characters a value / B big-endian IEEE binary) and the channels:
//! `U:reference line u,m,U0,DU` (virtual), `D:reference line phi,rad`, `...slope,m/m`,
//! `...banking,m/m`, `...x`/`...y`, and the long sections, `D:long section N,m` on the grid of
//! `LONG_SECTION_V_RIGHT/LEFT/INCREMENT` or `D:long section at v = V,m`. A text value that is not
//! a number (`*missing*`) and a binary NaN are missing; missing heights take the nearest valid
//! long section of their cross section (the library's `grid_nan_mode` "keep last", its usual
//! setting), and `grid_nan_offset` is added there as the library does. As the library does by
//! default, the heights are shifted so that the reference point (the reference line's start at
//! v = 0, or `refpoint_u`, `refpoint_v` of `$ROAD_CRG_MODS`) is at z = 0 (or `refpoint_z`). The
//! other modifiers (x, y, heading, scaling) and the options of `$ROAD_CRG_OPTS` change how the
//! library places the road in x and y or warns; they are read and do not apply here (the vehicle
//! drives along the reference line, in u). A curved reference line (its `phi` channel, or start and end headings
//! that differ) is followed: heights are taken in (u, v), along it; the reference line's slope and
//! banking are added as the library adds them (`z = grid + integral of slope du + banking v`).
//! `$ROAD_CRG_FILE` includes are refused.
//!
//! **Writing.** LRFI or KRBI, a straight reference line along x, the profile's two tracks as
//! long sections at `v = -w/2` (right) and `+w/2` (left), every block closed, `U:` defined, and
//! `REFPOINT_Z` in `$ROAD_CRG_MODS` so that the reference library keeps the heights as they are.

use std::path::Path;

use crate::{Profile, TerrainError};
use fieldcheck::check::num;

/// Data formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CrgFormat {
    /// Long records, real (single), formatted text: 10 characters a value, 8 a line.
    Lrfi,
    /// Long records, double, formatted text: 20 characters a value, 4 a line.
    Ldfi,
    /// Compact records, real, big-endian binary: 4 bytes a value.
    Krbi,
    /// Compact records, double, big-endian binary: 8 bytes a value.
    Kdbi,
}

impl CrgFormat {
    fn parse(s: &str) -> Option<(bool, bool, bool)> {
        // (long, double, text), as crgLoader.c reads the four letters
        let s: String = s.chars().take(4).collect::<String>().to_ascii_uppercase();
        if s.len() < 4 {
            return None;
        }
        Some((s.contains('L'), s.contains('D'), s.contains('F')))
    }
}

/// A road read from an OpenCRG file, in its own coordinates (u along the reference line, v to
/// the left of it).
#[derive(Clone, Debug, PartialEq)]
pub struct Crg {
    /// u of the first cross section, m.
    pub u0_m: f64,
    /// Spacing of the cross sections along u, m.
    pub du_m: f64,
    /// v of each long section, m, increasing (right to left).
    pub v_m: Vec<f64>,
    /// Heights, cross section by cross section: `z[k * v_m.len() + j]` at `u0 + k du`, `v_m[j]`,
    /// m (missing values filled, slope and banking not yet added).
    pub z_m: Vec<f64>,
    /// The reference line's height from its slope, per cross section, m (zeros without slope).
    pub ref_z_m: Vec<f64>,
    /// The reference line's banking per cross section, m/m (zeros without).
    pub bank: Vec<f64>,
    /// Whether the reference line is curved (it is followed: heights are in u, v).
    pub curved: bool,
}

impl Crg {
    /// Number of cross sections.
    pub fn len(&self) -> usize {
        self.ref_z_m.len()
    }

    /// Whether it has no cross section.
    pub fn is_empty(&self) -> bool {
        self.ref_z_m.is_empty()
    }

    /// Height at cross section `k` and lateral position `v` (m): linear between long sections,
    /// the border section's value beyond them, plus the reference line's slope and banking.
    pub fn height(&self, k: usize, v: f64) -> f64 {
        let n = self.v_m.len();
        let row = &self.z_m[k * n..(k + 1) * n];
        let grid = if n == 1 {
            row[0]
        } else {
            let j = self.v_m.partition_point(|&x| x < v).clamp(1, n - 1);
            let (a, b) = (self.v_m[j - 1], self.v_m[j]);
            let t = ((v - a) / (b - a)).clamp(0.0, 1.0);
            row[j - 1] * (1.0 - t) + row[j] * t
        };
        grid + self.ref_z_m[k] + self.bank[k] * v
    }

    /// Height at (u, v), m: bilinear in the grid.
    pub fn height_uv(&self, u: f64, v: f64) -> f64 {
        let s = ((u - self.u0_m) / self.du_m).clamp(0.0, (self.len() - 1) as f64);
        let k = (s.floor() as usize).min(self.len().saturating_sub(2));
        let t = s - k as f64;
        if self.len() == 1 {
            return self.height(0, v);
        }
        self.height(k, v) * (1.0 - t) + self.height(k + 1, v) * t
    }

    /// The wheel tracks at `v = ±track_width/2` as a profile along u.
    pub fn tracks(&self, track_width_m: f64) -> Profile {
        let h = 0.5 * track_width_m;
        Profile {
            dx_m: self.du_m,
            x0_m: self.u0_m,
            track_width_m,
            left_m: (0..self.len()).map(|k| self.height(k, h)).collect(),
            right_m: (0..self.len()).map(|k| self.height(k, -h)).collect(),
        }
    }
}

fn err(path: &Path, block: &str, msg: impl Into<String>) -> TerrainError {
    TerrainError::new(format!("{}: {block}", path.display()), msg)
}

/// The most cross sections a file may have (a 100 km road at 1 cm).
pub const MAX_CROSS_SECTIONS: usize = 10_000_000;
/// The most long sections a file may have.
pub const MAX_LONG_SECTIONS: usize = 10_000;

/// Read an OpenCRG file.
pub fn read(path: &Path) -> Result<Crg, TerrainError> {
    let bytes = std::fs::read(path).map_err(|e| err(path, "-", e.to_string()))?;
    parse(path, &bytes)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Channel {
    /// Long section at v (m).
    Long(f64),
    /// A long section by index (1-based) on the header's grid.
    LongIndex(f64),
    Phi,
    Slope,
    Bank,
    /// x, y, u as data: read and not used (u must be evenly spaced).
    Other,
}

#[derive(Default)]
struct Header {
    road: Vec<(String, f64)>,
    mods: Vec<(String, String)>,
    format: Option<(bool, bool, bool)>,
    u_def: Option<(f64, f64)>,
    channels: Vec<Channel>,
}

impl Header {
    fn road(&self, key: &str) -> Option<f64> {
        self.road.iter().rev().find(|(k, _)| k == key).map(|(_, v)| *v)
    }
}

/// One header line without its in-line comment.
fn strip(line: &str) -> &str {
    match line.find('!') {
        Some(i) => &line[..i],
        None => line,
    }
    .trim_end()
}

fn number(path: &Path, block: &str, key: &str, s: &str) -> Result<f64, TerrainError> {
    let v: f64 = s
        .trim()
        .replace(['d', 'D'], "e")
        .parse()
        .map_err(|_| err(path, block, format!("`{key}`: not a number: `{}`", s.trim())))?;
    if !v.is_finite() {
        return Err(err(path, block, format!("`{key}`: not a finite number: {v}")));
    }
    Ok(v)
}

/// One `$KD_DEFINITION` line: the data format (`#:`), the u grid (`U:`) or a channel (`D:`).
fn kd_definition(
    path: &Path,
    bname: &str,
    content: &str,
    h: &mut Header,
) -> Result<(), TerrainError> {
    let lower = content.to_ascii_lowercase();
    if let Some(f) = content.strip_prefix("#:") {
        h.format = Some(
            CrgFormat::parse(f.trim())
                .ok_or_else(|| err(path, bname, format!("unknown data format `#:{f}`")))?,
        );
    } else if let Some(rest) = lower.strip_prefix("u:") {
        // U:reference line u,m,U0,DU
        let parts: Vec<&str> = rest.split(',').collect();
        if parts.len() >= 4 {
            let u0 = number(path, bname, "U: u0", parts[2])?;
            let du = number(path, bname, "U: increment", parts[3])?;
            h.u_def = Some((u0, du));
        }
    } else if let Some(rest) = lower.strip_prefix("d:") {
        let ch = if let Some(r) = rest.trim().strip_prefix("long section") {
            let (what, unit) = r
                .split_once(',')
                .ok_or_else(|| err(path, bname, format!("`{content}`: no unit")))?;
            if !unit.trim().starts_with('m') {
                return Err(err(path, bname, format!("`{content}`: unit must be m")));
            }
            match what.trim().strip_prefix("at v") {
                Some(v) => {
                    let v = v.trim().trim_start_matches('=');
                    Channel::Long(number(path, bname, "long section v", v)?)
                }
                None => Channel::LongIndex(number(path, bname, "long section", what)?),
            }
        } else if let Some(r) = rest.trim().strip_prefix("reference line") {
            let name = r.split(',').next().unwrap_or("").trim();
            match name {
                "phi" => Channel::Phi,
                "slope" => Channel::Slope,
                "banking" => Channel::Bank,
                "x" | "y" | "u" => Channel::Other,
                other => {
                    return Err(err(
                        path,
                        bname,
                        format!("unknown reference line channel `{other}`"),
                    ))
                }
            }
        } else {
            return Err(err(path, bname, format!("unknown channel `{content}`")));
        };
        h.channels.push(ch);
    }

    Ok(())
}

/// The header blocks up to the `$$$$` line: the header and where the data start.
fn read_header(path: &Path, bytes: &[u8]) -> Result<(Header, usize), TerrainError> {
    let mut h = Header::default();
    let mut pos = 0usize;
    let mut block = String::new();
    let mut data_start = None;
    let mut line_no = 0usize;
    while pos < bytes.len() {
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n' || b == b'\r')
            .map_or(bytes.len(), |i| pos + i);
        // ISO-8859-1: every byte is one character
        let line: String = bytes[pos..end].iter().map(|&b| b as char).collect();
        pos = end;
        while pos < bytes.len() && (bytes[pos] == b'\n' || bytes[pos] == b'\r') {
            pos += 1;
        }
        line_no += 1;
        if line.starts_with("$$$$") {
            data_start = Some(pos);
            break;
        }
        if let Some(tag) = line.strip_prefix('$') {
            let tag = strip(tag).trim().to_ascii_uppercase();
            block = match tag.as_str() {
                "" => String::new(),
                t if t.starts_with('!') => String::new(),
                "CT" | "ROAD_CRG" | "ROAD_CRG_OPTS" | "ROAD_CRG_MODS" | "KD_DEFINITION" => tag,
                "ROAD_CRG_FILE" => {
                    return Err(err(
                        path,
                        "$ROAD_CRG_FILE",
                        "file includes are not supported: merge the files first",
                    ))
                }
                other => {
                    return Err(err(
                        path,
                        &format!("line {line_no}"),
                        format!("unknown block `${other}`"),
                    ))
                }
            };
            continue;
        }
        if block == "CT" || block.is_empty() {
            continue;
        }
        if line.trim_start().starts_with('*') || strip(&line).trim().is_empty() {
            continue;
        }
        let content = strip(&line).trim().to_string();
        let bname = format!("${block}");
        match block.as_str() {
            "ROAD_CRG" | "ROAD_CRG_OPTS" | "ROAD_CRG_MODS" => {
                let (k, v) = content.split_once('=').ok_or_else(|| {
                    err(path, &bname, format!("line {line_no}: expected KEY = VALUE"))
                })?;
                let key = k.trim().to_ascii_lowercase();
                if block == "ROAD_CRG" {
                    let v = number(path, &bname, &key, v)?;
                    h.road.push((key, v));
                } else if block == "ROAD_CRG_MODS" {
                    h.mods.push((key, v.trim().to_string()));
                }
            }
            "KD_DEFINITION" => kd_definition(path, &bname, &content, &mut h)?,
            _ => {}
        }
    }
    let data_start = data_start.ok_or_else(|| err(path, "$$$$", "no data section"))?;
    Ok((h, data_start))
}

/// The long sections' channels and their v positions (m), sorted by v.
fn long_sections(path: &Path, h: &Header) -> Result<Vec<(usize, f64)>, TerrainError> {
    // long sections' v positions
    let inc = h.road("long_section_v_increment");
    let right = h.road("long_section_v_right");
    let left = h.road("long_section_v_left");
    let n_long =
        h.channels.iter().filter(|c| matches!(c, Channel::Long(_) | Channel::LongIndex(_))).count();
    if n_long == 0 {
        return Err(err(path, "$KD_DEFINITION", "no long section (`D:long section ...`)"));
    }
    let grid_v = |i: f64| -> Result<f64, TerrainError> {
        let inc = inc.ok_or_else(|| {
            err(path, "$ROAD_CRG", "`long_section_v_increment` missing for numbered long sections")
        })?;
        if !(inc > 0.0) {
            return Err(err(path, "$ROAD_CRG", format!("`long_section_v_increment` {inc}")));
        }
        let start = match (right, left) {
            (Some(r), _) => r,
            (None, Some(l)) => l - inc * (n_long as f64 - 1.0),
            // the library's default: the first long section on the reference line
            (None, None) => 0.0,
        };
        Ok(start + (i - 1.0) * inc)
    };
    let mut v_of: Vec<(usize, f64)> = Vec::new();
    for (c, ch) in h.channels.iter().enumerate() {
        match ch {
            Channel::Long(v) => v_of.push((c, *v)),
            Channel::LongIndex(i) => v_of.push((c, grid_v(*i)?)),
            _ => {}
        }
    }
    v_of.sort_by(|a, b| a.1.total_cmp(&b.1));
    if v_of.windows(2).any(|w| w[1].1 <= w[0].1) {
        return Err(err(path, "$KD_DEFINITION", "two long sections at the same v"));
    }
    Ok(v_of)
}

/// The reference line's start and increment, m: the `U:` channel's or `$ROAD_CRG`'s.
fn u_grid(path: &Path, h: &Header) -> Result<(f64, f64), TerrainError> {
    let (u0, du) = match h.u_def {
        Some(d) => d,
        None => (
            h.road("reference_line_start_u").unwrap_or(0.0),
            h.road("reference_line_increment").ok_or_else(|| {
                err(path, "$ROAD_CRG", "`reference_line_increment` missing (and no `U:` channel)")
            })?,
        ),
    };
    if !(du > 0.0 && du.is_finite()) {
        return Err(err(
            path,
            "$ROAD_CRG",
            format!("reference line increment {}: must be > 0", num(du)),
        ));
    }
    Ok((u0, du))
}

/// Text records: `width` characters a value, a record's values continuing across its lines
/// (80 characters each when `long`); `**unused**` reads as 0, anything else not a number as NaN.
fn text_records(
    path: &Path,
    data: &[u8],
    nch: usize,
    width: usize,
    long: bool,
) -> Result<Vec<f64>, TerrainError> {
    let mut values: Vec<f64> = Vec::new();
    // values are `width` characters each, continuing across the lines of a record
    let mut cur: Vec<f64> = Vec::with_capacity(nch);
    for line in data.split(|&b| b == b'\n' || b == b'\r') {
        if line.is_empty() {
            continue;
        }
        if line.first() == Some(&b'*') || line.first() == Some(&b'%') {
            continue;
        }
        let per_line = if long { 80 / width } else { nch };
        let mut off = 0;
        let mut taken = 0;
        while taken < per_line && cur.len() < nch {
            let field: String = line
                .get(off..(off + width).min(line.len()))
                .unwrap_or(&[])
                .iter()
                .map(|&b| b as char)
                .collect();
            if field.is_empty() {
                break;
            }
            let t = field.trim();
            let v = if t.chars().all(|c| "0123456789+-.eEdD".contains(c)) && !t.is_empty() {
                t.replace(['d', 'D'], "e").parse::<f64>().unwrap_or(f64::NAN)
            } else if t == "**unused**" {
                0.0
            } else {
                f64::NAN
            };
            cur.push(v);
            off += width;
            taken += 1;
        }
        if cur.len() == nch {
            values.append(&mut cur);
            if values.len() / nch > MAX_CROSS_SECTIONS {
                return Err(err(path, "data", "more than 10 million cross sections"));
            }
        }
    }
    if !cur.is_empty() {
        return Err(err(path, "data", "the last cross section is cut short"));
    }
    Ok(values)
}

/// Binary records of `rec` bytes, big-endian `f32` or `f64` values, as many as the u range asks
/// for when the header gives it.
#[allow(clippy::too_many_arguments)]
fn binary_records(
    path: &Path,
    h: &Header,
    data: &[u8],
    nch: usize,
    width: usize,
    rec: usize,
    double: bool,
    du: f64,
) -> Result<Vec<f64>, TerrainError> {
    let mut values: Vec<f64> = Vec::new();
    let n_rec = data.len() / rec;
    if n_rec > MAX_CROSS_SECTIONS {
        return Err(err(path, "data", "more than 10 million cross sections"));
    }
    if let (Some(s), Some(e)) = (h.road("reference_line_start_u"), h.road("reference_line_end_u")) {
        let want = ((e - s) / du + 0.5) as usize + 1;
        if data.len() < want * rec {
            return Err(err(
                path,
                "data",
                format!(
                    "truncated: {} bytes of binary data for {want} cross sections of {rec} bytes",
                    data.len()
                ),
            ));
        }
    }
    for r in 0..n_rec {
        let base = r * rec;
        for c in 0..nch {
            let o = base + c * width;
            let v = if double {
                let mut b = [0u8; 8];
                b.copy_from_slice(&data[o..o + 8]);
                f64::from_be_bytes(b)
            } else {
                let mut b = [0u8; 4];
                b.copy_from_slice(&data[o..o + 4]);
                f32::from_be_bytes(b) as f64
            };
            values.push(v);
        }
    }
    // the library reads as many records as the u range asks for
    if let (Some(s), Some(e)) = (h.road("reference_line_start_u"), h.road("reference_line_end_u")) {
        let want = ((e - s) / du + 0.5) as usize + 1;
        values.truncate(want * nch);
    }

    Ok(values)
}

/// The data records as values, `nch` per cross section, read as the reference library reads
/// them (text or binary, single or double precision, 80-character lines when `long`).
fn read_records(
    path: &Path,
    h: &Header,
    data: &[u8],
    (long, double, text): (bool, bool, bool),
    du: f64,
) -> Result<Vec<f64>, TerrainError> {
    let nch = h.channels.len();
    let width = match (text, double) {
        (true, false) => 10,
        (true, true) => 20,
        (false, false) => 4,
        (false, true) => 8,
    };
    let mut rec = width * nch;
    if long {
        rec = rec.div_ceil(80) * 80;
    }
    let mut values = if text {
        text_records(path, data, nch, width, long)?
    } else {
        binary_records(path, h, data, nch, width, rec, double, du)?
    };
    // A text file one cross section short of its u range (the handmade samples with reference
    // line channels): the reference library takes the records as the sections after the first,
    // which is all zero. So do we.
    if text {
        if let (Some(s0), Some(e)) =
            (h.road("reference_line_start_u"), h.road("reference_line_end_u"))
        {
            let want = ((e - s0) / du + 0.5) as usize + 1;
            let have = values.len() / nch;
            if have + 1 == want {
                let mut with = vec![0.0; nch];
                with.append(&mut values);
                values = with;
            } else if have != want && h.u_def.is_none() {
                return Err(err(
                    path,
                    "data",
                    format!(
                        "{have} cross sections, but the u range {} .. {} m at {} m has {want}",
                        num(s0),
                        num(e),
                        num(du)
                    ),
                ));
            }
        }
    }
    Ok(values)
}

/// The heights, `n` cross sections of the long sections `v_of` (row-major, m), missing values
/// filled from the nearest valid long section plus `grid_nan_offset`.
fn heights(
    path: &Path,
    h: &Header,
    values: &[f64],
    v_of: &[(usize, f64)],
    n: usize,
) -> Result<Vec<f64>, TerrainError> {
    let nch = h.channels.len();
    let nan_offset = h
        .mods
        .iter()
        .find(|(k, _)| k == "grid_nan_offset")
        .and_then(|(_, v)| v.parse::<f64>().ok())
        .unwrap_or(0.0);
    let nv = v_of.len();
    let mut z = vec![0.0; n * nv];
    let col = |c: usize| -> Vec<f64> { (0..n).map(|k| values[k * nch + c]).collect() };
    for (j, (c, _)) in v_of.iter().enumerate() {
        for (k, x) in col(*c).into_iter().enumerate() {
            z[k * nv + j] = x;
        }
    }
    for k in 0..n {
        let row = &mut z[k * nv..(k + 1) * nv];
        if row.iter().any(|x| x.is_infinite() || x.abs() > 1e4) {
            return Err(err(path, "data", format!("cross section {k}: a height beyond 10 km")));
        }
        let Some(first) = row.iter().position(|x| x.is_finite()) else {
            return Err(err(path, "data", format!("cross section {k}: no height")));
        };
        let last = row.iter().rposition(|x| x.is_finite()).unwrap_or(first);
        for j in 0..nv {
            if !row[j].is_finite() {
                // the border: keep the last valid value; inside: the one to the right
                let src = if j < first {
                    first
                } else if j > last {
                    last
                } else {
                    (0..j).rev().find(|&i| row[i].is_finite()).unwrap_or(first)
                };
                row[j] = row[src] + nan_offset;
            }
        }
    }
    Ok(z)
}

/// The reference line's heights (integrated slope, m), bank (rad) and whether it curves.
fn reference_line(h: &Header, values: &[f64], n: usize, du: f64) -> (Vec<f64>, Vec<f64>, bool) {
    let nch = h.channels.len();
    let col = |c: usize| -> Vec<f64> { (0..n).map(|k| values[k * nch + c]).collect() };
    let channel = |want: Channel| h.channels.iter().position(|c| *c == want);
    let mut ref_z = vec![0.0; n];
    if let Some(c) = channel(Channel::Slope) {
        let s = col(c);
        // forward, each step with the slope at its end, as the library integrates it
        for k in 1..n {
            let b = if s[k].is_finite() { s[k] } else { 0.0 };
            ref_z[k] = ref_z[k - 1] + b * du;
        }
    }
    let bank = match channel(Channel::Bank) {
        Some(c) => col(c).into_iter().map(|b| if b.is_finite() { b } else { 0.0 }).collect(),
        None => vec![0.0; n],
    };
    let curved = match channel(Channel::Phi) {
        Some(c) => {
            let p = col(c);
            p.iter().any(|x| (x - p[0]).abs() > 1e-9)
        }
        None => match (h.road("reference_line_start_phi"), h.road("reference_line_end_phi")) {
            (Some(a), Some(b)) => (a - b).abs() > 1e-9,
            _ => false,
        },
    };
    (ref_z, bank, curved)
}

/// Parse an OpenCRG file's bytes; `path` names it in errors.
pub fn parse(path: &Path, bytes: &[u8]) -> Result<Crg, TerrainError> {
    let (h, data_start) = read_header(path, bytes)?;
    let format =
        h.format.ok_or_else(|| err(path, "$KD_DEFINITION", "block missing, or no `#:` format"))?;
    let nch = h.channels.len();
    if nch == 0 || nch > MAX_LONG_SECTIONS {
        return Err(err(path, "$KD_DEFINITION", format!("{nch} data channels")));
    }
    let v_of = long_sections(path, &h)?;
    let (u0, du) = u_grid(path, &h)?;
    let values = read_records(path, &h, &bytes[data_start..], format, du)?;
    let n = values.len() / nch;
    if n < 2 {
        return Err(err(path, "data", format!("{n} cross sections: at least two are needed")));
    }
    let z = heights(path, &h, &values, &v_of, n)?;
    let (ref_z, bank, curved) = reference_line(&h, &values, n, du);
    let mut road = Crg {
        u0_m: u0,
        du_m: du,
        v_m: v_of.iter().map(|x| x.1).collect(),
        z_m: z,
        ref_z_m: ref_z,
        bank,
        curved,
    };
    // The library's default modifier moves the reference point (the reference line's start,
    // v = 0, unless `refpoint_u` / `refpoint_v` say otherwise) to z = 0 (or `refpoint_z`).
    let m = |k: &str| -> Option<f64> {
        h.mods
            .iter()
            .find(|(key, _)| key == k)
            .and_then(|(_, v)| v.replace(['d', 'D'], "e").parse().ok())
    };
    let (ur, vr) = (m("refpoint_u").unwrap_or(u0), m("refpoint_v").unwrap_or(0.0));
    let shift = m("refpoint_z").unwrap_or(0.0) - road.height_uv(ur, vr);
    road.z_m.iter_mut().for_each(|x| *x += shift);
    Ok(road)
}

/// Write a profile as an OpenCRG file in `format` (LRFI or KRBI): a straight reference line
/// along x, its right and left tracks as long sections at `v = -w/2` and `+w/2`.
pub fn write(
    p: &Profile,
    path: &Path,
    format: CrgFormat,
    comment: &str,
) -> Result<(), TerrainError> {
    let bytes = to_bytes(p, format, comment)?;
    std::fs::write(path, bytes).map_err(|e| err(path, "-", e.to_string()))
}

/// The bytes of [`write()`].
pub fn to_bytes(p: &Profile, format: CrgFormat, comment: &str) -> Result<Vec<u8>, TerrainError> {
    use std::fmt::Write;
    let half = 0.5 * p.track_width_m;
    let end = p.x0_m + (p.len() as f64 - 1.0) * p.dx_m;
    let mut s = String::new();
    let _ = writeln!(s, "$CT");
    for line in comment.lines() {
        let _ = writeln!(s, "{}", line.replace('$', " "));
    }
    let _ = writeln!(s, "$");
    let _ = writeln!(s, "$ROAD_CRG");
    for (k, v) in [
        ("REFERENCE_LINE_START_U", p.x0_m),
        ("REFERENCE_LINE_END_U", end),
        ("REFERENCE_LINE_INCREMENT", p.dx_m),
        ("REFERENCE_LINE_START_X", p.x0_m),
        ("REFERENCE_LINE_START_Y", 0.0),
        ("REFERENCE_LINE_START_PHI", 0.0),
        ("REFERENCE_LINE_END_X", end),
        ("REFERENCE_LINE_END_Y", 0.0),
        ("REFERENCE_LINE_END_PHI", 0.0),
        ("LONG_SECTION_V_RIGHT", -half),
        ("LONG_SECTION_V_LEFT", half),
        ("LONG_SECTION_V_INCREMENT", 2.0 * half),
    ] {
        let _ = writeln!(s, "{k:<24} = {v:.12e}");
    }
    let _ = writeln!(s, "$");
    // the reference library moves the reference point (u0, v = 0) to z = 0 unless told where it
    // is: it stays at the profile's height there
    if !p.is_empty() {
        let _ = writeln!(s, "$ROAD_CRG_MODS");
        let _ = writeln!(s, "REFPOINT_Z = {:.12e}", 0.5 * (p.left_m[0] + p.right_m[0]));
        let _ = writeln!(s, "$");
    }
    let _ = writeln!(s, "$KD_DEFINITION");
    let f = match format {
        CrgFormat::Lrfi => "LRFI",
        CrgFormat::Krbi => "KRBI",
        other => {
            return Err(TerrainError::new(
                "crg",
                format!("writing {other:?} is not supported (LRFI, KRBI)"),
            ))
        }
    };
    let _ = writeln!(s, "#:{f}");
    let _ = writeln!(s, "U:reference line u,m,{:.9},{:.9}", p.x0_m, p.dx_m);
    let _ = writeln!(s, "D:long section 1,m");
    let _ = writeln!(s, "D:long section 2,m");
    let _ = writeln!(s, "$");
    let _ = writeln!(s, "$$$$");
    let mut out = s.into_bytes();
    match format {
        CrgFormat::Lrfi => {
            for k in 0..p.len() {
                let line = format!("{}{}", lrfi(p.right_m[k]), lrfi(p.left_m[k]));
                out.extend(format!("{line:<80}\n").bytes());
            }
        }
        _ => {
            for k in 0..p.len() {
                out.extend((p.right_m[k] as f32).to_be_bytes());
                out.extend((p.left_m[k] as f32).to_be_bytes());
            }
        }
    }
    Ok(out)
}

/// A value in 10 characters.
fn lrfi(v: f64) -> String {
    if v.abs() < 9.999_999 {
        format!("{v:10.7}")
    } else {
        format!("{v:10.3e}")
    }
}
