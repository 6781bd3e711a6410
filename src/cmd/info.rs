//! `granlog info`: topics, storage, time span and metadata of a log.

use granlog::replay;

pub fn run(path: &std::path::Path, json: bool) -> anyhow::Result<()> {
    let info = replay::info::info(path)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    println!("file        {}", info.path);
    println!("status      {}", info.status);
    if !info.finished {
        println!(
            "            unfinished: read up to the last complete chunk ({}); `granlog recover` can finish it",
            info.read.stopped_by.as_deref().unwrap_or("no footer")
        );
    }
    println!("bytes       {}", info.bytes);
    if let Some(s) = &info.storage {
        let comp = if s.compression.iter().all(|c| c.is_empty()) { "none".to_string() } else { s.compression.join(", ") };
        println!(
            "storage     {} chunks, compression {comp}, {} bytes compressed from {} ({:.1}%)",
            s.chunks,
            s.chunk_bytes_compressed,
            s.chunk_bytes_uncompressed,
            100.0 * s.chunk_bytes_compressed as f64 / (s.chunk_bytes_uncompressed as f64).max(1.0)
        );
    }
    println!("messages    {}", info.messages);
    if let (Some(a), Some(b)) = (info.start_time_s, info.end_time_s) {
        println!("time span   {a:.6} s .. {b:.6} s ({:.6} s)", b - a);
    }
    println!("topics      (payload bytes before compression; rate: messages per second of log time)");
    for t in &info.topics {
        let rate = t.rate_hz.map_or("-".to_string(), |r| format!("{} Hz", readable(&format!("{r:.4e}"))));
        println!(
            "  {:<12} {:<24} {:>8} msgs {:>12} B {:>12}  {:.6} .. {:.6} s",
            t.topic, t.schema, t.messages, t.payload_bytes, rate, t.first_time_s, t.last_time_s
        );
    }
    for (name, m) in &info.metadata {
        println!("metadata '{name}'");
        for (k, v) in m {
            println!("  {k:<24} {}", readable_list(v));
        }
    }
    if !info.attachment_sizes.is_empty() {
        println!("attachments");
        for a in &info.attachment_sizes {
            println!("  {:<24} {:<20} {} B", a.name, a.media_type, a.bytes);
        }
    }
    Ok(())
}

/// A number rounded to 10 significant digits for reading (0.28059999999999996
/// reads 0.2806); anything else unchanged. `--json` keeps the exact text.
fn readable(v: &str) -> String {
    match v.parse::<f64>() {
        Ok(x) if x.is_finite() && v.contains(['.', 'e', 'E']) => {
            let r: f64 = format!("{x:.9e}").parse().unwrap_or(x);
            format!("{r}")
        }
        _ => v.to_string(),
    }
}

/// [`readable`] for each item of a comma-separated list (box_m).
fn readable_list(v: &str) -> String {
    v.split(',').map(readable).collect::<Vec<_>>().join(",")
}
