//! A log's topics as named columns with units: one row per message for the
//! scalar fields, one row per window and bin for the profiles. The names
//! are the log's field names with `time_s` as `t_s` and the tensor
//! components spelled `p_<ab>_pa`; `granlog export` and the Python package
//! both take their columns from here, so a quantity has one name in both
//! (the list is in docs/python.md).

use super::typed::{Log, Message, RunMeta, Topic};
use crate::error::{Error, Result};
use crate::schema::v1;
use std::path::Path;

/// The values of one column.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    U64(Vec<u64>),
    Bool(Vec<bool>),
    /// A variable-length list per row (the interface crossings).
    ListF64(Vec<Vec<f64>>),
}

impl Values {
    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::U64(v) => v.len(),
            Values::Bool(v) => v.len(),
            Values::ListF64(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A named column; `unit` is SI ("" for dimensionless counts and flags).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: String,
    pub unit: &'static str,
    pub description: &'static str,
    pub values: Values,
}

/// Columns of equal length.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub columns: Vec<Column>,
}

impl Table {
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }
}

/// One f64 field of a message: column name, unit, description, getter.
type F64Field<T> = (&'static str, &'static str, &'static str, fn(&T) -> f64);

/// Which bins of a profile topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Bins {
    /// /pressure's 5 d bins, /density's 1 d bins.
    #[default]
    Fine,
    /// /density's 5 d bins (the pressure bins).
    Coarse,
}

/// The binned fields of a profile topic: `fields[k].1` holds
/// `windows × bins` values, window-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Profiles {
    pub topic: String,
    /// Window end times, s.
    pub t_s: Vec<f64>,
    pub window_s: Vec<f64>,
    /// Bin centres and edges, m (the same in every window of a run).
    pub x_m: Vec<f64>,
    pub x_edges_m: Vec<f64>,
    pub fields: Vec<(&'static str, &'static str, Vec<f64>)>,
}

/// The topics that have scalar columns, and the ones with profiles.
pub const SCALAR_TOPICS: [Topic; 4] = [Topic::Pressure, Topic::Stats, Topic::Wall, Topic::Interface];
pub const PROFILE_TOPICS: [Topic; 2] = [Topic::Pressure, Topic::Density];

/// The six components of one of the whole-cell tensors, as `<prefix>_<ab>_pa`.
macro_rules! tensor {
    ($field:ident, $xx:literal, $yy:literal, $zz:literal, $xy:literal, $xz:literal, $yz:literal) => {{
        let f: Vec<F64Field<v1::Pressure>> = vec![
            ($xx, "Pa", "", |p| p.$field.as_ref().map_or(f64::NAN, |t| t.xx_pa)),
            ($yy, "Pa", "", |p| p.$field.as_ref().map_or(f64::NAN, |t| t.yy_pa)),
            ($zz, "Pa", "", |p| p.$field.as_ref().map_or(f64::NAN, |t| t.zz_pa)),
            ($xy, "Pa", "", |p| p.$field.as_ref().map_or(f64::NAN, |t| t.xy_pa)),
            ($xz, "Pa", "", |p| p.$field.as_ref().map_or(f64::NAN, |t| t.xz_pa)),
            ($yz, "Pa", "", |p| p.$field.as_ref().map_or(f64::NAN, |t| t.yz_pa)),
        ];
        f
    }};
}

fn pressure_fields() -> Vec<F64Field<v1::Pressure>> {
    let mut f: Vec<F64Field<v1::Pressure>> = vec![
        ("t_s", "s", "end of the window", |p| p.time_s),
        ("window_s", "s", "length of the window", |p| p.window_s),
        ("p_pa", "Pa", "whole cell's (P_xx + P_yy)/2", |p| p.p_pa),
    ];
    f.extend(tensor!(whole_cell, "p_xx_pa", "p_yy_pa", "p_zz_pa", "p_xy_pa", "p_xz_pa", "p_yz_pa"));
    f.extend(tensor!(
        whole_cell_kinetic,
        "p_kinetic_xx_pa",
        "p_kinetic_yy_pa",
        "p_kinetic_zz_pa",
        "p_kinetic_xy_pa",
        "p_kinetic_xz_pa",
        "p_kinetic_yz_pa"
    ));
    f.extend(tensor!(
        whole_cell_contact,
        "p_contact_xx_pa",
        "p_contact_yy_pa",
        "p_contact_zz_pa",
        "p_contact_xy_pa",
        "p_contact_xz_pa",
        "p_contact_yz_pa"
    ));
    f
}

