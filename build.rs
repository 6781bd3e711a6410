//! Compiles schemas/ with protox (no protoc needed), embeds the
//! FileDescriptorSet for the MCAP schema records, and generates prost types.
use prost::Message;
use std::path::{Path, PathBuf};

/// Foxglove messages that granlog writes as channel schemas.
const FOXGLOVE_SCHEMAS: &[&str] = &["SceneUpdate", "PointCloud", "FrameTransform", "Log"];

fn protos(dir: &str) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "proto"))
        .collect();
    files.sort();
    Ok(files)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let files = protos("schemas/granlog/v1")?;
    println!("cargo:rerun-if-changed=schemas");
    let fds = protox::compile(&files, ["schemas"])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(out.join("granlog_descriptor.bin"), fds.encode_to_vec())?;
    prost_build::Config::new().compile_fds(fds)?;

    // Viewer schemas (package foxglove). Each MCAP schema record carries the
    // set of its own file and every file it imports, google/protobuf/*
    // included, which is what Foxglove, Lichtblick and Rerun decode with.
    let fox = protos("schemas/foxglove")?;
    prost_build::Config::new().compile_fds(protox::compile(&fox, ["schemas"])?)?;
    for name in FOXGLOVE_SCHEMAS {
        let file = Path::new("schemas/foxglove").join(format!("{name}.proto"));
        let set = protox::Compiler::new(["schemas"])?
            .include_imports(true)
            .include_source_info(false)
            .open_files([&file])?
            .file_descriptor_set();
        std::fs::write(out.join(format!("foxglove_{name}.bin")), set.encode_to_vec())?;
    }
    Ok(())
}
