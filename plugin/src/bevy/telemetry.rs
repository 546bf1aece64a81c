//! Telemetry out of the plugin: a message per vehicle and tick, and an optional CSV file.

use bevy::prelude::*;

use super::components::VehicleTelemetry;

/// The telemetry of one vehicle at one tick.
#[derive(Message, Clone, Debug)]
pub struct TelemetryMessage {
    /// The vehicle.
    pub vehicle: Entity,
    /// Its telemetry.
    pub telemetry: VehicleTelemetry,
}

/// The optional CSV recorder of [`super::MrdPlugin::with_csv`].
#[derive(Resource)]
pub struct TelemetryCsv {
    w: csv::Writer<std::io::BufWriter<std::fs::File>>,
}

impl TelemetryCsv {
    pub(crate) fn create(path: &std::path::Path) -> std::io::Result<Self> {
        if let Some(dir) = path.parent() {
            if !dir.as_os_str().is_empty() {
                std::fs::create_dir_all(dir)?;
            }
        }
        let mut w = csv::Writer::from_writer(std::io::BufWriter::new(std::fs::File::create(path)?));
        w.write_record([
            "tick",
            "vehicle",
            "w",
            "w_hat",
            "i_fl_a",
            "i_fr_a",
            "i_rl_a",
            "i_rr_a",
            "f_fl_n",
            "f_fr_n",
            "f_rl_n",
            "f_rr_n",
            "faults_fl",
            "faults_fr",
            "faults_rl",
            "faults_rr",
        ])?;
        Ok(Self { w })
    }
}

/// Write each vehicle's telemetry to the CSV recorder.
pub fn record_csv(mut rec: ResMut<TelemetryCsv>, vehicles: Query<(Entity, &VehicleTelemetry)>) {
    for (e, t) in &vehicles {
        let mut row =
            vec![t.ticks.to_string(), format!("{e:?}"), t.w.to_string(), t.w_hat.to_string()];
        row.extend(t.currents_a.iter().map(|x| x.to_string()));
        row.extend(t.forces_n.iter().map(|x| x.to_string()));
        row.extend(t.faults.iter().map(|x| x.to_string()));
        if let Err(err) = rec.w.write_record(&row) {
            log::error!("mrd: telemetry CSV: {err}");
        }
    }
    let _ = rec.w.flush();
}
