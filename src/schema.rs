//! The log format: prost types generated from schemas/*.proto, the embedded
//! FileDescriptorSet, and the topic names (a file-format contract).

#[allow(clippy::all)]
pub mod v1 {
    include!(concat!(env!("OUT_DIR"), "/granlog.v1.rs"));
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
        _ => return None,
    })
}

/// Name of the MCAP metadata record with the run parameters.
pub const RUN_METADATA: &str = "run";
/// Name of the MCAP attachment holding the resolved config.
pub const CONFIG_ATTACHMENT: &str = "config.toml";
