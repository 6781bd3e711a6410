//! Analyzer throughput in MB/s of log file, on one core.
//!
//! Writes two logs shaped like the paper's long cell (460 d × 20 d, 23 000
//! particles, 60 Hz windows with 1 d and 5 d profiles, /wall at 960 Hz),
//! filled with noise so they compress like real doubles:
//! - "long-cell": with /particles snapshots every 0.1 s, as the preset
//!   records (snapshots dominate the bytes; the analyzers skip them undecoded);
//! - "windows-only": no snapshots, so every byte is decoded (the worst case).
//!
//! Then times, best of 3: the raw MCAP pass, the typed decode of every
//! topic, the long-cell analyzer pass (`read_long`) and the EOS pass
//! (`read_run`). Run: `cargo bench --bench analyze_throughput`
//! (GRANLOG_BENCH_SECONDS scales the simulated span, default 6 s;
//! GRANLOG_BENCH_DIR keeps the generated logs).

use granlog::analysis::eos::read_run;
use granlog::analysis::long::{LongOptions, read_long};
use granlog::math::numeric::Normal;
use granlog::record::{McapSink, Sink};
use granlog::replay::typed::Log;
use granlog::replay::LogReader;
use granlog::schema::v1;
use prost::Message;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// A named pass over a log, run and timed by the bench.
type Pass<'a> = (&'static str, Box<dyn Fn() + 'a>);

const D: f64 = 610e-6;

/// The `run` record of the synthetic long cell: `n` particles in `box_m`.
fn run_meta(n: usize, [lx, ly, lz]: [f64; 3]) -> BTreeMap<String, String> {
    let mut meta = BTreeMap::new();
    for (k, v) in [
        ("format_version", "1".to_string()),
        ("n_particles", n.to_string()),
        ("diameter_m", D.to_string()),
        ("mass_kg", "2.97e-7".into()),
        ("box_m", format!("{lx},{ly},{lz}")),
        ("boundaries", "walls,periodic,plates".into()),
        ("volume_fraction", "0.08".into()),
        ("amplitude_m", (2.1 * D).to_string()),
        ("frequency_hz", "60".into()),
        ("window_s", (1.0 / 60.0).to_string()),
        ("placement", "slab".into()),
    ] {
        meta.insert(k.to_string(), v);
    }
    meta
}

