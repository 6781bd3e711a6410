//! A user's own analyzer over the typed message streams: the anisotropy of
//! the pressure tensor, P_zz / P, and the granular temperature per drive
//! period after the transient, with Flyvbjerg–Petersen errors.
//!
//!     cargo run --release --example custom_analyzer -- RUN.mcap [RUN.mcap ...]

use granlog::math::stats::{block_error, mean};
use granlog::replay::typed::{Log, Message, Topic};
use std::path::PathBuf;

fn main() -> Result<(), granlog::Error> {
    let paths: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    if paths.is_empty() {
        eprintln!("usage: custom_analyzer RUN.mcap...");
        std::process::exit(2);
    }
    println!("{:<28} {:>8} {:>10} {:>14} {:>9}", "log", "phi", "Pzz/P", "T (J)", "periods");
    for path in &paths {
        // Only these two topics are decoded; /particles is skipped unread.
        let mut log = Log::open(path)?.topics(&[Topic::Pressure, Topic::Stats]);
        let meta = log.meta().clone();
        let skip_s = 10.0 / meta.frequency_hz.max(1e-9);
        let (mut ratio, mut temp) = (Vec::new(), Vec::new());
        while let Some(m) = log.next_message()? {
            match m.message {
                Message::Pressure(p) if p.time_s - p.window_s >= skip_s => {
                    let zz = p.whole_cell.map_or(f64::NAN, |t| t.zz_pa);
                    ratio.push(zz / p.p_pa);
                }
                Message::Stats(s) if s.time_s - meta.window_s >= skip_s => temp.push(s.temperature_j),
                _ => {}
            }
        }
        println!(
            "{:<28} {:>8.4} {:>5.3}±{:<4.3} {:>9.3e}±{:<8.1e} {:>5}",
            path.file_name().unwrap_or_default().to_string_lossy(),
            meta.volume_fraction,
            mean(&ratio),
            block_error(&ratio),
            mean(&temp),
            block_error(&temp),
            ratio.len()
        );
    }
    Ok(())
}
