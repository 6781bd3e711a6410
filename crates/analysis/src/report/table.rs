//! CSV tables of numbers (through the `csv` crate): a header row, then one
//! row per record. Non-finite values are written as empty fields and read
//! back as NaN; lines starting with `#` are comments.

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
        let mut w = csv::Writer::from_writer(Vec::new());
        // Writing into memory cannot fail; the fields are numbers and the header's own names.
        let _ = w.write_record(&self.columns);
        for r in &self.rows {
            let _ = w.write_record(r.iter().map(|x| if x.is_finite() { format!("{x}") } else { String::new() }));
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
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
        let bad = |line: u64, why: String| Error::BadLog { path: PathBuf::from(path), message: format!("line {line}: {why}") };
        let mut r = csv::ReaderBuilder::new().comment(Some(b'#')).trim(csv::Trim::All).from_reader(text.as_bytes());
        let columns: Vec<String> = match r.headers() {
            Ok(h) if !h.is_empty() => h.iter().map(str::to_string).collect(),
            Ok(_) => return Err(Error::BadLog { path: path.to_path_buf(), message: "empty table (no header row)".into() }),
            Err(e) => return Err(Error::BadLog { path: path.to_path_buf(), message: format!("not a CSV table: {e}") }),
        };
        let mut rows = Vec::new();
        for rec in r.records() {
            let rec = rec.map_err(|e| match e.kind() {
                csv::ErrorKind::UnequalLengths { pos, len, .. } => {
                    bad(pos.as_ref().map_or(0, |p| p.line()), format!("{len} fields, the header has {}", columns.len()))
                }
                _ => bad(e.position().map_or(0, |p| p.line()), e.to_string()),
            })?;
            let line = rec.position().map_or(0, |p| p.line());
            let mut row = Vec::with_capacity(rec.len());
            for (f, c) in rec.iter().zip(&columns) {
                row.push(if f.is_empty() {
                    f64::NAN
                } else {
                    f.parse::<f64>().map_err(|_| bad(line, format!("column {c}: '{f}' is not a number")))?
                });
            }
            rows.push(row);
        }
        Ok(Table { columns, rows })
    }
}

#[cfg(test)]
mod tests {
    use super::Table;
    use std::path::Path;

    #[test]
    fn csv_round_trip_keeps_numbers_and_missing_values() {
        let mut t = Table::new(&["v", "p_pa", "p_err_pa"]);
        t.push(vec![3.0, 17.17669, f64::NAN]);
        t.push(vec![1e-9, -2.5, 0.1]);
        let text = t.to_csv();
        assert_eq!(text, "v,p_pa,p_err_pa\n3,17.17669,\n0.000000001,-2.5,0.1\n");
        let back = Table::parse(Path::new("t.csv"), &text).unwrap();
        assert_eq!(back.columns, t.columns);
        assert_eq!(back.rows[1], t.rows[1]);
        assert!(back.rows[0][2].is_nan());
    }

    #[test]
    fn comments_quotes_and_ragged_rows() {
        let text = "# a comment\n\"v\", p_pa\n1, 2\n\n3,4\n";
        let t = Table::parse(Path::new("t.csv"), text).unwrap();
        assert_eq!(t.columns, ["v", "p_pa"]);
        assert_eq!(t.rows, vec![vec![1.0, 2.0], vec![3.0, 4.0]]);
        let e = Table::parse(Path::new("t.csv"), "v,p_pa\n1,2\n3\n").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("1 fields, the header has 2"), "{e}");
        let e = Table::parse(Path::new("t.csv"), "v,p_pa\n1,x\n").unwrap_err().to_string();
        assert!(e.contains("column p_pa: 'x' is not a number"), "{e}");
    }
}
