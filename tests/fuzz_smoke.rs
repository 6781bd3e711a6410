//! Bounded mutation fuzzing on stable Rust, run by `cargo test`: real logs,
//! checkpoints and configs, mutated at random (bit flips, hostile length
//! fields, truncation, splices), through the same harnesses as the
//! cargo-fuzz targets in fuzz/ (granlog::fuzzing). Any panic fails the test,
//! and a counting allocator fails it if one input makes the harness hold
//! more than 256 MiB at once (the reader's own bound is 32 MiB of
//! decompressed chunk for a small file, see replay::reader::record_limit).
//!
//! GRANLOG_FUZZ_SECONDS (default 2) bounds the time per target.
//! GRANLOG_WRITE_FUZZ_SEEDS=DIR writes the seed corpus for cargo-fuzz.

mod common;
use common::reliability::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::{Duration, Instant};

struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is passed to System, which upholds GlobalAlloc;
// the counters only add and subtract sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        // SAFETY: GlobalAlloc's contract, passed on unchanged to System.
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Relaxed) + l.size();
            PEAK.fetch_max(now, Relaxed);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        // SAFETY: as in alloc.
        let p = unsafe { System.alloc_zeroed(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Relaxed) + l.size();
            PEAK.fetch_max(now, Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: as in alloc: p came from System with layout l.
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        // SAFETY: as in dealloc.
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() {
            if new >= l.size() {
                let now = LIVE.fetch_add(new - l.size(), Relaxed) + new - l.size();
                PEAK.fetch_max(now, Relaxed);
            } else {
                LIVE.fetch_sub(l.size() - new, Relaxed);
            }
        }
        q
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const MAX_PER_INPUT: usize = 256 << 20;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        // splitmix64
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.next() % n as u64) as usize }
    }
}

/// Lengths and sizes a hostile file would put in a length field.
const EVIL: [u64; 8] = [0, 1, 8, 0xffff, 0xffff_ffff, 1 << 32, 1 << 40, u64::MAX];

fn mutate(rng: &mut Rng, seeds: &[Vec<u8>], text: bool) -> Vec<u8> {
    let mut b = seeds[rng.below(seeds.len())].clone();
    for _ in 0..1 + rng.below(4) {
        let n = b.len();
        match rng.below(if text { 5 } else { 7 }) {
            0 if n > 0 => {
                let i = rng.below(n);
                b[i] ^= 1 << rng.below(8);
            }
            1 if n > 0 => b.truncate(rng.below(n)),
            2 => {
                let i = rng.below(n + 1);
                let k = 1 + rng.below(16);
                let bytes: Vec<u8> =
                    (0..k).map(|_| if text { b"=[]\".,0123456789e-ainf \n"[rng.below(24)] } else { rng.next() as u8 }).collect();
                b.splice(i..i, bytes);
            }
            3 if n > 2 => {
                let (i, j) = (rng.below(n), rng.below(n));
                let (lo, hi) = (i.min(j), i.max(j).min(i.min(j) + 4096));
                let piece = b[lo..hi].to_vec();
                let at = rng.below(b.len() + 1);
                b.splice(at..at, piece);
            }
            4 => {
                let other = &seeds[rng.below(seeds.len())];
                if !other.is_empty() {
                    let cut = rng.below(b.len() + 1);
                    let from = rng.below(other.len());
                    b.truncate(cut);
                    b.extend_from_slice(&other[from..]);
                }
            }
            5 if n >= 8 => {
                let i = rng.below(n - 7);
                b[i..i + 8].copy_from_slice(&EVIL[rng.below(EVIL.len())].to_le_bytes());
            }
            6 if n >= 4 => {
                let i = rng.below(n - 3);
                b[i..i + 4].copy_from_slice(&(EVIL[rng.below(EVIL.len())] as u32).to_le_bytes());
            }
            _ => {}
        }
    }
    b
}

struct Seeds {
    logs: Vec<Vec<u8>>,
    analyzer_logs: Vec<Vec<u8>>,
    eos: Vec<Vec<u8>>,
    checkpoints: Vec<Vec<u8>>,
    configs: Vec<Vec<u8>>,
}

