//! The bad-input table (tests/fixtures/bad_inputs.toml) and the config
//! fixtures (tests/fixtures/config/{good,bad}/*.toml): every bad input gets
//! its expected exit code and an error naming the key or file and the fault,
//! never a panic, and a refused command writes nothing.

mod common;
use common::reliability::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

#[derive(serde::Deserialize, Debug)]
struct Table {
    case: Vec<Case>,
}

#[derive(serde::Deserialize, Debug)]
struct Case {
    section: String,
    name: String,
    args: Vec<String>,
    exit: i32,
    #[serde(default)]
    stderr: Vec<String>,
    #[serde(default)]
    stdout: Vec<String>,
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// Real files shared by all cases: made once.
struct Shared {
    _dir: tempfile::TempDir,
    log: PathBuf,
    killed: PathBuf,
    ckpt: PathBuf,
    files: BTreeMap<&'static str, PathBuf>,
}

fn small_run(out: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(bin());
    c.arg("run").args(SMALL).arg("--output").arg(out).args(extra);
    c
}

/// Offsets (opcode position) and lengths of the top-level records of an MCAP.
fn records(bytes: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let op = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if at + 9 + len > bytes.len() {
            break;
        }
        out.push((at, op, len));
        at += 9 + len;
    }
    out
}

const OP_HEADER: u8 = 0x01;
const OP_CHUNK: u8 = 0x06;

/// The body offset of the first chunk that holds messages (the first chunk
/// holds only schemas and channels).
fn message_chunk(bytes: &[u8]) -> (usize, usize) {
    let chunks: Vec<_> = records(bytes).into_iter().filter(|r| r.1 == OP_CHUNK).collect();
    let (at, _, len) = chunks[1];
    (at + 9, len)
}

fn mcap_file(path: &Path, schema: &str, encoding: &str, schema_data: &[u8], meta: Option<(&str, &str)>) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::Writer::new(f).unwrap();
    let sid = w.add_schema(schema, encoding, schema_data).unwrap();
    let cid = w.add_channel(sid, "/points", if encoding == "protobuf" { "protobuf" } else { "json" }, &BTreeMap::new()).unwrap();
    let header = mcap::records::MessageHeader { channel_id: cid, sequence: 1, log_time: 1, publish_time: 1 };
    w.write_to_known_channel(&header, b"{\"x\": 1}").unwrap();
    if let Some((k, v)) = meta {
        let mut m = BTreeMap::new();
        m.insert(k.to_string(), v.to_string());
        w.write_metadata(&mcap::records::Metadata { name: "run".into(), metadata: m }).unwrap();
    }
    w.finish().unwrap();
}

/// Makes every `{file:KIND}` of the table.
fn make_files(dir: &Path, log: &Path, ckpt: &Path, short: &Path) -> BTreeMap<&'static str, PathBuf> {
    let good = std::fs::read(log).unwrap();
    let ck = std::fs::read(ckpt).unwrap();
    let mut files = BTreeMap::new();
    let mut put = |kind: &'static str, bytes: Vec<u8>| {
        let p = dir.join(format!("{kind}.bin"));
        std::fs::write(&p, bytes).unwrap();
        files.insert(kind, p);
    };
    put("empty", Vec::new());
    put("copy", good.clone());
    put("text", b"time,x\n0,1\n".to_vec());
    put("tiny_csv", b"v,P\n".to_vec());
    put("eos_csv", b"v,p_pa,p_err_pa\n3,20,0.1\n4,17,0.1\n5,15,0.1\n6,14,0.1\n".to_vec());
    put("cut_in_header", good[..5].to_vec());
    let (body, len) = message_chunk(&good);
    put("cut_mid_file", good[..body + len / 2].to_vec());
    let mut b = good.clone();
    b[body + len - 10] ^= 0x5a;
    put("flipped_byte", b);
    let mut b = good.clone();
    // Chunk body: start time u64, end time u64, uncompressed size u64, ...
    b[body + 16..body + 24].copy_from_slice(&(1u64 << 40).to_le_bytes());
    put("chunk_bomb", b);
    // A metadata record claiming 2^50 bytes right after the header.
    let header = records(&good).into_iter().find(|r| r.1 == OP_HEADER).unwrap();
    let cut = header.0 + 9 + header.2;
    let mut b = good[..cut].to_vec();
    b.push(0x0c);
    b.extend_from_slice(&(1u64 << 50).to_le_bytes());
    b.extend_from_slice(&good[cut..]);
    put("huge_record", b);
    // A metadata record of 16 bytes whose name claims 4 GiB (mcap would
    // reserve the claimed length before reading).
    let mut b = good[..cut].to_vec();
    b.push(0x0c);
    b.extend_from_slice(&16u64.to_le_bytes());
    b.extend_from_slice(&0xffff_fff0u32.to_le_bytes());
    b.extend_from_slice(&[b'x'; 12]);
    b.extend_from_slice(&good[cut..]);
    put("string_bomb", b);
    // An attachment record with no room for its CRC (mcap would slice out of bounds).
    let mut body = Vec::new();
    body.extend_from_slice(&[0u8; 16]);
    for s in ["a", "b"] {
        body.extend_from_slice(&(s.len() as u32).to_le_bytes());
        body.extend_from_slice(s.as_bytes());
    }
    body.extend_from_slice(&0u64.to_le_bytes());
    let mut b = good[..cut].to_vec();
    b.push(0x09);
    b.extend_from_slice(&(body.len() as u64).to_le_bytes());
    b.extend_from_slice(&body);
    b.extend_from_slice(&good[cut..]);
    put("short_attachment", b);
    put("ckpt_empty", Vec::new());
    put("ckpt_truncated", ck[..ck.len() / 2].to_vec());
    let mut b = ck.clone();
    let mid = ck.len() / 2;
    b[mid] ^= 0x01;
    put("ckpt_flipped", b);
    let mut b = ck.clone();
    let at = granlog::checkpoint::MAGIC.len();
    b[at..at + 4].copy_from_slice(&99u32.to_le_bytes());
    put("ckpt_v99", b);
    files.insert("one_step", short.to_path_buf());
    for (kind, schema, enc, data, meta) in [
        ("foreign", "demo.Point", "jsonschema", &b"{\"type\": \"object\"}"[..], None),
        ("format_v2", "granlog.v1.Stats", "protobuf", granlog::schema::DESCRIPTOR_SET, Some(("format_version", "2"))),
        ("schema_v2", "granlog.v2.Stats", "protobuf", granlog::schema::DESCRIPTOR_SET, Some(("format_version", "2"))),
    ] {
        let p = dir.join(format!("{kind}.mcap"));
        mcap_file(&p, schema, enc, data, meta);
        files.insert(kind, p);
    }
    files
}

