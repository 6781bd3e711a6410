//! Batched stepping (`Simulation::advance_with`, where each force pass but
//! the last also runs the next step's kick and drift) gives the same bits
//! as stepping one step at a time, on one thread and on a team of two, and
//! an early stop still leaves a whole step.

use granlog_sim::config;
use granlog_sim::step::Simulation;
use std::ops::ControlFlow;

fn sim(preset: &str, sets: &[&str]) -> Simulation {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Simulation::new(config::resolve(config::load(Some(preset), None, &sets).unwrap()).unwrap()).unwrap()
}

fn assert_same_particles(a: &Simulation, b: &Simulation, what: &str) {
    let (p, q) = (&a.state.particles, &b.state.particles);
    assert_eq!(a.state.step, b.state.step, "{what}: step");
    assert_eq!(p.id, q.id, "{what}: storage order");
    for (name, u, v) in [
        ("x", &p.x, &q.x),
        ("y", &p.y, &q.y),
        ("z", &p.z, &q.z),
        ("vx", &p.vx, &q.vx),
        ("vy", &p.vy, &q.vy),
        ("vz", &p.vz, &q.vz),
        ("fx", &p.fx, &q.fx),
        ("fy", &p.fy, &q.fy),
        ("fz", &p.fz, &q.fz),
    ] {
        let same = u.iter().zip(v.iter()).all(|(s, t)| s.to_bits() == t.to_bits());
        assert!(same, "{what}: {name} differs");
    }
    assert_eq!(a.state.injected_j.to_bits(), b.state.injected_j.to_bits(), "{what}: injected energy");
    assert_eq!(a.state.dissipated_j.to_bits(), b.state.dissipated_j.to_bits(), "{what}: dissipated energy");
    assert_eq!(a.state.neighbour_rebuilds, b.state.neighbour_rebuilds, "{what}: rebuilds");
}

/// Soft contacts and a dense gas so that a few hundred steps hold many
/// contacts, plate hits and list rebuilds inside the batches.
const WALLED: &[&str] = &["contact.contact_time_s=1e-4", "particles.volume_fraction=0.2", "run.duration_s=1"];

#[test]
fn batches_give_the_bits_of_single_steps() {
    for (preset, sets, steps) in [("small-cell", WALLED, 600), ("cooling", &["run.duration_s=1"][..], 3000)] {
        let mut one = sim(preset, sets);
        let mut batched = sim(preset, sets);
        for _ in 0..steps {
            one.step();
        }
        // Uneven batches, as the run loop makes between observations.
        let mut left = steps;
        for b in [1, 7, 250, 2, 3].iter().cycle() {
            let b = left.min(*b);
            batched.advance(b);
            left -= b;
            if left == 0 {
                break;
            }
        }
        assert!(one.state.neighbour_rebuilds > 5, "{preset}: only {} rebuilds", one.state.neighbour_rebuilds);
        assert_same_particles(&one, &batched, preset);
    }
}

#[test]
fn a_team_of_two_gives_the_bits_of_one_thread() {
    // Enough particles for the team to split the work (at least 8 chunks).
    let sets = ["contact.contact_time_s=1e-4", "particles.volume_fraction=0.2", "cell.size_d=[40.0, 20.0, 16.4]", "run.duration_s=1"];
    let with = |threads: &str| {
        let mut s: Vec<&str> = sets.to_vec();
        s.push(threads);
        sim("small-cell", &s)
    };
    let (mut one, mut two) = (with("run.threads=1"), with("run.threads=2"));
    assert!(one.state.particles.len() >= 8 * 512, "{} particles is too few for the team", one.state.particles.len());
    for b in [3, 100, 1, 200] {
        one.advance(b);
        two.advance(b);
    }
    assert!(one.state.neighbour_rebuilds > 2, "only {} rebuilds", one.state.neighbour_rebuilds);
    assert_same_particles(&one, &two, "threads 1 vs 2");
}

#[test]
fn an_early_stop_completes_the_begun_step() {
    let mut stopped = sim("small-cell", WALLED);
    let mut seen = Vec::new();
    let taken = stopped.advance_with(50, |r| {
        seen.push(r.step);
        if r.step == 20 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    });
    assert_eq!(seen, (1..=20).collect::<Vec<_>>(), "reports");
    // Step 20's force pass had begun step 21, which is completed.
    assert_eq!(taken, 21);
    let mut reference = sim("small-cell", WALLED);
    reference.advance(21);
    assert_same_particles(&stopped, &reference, "early stop");

    // A stop on the batch's last step takes no extra step.
    let mut last = sim("small-cell", WALLED);
    assert_eq!(last.advance_with(5, |r| if r.step == 5 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }), 5);
    assert_eq!(last.state.step, 5);
}
