//! railmon-sim: the `railmon` desktop tool around railmon-core.

pub mod comfort;
pub mod comfort_cmd;
pub mod decode_cmd;
pub mod error;
pub mod main_job;
pub mod modes;
pub mod monitor_cmd;
pub mod monitor_eval;
pub mod monitor_run;
pub mod numeric_csv;
pub mod output;
pub mod plot;
pub mod preset_file;
pub mod record_cmd;
pub mod replay_cmd;
pub mod rerun_cmd;
pub mod sensor_model;
pub mod separability_cmd;
pub mod sim;
pub mod simulate_cmd;
pub mod spectrum;
pub mod sweep_cmd;
pub mod track;
pub mod track_cmd;
pub mod vehicle;
pub mod vehicle_file;
