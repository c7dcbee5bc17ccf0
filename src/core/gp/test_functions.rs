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
