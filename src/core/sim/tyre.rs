//! Tyre force models: Pacejka's Magic Formula (pure and simply combined slip) and a linear
//! fallback with friction saturation (physics.md §4).
//!
//! # Sign convention (ISO 8855)
//! The slip angle α is the angle from the wheel's heading to its velocity, positive
//! anticlockwise seen from above: α = atan(v_y / v_x) in the wheel frame. The lateral force then
//! *opposes* the slip: **F_y = -C_α·α** for small α. For a front wheel steered by δ on a car
//! with body slip β, yaw rate r and speed u this is α_f = β + a·r/u - δ, so a left steer
//! (δ > 0) gives α_f < 0 and a leftward force F_y > 0. The slip ratio is κ = (ω R_e - v_x)/|v_x|,
//! positive when driving, and **F_x = +C_κ·κ**. A vertical load Fz ≤ 0 (the wheel has lifted
//! off) gives zero force.

/// Magic Formula curve `y = D sin(C atan(Bx - E(Bx - atan Bx)))` with D = μ·Fz.
///
/// Shifts S_h, S_v are zero (zero camber, symmetric tyre) and B does not change with load, so the
/// slip stiffness B·C·μ·Fz is proportional to the load, a simplification of PAC2002's degressive
/// PKY law (physics.md §4.1) that is accurate near the nominal load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagicFormula {
    /// Stiffness factor B (per unit slip: 1/rad lateral, 1 longitudinal).
    pub b: f64,
    /// Shape factor C.
    pub c: f64,
    /// Peak friction coefficient μ: D = μ·Fz.
    pub mu: f64,
    /// Curvature factor E (≤ 1).
    pub e: f64,
}

impl MagicFormula {
    /// The curve's value at slip `x` and load `fz_n` (no sign convention applied: positive for
    /// positive x), 0 for fz_n ≤ 0.
    pub fn eval(&self, x: f64, fz_n: f64) -> f64 {
        if fz_n <= 0.0 || fz_n.is_nan() {
            return 0.0;
        }
        let bx = self.b * x;
        self.mu * fz_n * (self.c * (bx - self.e * (bx - bx.atan())).atan()).sin()
    }

    /// Slope at the origin per newton of load: B·C·μ.
    pub fn stiffness_per_load(&self) -> f64 {
        self.b * self.c * self.mu
    }
}

/// A Magic Formula tyre with its reference data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MfTyre {
    /// Lateral force against slip angle (rad).
    pub lateral: MagicFormula,
    /// Longitudinal force against slip ratio.
    pub longitudinal: MagicFormula,
    /// Nominal load Fz0 the coefficients were fitted at.
    pub nominal_load_n: f64,
    /// Radial stiffness.
    pub vertical_stiffness_n_per_m: f64,
}

impl MfTyre {
    /// Bus/truck tyre (315/80 R22.5 class: 0.318 m section, AR 0.8, R0 0.548 m) from Chrono's
    /// PAC2002 file `data/vehicle/citybus/tire/CityBus_Pac02Tire.tir`, reduced at Fz0 = 35 kN,
    /// zero camber, shifts ignored (physics.md §4.1): C_α = 198 kN/rad (5.7·Fz0), C_κ = 520 kN.
    pub fn bus_truck() -> Self {
        Self {
            lateral: MagicFormula {
                b: 4.82,
                c: 1.587,
                mu: 0.740,
                e: 0.376,
            },
            longitudinal: MagicFormula {
                b: 11.1,
                c: 1.720,
                mu: 0.778,
                e: 0.467,
            },
            nominal_load_n: 35_000.0,
            vertical_stiffness_n_per_m: 1.0e6,
        }
    }

    /// Passenger-car tyre (0.245 m section, AR 0.4, R0 0.344 m) from Chrono's PAC2002 file
    /// `data/vehicle/sedan/tire/Sedan_Pac02Tire.tir`, reduced at Fz0 = 4.85 kN (physics.md §4.1):
    /// C_α = 85 kN/rad (17.5·Fz0), C_κ = 108 kN.
    pub fn car() -> Self {
        Self {
            lateral: MagicFormula {
                b: 12.4,
                c: 1.351,
                mu: 1.049,
                e: -0.007,
            },
            longitudinal: MagicFormula {
                b: 11.6,
                c: 1.641,
                mu: 1.174,
                e: 0.464,
            },
            nominal_load_n: 4_850.0,
            vertical_stiffness_n_per_m: 281_000.0,
        }
    }

