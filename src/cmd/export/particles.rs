//! Particle snapshots as LAMMPS text dumps and extended XYZ, one frame per
//! /particles snapshot, streamed (one snapshot in memory at a time).
//! Numbers are written in the shortest form that reads back to the same
//! f64, so a reader gets the log's values exactly.

use super::Format;
use granlog::replay::RunMeta;
use granlog::replay::columns::plates_at;
use granlog::replay::typed::Log;
use granlog::schema::atomic::AtomicFile;
use granlog::schema::v1::Particles;
use std::io::Write;
use std::path::Path;

/// The box of a frame: [lo, hi] along x, y, z. Along z a cell with plates
/// is bounded by the plates' inner surfaces at the snapshot's time.
fn frame_box(meta: &RunMeta, t_s: f64) -> [[f64; 2]; 3] {
    let l = meta.box_m;
    let z = plates_at(meta, t_s).map_or([0.0, l[2]], |(b, t)| [b, t]);
    [[0.0, l[0]], [0.0, l[1]], z]
}

fn periodic(meta: &RunMeta) -> [bool; 3] {
    meta.boundaries.map(|b| b == granlog::schema::meta::Boundary::Periodic)
}

/// `dump custom` text: `ITEM: TIME` (LAMMPS's `dump_modify time yes`),
/// bounds pp for periodic axes and ff for walls and plates; ids are the
/// particle index + 1 (LAMMPS counts from 1).
fn lammps_frame(w: &mut impl Write, meta: &RunMeta, p: &Particles) -> std::io::Result<()> {
    let n = p.x_m.len();
    let b = frame_box(meta, p.time_s);
    let per = periodic(meta).map(|q| if q { "pp" } else { "ff" });
    writeln!(w, "ITEM: TIMESTEP\n{}\nITEM: TIME\n{:e}\nITEM: NUMBER OF ATOMS\n{n}", p.step, p.time_s)?;
    writeln!(w, "ITEM: BOX BOUNDS {} {} {}", per[0], per[1], per[2])?;
    for [lo, hi] in b {
        writeln!(w, "{lo:e} {hi:e}")?;
    }
    writeln!(w, "ITEM: ATOMS id type x y z vx vy vz radius")?;
    let r = 0.5 * meta.diameter_m;
    for i in 0..n {
        writeln!(
            w,
            "{} 1 {:e} {:e} {:e} {:e} {:e} {:e} {r:e}",
            i + 1,
            p.x_m[i],
            p.y_m[i],
            p.z_m[i],
            p.vx_m_per_s[i],
            p.vy_m_per_s[i],
            p.vz_m_per_s[i]
        )?;
    }
    Ok(())
}

/// Extended XYZ (the ASE/OVITO convention): Lattice and Origin give the
/// frame's box, pbc its periodic axes; species X (ASE's dummy atom), ids
/// are the particle index. Units are the log's (SI), said in `units`.
fn extxyz_frame(w: &mut impl Write, meta: &RunMeta, p: &Particles) -> std::io::Result<()> {
    let n = p.x_m.len();
    let b = frame_box(meta, p.time_s);
    let l = b.map(|[lo, hi]| hi - lo);
    let pbc = periodic(meta).map(|q| if q { "T" } else { "F" });
    writeln!(w, "{n}")?;
    write!(
        w,
        "Lattice=\"{:e} 0 0 0 {:e} 0 0 0 {:e}\" Origin=\"{:e} {:e} {:e}\" pbc=\"{} {} {}\" ",
        l[0], l[1], l[2], b[0][0], b[1][0], b[2][0], pbc[0], pbc[1], pbc[2]
    )?;
    write!(w, "Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:id:I:1 Time={:e} step={} ", p.time_s, p.step)?;
    if let Some((bottom, top)) = plates_at(meta, p.time_s) {
        write!(w, "bottom_z_m={bottom:e} top_z_m={top:e} ")?;
    }
    writeln!(w, "units=\"SI: m, m/s, s\"")?;
    let r = 0.5 * meta.diameter_m;
    for i in 0..n {
        writeln!(
            w,
            "X {:e} {:e} {:e} {:e} {:e} {:e} {r:e} {i}",
            p.x_m[i], p.y_m[i], p.z_m[i], p.vx_m_per_s[i], p.vy_m_per_s[i], p.vz_m_per_s[i]
        )?;
    }
    Ok(())
}

/// Writes every /particles snapshot of `input` to `out`; the snapshot count.
pub fn write(input: &Path, meta: &RunMeta, format: Format, out: &Path, force: bool) -> anyhow::Result<usize> {
    let (guard, file) = AtomicFile::create(out, force)?;
    let mut w = std::io::BufWriter::new(&file);
    let mut frames = 0;
    for item in Log::open(input)?.stream::<Particles>() {
        let (_, p) = item?;
        let n = p.x_m.len();
        if [&p.y_m, &p.z_m, &p.vx_m_per_s, &p.vy_m_per_s, &p.vz_m_per_s].iter().any(|a| a.len() != n) {
            anyhow::bail!(granlog::Error::BadLog { path: input.to_path_buf(), message: format!("/particles at t = {} s: arrays of different lengths", p.time_s) });
        }
        match format {
            Format::LammpsDump => lammps_frame(&mut w, meta, &p),
            _ => extxyz_frame(&mut w, meta, &p),
        }
        .map_err(|e| granlog::Error::io(out, e))?;
        frames += 1;
    }
    if frames == 0 {
        anyhow::bail!(granlog::Error::Analysis(format!("{}: no /particles snapshot to export", input.display())));
    }
    w.flush().map_err(|e| granlog::Error::io(out, e))?;
    drop(w);
    guard.commit(file)?;
    Ok(frames)
}
