//! EOS point errors with known truth: the per-run error of a correlated
//! series (coverage on AR(1) series of known τ), the rule P_err =
//! max(seed error, block error) on synthetic small-cell logs, and the
//! refusal to pool the same run twice.

use granlog::analysis::eos::{pool, read_run};
use granlog::math::numeric::Normal;
use granlog::analysis::runs::{check_distinct, run_error};
use granlog::math::stats::{block_error, mean, std_error};
use granlog::schema::v1;
use prost::Message;
use std::path::Path;
use std::process::Command;

mod common;
use common::synthetic::{D, RunMeta, Start, WINDOW, ar1_path, create_log};

/// x_0 … x_{n−1}, starting from the stationary distribution so no transient
/// biases the mean (x_n is drawn too, and dropped).
fn ar1(n: usize, a: f64, rng: &mut Normal) -> Vec<f64> {
    let mut x = ar1_path(n, a, Start::Stationary, rng);
    x.truncate(n);
    x
}

/// AR(1) with a = 0.8: τ_int = ½ (1 + a)/(1 − a) = 4.5 samples. Over many
/// independent series of known mean 0, |mean| ≤ err must hold about 68% of
/// the time (and ≤ 2 err about 95%); the naive error covers far less.
#[test]
fn run_error_covers_the_true_mean_of_ar1_series() {
    let mut rng = Normal::new(2024);
    let (reps, n, a) = (1000, 1024, 0.8);
    let (mut c1, mut c2, mut naive, mut fp_all) = (0, 0, 0, 0);
    let mut taus = Vec::new();
    for _ in 0..reps {
        let x = ar1(n, a, &mut rng);
        let m = mean(&x).abs();
        let e = run_error(&x);
        taus.push(e.tau);
        c1 += (m <= e.err) as usize;
        c2 += (m <= 2.0 * e.err) as usize;
        naive += (m <= std_error(&x)) as usize;
        fp_all += (m <= block_error(&x)) as usize;
    }
    let tau = mean(&taus);
    eprintln!(
        "AR(1) a = {a}, n = {n}, {reps} series: mean tau {tau:.2} (true 4.5); 1-sigma coverage {c1}, 2-sigma {c2}, \
         naive {naive}, unrestricted FP {fp_all}"
    );
    assert!((tau - 4.5).abs() < 0.6, "tau {tau}");
    // Binomial s.d. at p = 0.683, n = 1000 is 15: allow ±4.5 s.d. plus the estimator's own small bias.
    assert!((620..=750).contains(&c1), "1-sigma coverage {c1}/1000");
    assert!((910..=985).contains(&c2), "2-sigma coverage {c2}/1000");
    assert!(naive < 450, "the naive error should under-cover, got {naive}");
}

/// A small cell with bulk pressures `p` alone.
fn write_small(path: &Path, phi: f64, seed: u64, p: &[f64]) {
    let meta =
        RunMeta { box_m: [20.0 * D, 20.0 * D, 16.4 * D], phi_mean: phi, seed, boundaries: "periodic,periodic,plates", placement: "random", settings: true };
    let mut sink = create_log(path, &meta);
    let cp = sink.add_channel("/pressure", "granlog.v1.Pressure").unwrap();
    let mut buf = Vec::new();
    for (k, &pk) in p.iter().enumerate() {
        let t = (k + 1) as f64 * WINDOW;
        buf.clear();
        v1::Pressure { time_s: t, window_s: WINDOW, p_pa: pk, ..Default::default() }.encode(&mut buf).unwrap();
        sink.write(cp, 0, (t * 1e9).round() as u64, &buf).unwrap();
    }
    sink.finish().unwrap();
}

fn series(seed: u64, offset: f64) -> Vec<f64> {
    let mut rng = Normal::new(seed);
    ar1(512, 0.8, &mut rng).into_iter().map(|x| 10.0 + offset + 0.1 * x).collect()
}

