//! The log format: prost types generated from schemas/*.proto, the embedded
//! FileDescriptorSet, and the topic names (a file-format contract).

#[allow(clippy::all)]
pub mod v1 {
    include!(concat!(env!("OUT_DIR"), "/granlog.v1.rs"));
}

/// Foxglove message types for the viewer channels (schemas/foxglove/).
#[allow(clippy::all)]
pub mod foxglove {
    include!(concat!(env!("OUT_DIR"), "/foxglove.rs"));
}

/// Serialized `google.protobuf.FileDescriptorSet` of every granlog schema,
/// stored in each MCAP schema record.
pub const DESCRIPTOR_SET: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/granlog_descriptor.bin"));

/// Version of the log format; bumped on any incompatible schema change.
pub const FORMAT_VERSION: &str = "1";

pub mod topic {
    pub const PARTICLES: &str = "/particles";
    pub const WALL: &str = "/wall";
    pub const PRESSURE: &str = "/pressure";
    pub const DENSITY: &str = "/density";
    pub const INTERFACE: &str = "/interface";
    pub const STATS: &str = "/stats";
    // Viewer channels (crates/sim/src/record/viewer/), Foxglove schemas.
    pub const POINTS: &str = "/points";
    pub const SCENE: &str = "/scene";
    pub const PLATES: &str = "/plates";
    pub const TF: &str = "/tf";
    pub const TF_STATIC: &str = "/tf_static";
    pub const LOG: &str = "/log";
}

/// The FileDescriptorSet an MCAP schema record of `schema_name` carries: the
/// schema's file and all its imports for the Foxglove viewer schemas, the
/// granlog set for everything else.
pub fn descriptor_set(schema_name: &str) -> &'static [u8] {
    match schema_name {
        "foxglove.SceneUpdate" => include_bytes!(concat!(env!("OUT_DIR"), "/foxglove_SceneUpdate.bin")),
        "foxglove.PointCloud" => include_bytes!(concat!(env!("OUT_DIR"), "/foxglove_PointCloud.bin")),
        "foxglove.FrameTransform" => include_bytes!(concat!(env!("OUT_DIR"), "/foxglove_FrameTransform.bin")),
        "foxglove.Log" => include_bytes!(concat!(env!("OUT_DIR"), "/foxglove_Log.bin")),
        _ => DESCRIPTOR_SET,
    }
}

/// Fully qualified protobuf message name of each topic's schema.
pub fn schema_name(topic: &str) -> Option<&'static str> {
    Some(match topic {
        topic::PARTICLES => "granlog.v1.Particles",
        topic::WALL => "granlog.v1.Wall",
        topic::PRESSURE => "granlog.v1.Pressure",
        topic::DENSITY => "granlog.v1.Density",
        topic::INTERFACE => "granlog.v1.Interface",
        topic::STATS => "granlog.v1.Stats",
        topic::POINTS => "foxglove.PointCloud",
        topic::SCENE | topic::PLATES => "foxglove.SceneUpdate",
        topic::TF | topic::TF_STATIC => "foxglove.FrameTransform",
        topic::LOG => "foxglove.Log",
        _ => return None,
    })
}

/// Metadata of a topic's MCAP channel record: the units (a field's name
/// ends in its SI unit; the fields without one are listed), and for the
/// viewer channels the frame and rate. Viewers show channel metadata; the
/// .proto comments say the same at more length.
pub fn channel_metadata(t: &str) -> std::collections::BTreeMap<String, String> {
    const SUFFIXES: &str = "SI; a field name ends in its unit: _m, _s, _pa, _j, _m_per_s, _rad, _hz";
    let (units, extra): (String, &[(&str, &str)]) = match t {
        topic::PARTICLES => (SUFFIXES.into(), &[("rate", "sampling.snapshot_interval_s")]),
        topic::WALL => (SUFFIXES.into(), &[("rate", "sampling.wall_interval_s")]),
        topic::PRESSURE => (format!("{SUFFIXES}; bin_edges_m has one more element than each profile"), &[("rate", "one per window")]),
        topic::DENSITY => (format!("{SUFFIXES}; phi: volume fraction (1); bin_edges_m has one more element than phi"), &[("rate", "one per window")]),
        topic::INTERFACE => (
            format!("{SUFFIXES}; phi_*: volume fraction (1); center_m and width_m are the tanh fit's where fit_converged, else the threshold crossing's"),
            &[("rate", "one per window")],
        ),
        topic::STATS => (
            format!("{SUFFIXES}; max_overlap_fraction: in particle diameters d; contacts, mean_contacts: counts; steps_per_wall_s measures the machine"),
            &[("rate", "one per window")],
        ),
        topic::POINTS => ("x, y, z in m; speed_m_per_s in m/s".into(), &[("frame_id", "cell"), ("rate", "each /particles snapshot")]),
        topic::SCENE => ("poses and sizes in m; colour from color_by, color_min..color_max (entity metadata)".into(), &[("frame_id", "cell"), ("rate", "viewer.scene_interval_s")]),
        topic::PLATES => ("poses and sizes in m".into(), &[("frame_id", "cell"), ("rate", "40 per simulated second and at each snapshot")]),
        topic::TF => ("translation in m".into(), &[("rate", "with /plates")]),
        topic::TF_STATIC => ("translation in m".into(), &[("rate", "once, at the start")]),
        topic::LOG => ("text".into(), &[("rate", "start, warnings, end")]),
        _ => return Default::default(),
    };
    let mut m: std::collections::BTreeMap<String, String> = extra.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    m.insert("units".into(), units);
    m
}

/// Name of the MCAP metadata record with the run parameters.
pub const RUN_METADATA: &str = "run";
/// Name of the MCAP metadata record written when the run ends.
pub const RUN_END_METADATA: &str = "run_end";
/// Name of the MCAP attachment holding the resolved config.
pub const CONFIG_ATTACHMENT: &str = "config.toml";
