//! Tables as CSV (csv crate) or Parquet (arrow + parquet, zstd), written
//! atomically: a failed export leaves no partial file under the name.

use super::Format;
use anyhow::Context;
use arrow_array::{ArrayRef, BooleanArray, Float64Array, ListArray, RecordBatch, UInt64Array, types::Float64Type};
use arrow_schema::{DataType, Field, Schema};
use granlog::replay::RunMeta;
use granlog::replay::columns::{Table, Values};
use granlog::schema::atomic::AtomicFile;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// A number as CSV text: the shortest form that reads back to the same
/// f64, in exponent notation outside [1e-4, 1e15); a missing value
/// (non-finite) is an empty field.
pub fn number(x: f64) -> String {
    if !x.is_finite() {
        String::new()
    } else if x == 0.0 || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn cell(v: &Values, row: usize) -> String {
    match v {
        Values::F64(x) => number(x[row]),
        Values::U64(x) => x[row].to_string(),
        Values::Bool(x) => x[row].to_string(),
        // A variable-length list in one field, space-separated.
        Values::ListF64(x) => x[row].iter().map(|&y| number(y)).collect::<Vec<_>>().join(" "),
    }
}

fn write_csv(t: &Table, file: &std::fs::File) -> anyhow::Result<()> {
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
    w.write_record(t.columns.iter().map(|c| c.name.as_str()))?;
    for row in 0..t.rows() {
        w.write_record(t.columns.iter().map(|c| cell(&c.values, row)))?;
    }
    w.flush()?;
    Ok(())
}

fn arrow_column(v: &Values) -> (DataType, ArrayRef) {
    let finite = |x: f64| x.is_finite().then_some(x);
    match v {
        // Missing (non-finite) values are nulls, as they are empty in CSV.
        Values::F64(x) => (DataType::Float64, Arc::new(x.iter().map(|&y| finite(y)).collect::<Float64Array>())),
        Values::U64(x) => (DataType::UInt64, Arc::new(UInt64Array::from(x.clone()))),
        Values::Bool(x) => (DataType::Boolean, Arc::new(BooleanArray::from(x.clone()))),
        Values::ListF64(x) => {
            let a = ListArray::from_iter_primitive::<Float64Type, _, _>(x.iter().map(|l| Some(l.iter().map(|&y| finite(y)))));
            (DataType::List(Arc::new(Field::new_list_field(DataType::Float64, true))), Arc::new(a))
        }
    }
}

fn write_parquet(t: &Table, meta: &RunMeta, topic: &str, source: &Path, file: &std::fs::File) -> anyhow::Result<()> {
    use parquet::arrow::ArrowWriter;
    use parquet::basic::{Compression, ZstdLevel};
    use parquet::file::properties::WriterProperties;
    let mut fields = Vec::new();
    let mut arrays = Vec::new();
    for c in &t.columns {
        let (ty, a) = arrow_column(&c.values);
        let mut md = HashMap::from([("unit".to_string(), c.unit.to_string())]);
        if !c.description.is_empty() {
            md.insert("description".into(), c.description.to_string());
        }
        fields.push(Field::new(&c.name, ty, true).with_metadata(md));
        arrays.push(a);
    }
    let schema_md = HashMap::from([
        ("granlog.topic".to_string(), topic.to_string()),
        ("granlog.source".to_string(), source.display().to_string()),
        ("granlog.version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
        ("granlog.run".to_string(), serde_json::to_string(&meta.raw)?),
    ]);
    let schema = Arc::new(Schema::new(fields).with_metadata(schema_md));
    let batch = RecordBatch::try_new(schema.clone(), arrays).context("building the Arrow table")?;
    let props = WriterProperties::builder().set_compression(Compression::ZSTD(ZstdLevel::default())).build();
    let mut w = ArrowWriter::try_new(file.try_clone()?, schema, Some(props))?;
    w.write(&batch)?;
    w.close()?;
    Ok(())
}

/// Writes `t` (the columns of `topic`) in `format` to `out`.
pub fn write(t: &Table, meta: &RunMeta, topic: &str, source: &Path, format: Format, out: &Path, force: bool) -> anyhow::Result<()> {
    let (guard, file) = AtomicFile::create(out, force)?;
    match format {
        Format::Csv => write_csv(t, &file)?,
        Format::Parquet => write_parquet(t, meta, topic, source, &file)?,
        Format::LammpsDump | Format::Extxyz => unreachable!("particle formats are not tables"),
    }
    guard.commit(file)?;
    Ok(())
}
