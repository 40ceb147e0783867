//! The integration tests, in one test binary: the library's generic code is
//! compiled and linked once for all of them rather than once per file. Each
//! module is one concern; `cargo test --release --test integration MODULE::`
//! runs one of them (e.g. `wcsph_validation::`).

#[path = "../common/mod.rs"]
mod common;

mod behaviour_hashes;
mod cli_decompose;
mod cli_errors;
mod cli_gas;
mod cli_ranks;
mod cli_run;
mod cli_surface;
mod density_oracle;
mod floating_bodies;
mod fuzz_readers;
mod geometry_bodies;
mod incompressible;
mod layers;
// Distributed runs through MPI (cargo feature `mpi`).
#[cfg(feature = "mpi")]
mod mpi;
mod open_boundaries;
mod reliability;
mod safety;
mod wcsph_validation;
