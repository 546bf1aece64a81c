//! Where a run's rows go: CSV (every value in its shortest exact decimal form), Parquet (one
//! column per field, which pandas, polars, Arrow and DuckDB read without a parser), memory for
//! plots, one row in N, several sinks at once.

use std::io::Write;
use std::path::Path;
use std::sync::Arc;

use parquet::basic::{Compression, Encoding};
use parquet::column::writer::ColumnWriter;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;

use crate::model::sim::Row;

/// Where rows go. `Send`: a run loop whose step is slow hands its rows to the recorder on a
/// thread of its own as it goes on.
pub trait Recorder: Send {
    /// Take one row.
    fn record(&mut self, row: &Row) -> std::io::Result<()>;
    /// Take consecutive rows (the run loop hands them over in batches); the default takes them
    /// one by one.
    fn record_batch(&mut self, rows: &[Row]) -> std::io::Result<()> {
        for r in rows {
            self.record(r)?;
        }
        Ok(())
    }
    /// Write out what is buffered and close the file (called once, at the end of a run).
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
    /// Whether the recorder may spread its work over the rayon pool (it may, unless told
    /// otherwise): a recorder on a thread of its own beside the run loop is told not to, so that
    /// the loop keeps its core.
    fn set_parallel(&mut self, _parallel: bool) {}
}

/// The time series' columns, in order (units in the names: s, N, m/s, A; `fault_*` 0 or 1,
/// `faults` the corners faulted at the step).
pub const CSV_HEADER: [&str; 28] = [
    "t_s",
    "w",
    "w_hat",
    "dn_fl_n",
    "dn_fr_n",
    "dn_rl_n",
    "dn_rr_n",
    "dn_hat_fl_n",
    "dn_hat_fr_n",
    "dn_hat_rl_n",
    "dn_hat_rr_n",
    "v_fl_mps",
    "v_fr_mps",
    "v_rl_mps",
    "v_rr_mps",
    "f_fl_n",
    "f_fr_n",
    "f_rl_n",
    "f_rr_n",
    "i_fl_a",
    "i_fr_a",
    "i_rl_a",
    "i_rr_a",
    "fault_fl",
    "fault_fr",
    "fault_rl",
    "fault_rr",
    "faults",
];

/// A row's first three floating-point columns (`t_s`, `w`, `w_hat`), in [`CSV_HEADER`] order.
const SCALAR_COLUMNS: [fn(&Row) -> f64; 3] = [|r| r.t_s, |r| r.w, |r| r.w_hat];

/// The per-corner columns that follow them, four each (front left, front right, rear left,
/// rear right), in [`CSV_HEADER`] order.
const CORNER_COLUMNS: [fn(&Row) -> &[f64; 4]; 5] =
    [|r| &r.dn_n, |r| &r.dn_hat_n, |r| &r.v_mps, |r| &r.force_n, |r| &r.current_a];

/// The 23 floating-point columns of a row, in [`CSV_HEADER`] order.
fn floats(r: &Row) -> [f64; 23] {
    let mut v = [0.0; 23];
    for (k, column) in SCALAR_COLUMNS.iter().enumerate() {
        v[k] = column(r);
    }
    for (k, field) in CORNER_COLUMNS.iter().enumerate() {
        v[3 + 4 * k..7 + 4 * k].copy_from_slice(field(r));
    }
    v
}

/// A row's 28 columns in [`CSV_HEADER`] order as numbers (`fault_*` 0 or 1, `faults` their
/// count), as the CSV writes them.
pub fn row_values(r: &Row) -> [f64; 28] {
    let mut v = [0.0; 28];
    v[..23].copy_from_slice(&floats(r));
    for (k, f) in r.fault.iter().enumerate() {
        v[23 + k] = f64::from(u8::from(*f));
    }
    v[27] = r.fault.iter().filter(|&&f| f).count() as f64;
    v
}

