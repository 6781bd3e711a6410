#!/usr/bin/env bash
# No dependency is declared and unused (CODE_STYLE.md): cargo-machete reads
# every Cargo.toml of the tree (the workspace, python/, fuzz/) and fails on
# a dependency that no source file names. Where it is wrong (a crate used
# only through a macro or generated code), the Cargo.toml says so in
# [package.metadata.cargo-machete] ignored = [...], with the reason.
set -euo pipefail
cd "$(dirname "$0")/../.."
version=0.10.1
if ! cargo machete --version 2>/dev/null | grep -q "$version"; then
  # A prebuilt binary when cargo-binstall is there (seconds), else a build
  # (about a minute on 2 cores; its own target dir, removed after).
  if command -v cargo-binstall >/dev/null 2>&1; then
    cargo binstall -y --quiet "cargo-machete@$version"
  else
    tmp=$(mktemp -d)
    CARGO_TARGET_DIR="$tmp" cargo install --quiet --locked cargo-machete --version "$version"
    rm -rf "$tmp"
  fi
fi
cargo machete
