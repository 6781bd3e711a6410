//! Minimal CSV tables of numbers: a header row, then one row per record.
//! Non-finite values are written as empty fields and read back as NaN.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Default)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn new(columns: &[&str]) -> Table {
        Table { columns: columns.iter().map(|s| s.to_string()).collect(), rows: Vec::new() }
    }

    pub fn push(&mut self, row: Vec<f64>) {
        assert_eq!(row.len(), self.columns.len(), "row width");
        self.rows.push(row);
    }

    pub fn to_csv(&self) -> String {
        let mut s = self.columns.join(",");
        s.push('\n');
        for r in &self.rows {
            let fields: Vec<String> = r.iter().map(|x| if x.is_finite() { format!("{x}") } else { String::new() }).collect();
            s.push_str(&fields.join(","));
            s.push('\n');
        }
        s
    }

    pub fn write(&self, path: &Path, force: bool) -> Result<()> {
        super::write_atomic(path, self.to_csv().as_bytes(), force)
    }

    /// Index of a column, if present.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of a column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.col(name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    pub fn read(path: &Path) -> Result<Table> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        // The wrong kind of file is named as such, not as a UTF-8 error.
        if bytes.starts_with(crate::schema::reader::MCAP_MAGIC) {
            return Err(Error::BadLog {
                path: path.to_path_buf(),
                message: "this is an MCAP log, not a CSV table; make the table from the logs first (granlog analyze eos RUN.mcap ... --output eos.csv)".into(),
            });
        }
        let text = String::from_utf8(bytes)
            .map_err(|_| Error::BadLog { path: path.to_path_buf(), message: "not a CSV table (a binary file, not UTF-8 text)".into() })?;
        Self::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Table> {
        let bad = |line: usize, why: String| Error::BadLog { path: PathBuf::from(path), message: format!("line {line}: {why}") };
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((_, header)) = lines.next() else {
            return Err(Error::BadLog { path: path.to_path_buf(), message: "empty table (no header row)".into() });
        };
        let columns: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (i, line) in lines {
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != columns.len() {
                return Err(bad(i + 1, format!("{} fields, the header has {}", fields.len(), columns.len())));
            }
            let mut row = Vec::with_capacity(fields.len());
            for (f, c) in fields.iter().zip(&columns) {
                let f = f.trim();
                row.push(if f.is_empty() {
                    f64::NAN
                } else {
                    f.parse::<f64>().map_err(|_| bad(i + 1, format!("column {c}: '{f}' is not a number")))?
                });
            }
            rows.push(row);
        }
        Ok(Table { columns, rows })
    }
}