/// Streams rows to a CSV file: each number in the shortest decimal that reads back to the same
/// `f64` (`zmij`: the digits ryu gives), no per-row allocation. Rows are gathered until 4 096 are waiting (the run loop hands
/// over small batches, which stay in its core's cache), then formatted in blocks of rows on the
/// rayon pool and written in order, so the file is the same whatever the threads and batches.
pub struct CsvRecorder {
    w: std::io::BufWriter<std::fs::File>,
    /// Rows handed over and not yet formatted.
    pending: Vec<Row>,
    /// Whether the pending rows are formatted on the rayon pool ([`Recorder::set_parallel`]).
    parallel: bool,
    /// One text buffer per block of the pending rows, kept from one formatting to the next.
    blocks: Vec<Vec<u8>>,
}

/// Rows a formatting block holds (the pending rows give four, for two or more threads).
const CSV_BLOCK_ROWS: usize = 1024;
/// Rows gathered before they are formatted.
const CSV_PENDING_ROWS: usize = 4 * CSV_BLOCK_ROWS;

impl CsvRecorder {
    /// Create (truncate) a CSV file and write its header.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut w = std::io::BufWriter::with_capacity(1 << 16, std::fs::File::create(path)?);
        w.write_all(CSV_HEADER.join(",").as_bytes())?;
        w.write_all(b"\n")?;
        Ok(Self {
            w,
            pending: Vec::with_capacity(CSV_PENDING_ROWS),
            parallel: true,
            blocks: Vec::new(),
        })
    }

    /// Format the pending rows (in blocks on the rayon pool, unless told to stay on its thread)
    /// and write them in order.
    fn write_pending(&mut self) -> std::io::Result<()> {
        use rayon::prelude::*;
        let rows = &self.pending;
        // (on one thread: one block holds them all)
        let n = if self.parallel { rows.len().div_ceil(CSV_BLOCK_ROWS) } else { 1 };
        if self.blocks.len() < n {
            self.blocks.resize_with(n, Vec::new);
        }
        let blocks = &mut self.blocks[..n];
        if n == 1 {
            blocks[0].clear();
            for r in rows {
                csv_line(r, &mut blocks[0]);
            }
        } else {
            blocks.par_iter_mut().zip(rows.par_chunks(CSV_BLOCK_ROWS)).for_each(|(text, rows)| {
                text.clear();
                for r in rows {
                    csv_line(r, text);
                }
            });
        }
        for text in blocks.iter() {
            self.w.write_all(text)?;
        }
        self.pending.clear();
        Ok(())
    }
}

/// One row as a CSV line (with its newline), appended to `out`.
fn csv_line(r: &Row, out: &mut Vec<u8>) {
    let mut buf = zmij::Buffer::new();
    for x in floats(r) {
        let text: &[u8] = if x.is_finite() {
            buf.format_finite(x).as_bytes()
        } else if x.is_nan() {
            b"NaN"
        } else if x > 0.0 {
            b"inf"
        } else {
            b"-inf"
        };
        out.extend_from_slice(text);
        out.push(b',');
    }
    for f in r.fault {
        out.extend_from_slice(if f { b"1," } else { b"0," });
    }
    out.push(b'0' + r.fault.iter().filter(|&&f| f).count() as u8);
    out.push(b'\n');
}

impl Recorder for CsvRecorder {
    fn record(&mut self, r: &Row) -> std::io::Result<()> {
        self.record_batch(std::slice::from_ref(r))
    }