    /// Cornering stiffness B·C·μ·Fz at load `fz_n` (N/rad).
    pub fn cornering_stiffness_n_per_rad(&self, fz_n: f64) -> f64 {
        self.lateral.stiffness_per_load() * fz_n.max(0.0)
    }

    /// Longitudinal slip stiffness B·C·μ·Fz at load `fz_n` (N per unit slip).
    pub fn longitudinal_stiffness_n(&self, fz_n: f64) -> f64 {
        self.longitudinal.stiffness_per_load() * fz_n.max(0.0)
    }
}

/// No contact: zero, negative or NaN load.
fn lifted_off(fz_n: f64) -> bool {
    fz_n.is_nan() || fz_n <= 0.0
}

/// A tyre force model (ISO sign convention: see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tyre {
    /// Linear in slip, saturated at the friction circle μ·Fz. The stiffnesses do not depend on
    /// the load (only the saturation does); physics.md §4.3 gives C_α/Fz ≈ 15-18 /rad (car),
    /// 5-7.5 /rad (truck) at nominal load.
    Linear {
        /// C_α.
        cornering_stiffness_n_per_rad: f64,
        /// C_κ.
        longitudinal_stiffness_n: f64,
        /// Friction coefficient of the saturation.
        mu: f64,
    },
    /// Pacejka Magic Formula.
    MagicFormula(MfTyre),
}

impl Tyre {
    /// Pure-slip lateral force F_y(α, Fz): -C_α·α for small α, |F_y| ≤ μ_y·Fz.
    pub fn lateral_force_n(&self, slip_angle_rad: f64, vertical_load_n: f64) -> f64 {
        if lifted_off(vertical_load_n) {
            return 0.0;
        }
        match self {
            Tyre::Linear {
                cornering_stiffness_n_per_rad,
                mu,
                ..
            } => {
                let cap = mu * vertical_load_n;
                (-cornering_stiffness_n_per_rad * slip_angle_rad).clamp(-cap, cap)
            }
            Tyre::MagicFormula(t) => -t.lateral.eval(slip_angle_rad, vertical_load_n),
        }
    }

    /// Pure-slip longitudinal force F_x(κ, Fz): +C_κ·κ for small κ, |F_x| ≤ μ_x·Fz.
    pub fn longitudinal_force_n(&self, slip_ratio: f64, vertical_load_n: f64) -> f64 {
        if lifted_off(vertical_load_n) {
            return 0.0;
        }
        match self {
            Tyre::Linear {
                longitudinal_stiffness_n,
                mu,
                ..
            } => {
                let cap = mu * vertical_load_n;
                (longitudinal_stiffness_n * slip_ratio).clamp(-cap, cap)
            }
            Tyre::MagicFormula(t) => t.longitudinal.eval(slip_ratio, vertical_load_n),
        }
    }

