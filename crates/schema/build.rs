//! Compiles schemas/ with protox (no protoc needed), embeds the
//! FileDescriptorSet for the MCAP schema records, and generates prost types.
use prost::Message;
use std::path::{Path, PathBuf};

/// Foxglove messages that granlog writes as channel schemas.
const FOXGLOVE_SCHEMAS: &[&str] = &["SceneUpdate", "PointCloud", "FrameTransform", "Log"];

fn protos(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "proto"))
        .collect();
    files.sort();
    Ok(files)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The .proto files stay at the repository's top, next to the docs that describe them.
    let root = std::fs::canonicalize(PathBuf::from(std::env::var("CARGO_MANIFEST_DIR")?).join("../../schemas"))?;
    let files = protos(&root.join("granlog/v1"))?;
    println!("cargo:rerun-if-changed={}", root.display());
    let fds = protox::compile(&files, [&root])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(out.join("granlog_descriptor.bin"), fds.encode_to_vec())?;
    prost_build::Config::new().compile_fds(fds)?;

    // Viewer schemas (package foxglove). Each MCAP schema record carries the
    // set of its own file and every file it imports, google/protobuf/*
    // included, which is what Foxglove, Lichtblick and Rerun decode with.
    let fox = protos(&root.join("foxglove"))?;
    prost_build::Config::new().compile_fds(protox::compile(&fox, [&root])?)?;
    for name in FOXGLOVE_SCHEMAS {
        let file = root.join("foxglove").join(format!("{name}.proto"));
        let set = protox::Compiler::new([&root])?
            .include_imports(true)
            .include_source_info(false)
            .open_files([&file])?
            .file_descriptor_set();
        std::fs::write(out.join(format!("foxglove_{name}.bin")), set.encode_to_vec())?;
    }
    Ok(())
}