    fn record_batch(&mut self, mut rows: &[Row]) -> std::io::Result<()> {
        while !rows.is_empty() {
            let take = (CSV_PENDING_ROWS - self.pending.len()).min(rows.len());
            self.pending.extend_from_slice(&rows[..take]);
            rows = &rows[take..];
            if self.pending.len() == CSV_PENDING_ROWS {
                self.write_pending()?;
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        if !self.pending.is_empty() {
            self.write_pending()?;
        }
        self.w.flush()
    }

    fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }
}

/// Rows per Parquet row group.
const ROW_GROUP: usize = 1 << 16;

/// Writes rows to a Parquet file, a row group every 65 536 rows: 23 `DOUBLE` columns, four
/// `BOOLEAN` fault flags and an `INT32` fault count, named as [`CSV_HEADER`], uncompressed with
/// plain encoding (the reader needs no codec).
pub struct ParquetRecorder {
    w: Option<SerializedFileWriter<std::fs::File>>,
    floats: Vec<Vec<f64>>,
    faults: [Vec<bool>; 4],
    count: Vec<i32>,
}

fn io(e: parquet::errors::ParquetError) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

impl ParquetRecorder {
    /// Create (truncate) a Parquet file.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let mut schema = String::from("message timeseries {\n");
        for (k, name) in CSV_HEADER.iter().enumerate() {
            let ty = match k {
                0..=22 => "DOUBLE",
                23..=26 => "BOOLEAN",
                _ => "INT32",
            };
            schema += &format!("  REQUIRED {ty} {name};\n");
        }
        schema += "}\n";
        let schema = Arc::new(parse_message_type(&schema).map_err(io)?);
        let props = Arc::new(
            WriterProperties::builder()
                .set_compression(Compression::UNCOMPRESSED)
                .set_dictionary_enabled(false)
                .set_encoding(Encoding::PLAIN)
                .set_created_by(format!("honker {}", env!("CARGO_PKG_VERSION")))
                .build(),
        );
        let w =
            SerializedFileWriter::new(std::fs::File::create(path)?, schema, props).map_err(io)?;
        Ok(Self {
            w: Some(w),
            floats: (0..23).map(|_| Vec::with_capacity(ROW_GROUP)).collect(),
            faults: Default::default(),
            count: Vec::with_capacity(ROW_GROUP),
        })
    }

    fn flush_group(&mut self) -> std::io::Result<()> {
        if self.count.is_empty() {
            return Ok(());
        }
        let Some(w) = self.w.as_mut() else {
            return Ok(());
        };
        let mut rg = w.next_row_group().map_err(io)?;
        let mut k = 0;
        while let Some(mut col) = rg.next_column().map_err(io)? {
            match col.untyped() {
                ColumnWriter::DoubleColumnWriter(c) => {
                    c.write_batch(&self.floats[k], None, None).map_err(io)?;
                }
                ColumnWriter::BoolColumnWriter(c) => {
                    c.write_batch(&self.faults[k - 23], None, None).map_err(io)?;
                }
                ColumnWriter::Int32ColumnWriter(c) => {
                    c.write_batch(&self.count, None, None).map_err(io)?;
                }
                _ => return Err(std::io::Error::other("unexpected Parquet column type")),
            }
            col.close().map_err(io)?;
            k += 1;
        }
        rg.close().map_err(io)?;
        for c in &mut self.floats {
            c.clear();
        }
        for c in &mut self.faults {
            c.clear();
        }
        self.count.clear();
        Ok(())
    }
}

impl Recorder for ParquetRecorder {
    fn record(&mut self, r: &Row) -> std::io::Result<()> {
        self.record_batch(std::slice::from_ref(r))
    }

    /// Column by column, each read where it lies in the rows (not gathered a row at a time
    /// into the array of `floats`: its copy was a tenth of a Parquet run's time).
    fn record_batch(&mut self, mut rows: &[Row]) -> std::io::Result<()> {
        while !rows.is_empty() {
            let take = (ROW_GROUP - self.count.len()).min(rows.len());
            let (now, rest) = rows.split_at(take);
            let (scalars, corners) = self.floats.split_at_mut(SCALAR_COLUMNS.len());
            for (c, column) in scalars.iter_mut().zip(SCALAR_COLUMNS) {
                c.extend(now.iter().map(column));
            }
            for (k, c) in corners.iter_mut().enumerate() {
                let (field, corner) = (CORNER_COLUMNS[k / 4], k % 4);
                c.extend(now.iter().map(|r| field(r)[corner]));
            }
            for (j, c) in self.faults.iter_mut().enumerate() {
                c.extend(now.iter().map(|r| r.fault[j]));
            }
            self.count.extend(now.iter().map(|r| r.fault.iter().filter(|&&f| f).count() as i32));
            if self.count.len() >= ROW_GROUP {
                self.flush_group()?;
            }
            rows = rest;
        }
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        self.flush_group()?;
        if let Some(w) = self.w.take() {
            w.close().map_err(io)?;
        }
        Ok(())
    }
}

