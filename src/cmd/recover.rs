//! `granlog recover`: a killed or damaged log, finished.

use granlog::replay;

pub fn run(input: &std::path::Path, output: &std::path::Path, force: bool, json: bool) -> anyhow::Result<()> {
    let r = replay::recover::recover(input, output, force)?;
    if json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!("input       {} ({} bytes, {})", r.input, r.input_bytes, if r.input_finished { "finished" } else { "unfinished" });
        if let Some(why) = &r.input_stopped_by {
            println!("            stopped by: {why}");
        }
        println!("output      {} ({} bytes, finished)", r.output, r.output_bytes);
        println!("messages    {}", r.messages);
        if let Some(t) = r.last_time_s {
            println!("last time   {t:.6} s");
        }
        println!("kept        {} schemas, {} channels, {} metadata, {} attachments", r.schemas, r.channels, r.metadata, r.attachments);
    }
    Ok(())
}
