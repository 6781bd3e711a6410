//! Connects to a `granlog run --live` server, subscribes to everything and
//! prints what arrived as JSON: messages, bytes and first-message latency
//! per topic.
//!
//! cargo run --release --example live_client -- ws://127.0.0.1:8765 [SECONDS] [UNTIL_TOPIC]

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let url = args.next().unwrap_or_else(|| format!("ws://{}", granlog::live::DEFAULT_ADDR));
    let secs: f64 = match args.next() {
        Some(s) => s.parse()?,
        None => 10.0,
    };
    let until = args.next();
    let report = granlog::live::probe::probe(&url, std::time::Duration::from_secs_f64(secs), until.as_deref())?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
