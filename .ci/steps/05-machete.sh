#!/usr/bin/env bash
# No dependency is declared and unused (CODE_STYLE.md): cargo-machete reads
# every Cargo.toml of the tree (the workspace, python/, fuzz/) and fails on
# a dependency that no source file names. Where it is wrong (a crate used
# only through a macro or generated code), the Cargo.toml says so in
# [package.metadata.cargo-machete] ignored = [...], with the reason.
set -euo pipefail
cd "$(dirname "$0")/../.."
# 0.10.1 does not build with rustc 1.95 (an unstable library feature).
version=0.9.1
if ! cargo machete --version 2>/dev/null | grep -q "$version"; then
  # A prebuilt binary when cargo-binstall is there (seconds), else a build
  # in its own target dir, removed after (16 minutes at nice 5 on a 2-vCPU
  # host with a load average near 15; once per machine, as ~/.cargo/bin
  # keeps it).
  if command -v cargo-binstall >/dev/null 2>&1; then
    cargo binstall -y --quiet "cargo-machete@$version"
  else
    tmp=$(mktemp -d)
    CARGO_TARGET_DIR="$tmp" cargo install --quiet --locked cargo-machete --version "$version"
    rm -rf "$tmp"
  fi
fi
cargo machete