fn stats_fields() -> Vec<F64Field<v1::Stats>> {
    vec![
        ("t_s", "s", "end of the window", |s| s.time_s),
        ("temperature_j", "J", "granular temperature m<c^2>/3, window mean", |s| s.temperature_j),
        ("temperature_x_j", "J", "", |s| s.temperature_x_j),
        ("temperature_y_j", "J", "", |s| s.temperature_y_j),
        ("temperature_z_j", "J", "", |s| s.temperature_z_j),
        ("kinetic_energy_j", "J", "at t_s", |s| s.kinetic_energy_j),
        ("potential_energy_j", "J", "at t_s", |s| s.potential_energy_j),
        ("elastic_energy_j", "J", "at t_s", |s| s.elastic_energy_j),
        ("injected_energy_j", "J", "since t = 0", |s| s.injected_energy_j),
        ("dissipated_energy_j", "J", "since t = 0", |s| s.dissipated_energy_j),
        ("steps_per_wall_s", "1/s", "machine speed", |s| s.steps_per_wall_s),
        ("end_wall_low_pa", "Pa", "", |s| s.end_wall_low_pa),
        ("end_wall_high_pa", "Pa", "", |s| s.end_wall_high_pa),
        ("max_overlap_fraction", "d", "largest overlap in the window, in diameters", |s| s.max_overlap_fraction),
        ("mean_contacts", "", "", |s| s.mean_contacts),
    ]
}

