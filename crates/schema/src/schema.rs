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
    // Viewer channels (src/record/viewer.rs), Foxglove schemas.
    pub const POINTS: &str = "/points";
    pub const SCENE: &str = "/scene";
    pub const PLATES: &str = "/plates";
    pub const TF: &str = "/tf";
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
        topic::TF => "foxglove.FrameTransform",
        topic::LOG => "foxglove.Log",
        _ => return None,
    })
}

/// Name of the MCAP metadata record with the run parameters.
pub const RUN_METADATA: &str = "run";
/// Name of the MCAP attachment holding the resolved config.
pub const CONFIG_ATTACHMENT: &str = "config.toml";
