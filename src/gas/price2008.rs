//! Artificial conductivity of Price (2008, J. Comput. Phys. 227, 10040):
//! a diffusion of the specific internal energy across a contact
//! discontinuity, where the pressure is continuous but `u` jumps, so that the
//! discrete pressure has no spurious blip ("wall heating", the contact's
//! pressure spike). Its signal speed is `v_sig^u = √(|P_i − P_j|/ρ̄_ij)`
//! (Price 2008, eq. 28), which vanishes where the pressure is smooth: a contact
//! in pressure balance is smoothed only as far as its pressure is not.
//!
//! Under self-gravity a star's pressure gradient balances its weight, so
//! that signal speed would conduct heat outwards through a star in
//! equilibrium, and its core, cooling, would contract. There the signal
//! speed is the pair's approach or recession speed, `|v_ij·r̂_ij|`
//! (Wadsley, Veeravalli & Couchman 2008; Price et al. 2018, Phantom, §2.2.9),
//! which vanishes in any static state.
//!
//! The pair term (Price 2012, eq. 134):
//! `du_i/dt += Σ_j m_j α_u v_sig^u (u_i − u_j) F̄_ij / ρ̄_ij`, with
//! `F̄_ij = ½ (F_ij(h_i)/Ω_i + F_ij(h_j)/Ω_j)` and `∇W = r̂ F`; it is
//! antisymmetric in the pair, so it conserves the total energy.

/// `v_sig^u` of a pair, given `1/ρ̄_ij` (the pair loop computes it once).
#[inline]
pub fn signal_speed(pressure_i: f64, pressure_j: f64, inverse_mean_density: f64) -> f64 {
    ((pressure_i - pressure_j).abs() * inverse_mean_density).sqrt()
}

/// `v_sig^u` of a pair under self-gravity, from `v_ij·r̂_ij`.
#[inline]
pub fn flow_signal_speed(approach: f64) -> f64 {
    approach.abs()
}

/// The factor on `α_u` in a shock: `1 − (α − α_min)/(α_max − α_min)` of the
/// viscosity's `α`, in `[0, 1]`.
#[inline]
pub fn shock_limiter(alpha: f64, alpha_min: f64, alpha_max: f64) -> f64 {
    if alpha_max <= alpha_min {
        return 1.0;
    }
    (1.0 - (alpha - alpha_min) / (alpha_max - alpha_min)).clamp(0.0, 1.0)
}

/// The pair's `du_i/dt` contribution per unit of `m_j`, given `1/ρ̄_ij`.
#[inline]
pub fn energy_rate(alpha_u: f64, signal: f64, u_i: f64, u_j: f64, mean_f: f64, inverse_mean_density: f64) -> f64 {
    alpha_u * signal * (u_i - u_j) * mean_f * inverse_mean_density
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limiter_stands_the_conductivity_down_in_a_shock_only() {
        assert_eq!(shock_limiter(0.1, 0.1, 1.0), 1.0);
        assert_eq!(shock_limiter(1.0, 0.1, 1.0), 0.0);
        assert!((shock_limiter(0.55, 0.1, 1.0) - 0.5).abs() < 1e-15);
        // Out of range and degenerate switches: within [0, 1], and no limit
        // without a range.
        assert_eq!(shock_limiter(0.0, 0.1, 1.0), 1.0);
        assert_eq!(shock_limiter(2.0, 0.1, 1.0), 0.0);
        assert_eq!(shock_limiter(1.0, 1.0, 1.0), 1.0);
    }

    #[test]
    fn heat_flows_from_hot_to_cold_only_where_pressure_jumps() {
        // F < 0 (the kernel falls off): the hotter particle cools.
        let f = -3.0;
        assert!(energy_rate(1.0, signal_speed(2.0, 1.0, 1.0), 5.0, 1.0, f, 1.0) < 0.0);
        assert!(energy_rate(1.0, signal_speed(2.0, 1.0, 1.0), 1.0, 5.0, f, 1.0) > 0.0);
        // In pressure balance, nothing.
        assert_eq!(energy_rate(1.0, signal_speed(1.0, 1.0, 1.0), 5.0, 1.0, f, 1.0), 0.0);
        // Antisymmetric: what one gains, the other loses (equal masses).
        let s = signal_speed(3.0, 1.0, 0.5);
        assert_eq!(energy_rate(1.0, s, 4.0, 1.0, f, 0.5), -energy_rate(1.0, s, 1.0, 4.0, f, 0.5));
        // Against the formula: α_u √(|ΔP|/ρ̄) Δu F̄/ρ̄.
        let expect = 0.7 * (2.0f64 / 2.0).sqrt() * 3.0 * f / 2.0;
        let got = energy_rate(0.7, signal_speed(3.0, 1.0, 0.5), 4.0, 1.0, f, 0.5);
        assert!((got - expect).abs() < 1e-15 * expect.abs(), "{got} against {expect}");
    }
}
