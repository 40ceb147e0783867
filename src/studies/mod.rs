//! Experiments built on the library.
//!
//! - [`kernel_accuracy`]: the report's study of summation-density accuracy
//!   against kernel and support radius.

pub mod kernel_accuracy;
