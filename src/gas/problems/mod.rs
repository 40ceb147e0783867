//! The gas problems: each builds its initial condition and measures a run
//! against the exact answer or the published one.
//!
//! - gas dynamics: [`shock_tube`] (Sod), [`sedov_taylor`], [`noh`],
//!   [`gresho_chan1990`], [`kelvin_helmholtz`] (McNally et al. 2012);
//! - self-gravitating gas: [`evrard1988`]'s collapse and the `n = 1`
//!   polytrope of [`lane_emden`].

pub mod evrard1988;
pub mod gresho_chan1990;
pub mod kelvin_helmholtz;
pub mod lane_emden;
pub mod noh;
pub mod sedov_taylor;
pub mod shock_tube;
