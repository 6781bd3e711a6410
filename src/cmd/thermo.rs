//! `granlog run --thermo S`: LAMMPS-style thermo lines (step, t, T, P,
//! E_kin, largest overlap) every S simulated seconds, taken from the
//! /stats and /pressure messages the run records. A sink wrapper, so the
//! run loop and the log are untouched: the lines are diagnostics, on
//! stderr (above the progress bar on a terminal), and the log is the same
//! with or without them.

use granlog_sim::Result;
use granlog::record::Sink;
use granlog::schema::{topic, v1};
use prost::Message;
use std::collections::BTreeMap;

/// Column names (the glossary's) and widths, as LAMMPS aligns its thermo output.
const COLUMNS: [(&str, usize); 6] =
    [("step", 12), ("time_s", 12), ("temperature_j", 14), ("p_pa", 12), ("kinetic_energy_j", 17), ("max_overlap_d", 14)];

pub struct ThermoSink<'a> {
    inner: &'a mut dyn Sink,
    every_s: f64,
    next_s: f64,
    stats: Option<u16>,
    pressure: Option<u16>,
    /// The latest window's pressure, (time_s, p_pa).
    last_p: Option<(f64, f64)>,
    /// A /stats message waiting for its window's pressure.
    pending: Option<v1::Stats>,
    bar: indicatif::ProgressBar,
    header_done: bool,
}

impl<'a> ThermoSink<'a> {
    pub fn new(inner: &'a mut dyn Sink, every_s: f64, bar: indicatif::ProgressBar) -> Self {
        ThermoSink { inner, every_s, next_s: 0.0, stats: None, pressure: None, last_p: None, pending: None, bar, header_done: false }
    }

    fn say(&self, line: String) {
        if self.bar.is_hidden() { eprintln!("{line}") } else { self.bar.println(line) }
    }

    fn print(&mut self, s: &v1::Stats, p: Option<f64>) {
        if !self.header_done {
            self.header_done = true;
            self.say(COLUMNS.iter().map(|(n, w)| format!("{n:>w$}")).collect::<Vec<_>>().join(" "));
        }
        let cells = [
            s.step.to_string(),
            format!("{:.6}", s.time_s),
            format!("{:.6e}", s.temperature_j),
            p.map_or_else(|| "n/a".into(), |p| format!("{p:.5}")),
            format!("{:.6e}", s.kinetic_energy_j),
            format!("{:.5}", s.max_overlap_fraction),
        ];
        self.say(COLUMNS.iter().zip(cells).map(|((_, w), c)| format!("{c:>w$}")).collect::<Vec<_>>().join(" "));
        // The next line at the first window end at or after the next multiple of S.
        while self.next_s <= s.time_s + 1e-12 {
            self.next_s += self.every_s;
        }
    }

    fn saw_stats(&mut self, s: v1::Stats) {
        if s.time_s + 1e-12 < self.next_s {
            return;
        }
        match (self.pressure, self.last_p) {
            // Without /pressure (--record minimal), or at t = 0 before any window.
            (None, _) => self.print(&s, None),
            (Some(_), Some((t, p))) if (t - s.time_s).abs() < 1e-12 => self.print(&s, Some(p)),
            (Some(_), _) if s.time_s == 0.0 => self.print(&s, None),
            _ => self.pending = Some(s),
        }
    }

    fn saw_pressure(&mut self, p: v1::Pressure) {
        self.last_p = Some((p.time_s, p.p_pa));
        if let Some(s) = self.pending.take() {
            let same = (s.time_s - p.time_s).abs() < 1e-12;
            self.print(&s, same.then_some(p.p_pa));
        }
    }
}

impl Sink for ThermoSink<'_> {
    fn add_channel(&mut self, t: &str, schema_name: &str) -> Result<u16> {
        let id = self.inner.add_channel(t, schema_name)?;
        if t == topic::STATS {
            self.stats = Some(id);
        } else if t == topic::PRESSURE {
            self.pressure = Some(id);
        }
        Ok(id)
    }

    fn write(&mut self, channel: u16, sequence: u32, log_time_ns: u64, data: &[u8]) -> Result<()> {
        self.inner.write(channel, sequence, log_time_ns, data)?;
        // A message the sink cannot decode is the recorder's own bytes: never the case; skip quietly.
        if Some(channel) == self.stats {
            if let Ok(s) = v1::Stats::decode(data) {
                self.saw_stats(s);
            }
        } else if Some(channel) == self.pressure
            && let Ok(p) = v1::Pressure::decode(data)
        {
            self.saw_pressure(p);
        }
        Ok(())
    }

    fn metadata(&mut self, name: &str, values: &BTreeMap<String, String>) -> Result<()> {
        self.inner.metadata(name, values)
    }

    fn attachment(&mut self, name: &str, media_type: &str, data: &[u8]) -> Result<()> {
        self.inner.attachment(name, media_type, data)
    }

    fn flush(&mut self) -> Result<()> {
        self.inner.flush()
    }

    fn finish(&mut self) -> Result<()> {
        if let Some(s) = self.pending.take() {
            self.print(&s, None);
        }
        self.inner.finish()
    }
}