#[test]
fn eos_error_is_the_larger_of_seed_and_block_errors() {
    let dir = tempfile::tempdir().unwrap();
    // Two seeds whose means agree closely (the seed error is small), and
    // two that disagree by far more than their block errors.
    let close = [dir.path().join("a1.mcap"), dir.path().join("a2.mcap")];
    write_small(&close[0], 0.05, 1, &series(1, 0.0));
    write_small(&close[1], 0.05, 2, &series(2, 0.0));
    let far = [dir.path().join("b1.mcap"), dir.path().join("b2.mcap")];
    write_small(&far[0], 0.1, 1, &series(3, 0.0));
    write_small(&far[1], 0.1, 2, &series(4, 1.0));
    let single = dir.path().join("c.mcap");
    write_small(&single, 0.15, 1, &series(5, 0.0));
    let mut paths: Vec<_> = close.iter().chain(&far).cloned().collect();
    paths.push(single.clone());
    check_distinct(&paths).unwrap();
    let runs: Vec<_> = paths.iter().map(|p| read_run(p, Some(0.0)).unwrap()).collect();
    let pts = pool(&runs, 1e-6);
    assert_eq!(pts.len(), 3);
    for (pt, g) in pts.iter().zip([vec![4usize], vec![2, 3], vec![0, 1]]) {
        let means: Vec<f64> = g.iter().map(|&i| runs[i].mean_p()).collect();
        let sig: Vec<f64> = g.iter().map(|&i| run_error(&runs[i].p_pa).err).collect();
        let blocks = sig.iter().map(|s| s * s).sum::<f64>().sqrt() / g.len() as f64;
        assert!((pt.p_err_blocks - blocks).abs() < 1e-12 * blocks, "{pt:?}");
        assert!(pt.p_err_blocks > 0.0 && pt.tau_windows > 2.0, "{pt:?}");
        if g.len() == 1 {
            assert!(pt.p_err_seeds.is_nan());
            assert_eq!(pt.p_err, pt.p_err_blocks, "one run gets its block error");
        } else {
            assert!((pt.p_err_seeds - std_error(&means)).abs() < 1e-12);
            assert_eq!(pt.p_err, pt.p_err_seeds.max(pt.p_err_blocks));
        }
    }
    // φ = 0.1: seeds 1.0 Pa apart, each run's error ~ 0.1·sqrt(9/512) ≈ 0.013 Pa.
    let far_pt = pts.iter().find(|p| (p.phi - 0.1).abs() < 1e-9).unwrap();
    assert!(far_pt.p_err == far_pt.p_err_seeds && far_pt.p_err > 0.3, "{far_pt:?}");

    // The CSV keeps the contract columns first and adds the new ones at the end.
    let csv = dir.path().join("eos.csv");
    let mut args = vec!["analyze".to_string(), "eos".into(), "--skip".into(), "0".into(), "--output".into(), csv.display().to_string()];
    args.extend(paths.iter().map(|p| p.display().to_string()));
    let o = Command::new(common::bin()).args(&args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().next().unwrap(), "v,phi,p_pa,p_err_pa,temperature_j,n_runs,periods,p_err_seeds_pa,p_err_blocks_pa,tau_windows");
}

fn granlog_fails(args: &[String], want: &[&str]) {
    let o = Command::new(common::bin()).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    for w in want {
        assert!(err.contains(w), "stderr lacks {w:?}: {err}");
    }
}

#[test]
fn the_same_run_twice_is_refused_by_every_pooling_analyzer() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.mcap");
    let b = dir.path().join("b_same_seed.mcap");
    let c = dir.path().join("c_other_seed.mcap");
    // b: same configuration and seed as a, different samples (e.g. a
    // shorter rerun): the same trajectory, so it must not count as a second seed.
    write_small(&a, 0.05, 7, &series(1, 0.0));
    write_small(&b, 0.05, 7, &series(2, 0.0)[..300]);
    write_small(&c, 0.05, 8, &series(3, 0.0));
    let s = |p: &Path| p.display().to_string();
    assert!(check_distinct(&[a.clone(), c.clone()]).is_ok());
    let e = check_distinct(&[a.clone(), c.clone(), b.clone()]).unwrap_err().to_string();
    assert!(e.contains("a.mcap") && e.contains("b_same_seed.mcap") && e.contains("seed (7)"), "{e}");
    let dotted = dir.path().join(".").join("a.mcap");
    let e = check_distinct(&[a.clone(), dotted]).unwrap_err().to_string();
    assert!(e.contains("same file"), "{e}");
    let copy = dir.path().join("copy.mcap");
    std::fs::copy(&a, &copy).unwrap();
    let e = check_distinct(&[a.clone(), copy.clone()]).unwrap_err().to_string();
    assert!(e.contains("identical contents"), "{e}");
    let out = s(&dir.path().join("eos.csv"));
    for sub in [vec!["eos", "--output", &out], vec!["sizes"], vec!["coexistence"], vec!["lever"], vec!["compare", &out]] {
        let mut args: Vec<String> = vec!["analyze".into()];
        args.extend(sub.iter().map(|x| x.to_string()));
        args.extend([s(&a), s(&c), s(&b)]);
        granlog_fails(&args, &["a.mcap", "b_same_seed.mcap", "same configuration and seed"]);
    }
    assert!(!dir.path().join("eos.csv").exists());
}