/// Whether a time-series path has a format's extension (`.csv`, `.parquet`); one line naming the
/// file otherwise.
pub fn check_timeseries_path(path: &Path) -> Result<(), String> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("csv") | Some("parquet") => Ok(()),
        _ => Err(format!(
            "{}: `--timeseries`: the extension must be .csv or .parquet",
            path.display()
        )),
    }
}

/// A time-series file by its extension: `.csv` or `.parquet`; one line naming the file otherwise.
pub fn create_timeseries(path: &Path) -> Result<Box<dyn Recorder>, String> {
    check_timeseries_path(path)?;
    let open = |e: std::io::Error| format!("{}: cannot create: {e}", path.display());
    match path.extension().and_then(|e| e.to_str()) {
        Some("parquet") => Ok(Box::new(ParquetRecorder::create(path).map_err(open)?)),
        _ => Ok(Box::new(CsvRecorder::create(path).map_err(open)?)),
    }
}

/// Bytes a time-series row takes in a file of this format, about (for the size check).
pub fn row_bytes(path: &Path) -> u64 {
    match path.extension().and_then(|e| e.to_str()) {
        Some("parquet") => 23 * 8 + 4 + 4,
        // the shortest forms run to 17 significant digits, an exponent and a sign
        _ => 23 * 22 + 10,
    }
}

/// Passes one row in `every` on, the first included.
pub struct Decimate<R> {
    /// Keep one row in this many.
    pub every: usize,
    /// Where the kept rows go.
    pub inner: R,
    seen: usize,
}

impl<R> Decimate<R> {
    /// Keep one row in `every` (at least 1).
    pub fn new(every: usize, inner: R) -> Self {
        Self { every: every.max(1), inner, seen: 0 }
    }
}

impl<R: Recorder> Recorder for Decimate<R> {
    fn record(&mut self, row: &Row) -> std::io::Result<()> {
        let keep = self.seen.is_multiple_of(self.every);
        self.seen += 1;
        if keep {
            self.inner.record(row)?;
        }
        Ok(())
    }
    fn record_batch(&mut self, rows: &[Row]) -> std::io::Result<()> {
        if self.every == 1 {
            self.seen += rows.len();
            return self.inner.record_batch(rows);
        }
        // The first row of the batch that is kept: the one whose count is a multiple of `every`.
        let first = (self.every - self.seen % self.every) % self.every;
        let kept: Vec<Row> = rows.iter().skip(first).step_by(self.every).copied().collect();
        self.seen += rows.len();
        self.inner.record_batch(&kept)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.inner.finish()
    }
    fn set_parallel(&mut self, parallel: bool) {
        self.inner.set_parallel(parallel)
    }
}

impl Recorder for Box<dyn Recorder> {
    fn record(&mut self, row: &Row) -> std::io::Result<()> {
        (**self).record(row)
    }
    fn record_batch(&mut self, rows: &[Row]) -> std::io::Result<()> {
        (**self).record_batch(rows)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        (**self).finish()
    }
    fn set_parallel(&mut self, parallel: bool) {
        (**self).set_parallel(parallel)
    }
}

/// Keeps every `every`-th row in memory (for plots).
#[derive(Default, Clone, Debug)]
pub struct MemoryRecorder {
    /// Keep one row in this many.
    pub every: usize,
    /// Rows kept.
    pub rows: Vec<Row>,
    seen: usize,
}

impl MemoryRecorder {
    /// Keep one row in `every`.
    pub fn new(every: usize) -> Self {
        Self { every: every.max(1), rows: Vec::new(), seen: 0 }
    }
}

impl Recorder for MemoryRecorder {
    fn record(&mut self, row: &Row) -> std::io::Result<()> {
        if self.seen.is_multiple_of(self.every) {
            self.rows.push(*row);
        }
        self.seen += 1;
        Ok(())
    }
}

