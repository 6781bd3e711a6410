//! Where the time of a run goes, phase by phase (BENCHMARKS.md).

use std::time::Duration;

/// Wall-clock time spent in each phase since the start of the run.
/// Serialised as seconds, one `<phase>_s` key per phase.
#[derive(Debug, Clone, Copy, Default)]
pub struct PhaseTimings {
    pub kick_drift: Duration,
    pub drive_walls: Duration,
    pub neighbours: Duration,
    /// The force pass, with the second half kick fused into it.
    pub forces_and_kick: Duration,
    pub observe: Duration,
    pub record: Duration,
    /// What the thread team's governor did (None on one thread): since
    /// the team started, so warm-up steps a bench leaves out count here.
    pub team: Option<super::parallel::TeamStats>,
}

impl PhaseTimings {
    pub fn total(&self) -> Duration {
        self.kick_drift + self.drive_walls + self.neighbours + self.forces_and_kick + self.observe + self.record
    }
    pub fn as_rows(&self) -> [(&'static str, Duration); 6] {
        [
            ("kick_drift", self.kick_drift),
            ("drive_walls", self.drive_walls),
            ("neighbours", self.neighbours),
            ("forces_and_kick", self.forces_and_kick),
            ("observe", self.observe),
            ("record", self.record),
        ]
    }
}

impl serde::Serialize for PhaseTimings {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let rows = self.as_rows();
        let mut map = serializer.serialize_map(Some(rows.len() + usize::from(self.team.is_some())))?;
        for (name, d) in rows {
            map.serialize_entry(&format!("{name}_s"), &d.as_secs_f64())?;
        }
        if let Some(team) = &self.team {
            map.serialize_entry("team", team)?;
        }
        map.end()
    }
}
