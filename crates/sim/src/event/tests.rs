use super::cells::Cells;

fn cells(size_d: [f64; 3], boundaries: [&str; 3]) -> Cells {
    let sets: Vec<String> = vec![
        format!("cell.size_d=[{},{},{}]", size_d[0], size_d[1], size_d[2]),
        format!("cell.boundary_x={}", boundaries[0]),
        format!("cell.boundary_y={}", boundaries[1]),
        format!("cell.boundary_z={}", boundaries[2]),
        "particles.count=10".into(),
    ];
    let cfg = crate::config::resolve(crate::config::load(Some("small-cell"), None, &sets).unwrap()).unwrap();
    Cells::new(&cfg)
}

/// After a move, the new block is the old block (less what fell behind)
/// plus the new layer: no cell that became adjacent is missed.
#[test]
fn new_layers_complete_the_block_after_every_move() {
    for (size, b) in [([20.0, 20.0, 16.4], ["periodic", "periodic", "plates"]), ([3.0, 4.0, 16.4], ["periodic", "walls", "plates"])] {
        let c = cells(size, b);
        let (mut old, mut new, mut layer) = (Vec::new(), Vec::new(), Vec::new());
        for from in [[0, 0, 0], [1, 2, 3], [c.n[0] - 1, c.n[1] - 1, c.n[2] - 1]] {
            for a in 0..3 {
                for dir in [-1, 1] {
                    let mut o = [0; 3];
                    o[a] = dir;
                    let Some(to) = c.offset(from, o) else { continue };
                    c.block(from, &mut old);
                    c.block(to, &mut new);
                    c.new_layer(to, a, dir, &mut layer);
                    for k in &new {
                        assert!(old.contains(k) || layer.contains(k), "{size:?} {from:?} -> {to:?}: cell {k} missed");
                    }
                    assert!(layer.iter().all(|k| new.contains(k) && !old.contains(k)));
                }
            }
        }
    }
}
