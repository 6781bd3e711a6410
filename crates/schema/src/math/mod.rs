//! Small numerical tools shared by the observers and the analyzers (no
//! knowledge of the simulator or the log format); the statistics are in
//! `granlog_analysis::stats`. The binning cast of the
//! hot loops, `bin_index`, is in `granlog_sim::step::bins`, beside the other
//! unchecked code.
pub mod fit;
pub mod numeric;