fn shared() -> &'static Shared {
    static S: OnceLock<Shared> = OnceLock::new();
    S.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("good.mcap");
        let o = small_run(&log, &["--duration", "0.02"]).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let ckpt = dir.path().join("good.ckpt");
        let run2 = dir.path().join("ck.mcap");
        let o = small_run(&run2, &["--duration", "0.02", "--checkpoint-every", "0.01", "--checkpoint", ckpt.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        // A real kill: wait until at least one chunk of messages is on disk.
        let killed = dir.path().join("killed.mcap");
        let mut child = small_run(&killed, &["--duration", "5", "--set", "sampling.flush_interval_s=0.05"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        loop {
            std::thread::sleep(Duration::from_millis(50));
            let n = std::fs::read(&killed).map(|b| records(&b).iter().filter(|r| r.1 == OP_CHUNK).count()).unwrap_or(0);
            if n >= 3 || start.elapsed() > Duration::from_secs(30) {
                break;
            }
        }
        child.kill().unwrap();
        child.wait().unwrap();
        // A finished log shorter than one sampling window (no /pressure).
        let short = dir.path().join("short.mcap");
        let o = small_run(&short, &["--duration", "0.002"]).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        let files = make_files(dir.path(), &log, &ckpt, &short);
        Shared { _dir: dir, log, killed, ckpt, files }
    })
}

fn substitute(arg: &str, tmp: &Path) -> String {
    let s = shared();
    let mut a = arg
        .replace("{tmp}", tmp.to_str().unwrap())
        .replace("{fixtures}", fixtures().to_str().unwrap())
        .replace("{log}", s.log.to_str().unwrap())
        .replace("{killed}", s.killed.to_str().unwrap())
        .replace("{ckpt}", s.ckpt.to_str().unwrap());
    while let Some(i) = a.find("{file:") {
        let j = a[i..].find('}').expect("closing brace") + i;
        let kind = &a[i + 6..j];
        let p = s.files.get(kind).unwrap_or_else(|| panic!("no file kind '{kind}' in make_files"));
        a = format!("{}{}{}", &a[..i], p.display(), &a[j + 1..]);
    }
    a
}

/// Runs one case; returns what went wrong, if anything.
fn check(args: &[String], exit: i32, want_err: &[String], want_out: &[String], tmp: &Path) -> Option<String> {
    let o = Command::new(bin()).args(args).stdin(Stdio::null()).output().unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let mut problems = Vec::new();
    if o.status.code() != Some(exit) {
        problems.push(format!("exit {:?}, expected {exit}", o.status.code()));
    }
    for f in want_err {
        if !err.contains(f.as_str()) {
            problems.push(format!("stderr lacks {f:?}"));
        }
    }
    for f in want_out {
        if !out.contains(f.as_str()) {
            problems.push(format!("stdout lacks {f:?}"));
        }
    }
    if err.contains("panicked") || err.contains("RUST_BACKTRACE") {
        problems.push("panicked".into());
    }
    if exit != 0 && tmp.join("out.mcap").exists() {
        problems.push("a refused command wrote {tmp}/out.mcap".into());
    }
    (!problems.is_empty()).then(|| format!("{}\n      stderr: {}", problems.join("; "), err.trim()))
}

#[test]
fn bad_input_table() {
    let text = std::fs::read_to_string(fixtures().join("bad_inputs.toml")).unwrap();
    let table: Table = toml::from_str(&text).expect("bad_inputs.toml parses");
    let known = ["config", "cli", "log-file", "checkpoint", "output", "sweep"];
    let mut failures = Vec::new();
    let mut per_section: BTreeMap<&str, usize> = BTreeMap::new();
    for c in &table.case {
        assert!(known.contains(&c.section.as_str()), "case '{}': unknown section {}", c.name, c.section);
        *per_section.entry(known.iter().find(|k| **k == c.section).unwrap()).or_default() += 1;
        let tmp = tempfile::tempdir().unwrap();
        let args: Vec<String> = c.args.iter().map(|a| substitute(a, tmp.path())).collect();
        if let Some(p) = check(&args, c.exit, &c.stderr, &c.stdout, tmp.path()) {
            failures.push(format!("[{}] {}: {p}", c.section, c.name));
        }
    }
    eprintln!("bad-input table: {} cases {per_section:?}", table.case.len());
    for s in known {
        assert!(per_section.get(s).copied().unwrap_or(0) > 0, "no case in section {s}");
    }
    assert!(failures.is_empty(), "{} of {} cases failed:\n  {}", failures.len(), table.case.len(), failures.join("\n  "));
}

/// `# expect-exit: N` and `# expect-error: TEXT` lines of a fixture.
fn expectations(text: &str) -> (Option<i32>, Vec<String>) {
    let mut exit = None;
    let mut errs = Vec::new();
    for l in text.lines() {
        if let Some(v) = l.strip_prefix("# expect-exit:") {
            exit = Some(v.trim().parse().expect("expect-exit number"));
        } else if let Some(v) = l.strip_prefix("# expect-error:") {
            errs.push(v.trim().to_string());
        }
    }
    (exit, errs)
}

fn toml_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

#[test]
fn bad_config_fixtures_are_refused_with_their_error() {
    let mut failures = Vec::new();
    let files = toml_files(&fixtures().join("config/bad"));
    assert!(files.len() >= 20);
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let (exit, errs) = expectations(&text);
        let exit = exit.unwrap_or_else(|| panic!("{} has no '# expect-exit:' line", f.display()));
        assert!(!errs.is_empty(), "{} has no '# expect-error:' line", f.display());
        let tmp = tempfile::tempdir().unwrap();
        let file = f.display().to_string();
        for args in [
            vec!["config".to_string(), "--config".into(), file.clone()],
            vec!["run".into(), "--config".into(), file.clone(), "--output".into(), tmp.path().join("out.mcap").display().to_string()],
        ] {
            if let Some(p) = check(&args, exit, &errs, &[], tmp.path()) {
                failures.push(format!("{} ({}): {p}", f.file_name().unwrap().to_string_lossy(), args[0]));
            }
        }
    }
    assert!(failures.is_empty(), "{} failures:\n  {}", failures.len(), failures.join("\n  "));
}

#[test]
fn good_config_fixtures_resolve_and_round_trip() {
    let files = toml_files(&fixtures().join("config/good"));
    assert!(files.len() >= 4);
    for f in &files {
        let o = granlog(&["config", "--config", f.to_str().unwrap()]);
        assert!(o.status.success(), "{}: {}", f.display(), stderr(&o));
        let tmp = tempfile::tempdir().unwrap();
        let printed = tmp.path().join("printed.toml");
        std::fs::write(&printed, &o.stdout).unwrap();
        let again = granlog(&["config", "--config", printed.to_str().unwrap()]);
        assert!(again.status.success(), "{}", stderr(&again));
        assert_eq!(o.stdout, again.stdout, "{}: printed config does not read back unchanged", f.display());
    }
}

/// `granlog ... | head`: a reader that goes away ends granlog quietly (by
/// SIGPIPE, as other command-line tools), not with a panic.
#[test]
#[cfg(target_os = "linux")]
fn a_closed_stdout_ends_granlog_without_a_panic() {
    let mut child = Command::new(bin()).args(["presets", "--json"]).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked") && o.status.code() != Some(101), "{:?}: {err}", o.status);
}