/// Sends rows to several recorders.
pub struct Tee<'a>(pub Vec<&'a mut dyn Recorder>);

impl Recorder for Tee<'_> {
    fn record(&mut self, row: &Row) -> std::io::Result<()> {
        for r in self.0.iter_mut() {
            r.record(row)?;
        }
        Ok(())
    }
    fn record_batch(&mut self, rows: &[Row]) -> std::io::Result<()> {
        for r in self.0.iter_mut() {
            r.record_batch(rows)?;
        }
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        for r in self.0.iter_mut() {
            r.finish()?;
        }
        Ok(())
    }
    fn set_parallel(&mut self, parallel: bool) {
        for r in self.0.iter_mut() {
            r.set_parallel(parallel);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(n: usize) -> Vec<Row> {
        (0..n)
            .map(|k| {
                let t = k as f64 * 5e-4;
                Row {
                    t_s: t,
                    w: (t * 7.0).sin().abs(),
                    w_hat: f64::NAN,
                    dn_n: [t, -t, 1e-300 * t, 1e21 * t],
                    force_n: [f64::INFINITY, f64::NEG_INFINITY, 0.1 * t, -3.0],
                    fault: [k % 3 == 0, false, k % 7 == 0, true],
                    ..Default::default()
                }
            })
            .collect()
    }

    /// A run into the folder of the run before replaces its time series: the new rows and only
    /// those, with the old file's permissions.
    #[cfg(unix)]
    #[test]
    fn a_time_series_written_over_the_run_befores_replaces_it() {
        use std::os::unix::fs::PermissionsExt;
        let dir = std::env::temp_dir().join(format!("honker-over-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |path: &Path, n: usize| {
            let mut rec = CsvRecorder::create(path).unwrap();
            rec.record_batch(&rows(n)).unwrap();
            rec.finish().unwrap();
        };
        let lines = |path: &Path| std::fs::read_to_string(path).unwrap().lines().count();
        let ts = dir.join("timeseries.csv");
        write(&ts, 5000);
        std::fs::set_permissions(&ts, std::fs::Permissions::from_mode(0o640)).unwrap();
        write(&ts, 10);
        assert_eq!(lines(&ts), 11, "the shorter run's rows and header only");
        let mode = std::fs::metadata(&ts).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640, "the old file's permissions: {mode:o}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Batches of any size, decimated or not, formatted on the rayon pool or on one thread, keep
    /// the rows and bytes a row-at-a-time recorder keeps (its bytes must not depend on threads).
    #[test]
    fn batches_write_what_rows_one_at_a_time_write() {
        let all = rows(5000);
        for every in [1, 3, 1000] {
            let dir =
                std::env::temp_dir().join(format!("honker-rec-{}-{every}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let (one, batched) = (dir.join("one.csv"), dir.join("batched.csv"));
            let mut a = Decimate::new(every, CsvRecorder::create(&one).unwrap());
            for r in &all {
                a.record(r).unwrap();
            }
            a.finish().unwrap();
            let mut b = Decimate::new(every, CsvRecorder::create(&batched).unwrap());
            let mut mem_one = MemoryRecorder::new(every);
            let mut mem_batched = Decimate::new(every, MemoryRecorder::new(1));
            for (k, chunk) in all.chunks(1777).enumerate() {
                // uneven batches: a whole chunk, or its rows split in two
                let (x, y) = chunk.split_at(if k % 2 == 0 { chunk.len() } else { 5 });
                for part in [x, y] {
                    b.record_batch(part).unwrap();
                    mem_batched.record_batch(part).unwrap();
                }
                for r in chunk {
                    mem_one.record(r).unwrap();
                }
            }
            b.finish().unwrap();
            // and formatted on this thread alone, as beside a run loop
            let serial = dir.join("serial.csv");
            let mut c = Decimate::new(every, CsvRecorder::create(&serial).unwrap());
            c.set_parallel(false);
            for chunk in all.chunks(256) {
                c.record_batch(chunk).unwrap();
            }
            c.finish().unwrap();
            let (ta, tb) = (std::fs::read(&one).unwrap(), std::fs::read(&batched).unwrap());
            assert!(
                std::fs::read(&serial).unwrap() == ta,
                "every {every}: formatted on one thread, other bytes"
            );
            assert!(ta == tb, "every {every}: {} against {} bytes", ta.len(), tb.len());
            let lines = ta.iter().filter(|&&c| c == b'\n').count();
            assert_eq!(lines, 1 + all.len().div_ceil(every), "every {every}: lines");
            let kept: Vec<f64> = mem_batched.inner.rows.iter().map(|r| r.t_s).collect();
            let want: Vec<f64> = mem_one.rows.iter().map(|r| r.t_s).collect();
            assert_eq!(kept, want, "every {every}: kept rows");
            std::fs::remove_dir_all(&dir).ok();
        }
    }

    /// Each number reads back to the same `f64`; NaN and infinities as std writes them.
    #[test]
    fn csv_numbers_read_back_exactly() {
        let r = &rows(3)[2];
        let mut line = Vec::new();
        csv_line(r, &mut line);
        let text = String::from_utf8(line).unwrap();
        let cells: Vec<&str> = text.trim_end().split(',').collect();
        assert_eq!(cells.len(), CSV_HEADER.len(), "{text}");
        for (k, (c, x)) in cells.iter().zip(floats(r)).enumerate() {
            let y: f64 = c.parse().unwrap();
            assert!(
                y.to_bits() == x.to_bits() || (x.is_nan() && y.is_nan()),
                "column {} `{c}` reads {y}, was {x}",
                CSV_HEADER[k]
            );
        }
        assert_eq!(&cells[23..], ["0", "0", "0", "1", "1"], "{text}");
    }

    /// The longest numbers (24 characters, as `-2.2250738585072014e-308`) in all 23 columns and
    /// every fault set give the longest line; numbers of every length from 3 to 24
    /// characters come out whole, each reading back to its `f64` and written as std writes it.
    #[test]
    fn csv_lines_of_every_number_length_are_whole() {
        let x = -f64::MIN_POSITIVE;
        let longest = Row {
            t_s: x,
            w: x,
            w_hat: x,
            dn_n: [x; 4],
            dn_hat_n: [x; 4],
            v_mps: [x; 4],
            force_n: [x; 4],
            current_a: [x; 4],
            fault: [true; 4],
        };
        let mut line = Vec::new();
        csv_line(&longest, &mut line);
        let want = format!("{}1,1,1,1,4\n", format!("{x:e},").repeat(23));
        let cells: Vec<f64> = String::from_utf8(line.clone())
            .unwrap()
            .split(',')
            .take(23)
            .map(|c| c.parse().unwrap())
            .collect();
        assert!(cells.iter().all(|c| c.to_bits() == x.to_bits()), "{cells:?}");
        assert_eq!(line, want.as_bytes(), "std writes {x:e}");
        // powers of ten (`1.0` to `1e16`), then fractions and exponents
        let mut numbers: Vec<f64> = (0..17).map(|k| 10f64.powi(k)).collect();
        numbers.extend([0.5, -0.25, 1.0 / 3.0, -2.0 / 3.0, 1e-7, -1.5e-300, 123.456, x]);
        let mut seen = std::collections::BTreeSet::new();
        for &n in &numbers {
            let r = Row { w: n, dn_n: [n, -n, n * 7.0, n / 7.0], ..Default::default() };
            let mut line = Vec::new();
            csv_line(&r, &mut line);
            let text = String::from_utf8(line).unwrap();
            let cells: Vec<&str> = text.trim_end().split(',').collect();
            assert_eq!(cells.len(), CSV_HEADER.len(), "{text}");
            for (c, v) in cells.iter().zip(floats(&r)) {
                seen.insert(c.len());
                let y: f64 = c.parse().unwrap();
                assert_eq!(y.to_bits(), v.to_bits(), "`{c}` reads {y}, was {v}");
            }
        }
        // (zmij writes no number shorter than 3 characters: `1.0`, `0.0`)
        assert!((3..=24).all(|n| seen.contains(&n)), "number lengths met: {seen:?}");
    }
}
