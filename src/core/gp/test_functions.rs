//! Standard test functions of surrogates, shared by the GP's unit tests and the criterion
//! benches (`benches/core.rs` includes this file by path), so neither keeps its own copy.

/// The borehole function (Morris, Mitchell and Ylvisaker 1993; Virtual Library of Simulation
/// Experiments, Surjanovic and Bingham), water flow in m³/yr, a standard 8-input test of
/// surrogates, at a unit-box point mapped to its physical ranges: rw, r, Tu, Hu, Tl, Hl, L, Kw.
pub fn borehole(u: &[f64]) -> f64 {
    let s = |k: usize, lo: f64, hi: f64| lo + u[k] * (hi - lo);
    let (rw, r, tu, hu) = (
        s(0, 0.05, 0.15),
        s(1, 100.0, 50_000.0),
        s(2, 63_070.0, 115_600.0),
        s(3, 990.0, 1_110.0),
    );
    let (tl, hl, l, kw) = (
        s(4, 63.1, 116.0),
        s(5, 700.0, 820.0),
        s(6, 1_120.0, 1_680.0),
        s(7, 9_855.0, 12_045.0),
    );
    let lr = (r / rw).ln();
    2.0 * std::f64::consts::PI * tu * (hu - hl)
        / (lr * (1.0 + 2.0 * l * tu / (lr * rw * rw * kw) + tu / tl))
}

/// The Hartmann 6-input function on the unit box (Virtual Library of Simulation Experiments,
/// Surjanovic and Bingham): `-Σ_i α_i exp(-Σ_j A_ij (x_j - P_ij)²)`, four peaked bumps, a
/// standard hard case for surrogates from few points.
pub fn hartmann6(u: &[f64]) -> f64 {
    const ALPHA: [f64; 4] = [1.0, 1.2, 3.0, 3.2];
    const A: [[f64; 6]; 4] = [
        [10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
        [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
        [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
        [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
    ];
    const P: [[f64; 6]; 4] = [
        [0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886],
        [0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991],
        [0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650],
        [0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381],
    ];
    -(0..4)
        .map(|i| {
            let inner: f64 = (0..6).map(|j| A[i][j] * (u[j] - P[i][j]).powi(2)).sum();
            ALPHA[i] * (-inner).exp()
        })
        .sum::<f64>()
}

/// Branin-Hoo on the unit square mapped to `[-5, 10] x [0, 15]` (a = 1, b = 5.1/(4π²), c = 5/π,
/// r = 6, s = 10, t = 1/(8π); Surjanovic & Bingham, Virtual Library of Simulation Experiments).
pub fn branin(u: &[f64]) -> f64 {
    use std::f64::consts::PI;
    let (x1, x2) = (-5.0 + 15.0 * u[0], 15.0 * u[1]);
    let (b, c, t) = (5.1 / (4.0 * PI * PI), 5.0 / PI, 1.0 / (8.0 * PI));
    (x2 - b * x1 * x1 + c * x1 - 6.0).powi(2) + 10.0 * (1.0 - t) * x1.cos() + 10.0
}