    /// Simple combined slip (physics.md §4.2, theoretical-slip scaling); returns (Fx, Fy).
    ///
    /// Magic Formula: the slip vector (s_x, s_y) = (κ, α) has magnitude σ = √(κ² + α²); each
    /// pure curve is evaluated at σ and scaled by its component's share, F_x = (κ/σ)·F_x0(σ),
    /// F_y = (α/σ)·F_y0(σ). The pure-slip values are reproduced exactly (σ = |κ| or |α|), and
    /// since (κ/σ)² + (α/σ)² = 1 the force stays inside the friction ellipse
    /// (F_x/μ_x F_z)² + (F_y/μ_y F_z)² ≤ 1. Practical slips (κ, α) are used instead of
    /// Pacejka's theoretical ones (κ/(1+κ), tan α/(1+κ)) because those are singular for a locked
    /// wheel (κ = -1) and do not give back the pure curves. Linear: the linear forces scaled
    /// down onto the circle μ·Fz when they exceed it.
    pub fn combined_forces_n(
        &self,
        slip_ratio: f64,
        slip_angle_rad: f64,
        vertical_load_n: f64,
    ) -> (f64, f64) {
        if lifted_off(vertical_load_n) {
            return (0.0, 0.0);
        }
        match self {
            Tyre::Linear {
                cornering_stiffness_n_per_rad,
                longitudinal_stiffness_n,
                mu,
            } => {
                let fx = longitudinal_stiffness_n * slip_ratio;
                let fy = -cornering_stiffness_n_per_rad * slip_angle_rad;
                let cap = mu * vertical_load_n;
                let f = fx.hypot(fy);
                if f > cap {
                    (fx * cap / f, fy * cap / f)
                } else {
                    (fx, fy)
                }
            }
            Tyre::MagicFormula(t) => {
                let sigma = slip_ratio.hypot(slip_angle_rad);
                if sigma == 0.0 {
                    return (0.0, 0.0);
                }
                let fx0 = t.longitudinal.eval(sigma, vertical_load_n);
                let fy0 = t.lateral.eval(sigma, vertical_load_n);
                (slip_ratio / sigma * fx0, -(slip_angle_rad / sigma) * fy0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn tyres() -> [(&'static str, MfTyre); 2] {
        [("bus_truck", MfTyre::bus_truck()), ("car", MfTyre::car())]
    }

    #[test]
    fn reference_sets_reproduce_the_stiffnesses_quoted_in_physics_md() {
        // physics.md §4.1: bus C_α 198 kN/rad, C_κ 520 kN; car 85 kN/rad, 108 kN (3 digits).
        let bus = MfTyre::bus_truck();
        let car = MfTyre::car();
        let rel = |a: f64, b: f64| (a - b).abs() / b;
        assert!(rel(bus.cornering_stiffness_n_per_rad(35e3), 198e3) < 5e-3);
        assert!(rel(bus.longitudinal_stiffness_n(35e3), 520e3) < 5e-3);
        assert!(rel(car.cornering_stiffness_n_per_rad(4850.0), 85e3) < 5e-3);
        assert!(rel(car.longitudinal_stiffness_n(4850.0), 108e3) < 1e-2);
    }

    #[test]
    fn slope_at_the_origin_is_bcd_and_scales_with_load() {
        for (name, t) in tyres() {
            let tyre = Tyre::MagicFormula(t);
            for fz in [
                0.5 * t.nominal_load_n,
                t.nominal_load_n,
                1.5 * t.nominal_load_n,
            ] {
                let h = 1e-6;
                let dfy = (tyre.lateral_force_n(h, fz) - tyre.lateral_force_n(-h, fz)) / (2.0 * h);
                let dfx = (tyre.longitudinal_force_n(h, fz) - tyre.longitudinal_force_n(-h, fz))
                    / (2.0 * h);
                // Central difference: O(h²) relative truncation, 1e-6 is far above it.
                let cy = t.lateral.b * t.lateral.c * t.lateral.mu * fz;
                let cx = t.longitudinal.b * t.longitudinal.c * t.longitudinal.mu * fz;
                assert!((dfy + cy).abs() < 1e-6 * cy, "{name}: {dfy} vs -{cy}");
                assert!((dfx - cx).abs() < 1e-6 * cx, "{name}: {dfx} vs {cx}");
            }
        }
    }

    #[test]
    fn peak_force_is_mu_times_load() {
        for (name, t) in tyres() {
            let tyre = Tyre::MagicFormula(t);
            let fz = t.nominal_load_n;
            let peak_y = (0..=20_000)
                .map(|i| tyre.lateral_force_n(i as f64 * 1e-4, fz).abs())
                .fold(0.0, f64::max);
            let peak_x = (0..=20_000)
                .map(|i| tyre.longitudinal_force_n(i as f64 * 1e-4, fz).abs())
                .fold(0.0, f64::max);
            // The sine reaches 1 where C·atan(..) = π/2; a 1e-4 grid misses it by < 1e-6 relative.
            assert!(
                (peak_y / (t.lateral.mu * fz) - 1.0).abs() < 1e-5,
                "{name}: {peak_y}"
            );
            assert!(
                (peak_x / (t.longitudinal.mu * fz) - 1.0).abs() < 1e-5,
                "{name}: {peak_x}"
            );
        }
    }

    #[test]
    fn lifted_wheel_gives_no_force() {
        for tyre in [
            Tyre::MagicFormula(MfTyre::car()),
            Tyre::Linear {
                cornering_stiffness_n_per_rad: 8e4,
                longitudinal_stiffness_n: 1e5,
                mu: 1.0,
            },
        ] {
            for fz in [0.0, -100.0] {
                assert_eq!(tyre.lateral_force_n(0.1, fz), 0.0);
                assert_eq!(tyre.longitudinal_force_n(0.1, fz), 0.0);
                assert_eq!(tyre.combined_forces_n(0.1, 0.1, fz), (0.0, 0.0));
            }
        }
    }

    #[test]
    fn linear_tyre_equals_the_magic_formula_for_small_slip_when_bcd_matches() {
        for (name, t) in tyres() {
            let fz = t.nominal_load_n;
            let lin = Tyre::Linear {
                cornering_stiffness_n_per_rad: t.cornering_stiffness_n_per_rad(fz),
                longitudinal_stiffness_n: t.longitudinal_stiffness_n(fz),
                mu: t.lateral.mu,
            };
            let mf = Tyre::MagicFormula(t);
            for s in [1e-5, -3e-5, 1e-4] {
                // The MF deviates from its tangent by O((Bs)²) relative: (12.4e-4)² ~ 1.5e-6.
                let (a, b) = (lin.lateral_force_n(s, fz), mf.lateral_force_n(s, fz));
                assert!((a - b).abs() < 2e-6 * a.abs(), "{name} {s}: {a} {b}");
                let (a, b) = (
                    lin.longitudinal_force_n(s, fz),
                    mf.longitudinal_force_n(s, fz),
                );
                assert!((a - b).abs() < 2e-6 * a.abs(), "{name} {s}: {a} {b}");
            }
        }
    }

    #[test]
    fn combined_slip_gives_back_the_pure_curves() {
        let tyre = Tyre::MagicFormula(MfTyre::bus_truck());
        for s in [-0.3, -0.02, 0.05, 0.4] {
            let (fx, fy) = tyre.combined_forces_n(s, 0.0, 30e3);
            assert!((fx - tyre.longitudinal_force_n(s, 30e3)).abs() < 1e-9 * fx.abs());
            assert_eq!(fy, 0.0);
            let (fx, fy) = tyre.combined_forces_n(0.0, s, 30e3);
            assert!((fy - tyre.lateral_force_n(s, 30e3)).abs() < 1e-9 * fy.abs());
            assert_eq!(fx, 0.0);
        }
    }

    proptest! {
        #[test]
        fn forces_are_odd_and_bounded_by_mu_fz(
            slip in -1.5f64..1.5,
            fz in 100.0f64..60_000.0,
            which in 0usize..2,
        ) {
            let t = tyres()[which].1;
            let tyre = Tyre::MagicFormula(t);
            let fy = tyre.lateral_force_n(slip, fz);
            let fx = tyre.longitudinal_force_n(slip, fz);
            prop_assert!((fy + tyre.lateral_force_n(-slip, fz)).abs() <= 1e-9 * fz);
            prop_assert!((fx + tyre.longitudinal_force_n(-slip, fz)).abs() <= 1e-9 * fz);
            prop_assert!(fy.abs() <= t.lateral.mu * fz * (1.0 + 1e-12));
            prop_assert!(fx.abs() <= t.longitudinal.mu * fz * (1.0 + 1e-12));
            // ISO: the lateral force opposes the slip angle, the longitudinal one follows κ.
            prop_assert!(fy * slip <= 0.0 && fx * slip >= 0.0);
        }

        #[test]
        fn combined_forces_stay_inside_the_friction_ellipse(
            kappa in -1.0f64..1.0,
            alpha in -0.8f64..0.8,
            fz in 100.0f64..60_000.0,
            which in 0usize..2,
        ) {
            let t = tyres()[which].1;
            let (fx, fy) = Tyre::MagicFormula(t).combined_forces_n(kappa, alpha, fz);
            let u = (fx / (t.longitudinal.mu * fz)).powi(2) + (fy / (t.lateral.mu * fz)).powi(2);
            prop_assert!(u <= 1.0 + 1e-12, "ellipse {u}");
            let lin = Tyre::Linear {
                cornering_stiffness_n_per_rad: t.cornering_stiffness_n_per_rad(fz),
                longitudinal_stiffness_n: t.longitudinal_stiffness_n(fz),
                mu: t.lateral.mu,
            };
            let (fx, fy) = lin.combined_forces_n(kappa, alpha, fz);
            prop_assert!(fx.hypot(fy) <= t.lateral.mu * fz * (1.0 + 1e-12));
        }
    }
}