/// One count field of /stats: column name, getter.
type U64Field = (&'static str, fn(&v1::Stats) -> u64);

fn stats_counts() -> Vec<U64Field> {
    vec![
        ("step", |s| s.step),
        ("contacts", |s| s.contacts),
        ("neighbour_rebuilds", |s| s.neighbour_rebuilds),
        ("contact_steps_past_0p1_d", |s| s.contact_steps_past_0p1_d),
        ("contact_steps_past_0p2_d", |s| s.contact_steps_past_0p2_d),
    ]
}

fn wall_fields() -> Vec<F64Field<v1::Wall>> {
    vec![
        ("t_s", "s", "", |w| w.time_s),
        ("phase_rad", "rad", "drive phase in [0, 2 pi)", |w| w.phase_rad),
        ("plate_z_m", "m", "bottom plate's displacement from rest", |w| w.plate_z_m),
        ("plate_velocity_m_per_s", "m/s", "", |w| w.plate_velocity_m_per_s),
        ("bottom_z_m", "m", "bottom plate's inner surface", |w| w.bottom_z_m),
        ("top_z_m", "m", "top plate's inner surface", |w| w.top_z_m),
    ]
}

fn interface_fields() -> Vec<F64Field<v1::Interface>> {
    vec![
        ("t_s", "s", "end of the window", |i| i.time_s),
        ("threshold_phi", "", "", |i| i.threshold_phi),
        ("phi_liquid", "", "tanh fit", |i| i.phi_liquid),
        ("phi_gas", "", "tanh fit", |i| i.phi_gas),
        ("width_m", "m", "tanh fit", |i| i.width_m),
        ("center_m", "m", "tanh fit", |i| i.center_m),
        ("pressure_liquid_pa", "Pa", "bulk liquid bins' (P_xx + P_yy)/2", |i| i.pressure_liquid_pa),
        ("pressure_gas_pa", "Pa", "bulk gas bins' (P_xx + P_yy)/2", |i| i.pressure_gas_pa),
        ("bulk_phi_liquid", "", "", |i| i.bulk_phi_liquid),
        ("bulk_phi_gas", "", "", |i| i.bulk_phi_gas),
        ("bulk_margin_m", "m", "", |i| i.bulk_margin_m),
    ]
}

fn f64_columns<T>(fields: &[F64Field<T>], rows: &[T]) -> Vec<Column> {
    fields
        .iter()
        .map(|(name, unit, description, get)| Column {
            name: name.to_string(),
            unit,
            description,
            values: Values::F64(rows.iter().map(get).collect()),
        })
        .collect()
}

/// Every message of `topic`, decoded, in log order.
fn collect<T>(path: &Path, topic: Topic, pick: fn(Message) -> Option<T>) -> Result<Vec<T>> {
    let mut log = Log::open(path)?.topics(&[topic]);
    let mut out = Vec::new();
    while let Some(m) = log.next_message()? {
        if let Some(x) = pick(m.message) {
            out.push(x);
        }
    }
    Ok(out)
}

fn unknown(path: &Path, topic: &str, kind: &str, have: &[Topic]) -> Error {
    let names: Vec<&str> = have.iter().map(|t| t.name()).collect();
    Error::Analysis(format!("{}: topic '{topic}' has no {kind} (topics with {kind}: {})", path.display(), names.join(", ")))
}

/// The scalar fields of every message of `topic` (one of [`SCALAR_TOPICS`]).
pub fn scalar_table(path: &Path, topic: &str) -> Result<Table> {
    let t = Topic::from_name(topic).filter(|t| SCALAR_TOPICS.contains(t)).ok_or_else(|| unknown(path, topic, "scalar fields", &SCALAR_TOPICS))?;
    let columns = match t {
        Topic::Pressure => {
            let rows = collect(path, t, |m| if let Message::Pressure(p) = m { Some(p) } else { None })?;
            f64_columns(&pressure_fields(), &rows)
        }
        Topic::Stats => {
            let rows = collect(path, t, |m| if let Message::Stats(s) = m { Some(s) } else { None })?;
            let mut c = f64_columns(&stats_fields(), &rows);
            for (name, get) in stats_counts() {
                let col = Column { name: name.into(), unit: "", description: "count", values: Values::U64(rows.iter().map(get).collect()) };
                // The step beside the time; the other counts after the energies.
                if name == "step" { c.insert(1, col) } else { c.push(col) }
            }
            c
        }
        Topic::Wall => {
            let rows = collect(path, t, |m| if let Message::Wall(w) = m { Some(w) } else { None })?;
            f64_columns(&wall_fields(), &rows)
        }
        _ => {
            let rows = collect(path, t, |m| if let Message::Interface(i) = m { Some(i) } else { None })?;
            let mut c = f64_columns(&interface_fields(), &rows);
            c.insert(1, Column {
                name: "position_m".into(),
                unit: "m",
                description: "threshold crossings, ascending",
                values: Values::ListF64(rows.iter().map(|i| i.position_m.clone()).collect()),
            });
            let flag = |name: &str, description, get: fn(&v1::Interface) -> bool| Column {
                name: name.into(),
                unit: "",
                description,
                values: Values::Bool(rows.iter().map(get).collect()),
            };
            c.push(flag("liquid_at_low_x", "liquid at smaller x than the interface", |i| i.liquid_at_low_x));
            c.push(flag("fit_converged", "the tanh fit converged", |i| i.fit_converged));
            c
        }
    };
    Ok(Table { columns })
}

/// One window's bins: centres, edges, then the named fields.
type Window = (f64, f64, Vec<f64>, Vec<f64>, Vec<(&'static str, &'static str, Vec<f64>)>);

fn pressure_window(p: v1::Pressure) -> Window {
    let fields = vec![
        ("p_pa", "Pa", p.p_bin_pa),
        ("p_xx_pa", "Pa", p.pxx_pa),
        ("p_yy_pa", "Pa", p.pyy_pa),
        ("p_zz_pa", "Pa", p.pzz_pa),
        ("p_kinetic_xx_pa", "Pa", p.pxx_kinetic_pa),
    ];
    (p.time_s, p.window_s, p.bin_centers_m, p.bin_edges_m, fields)
}

fn density_window(d: v1::Density, bins: Bins) -> Window {
    let prof = if bins == Bins::Coarse { d.coarse } else { d.fine }.unwrap_or_default();
    (d.time_s, d.window_s, prof.bin_centers_m, prof.bin_edges_m, vec![("phi", "", prof.phi)])
}

/// The binned fields of `topic` (one of [`PROFILE_TOPICS`]), per window.
pub fn profiles(path: &Path, topic: &str, bins: Bins) -> Result<Profiles> {
    let t = Topic::from_name(topic).filter(|t| PROFILE_TOPICS.contains(t)).ok_or_else(|| unknown(path, topic, "profiles", &PROFILE_TOPICS))?;
    let windows: Vec<Window> = match t {
        Topic::Pressure => collect(path, t, |m| if let Message::Pressure(p) = m { Some(pressure_window(p)) } else { None })?,
        _ => collect(path, t, move |m| if let Message::Density(d) = m { Some(d) } else { None })?.into_iter().map(|d| density_window(d, bins)).collect(),
    };
    let mut out = Profiles { topic: topic.to_string(), t_s: vec![], window_s: vec![], x_m: vec![], x_edges_m: vec![], fields: vec![] };
    for (k, (t_s, window_s, x, edges, fields)) in windows.into_iter().enumerate() {
        if k == 0 {
            out.x_m = x;
            out.x_edges_m = edges;
            out.fields = fields.iter().map(|(n, u, _)| (*n, *u, Vec::new())).collect();
        } else if x != out.x_m {
            return Err(Error::BadLog { path: path.to_path_buf(), message: format!("{topic}: the bins change at t = {t_s} s") });
        }
        for ((name, _, all), (_, _, v)) in out.fields.iter_mut().zip(fields) {
            if v.len() != out.x_m.len() {
                return Err(Error::BadLog { path: path.to_path_buf(), message: format!("{topic}: {name} has {} values for {} bins at t = {t_s} s", v.len(), out.x_m.len()) });
            }
            all.extend(v);
        }
        out.t_s.push(t_s);
        out.window_s.push(window_s);
    }
    Ok(out)
}

impl Profiles {
    /// Long ("tidy") form: one row per window and bin, `t_s`, `x_m`, then the fields.
    pub fn long_table(&self) -> Table {
        let nb = self.x_m.len();
        let rep = |per_window: &[f64]| Values::F64(per_window.iter().flat_map(|&t| std::iter::repeat_n(t, nb)).collect());
        let mut columns = vec![
            Column { name: "t_s".into(), unit: "s", description: "end of the window", values: rep(&self.t_s) },
            Column {
                name: "x_m".into(),
                unit: "m",
                description: "bin centre",
                values: Values::F64(self.t_s.iter().flat_map(|_| self.x_m.iter().copied()).collect()),
            },
        ];
        for (name, unit, v) in &self.fields {
            columns.push(Column { name: name.to_string(), unit, description: "", values: Values::F64(v.clone()) });
        }
        Table { columns }
    }
}

/// Heights of the bottom and top plates' inner surfaces at `t_s`, m, in
/// the frame of the /particles positions: z_bottom(t) = A sin(2 pi f t),
/// z_top = z_bottom + the cell height (the /wall topic records the same).
/// None for a cell without plates along z.
pub fn plates_at(meta: &RunMeta, t_s: f64) -> Option<(f64, f64)> {
    if meta.boundaries[2] != crate::schema::meta::Boundary::Plates {
        return None;
    }
    let bottom = meta.amplitude_m * (std::f64::consts::TAU * meta.frequency_hz * t_s).sin();
    Some((bottom, bottom + meta.box_m[2]))
}
