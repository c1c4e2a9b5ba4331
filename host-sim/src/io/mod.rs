//! Reading numeric CSV input and writing output files.

pub mod numeric_csv;
pub mod output;
pub mod output_set;
pub mod progress;
