//! The step's hand-written vector kernels, each beside its scalar twin and
//! behind a safe function that picks the vector copy only where the CPU has
//! the feature:
//!
//! - [`search`]: the contact search over a chunk's neighbour rows (scalar,
//!   AVX2 gathers, AVX2 over packed positions) and the packing of positions;
//! - [`touching`]: the prefilter marking the blocks of 8 particles that may
//!   touch a plate or a static wall.
//!
//! Every vector copy computes the same IEEE operations on the same numbers
//! as its twin, so the bits do not depend on which one ran (`tests/kernels.rs`
//! and the tests in each file compare them). The streaming loops of the
//! step (`integrate.rs`, the gravity-and-kick of `forces/`) are plain Rust
//! compiled twice by the `multiversion` crate, and live with the phase they
//! belong to.

pub mod search;
pub mod touching;
