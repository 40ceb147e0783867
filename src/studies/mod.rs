//! Experiments built on the library.
//!
//! - [`kernel_accuracy`]: the report's study of summation-density accuracy
//!   against kernel and support radius;
//! - [`dam_break`]: the surge front of a collapsing column against experiment.

pub mod dam_break;
pub mod kernel_accuracy;
