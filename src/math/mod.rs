//! Small numerical tools shared by the observers and the analyzers (no
//! knowledge of the simulator or the log format).
pub mod fit;
pub mod stats;