fn write(path: &Path, seconds: f64, particles: bool) {
    let (lx, ly, lz) = (460.0 * D, 20.0 * D, 16.4 * D);
    let n = 23_000usize;
    let mut sink = McapSink::create(path, true).unwrap();
    let meta = run_meta(n, [lx, ly, lz]);
    sink.metadata("run", &meta).unwrap();
    let ch = |s: &mut McapSink, t: &str| s.add_channel(t, granlog::schema::schema_name(t).unwrap()).unwrap();
    let (cp, cd, ci, cs, cw) = (ch(&mut sink, "/pressure"), ch(&mut sink, "/density"), ch(&mut sink, "/interface"), ch(&mut sink, "/stats"), ch(&mut sink, "/wall"));
    let cpart = ch(&mut sink, "/particles");
    let mut rng = Normal::new(42);
    let fine_e: Vec<f64> = (0..=460).map(|k| k as f64 * D).collect();
    let coarse_e: Vec<f64> = (0..=92).map(|k| k as f64 * 5.0 * D).collect();
    let mut buf = Vec::new();
    let mut put = |s: &mut McapSink, c: u16, t: f64, m: &dyn Fn(&mut Vec<u8>)| {
        buf.clear();
        m(&mut buf);
        s.write(c, 0, (t * 1e9) as u64, &buf).unwrap();
    };
    let windows = (seconds * 60.0) as usize;
    let mut part = v1::Particles::default();
    for w in 1..=windows {
        let t = w as f64 / 60.0;
        for k in 0..16 {
            let tw = t - 1.0 / 60.0 + (k + 1) as f64 / 960.0;
            let msg = v1::Wall { time_s: tw, phase_rad: rng.sample(), plate_z_m: rng.sample() * 1e-3, plate_velocity_m_per_s: rng.sample(), bottom_z_m: 0.0, top_z_m: lz };
            put(&mut sink, cw, tw, &|b| msg.encode(b).unwrap());
        }
        let x0 = 230.0 * D + 5.0 * D * rng.sample();
        let noisy = |n: usize, base: &dyn Fn(usize) -> f64, r: &mut Normal| -> Vec<f64> { (0..n).map(|k| base(k) * (1.0 + 0.05 * r.sample())).collect() };
        let phi_at = |x: f64| 0.11 - 0.09 * ((x - x0) / (4.0 * D)).tanh();
        let pb = noisy(92, &|_| 12.0, &mut rng);
        let pr = v1::Pressure {
            time_s: t,
            window_s: 1.0 / 60.0,
            p_pa: 12.0,
            bin_edges_m: coarse_e.clone(),
            pxx_pa: noisy(92, &|_| 12.0, &mut rng),
            pyy_pa: noisy(92, &|_| 12.0, &mut rng),
            pzz_pa: noisy(92, &|_| 20.0, &mut rng),
            p_bin_pa: pb,
            pxx_kinetic_pa: noisy(92, &|_| 10.0, &mut rng),
            whole_cell: Some(Default::default()),
            whole_cell_kinetic: Some(Default::default()),
            whole_cell_contact: Some(Default::default()),
            bin_centers_m: Vec::new(),
        };
        put(&mut sink, cp, t, &|b| pr.encode(b).unwrap());
        let de = v1::Density {
            time_s: t,
            window_s: 1.0 / 60.0,
            fine: Some(v1::Profile { bin_edges_m: fine_e.clone(), phi: noisy(460, &|k| phi_at((k as f64 + 0.5) * D), &mut rng), ..Default::default() }),
            coarse: Some(v1::Profile { bin_edges_m: coarse_e.clone(), phi: noisy(92, &|k| phi_at((k as f64 + 0.5) * 5.0 * D), &mut rng), ..Default::default() }),
        };
        put(&mut sink, cd, t, &|b| de.encode(b).unwrap());
        let it = v1::Interface { time_s: t, position_m: vec![x0], threshold_phi: 0.11, phi_liquid: 0.2, phi_gas: 0.02, width_m: 4.0 * D, center_m: x0, liquid_at_low_x: true, fit_converged: true, ..Default::default() };
        put(&mut sink, ci, t, &|b| it.encode(b).unwrap());
        let st = v1::Stats { time_s: t, temperature_j: 1e-8 * (1.0 + 0.1 * rng.sample()), ..Default::default() };
        put(&mut sink, cs, t, &|b| st.encode(b).unwrap());
        if particles && w % 6 == 0 {
            part.time_s = t;
            for a in [&mut part.x_m, &mut part.y_m, &mut part.z_m, &mut part.vx_m_per_s, &mut part.vy_m_per_s, &mut part.vz_m_per_s] {
                a.clear();
                a.extend((0..n).map(|_| rng.sample() * 1e-3));
            }
            put(&mut sink, cpart, t, &|b| part.encode(b).unwrap());
        }
    }
    sink.finish().unwrap();
}

fn best_of(n: usize, mut f: impl FnMut()) -> f64 {
    (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let seconds: f64 = std::env::var("GRANLOG_BENCH_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(6.0);
    let tmp = tempfile::tempdir().unwrap();
    // GRANLOG_BENCH_DIR keeps the generated logs (for profiling).
    let dir_path = std::env::var("GRANLOG_BENCH_DIR").map(std::path::PathBuf::from).unwrap_or_else(|_| tmp.path().to_path_buf());
    println!("{:<14} {:<26} {:>10} {:>10} {:>10}", "log", "pass", "MB", "s", "MB/s");
    for (name, particles, secs) in [("long-cell", true, seconds), ("windows-only", false, seconds * 8.0)] {
        let path = dir_path.join(format!("{name}.mcap"));
        write(&path, secs, particles);
        let mb = std::fs::metadata(&path).unwrap().len() as f64 / 1e6;
        let opts = LongOptions { skip: Some(0.0), ..LongOptions::default() };
        let passes: Vec<Pass> = vec![
            ("raw MCAP (LogReader)", Box::new(|| {
                let mut r = LogReader::open(&path).unwrap();
                let mut n = 0u64;
                r.read(|m| {
                    n += m.data.len() as u64;
                    Ok(())
                })
                .unwrap();
                std::hint::black_box(n);
            })),
            ("typed decode, all topics", Box::new(|| {
                let n = Log::open(&path).unwrap().try_fold(0usize, |n, m| m.map(|_| n + 1)).unwrap();
                std::hint::black_box(n);
            })),
            ("long-cell pass (read_long)", Box::new(|| {
                std::hint::black_box(read_long(&path, &opts).unwrap().windows.len());
            })),
            ("eos pass (read_run)", Box::new(|| {
                std::hint::black_box(read_run(&path, Some(0.0)).unwrap().p_pa.len());
            })),
        ];
        for (pass, f) in passes {
            let s = best_of(3, &f);
            println!("{name:<14} {pass:<26} {mb:>10.1} {s:>10.3} {:>10.0}", mb / s);
        }
    }
}