fn seeds(dir: &Path) -> Seeds {
    let p = |n: &str| dir.join(n).display().to_string();
    let run = |args: &[&str]| {
        let o = granlog(args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run(&["run", "--preset", "pair", "--output", &p("pair.mcap"), "--quiet"]);
    let quiet_small: Vec<&str> =
        SMALL.iter().copied().chain(["--set", "sampling.snapshot_interval_s=0", "--set", "sampling.window_s=0.001"]).collect();
    let (small_path, ckpt_path) = (p("small.mcap"), p("c.ckpt"));
    let mut a = vec!["run"];
    a.extend(&quiet_small);
    a.extend(["--duration", "0.005", "--output", &small_path, "--checkpoint-every", "0.004", "--checkpoint", &ckpt_path]);
    run(&a);
    let small = std::fs::read(p("small.mcap")).unwrap();
    std::fs::write(p("killed.mcap"), &small[..small.len() * 3 / 5]).unwrap();
    run(&["recover", &p("killed.mcap"), &p("recovered.mcap")]);
    let logs = ["pair.mcap", "small.mcap", "killed.mcap", "recovered.mcap"].map(|f| std::fs::read(p(f)).unwrap()).to_vec();
    // A tiny long cell (end walls, slab start) for the long-cell analyzer.
    let long_path = p("long.mcap");
    run(&[
        "run", "--preset", "long-cell", "--set", "cell.size_d=[40,5,16.4]", "--set", "contact.contact_time_s=1e-4",
        "--set", "init.placement=slab", "--set", "sampling.snapshot_interval_s=0", "--set", "sampling.wall_interval_s=0",
        "--duration", "0.1", "--output", &long_path, "--quiet",
    ]);
    let mut analyzer_logs = vec![std::fs::read(&long_path).unwrap()];
    analyzer_logs.extend(logs[..2].iter().cloned());
    // Van der Waals isotherms below and above the critical point, as (v..., P...).
    let eos = [0.85f64, 0.95, 1.1]
        .iter()
        .map(|&t| {
            let v: Vec<f64> = (0..24).map(|i| 0.5 + 0.2 * i as f64).collect();
            let p: Vec<f64> = v.iter().map(|&v| 8.0 * t / (3.0 * v - 1.0) - 3.0 / (v * v)).collect();
            v.iter().chain(&p).flat_map(|x| x.to_le_bytes()).collect()
        })
        .collect();
    let checkpoints = vec![std::fs::read(p("c.ckpt")).unwrap()];
    let mut configs = Vec::new();
    for sub in ["good", "bad"] {
        let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/config").join(sub);
        let mut files: Vec<_> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        configs.extend(files.iter().map(|f| std::fs::read(f).unwrap()));
    }
    configs.push(b"preset = \"pair\"\n#set contact.restitution=0.9\n#set cell.size_d=[20,20,20]\n".to_vec());
    Seeds { logs, analyzer_logs, eos, checkpoints, configs }
}

fn write_seeds(s: &Seeds, root: &Path) {
    for (target, set) in [
        ("log_reader", &s.logs),
        ("info", &s.logs),
        ("checkpoint", &s.checkpoints),
        ("config", &s.configs),
        ("analyzers", &s.analyzer_logs),
        ("maxwell", &s.eos),
    ] {
        let d = root.join(target);
        std::fs::create_dir_all(&d).unwrap();
        for (i, b) in set.iter().enumerate() {
            std::fs::write(d.join(format!("seed-{i:02}")), b).unwrap();
        }
    }
}

fn fuzz(name: &str, seeds: &[Vec<u8>], text: bool, budget: Duration, rng: &mut Rng, f: fn(&[u8])) -> u64 {
    for s in seeds {
        f(s);
    }
    let start = Instant::now();
    let mut execs = 0u64;
    while start.elapsed() < budget {
        let input = mutate(rng, seeds, text);
        let base = LIVE.load(Relaxed);
        PEAK.store(base, Relaxed);
        let r = std::panic::catch_unwind(|| f(&input));
        let held = PEAK.load(Relaxed).saturating_sub(base);
        if r.is_err() || held > MAX_PER_INPUT {
            let keep = std::env::temp_dir().join(format!("granlog-fuzz-{name}-crash"));
            std::fs::write(&keep, &input).unwrap();
            panic!(
                "{name}: input {} ({} bytes, kept in {}) {}",
                execs,
                input.len(),
                keep.display(),
                if r.is_err() { "panicked".to_string() } else { format!("held {} MiB at once", held >> 20) }
            );
        }
        execs += 1;
    }
    eprintln!("fuzz_smoke {name}: {execs} inputs in {:.1} s, no panic, no input held > {} MiB", budget.as_secs_f64(), MAX_PER_INPUT >> 20);
    execs
}

#[test]
fn mutated_inputs_never_panic_or_blow_up_memory() {
    let dir = tempfile::tempdir().unwrap();
    let s = seeds(dir.path());
    if let Ok(root) = std::env::var("GRANLOG_WRITE_FUZZ_SEEDS") {
        write_seeds(&s, Path::new(&root));
    }
    let secs: f64 = std::env::var("GRANLOG_FUZZ_SECONDS").ok().and_then(|v| v.parse().ok()).unwrap_or(2.0);
    let budget = Duration::from_secs_f64(secs);
    let mut rng = Rng(std::env::var("GRANLOG_FUZZ_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(1));
    let n = fuzz("log_reader", &s.logs, false, budget, &mut rng, granlog::fuzzing::log_reader)
        + fuzz("info", &s.logs, false, budget / 2, &mut rng, granlog::fuzzing::info)
        + fuzz("checkpoint", &s.checkpoints, false, budget / 2, &mut rng, granlog::fuzzing::checkpoint)
        + fuzz("config", &s.configs, true, budget, &mut rng, granlog::fuzzing::config)
        + fuzz("analyzers", &s.analyzer_logs, false, budget, &mut rng, granlog::fuzzing::analyzers)
        + fuzz("maxwell", &s.eos, false, budget / 2, &mut rng, granlog::fuzzing::maxwell);
    assert!(n > 100, "only {n} inputs tried");
}
