//! The one CSV writer of the front ends (RFC 4180 through the `csv` crate) and the number
//! format of CSV cells.

use crate::write_atomic;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// The one CSV writer of the crate (RFC 4180 through the `csv` crate): a field holding a
/// comma, a quote or a line break is quoted (quotes doubled), in the header as in the rows;
/// records end with `\n`. Built in memory, then written with [`write_atomic`] or
/// [`crate::ResultSet::write`].
pub struct Csv {
    w: csv::Writer<Vec<u8>>,
    columns: usize,
}

impl Csv {
    /// A table with this header.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Result<Self> {
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        w.write_record(header.iter().map(|h| h.as_ref()))
            .context("writing a CSV header")?;
        Ok(Csv {
            w,
            columns: header.len(),
        })
    }

    /// Appends one row. Errors: a row with another number of fields than the header (an
    /// internal error, never user input).
    pub fn row<I, S>(&mut self, fields: I) -> Result<()>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        let record: Vec<S> = fields.into_iter().collect();
        if record.len() != self.columns {
            bail!(
                "internal: a CSV row of {} fields under a header of {}",
                record.len(),
                self.columns
            );
        }
        self.w
            .write_record(record.iter().map(|f| f.as_ref()))
            .context("writing a CSV row")
    }

    /// The table's bytes.
    pub fn into_bytes(self) -> Result<Vec<u8>> {
        self.w
            .into_inner()
            .map_err(|e| anyhow::anyhow!("finishing a CSV table: {}", e.error()))
    }
}

/// A CSV table (header + rows of numbers in `{:.10e}`) as bytes, through [`Csv`].
pub fn csv_bytes<S: AsRef<str>>(header: &[S], rows: &[Vec<f64>]) -> Result<Vec<u8>> {
    let mut t = Csv::new(header)?;
    for r in rows {
        t.row(r.iter().map(|v| format!("{v:.10e}")))?;
    }
    t.into_bytes()
}

/// Writes a CSV table (header + rows) atomically ([`csv_bytes`], [`write_atomic`]).
pub fn write_csv(path: &Path, header: &[String], rows: &[Vec<f64>]) -> Result<()> {
    write_atomic(path, &csv_bytes(header, rows)?)
}

/// One CSV field: a number in full precision, empty when not finite (a `status` or
/// `termination` column says why). Used by every CSV the commands write.
pub fn csv_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.10e}")
    } else {
        String::new()
    }
}
