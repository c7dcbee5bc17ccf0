//! Initial-value integration of `y' = rhs(t, y)` on a uniform output grid: fixed-step RK4,
//! adaptive Dormand-Prince 5(4) with its continuous extension, and an L-stable Rosenbrock
//! method (Shampine-Reichelt, MATLAB's `ode23s`) for stiff systems such as hydraulics with oil
//! compressibility.
//!
//! All three share one driver contract: the caller gives a start, an end and an output step;
//! the result holds the state at `t0 + k·output_step_s`, `k = 0, 1, ...` up to `t_end`, whatever
//! steps the method took internally. Between its own steps a method interpolates (DP54: the
//! fourth-order dense output of Hairer, Nørsett & Wanner, "Solving ODEs I", §II.6; Stiff: the
//! cubic Hermite interpolant of the two step ends and their derivatives), so the output grid
//! never forces small steps.

use nalgebra::{DMatrix, DVector};

use super::error::SimError;

/// An integration method and its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Classical fourth-order Runge-Kutta with a fixed step, which must divide the output step
    /// into a whole number of steps.
    Rk4 {
        /// Step size.
        step_s: f64,
    },
    /// Dormand-Prince 5(4), error control on the 5th-order solution (local extrapolation), PI or standard step control.
    DormandPrince54 {
        /// Relative tolerance per component.
        rtol: f64,
        /// Absolute tolerance per component.
        atol: f64,
        /// Largest step the controller may take.
        max_step_s: f64,
    },
    /// L-stable linearly implicit (Rosenbrock, e.g. the ode23s/Shampine-Reichelt (2,3) pair or ROS3P/RODAS) or TR-BDF2,
    /// finite-difference Jacobian, nalgebra LU. For the stiff hydraulics (oil compressibility).
    ///
    /// Implemented as the Shampine-Reichelt (2,3) pair of `ode23s` (SIAM J. Sci. Comput. 18(1),
    /// 1997): an L-stable second-order Rosenbrock step with a third-order error estimate, a
    /// forward-difference Jacobian and time derivative every step, one LU of `I - h·d·J` per
    /// step (d = 1/(2 + √2)).
    Stiff {
        /// Relative tolerance per component.
        rtol: f64,
        /// Absolute tolerance per component.
        atol: f64,
        /// Largest step the controller may take.
        max_step_s: f64,
    },
}

/// Work done by an integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    /// Steps kept.
    pub steps_accepted: usize,
    /// Steps rejected by the error test (and retried smaller).
    pub steps_rejected: usize,
    /// Calls of the right-hand side, including those for Jacobians.
    pub rhs_evaluations: usize,
    /// Finite-difference Jacobians formed.
    pub jacobian_evaluations: usize,
}

/// States on a uniform time grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Output times, `t0 + k·output_step_s`.
    pub times_s: Vec<f64>,
    /// Number of state components.
    pub n_states: usize,
    /// Row-major: (times, n_states).
    pub states: Vec<f64>,
    /// Work done.
    pub stats: SolverStats,
}

impl Trajectory {
    /// Number of output times.
    pub fn len(&self) -> usize {
        self.times_s.len()
    }

    /// Whether there are no output times.
    pub fn is_empty(&self) -> bool {
        self.times_s.is_empty()
    }

    /// The state at output time `i`.
    pub fn state(&self, i: usize) -> &[f64] {
        &self.states[i * self.n_states..(i + 1) * self.n_states]
    }

    /// Component `j` at every output time.
    pub fn component(&self, j: usize) -> Vec<f64> {
        self.states
            .chunks_exact(self.n_states.max(1))
            .map(|row| row[j])
            .collect()
    }
}

/// Steps an adaptive method may take before it gives up (`SimError::TooManySteps`).
pub const MAX_STEPS: usize = 2_000_000;

/// Integrates y' = rhs(t, y) from t0 to t_end and returns the state on the uniform output grid t0 + k·output_step_s
/// (dense output between steps: DP54's continuous extension; the stiff method's interpolant or cubic Hermite).
/// Rk4's step must divide output_step_s by a whole number (else an error). Non-finite state: SimError::Diverged.
///
/// The grid runs up to the last `t0 + k·output_step_s` not after `t_end_s` (within 1e-9 of a
/// step, so `t_end` itself is included when it is on the grid); `t_end_s == t0_s` gives one point.
pub fn integrate<F: FnMut(f64, &[f64], &mut [f64])>(
    method: &Method,
    rhs: F,
    t0_s: f64,
    y0: &[f64],
    t_end_s: f64,
    output_step_s: f64,
) -> Result<Trajectory, SimError> {
    check_grid(t0_s, y0, t_end_s, output_step_s)?;
    let times_s = grid(t0_s, t_end_s, output_step_s);
    let mut out = Output::new(times_s, y0.len(), None);
    let stats = run(method, rhs, y0, output_step_s, &mut out)?;
    Ok(Trajectory {
        times_s: out.times_s,
        n_states: out.n_states,
        states: out.states,
        stats,
    })
}

/// [`integrate`] without storing the trajectory: `observe(t, y)` sees the state at every
/// output time, `t0` included, in order, the moment it is known; an `Err` from it stops the
/// integration and is returned. For long runs that reduce the states to metrics as they go.
pub fn integrate_observed<F, O>(
    method: &Method,
    rhs: F,
    t0_s: f64,
    y0: &[f64],
    t_end_s: f64,
    output_step_s: f64,
    mut observe: O,
) -> Result<SolverStats, SimError>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64]) -> Result<(), SimError>,
{
    check_grid(t0_s, y0, t_end_s, output_step_s)?;
    let times_s = grid(t0_s, t_end_s, output_step_s);
    let mut out = Output::new(times_s, y0.len(), Some(&mut observe));
    out.push_row(y0)?;
    run(method, rhs, y0, output_step_s, &mut out)
}

/// [`integrate_observed`] whose observer also receives the derivative `rhs(t, y)` at every
/// output time, `observe(t, y, dy)`, for responses that are rates (accelerations). With
/// [`Method::Rk4`] that derivative is the next step's first stage, so the observer costs no
/// evaluation of `rhs` beyond the method's own (one at the last output time); the other methods
/// evaluate `rhs` once more at each output time.
pub fn integrate_observed_rates<F, O>(
    method: &Method,
    rhs: F,
    t0_s: f64,
    y0: &[f64],
    t_end_s: f64,
    output_step_s: f64,
    mut observe: O,
) -> Result<SolverStats, SimError>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64], &[f64]) -> Result<(), SimError>,
{
    check_grid(t0_s, y0, t_end_s, output_step_s)?;
    if let Method::Rk4 { step_s } = *method {
        let span = (t0_s, y0, t_end_s, output_step_s);
        return observed_from_t0(rhs, span, observe, |rhs, out, dy| {
            rk4(rhs, step_s, y0, output_step_s, out, Some(dy))
        });
    }
    let mut dy = vec![0.0; y0.len()];
    let rhs = std::cell::RefCell::new(rhs);
    let mut extra = 0;
    let mut stats = integrate_observed(
        method,
        |t, y, d| (rhs.borrow_mut())(t, y, d),
        t0_s,
        y0,
        t_end_s,
        output_step_s,
        |t, y| {
            (rhs.borrow_mut())(t, y, &mut dy);
            extra += 1;
            observe(t, y, &dy)
        },
    )?;
    stats.rhs_evaluations += extra;
    Ok(stats)
}

/// [`integrate_observed_rates`] whose observer, with [`Method::DormandPrince54`], receives at
/// each output time the derivative of the method's continuous extension instead of `rhs`
/// evaluated there: the dense output is a polynomial in time, its derivative costs a few
/// operations per state and is `rhs` itself at both ends of each step (the stages `k_1` and
/// `k_7`), so a run on a grid finer than its steps costs no evaluation per output time. It is
/// an approximation of the same order as the interpolated state, for rates that are responses
/// of their own (accelerations), not for quantities that must equal `rhs` at the output state.
/// The other methods behave as in [`integrate_observed_rates`].
pub fn integrate_observed_interpolated_rates<F, O>(
    method: &Method,
    rhs: F,
    t0_s: f64,
    y0: &[f64],
    t_end_s: f64,
    output_step_s: f64,
    observe: O,
) -> Result<SolverStats, SimError>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64], &[f64]) -> Result<(), SimError>,
{
    let Method::DormandPrince54 {
        rtol,
        atol,
        max_step_s,
    } = *method
    else {
        return integrate_observed_rates(method, rhs, t0_s, y0, t_end_s, output_step_s, observe);
    };
    check_grid(t0_s, y0, t_end_s, output_step_s)?;
    check_tolerances(rtol, atol, max_step_s)?;
    let span = (t0_s, y0, t_end_s, output_step_s);
    observed_from_t0(rhs, span, observe, |rhs, out, _| {
        dopri54(rhs, y0, Tol { rtol, atol }, max_step_s, out)
    })
}

/// The start of a run with a rates observer: `observe` sees `y0` and `rhs` there, then `method`
/// runs on the output grid `(t0, y0, t_end, output step)` from its second row, handing each
/// row and its derivative to `observe`, and is given `rhs` at `t0` (its first stage). The
/// evaluation at `t0` is counted.
fn observed_from_t0<F, O, M>(
    mut rhs: F,
    (t0_s, y0, t_end_s, output_step_s): (f64, &[f64], f64, f64),
    mut observe: O,
    method: M,
) -> Result<SolverStats, SimError>
where
    F: FnMut(f64, &[f64], &mut [f64]),
    O: FnMut(f64, &[f64], &[f64]) -> Result<(), SimError>,
    M: FnOnce(F, &mut Output<'_>, Vec<f64>) -> Result<SolverStats, SimError>,
{
    let mut dy = vec![0.0; y0.len()];
    rhs(t0_s, y0, &mut dy);
    observe(t0_s, y0, &dy)?;
    let mut out = Output::new(grid(t0_s, t_end_s, output_step_s), y0.len(), None);
    out.rates = Some(&mut observe);
    out.rows = 1;
    let mut stats = method(rhs, &mut out, dy)?;
    stats.rhs_evaluations += 1;
    Ok(stats)
}

/// The output times `t0 + k·output_step_s` up to `t_end` (within 1e-9 of a step).
fn grid(t0_s: f64, t_end_s: f64, output_step_s: f64) -> Vec<f64> {
    let n_out = ((t_end_s - t0_s) / output_step_s + 1e-9).floor() as usize + 1;
    (0..n_out)
        .map(|k| t0_s + k as f64 * output_step_s)
        .collect()
}

fn run<F: FnMut(f64, &[f64], &mut [f64])>(
    method: &Method,
    rhs: F,
    y0: &[f64],
    output_step_s: f64,
    out: &mut Output<'_>,
) -> Result<SolverStats, SimError> {
    if out.observer.is_none() {
        out.states.extend_from_slice(y0);
        out.rows = 1;
    }
    match *method {
        Method::Rk4 { step_s } => rk4(rhs, step_s, y0, output_step_s, out, None),
        Method::DormandPrince54 {
            rtol,
            atol,
            max_step_s,
        } => {
            check_tolerances(rtol, atol, max_step_s)?;
            dopri54(rhs, y0, Tol { rtol, atol }, max_step_s, out)
        }
        Method::Stiff {
            rtol,
            atol,
            max_step_s,
        } => {
            check_tolerances(rtol, atol, max_step_s)?;
            rosenbrock23(rhs, y0, Tol { rtol, atol }, max_step_s, out)
        }
    }
}

fn invalid(name: &str, reason: impl Into<String>) -> SimError {
    SimError::InvalidSettings {
        name: name.to_string(),
        reason: reason.into(),
    }
}

fn check_grid(t0_s: f64, y0: &[f64], t_end_s: f64, output_step_s: f64) -> Result<(), SimError> {
    if !t0_s.is_finite() {
        return Err(invalid("t0_s", "must be finite"));
    }
    if !t_end_s.is_finite() || t_end_s < t0_s {
        return Err(invalid("t_end_s", "must be finite and not before t0_s"));
    }
    if !(output_step_s.is_finite() && output_step_s > 0.0) {
        return Err(invalid("output_step_s", "must be finite and > 0"));
    }
    if (t_end_s - t0_s) / output_step_s > 1e8 {
        return Err(invalid(
            "output_step_s",
            "gives more than 1e8 output points; use a coarser output step",
        ));
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(invalid("y0", "every initial state must be finite"));
    }
    Ok(())
}

fn check_tolerances(rtol: f64, atol: f64, max_step_s: f64) -> Result<(), SimError> {
    // Below ~100 ulp the error estimate is rounding noise and the step collapses.
    if !(rtol.is_finite() && (1e-13..=1.0).contains(&rtol)) {
        return Err(invalid("rtol", "must be in [1e-13, 1]"));
    }
    if !(atol.is_finite() && atol > 0.0) {
        return Err(invalid("atol", "must be finite and > 0"));
    }
    if !(max_step_s.is_finite() && max_step_s > 0.0) {
        return Err(invalid("max_step_s", "must be finite and > 0"));
    }
    Ok(())
}

/// What an observer of the output grid is.
type Observer<'a> = &'a mut dyn FnMut(f64, &[f64]) -> Result<(), SimError>;
/// What an observer of the output grid and the derivative there is.
type RatesObserver<'a> = &'a mut dyn FnMut(f64, &[f64], &[f64]) -> Result<(), SimError>;

/// The output grid being filled: stored row by row, or handed to an observer row by row (then
/// `states` holds only the row being filled).
struct Output<'a> {
    times_s: Vec<f64>,
    n_states: usize,
    states: Vec<f64>,
    /// Rows completed.
    rows: usize,
    observer: Option<Observer<'a>>,
    /// Set instead of `observer` by [`integrate_observed_rates`] (fixed-step RK4) and
    /// [`integrate_observed_interpolated_rates`] (DP54).
    rates: Option<RatesObserver<'a>>,
}

impl<'a> Output<'a> {
    fn new(times_s: Vec<f64>, n_states: usize, observer: Option<Observer<'a>>) -> Self {
        let capacity = if observer.is_some() {
            n_states
        } else {
            times_s.len() * n_states
        };
        Self {
            times_s,
            n_states,
            states: Vec::with_capacity(capacity),
            rows: 0,
            observer,
            rates: None,
        }
    }

    /// Index of the next output time still to fill.
    fn next(&self) -> usize {
        self.rows
    }

    fn done(&self) -> bool {
        if self.n_states == 0 {
            return true;
        }
        self.next() >= self.times_s.len()
    }

    fn last_time(&self) -> f64 {
        *self.times_s.last().expect("grid has at least t0")
    }

    /// Appends one component of the current row; a completed row is counted (and observed).
    fn push(&mut self, v: f64) -> Result<(), SimError> {
        self.states.push(v);
        let filled = if self.observer.is_some() {
            self.states.len()
        } else {
            self.states.len() - self.rows * self.n_states
        };
        if filled == self.n_states {
            self.complete_row()?;
        }
        Ok(())
    }

    /// Appends a whole row.
    fn push_row(&mut self, y: &[f64]) -> Result<(), SimError> {
        self.states.extend_from_slice(y);
        self.complete_row()
    }

    /// Hands a whole row and the derivative there to the rates observer.
    fn push_row_rates(&mut self, y: &[f64], dy: &[f64]) -> Result<(), SimError> {
        let t = self.times_s[self.rows];
        self.rows += 1;
        match self.rates.as_mut() {
            Some(observe) => observe(t, y, dy),
            None => Ok(()),
        }
    }

    fn complete_row(&mut self) -> Result<(), SimError> {
        let t = self.times_s[self.rows];
        self.rows += 1;
        if let Some(observe) = self.observer.as_mut() {
            observe(t, &self.states)?;
            self.states.clear();
        }
        Ok(())
    }
}

#[derive(Clone, Copy)]
struct Tol {
    rtol: f64,
    atol: f64,
}

impl Tol {
    /// RMS norm of `err` scaled by `atol + rtol·max(|y0|, |y1|)` (Hairer's choice).
    fn norm(&self, err: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        let n = err.len().max(1) as f64;
        let s: f64 = err
            .iter()
            .zip(y0.iter().zip(y1))
            .map(|(e, (a, b))| {
                let sk = self.atol + self.rtol * a.abs().max(b.abs());
                (e / sk).powi(2)
            })
            .sum();
        (s / n).sqrt()
    }
}

fn diverged(t_s: f64, y: &[f64]) -> Result<(), SimError> {
    if y.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SimError::Diverged { t_s })
    }
}

/// Fixed-step RK4; `first_rate`, when known, is `rhs` at the initial state (the first step's
/// first stage). With a rates observer in `out`, the derivative at each output time is the next
/// step's first stage.
fn rk4<F: FnMut(f64, &[f64], &mut [f64])>(
    mut rhs: F,
    step_s: f64,
    y0: &[f64],
    output_step_s: f64,
    out: &mut Output<'_>,
    first_rate: Option<Vec<f64>>,
) -> Result<SolverStats, SimError> {
    if !(step_s.is_finite() && step_s > 0.0) {
        return Err(invalid("step_s", "must be finite and > 0"));
    }
    let ratio = output_step_s / step_s;
    let per_output = ratio.round();
    if per_output < 1.0 || (ratio - per_output).abs() > 1e-9 * ratio.max(1.0) {
        return Err(invalid(
            "step_s",
            format!(
                "must divide output_step_s = {output_step_s} s into a whole number of steps (ratio {ratio})"
            ),
        ));
    }
    let per_output = per_output as usize;
    let n = y0.len();
    let h = output_step_s / per_output as f64;
    let mut y = y0.to_vec();
    let [mut k1, mut k2, mut k3, mut k4, mut tmp] = std::array::from_fn(|_| vec![0.0; n]);
    // Whether k1 already holds rhs at (t, y) of the coming step.
    let mut have_k1 = false;
    if let Some(rate) = first_rate {
        k1 = rate;
        have_k1 = true;
    }
    let mut stats = SolverStats::default();
    let t0 = out.times_s[0];
    while !out.done() {
        let k_out = out.next();
        let t_base = t0 + (k_out - 1) as f64 * output_step_s;
        for s in 0..per_output {
            let t = t_base + s as f64 * h;
            if !have_k1 {
                rhs(t, &y, &mut k1);
                stats.rhs_evaluations += 1;
            }
            have_k1 = false;
            for i in 0..n {
                tmp[i] = y[i] + 0.5 * h * k1[i];
            }
            rhs(t + 0.5 * h, &tmp, &mut k2);
            for i in 0..n {
                tmp[i] = y[i] + 0.5 * h * k2[i];
            }
            rhs(t + 0.5 * h, &tmp, &mut k3);
            for i in 0..n {
                tmp[i] = y[i] + h * k3[i];
            }
            // The last stage of an output interval is at that output time exactly, as the next
            // step's first stage will be (right-hand sides that remember recent times hit).
            let t_next = if s + 1 == per_output {
                t0 + k_out as f64 * output_step_s
            } else {
                t + h
            };
            rhs(t_next, &tmp, &mut k4);
            for i in 0..n {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            stats.steps_accepted += 1;
            stats.rhs_evaluations += 3;
            diverged(t + h, &y)?;
        }
        if out.rates.is_some() {
            // The next step starts at this output time, t_base + output_step_s as it will
            // compute it, from this state: its first stage is the derivative observed here.
            rhs(t0 + k_out as f64 * output_step_s, &y, &mut k1);
            stats.rhs_evaluations += 1;
            have_k1 = true;
            out.push_row_rates(&y, &k1)?;
        } else {
            out.push_row(&y)?;
        }
    }
    Ok(stats)
}

/// Initial step from Hairer, Nørsett & Wanner I, §II.4 (`hinit` of DOPRI5), for a method whose
/// error estimate is of order `order`.
fn initial_step<F: FnMut(f64, &[f64], &mut [f64])>(
    rhs: &mut F,
    t: f64,
    y: &[f64],
    f0: &[f64],
    tol: Tol,
    order: f64,
    max_step_s: f64,
) -> f64 {
    let n = y.len();
    let zeros = vec![0.0; n];
    let d0 = tol.norm(y, y, &zeros);
    let d1 = tol.norm(f0, y, &zeros);
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h0 = h0.min(max_step_s);
    let y1: Vec<f64> = y.iter().zip(f0).map(|(a, b)| a + h0 * b).collect();
    let mut f1 = vec![0.0; n];
    rhs(t + h0, &y1, &mut f1);
    let diff: Vec<f64> = f1.iter().zip(f0).map(|(a, b)| a - b).collect();
    let d2 = tol.norm(&diff, y, &zeros) / h0;
    let dm = d1.max(d2);
    let h1 = if !dm.is_finite() {
        h0
    } else if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(1.0 / (order + 1.0))
    };
    (100.0 * h0).min(h1).min(max_step_s)
}

/// Dormand-Prince 5(4) tableau (Hairer, Nørsett & Wanner I, Table II.5.2).
mod dp {
    pub const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
    pub const A: [[f64; 6]; 7] = [
        [0.0; 6],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
            0.0,
        ],
        [
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
        ],
    ];
    // The 5th-order weights are A's last row (FSAL): the 7th stage is f at the new point.
    /// 5th minus 4th-order weights.
    pub const E: [f64; 7] = [
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ];
    /// Dense output coefficients (DOPRI5's `d1..d7`, Shampine 1986).
    pub const D: [f64; 7] = [
        -12715105075.0 / 11282082432.0,
        0.0,
        87487479700.0 / 32700410799.0,
        -10690763975.0 / 1880347072.0,
        701980252875.0 / 199316789632.0,
        -1453857185.0 / 822651844.0,
        69997945.0 / 29380423.0,
    ];
}

fn dopri54<F: FnMut(f64, &[f64], &mut [f64])>(
    mut rhs: F,
    y0: &[f64],
    tol: Tol,
    max_step_s: f64,
    out: &mut Output<'_>,
) -> Result<SolverStats, SimError> {
    let n = y0.len();
    let mut stats = SolverStats::default();
    if out.done() {
        return Ok(stats);
    }
    let t_end = out.last_time();
    let mut t = out.times_s[0];
    let mut y = y0.to_vec();
    let mut k: [Vec<f64>; 7] = std::array::from_fn(|_| vec![0.0; n]);
    let mut ytmp = vec![0.0; n];
    let mut ynew = vec![0.0; n];
    let mut err = vec![0.0; n];
    let mut rcont: [Vec<f64>; 5] = std::array::from_fn(|_| vec![0.0; n]);
    // The state and its rate at an output time, for a rates observer.
    let (mut yq, mut dyq) = if out.rates.is_some() {
        (vec![0.0; n], vec![0.0; n])
    } else {
        (Vec::new(), Vec::new())
    };
    rhs(t, &y, &mut k[0]);
    stats.rhs_evaluations += 1;
    diverged(t, &k[0])?;
    let mut h = initial_step(&mut rhs, t, &y, &k[0], tol, 4.0, max_step_s);
    stats.rhs_evaluations += 1;
    // PI controller of DOPRI5 (Hairer & Wanner I, §II.4 and IV.2): beta = 0.04.
    const BETA: f64 = 0.04;
    const EXPO1: f64 = 0.2 - BETA * 0.75;
    const SAFE: f64 = 0.9;
    let mut fac_old: f64 = 1e-4;
    let mut last_rejected = false;
    loop {
        if stats.steps_accepted + stats.steps_rejected >= MAX_STEPS {
            return Err(SimError::TooManySteps { t_s: t });
        }
        let floor = 16.0 * f64::EPSILON * t.abs().max(1e-300);
        if h < floor {
            return Err(SimError::StepSizeTooSmall { t_s: t });
        }
        let last = t + h >= t_end - floor;
        if last {
            h = t_end - t;
        }
        for s in 1..7 {
            for i in 0..n {
                let mut acc = 0.0;
                for (j, kj) in k.iter().enumerate().take(s) {
                    acc += dp::A[s][j] * kj[i];
                }
                ytmp[i] = y[i] + h * acc;
            }
            if s == 6 {
                ynew.copy_from_slice(&ytmp);
            }
            rhs(t + dp::C[s] * h, &ytmp, &mut k[s]);
        }
        stats.rhs_evaluations += 6;
        for i in 0..n {
            let mut acc = 0.0;
            for (s, ks) in k.iter().enumerate() {
                acc += dp::E[s] * ks[i];
            }
            err[i] = h * acc;
        }
        let e = tol.norm(&err, &y, &ynew);
        if !e.is_finite() {
            // A non-finite stage: shrink hard and retry; if the state itself is gone, stop.
            if ynew.iter().all(|v| v.is_finite()) || h > floor * 1e3 {
                stats.steps_rejected += 1;
                h *= 0.1;
                last_rejected = true;
                continue;
            }
            return Err(SimError::Diverged { t_s: t + h });
        }
        let fac11 = e.powf(EXPO1);
        if e <= 1.0 {
            // Accepted: dense output on [t, t + h], then FSAL.
            let t_new = if last { t_end } else { t + h };
            for i in 0..n {
                let ydiff = ynew[i] - y[i];
                let bspl = h * k[0][i] - ydiff;
                rcont[0][i] = y[i];
                rcont[1][i] = ydiff;
                rcont[2][i] = bspl;
                rcont[3][i] = ydiff - h * k[6][i] - bspl;
                let mut acc = 0.0;
                for (s, ks) in k.iter().enumerate() {
                    acc += dp::D[s] * ks[i];
                }
                rcont[4][i] = h * acc;
            }
            while !out.done() && out.times_s[out.next()] <= t_new + floor {
                let tq = out.times_s[out.next()];
                let theta = ((tq - t) / h).clamp(0.0, 1.0);
                let theta1 = 1.0 - theta;
                if out.rates.is_some() {
                    // The state and d/dt of the dense output (below), written out by the
                    // product rule: with a = r3 + θ₁r4, b = r2 + θa, c = r1 + θ₁b,
                    // y = r0 + θc and dy/dθ = c + θ(θ₁(a - θr4) - b).
                    #[allow(clippy::needless_range_loop)] // five arrays indexed alike
                    for i in 0..n {
                        let a = rcont[3][i] + theta1 * rcont[4][i];
                        let b = rcont[2][i] + theta * a;
                        let c = rcont[1][i] + theta1 * b;
                        yq[i] = rcont[0][i] + theta * c;
                        dyq[i] = (c + theta * (theta1 * (a - theta * rcont[4][i]) - b)) / h;
                    }
                    out.push_row_rates(&yq, &dyq)?;
                    continue;
                }
                #[allow(clippy::needless_range_loop)] // five arrays indexed alike
                for i in 0..n {
                    let v = rcont[0][i]
                        + theta
                            * (rcont[1][i]
                                + theta1
                                    * (rcont[2][i] + theta * (rcont[3][i] + theta1 * rcont[4][i])));
                    out.push(v)?;
                }
            }
            stats.steps_accepted += 1;
            y.copy_from_slice(&ynew);
            let k7 = std::mem::take(&mut k[6]);
            k[6] = std::mem::replace(&mut k[0], k7);
            t = t_new;
            diverged(t, &y)?;
            if out.done() {
                return Ok(stats);
            }
            // h_new = h / fac with fac in [1/10, 5]: the step grows at most 10x, shrinks at most 5x.
            let fac = (fac11 / fac_old.powf(BETA) / SAFE).clamp(0.1, 5.0);
            fac_old = e.max(1e-4);
            let mut h_new = (h / fac).min(max_step_s);
            if last_rejected {
                h_new = h_new.min(h);
            }
            last_rejected = false;
            h = h_new;
        } else {
            stats.steps_rejected += 1;
            h /= (fac11 / SAFE).min(5.0);
            last_rejected = true;
        }
    }
}

/// The Shampine-Reichelt (2,3) Rosenbrock pair of `ode23s`.
fn rosenbrock23<F: FnMut(f64, &[f64], &mut [f64])>(
    mut rhs: F,
    y0: &[f64],
    tol: Tol,
    max_step_s: f64,
    out: &mut Output<'_>,
) -> Result<SolverStats, SimError> {
    let n = y0.len();
    let mut stats = SolverStats::default();
    if out.done() {
        return Ok(stats);
    }
    // d = 1/(2 + √2) makes the method L-stable; e32 = 6 + √2.
    let d = 1.0 / (2.0 + std::f64::consts::SQRT_2);
    let e32 = 6.0 + std::f64::consts::SQRT_2;
    let t_end = out.last_time();
    let mut t = out.times_s[0];
    let mut y = y0.to_vec();
    let mut f0 = vec![0.0; n];
    rhs(t, &y, &mut f0);
    stats.rhs_evaluations += 1;
    diverged(t, &f0)?;
    let mut h = initial_step(&mut rhs, t, &y, &f0, tol, 2.0, max_step_s);
    stats.rhs_evaluations += 1;
    let mut ytmp = vec![0.0; n];
    let mut ynew = vec![0.0; n];
    let mut f1 = vec![0.0; n];
    let mut f2 = vec![0.0; n];
    let mut fpert = vec![0.0; n];
    let mut jac = DMatrix::<f64>::zeros(n, n);
    let mut dfdt = vec![0.0; n];
    let mut need_jacobian = true;
    let sqrt_eps = f64::EPSILON.sqrt();
    loop {
        if stats.steps_accepted + stats.steps_rejected >= MAX_STEPS {
            return Err(SimError::TooManySteps { t_s: t });
        }
        let floor = 16.0 * f64::EPSILON * t.abs().max(1e-300);
        if h < floor {
            return Err(SimError::StepSizeTooSmall { t_s: t });
        }
        if need_jacobian {
            // Forward differences: n extra calls, plus one for ∂f/∂t.
            for j in 0..n {
                let dy = sqrt_eps * y[j].abs().max(tol.atol / tol.rtol).max(1e-8);
                ytmp.copy_from_slice(&y);
                ytmp[j] += dy;
                let dy = ytmp[j] - y[j];
                rhs(t, &ytmp, &mut fpert);
                for i in 0..n {
                    jac[(i, j)] = (fpert[i] - f0[i]) / dy;
                }
            }
            let dt = sqrt_eps * t.abs().max(h).max(1e-8);
            rhs(t + dt, &y, &mut fpert);
            for i in 0..n {
                dfdt[i] = (fpert[i] - f0[i]) / dt;
            }
            stats.rhs_evaluations += n + 1;
            stats.jacobian_evaluations += 1;
            need_jacobian = false;
        }
        let last = t + h >= t_end - floor;
        if last {
            h = t_end - t;
        }
        let w = DMatrix::<f64>::identity(n, n) - &jac * (h * d);
        let lu = w.lu();
        let solve = |b: Vec<f64>| -> Option<Vec<f64>> {
            lu.solve(&DVector::from_vec(b)).map(|v| v.data.into())
        };
        let hd = h * d;
        let Some(k1) = solve((0..n).map(|i| f0[i] + hd * dfdt[i]).collect()) else {
            stats.steps_rejected += 1;
            h *= 0.25;
            continue;
        };
        for i in 0..n {
            ytmp[i] = y[i] + 0.5 * h * k1[i];
        }
        rhs(t + 0.5 * h, &ytmp, &mut f1);
        let Some(mut k2) = solve((0..n).map(|i| f1[i] - k1[i]).collect()) else {
            stats.steps_rejected += 1;
            h *= 0.25;
            continue;
        };
        for i in 0..n {
            k2[i] += k1[i];
            ynew[i] = y[i] + h * k2[i];
        }
        let t_new = if last { t_end } else { t + h };
        rhs(t_new, &ynew, &mut f2);
        let Some(k3) = solve(
            (0..n)
                .map(|i| f2[i] - e32 * (k2[i] - f1[i]) - 2.0 * (k1[i] - f0[i]) + hd * dfdt[i])
                .collect(),
        ) else {
            stats.steps_rejected += 1;
            h *= 0.25;
            continue;
        };
        stats.rhs_evaluations += 2;
        let err: Vec<f64> = (0..n)
            .map(|i| h / 6.0 * (k1[i] - 2.0 * k2[i] + k3[i]))
            .collect();
        let e = tol.norm(&err, &y, &ynew);
        if !e.is_finite() {
            if h > floor * 1e3 {
                stats.steps_rejected += 1;
                h *= 0.1;
                continue;
            }
            return Err(SimError::Diverged { t_s: t + h });
        }
        if e <= 1.0 {
            // Cubic Hermite interpolation from (y, f0) and (ynew, f2): third order, matching
            // the error estimate, and continuous with continuous slope across steps.
            while !out.done() && out.times_s[out.next()] <= t_new + floor {
                let tq = out.times_s[out.next()];
                let s = ((tq - t) / h).clamp(0.0, 1.0);
                let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
                let h10 = s * (1.0 - s) * (1.0 - s);
                let h01 = s * s * (3.0 - 2.0 * s);
                let h11 = s * s * (s - 1.0);
                for i in 0..n {
                    out.push(h00 * y[i] + h10 * h * f0[i] + h01 * ynew[i] + h11 * h * f2[i])?;
                }
            }
            stats.steps_accepted += 1;
            t = t_new;
            y.copy_from_slice(&ynew);
            f0.copy_from_slice(&f2);
            diverged(t, &y)?;
            if out.done() {
                return Ok(stats);
            }
            need_jacobian = true;
            // Error of order 3: h_new = h·0.8·e^(-1/3), growth at most 5x, as in ode23s.
            let fac = (0.8 * e.max(1e-12).powf(-1.0 / 3.0)).clamp(0.1, 5.0);
            h = (h * fac).min(max_step_s);
        } else {
            stats.steps_rejected += 1;
            let fac = (0.8 * e.powf(-1.0 / 3.0)).clamp(0.1, 0.5);
            h *= fac;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn dp(rtol: f64) -> Method {
        Method::DormandPrince54 {
            rtol,
            atol: rtol * 1e-3,
            max_step_s: 1.0,
        }
    }

    fn stiff(rtol: f64) -> Method {
        Method::Stiff {
            rtol,
            atol: rtol * 1e-3,
            max_step_s: 1.0,
        }
    }

    fn decay(_t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = -y[0];
    }

    fn oscillator(_t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = y[1];
        d[1] = -y[0];
    }

    #[test]
    fn the_rates_observer_sees_the_states_of_integrate_and_their_derivative() {
        // The harmonic oscillator: y = (cos t, -sin t), y' = (-sin t, -cos t). RK4 with two
        // steps per output and DP54, against the stored trajectory of `integrate` and the
        // right-hand side evaluated at each output state.
        for method in [Method::Rk4 { step_s: 0.005 }, dp(1e-9)] {
            let stored = integrate(&method, oscillator, 0.0, &[1.0, 0.0], 2.0, 0.01).unwrap();
            let mut rows = 0;
            let stats = integrate_observed_rates(
                &method,
                oscillator,
                0.0,
                &[1.0, 0.0],
                2.0,
                0.01,
                |t, y, dy| {
                    assert_eq!(y, stored.state(rows), "{method:?} at {t}");
                    assert_eq!(t, stored.times_s[rows]);
                    let mut f = [0.0; 2];
                    oscillator(t, y, &mut f);
                    assert_eq!(dy, f, "{method:?} at {t}");
                    // And close to the exact derivative (RK4's error at h = 5 ms is ~1e-10).
                    assert!((dy[0] + t.sin()).abs() < 1e-8 && (dy[1] + t.cos()).abs() < 1e-8);
                    rows += 1;
                    Ok(())
                },
            )
            .unwrap();
            assert_eq!(rows, stored.len());
            if let Method::Rk4 { .. } = method {
                // Four stages a step and one more at the last output: the observer's derivatives
                // are the steps' first stages.
                assert_eq!(stats.rhs_evaluations, 4 * stats.steps_accepted + 1);
                assert_eq!(stats.steps_accepted, 400);
            } else {
                assert_eq!(
                    stats.rhs_evaluations,
                    stored.stats.rhs_evaluations + stored.len()
                );
            }
        }
        // An error from the observer stops the run and is returned.
        let e = integrate_observed_rates(
            &Method::Rk4 { step_s: 0.01 },
            decay,
            0.0,
            &[1.0],
            1.0,
            0.01,
            |t, _, _| {
                if t > 0.5 {
                    Err(SimError::Diverged { t_s: t })
                } else {
                    Ok(())
                }
            },
        );
        assert!(matches!(e, Err(SimError::Diverged { t_s }) if (t_s - 0.51).abs() < 1e-9));
    }

    fn max_error_decay(m: &Method) -> f64 {
        let tr = integrate(m, decay, 0.0, &[1.0], 5.0, 0.01).unwrap();
        tr.times_s
            .iter()
            .zip(tr.component(0))
            .map(|(t, y)| (y - (-t).exp()).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn rk4_matches_the_exponential_with_fourth_order_convergence() {
        let e1 = max_error_decay(&Method::Rk4 { step_s: 0.01 });
        let e2 = max_error_decay(&Method::Rk4 { step_s: 0.005 });
        // Leading-order ratio 2^4 = 16.
        assert!((14.0..18.0).contains(&(e1 / e2)), "{e1} {e2}");
    }

    #[test]
    fn rk4_step_that_does_not_divide_the_output_step_is_refused() {
        let r = integrate(
            &Method::Rk4 { step_s: 0.003 },
            decay,
            0.0,
            &[1.0],
            1.0,
            0.01,
        );
        assert!(matches!(r, Err(SimError::InvalidSettings { ref name, .. }) if name == "step_s"));
    }

    #[test]
    fn dormand_prince_global_error_scales_with_the_tolerance() {
        // Global error of a tolerance-proportional method is ~C·tol (Hairer I, §II.4): over
        // five decades of rtol the error/tol ratio should stay within a factor ~10, and the
        // error fall at least 1e4 over the 1e5 range.
        let errs: Vec<f64> = [1e-4, 1e-6, 1e-8, 1e-9]
            .iter()
            .map(|&r| max_error_decay(&dp(r)))
            .collect();
        for (e, r) in errs.iter().zip([1e-4, 1e-6, 1e-8, 1e-9]) {
            assert!(*e < 10.0 * r, "error {e} at rtol {r}");
        }
        assert!(errs[0] / errs[3] > 1e4, "{errs:?}");
    }

    #[test]
    fn dormand_prince_follows_the_harmonic_oscillator_over_ten_periods() {
        let tr = integrate(&dp(1e-9), oscillator, 0.0, &[1.0, 0.0], 20.0 * PI, 0.05).unwrap();
        let worst = tr
            .times_s
            .iter()
            .enumerate()
            .map(|(i, t)| (tr.state(i)[0] - t.cos()).abs() + (tr.state(i)[1] + t.sin()).abs())
            .fold(0.0, f64::max);
        // Global error grows about linearly with the ~60 rad span: 1e-9 · 60 · safety 10.
        assert!(worst < 1e-6, "{worst}");
    }

    #[test]
    fn dormand_prince_energy_drift_of_an_undamped_oscillator_stays_at_the_tolerance() {
        let mut drifts = Vec::new();
        for rtol in [1e-5, 1e-8] {
            let tr = integrate(&dp(rtol), oscillator, 0.0, &[1.0, 0.0], 100.0, 0.1).unwrap();
            let drift = (0..tr.len())
                .map(|i| {
                    let s = tr.state(i);
                    (0.5 * (s[0] * s[0] + s[1] * s[1]) - 0.5).abs()
                })
                .fold(0.0, f64::max);
            // Per-step local errors of size ~tol accumulate over ~100/h steps; an explicit
            // RK is not symplectic, so the drift is a small multiple of tol·T, here < 20·tol·T.
            eprintln!("rtol {rtol}: energy drift {drift:e} over 100 s");
            // Per-step local errors of ~tol accumulate over the 16 periods (an explicit RK is not
            // symplectic): measured ~9·rtol; bound 20·rtol, i.e. at the tolerance's order.
            assert!(drift < 20.0 * rtol, "rtol {rtol}: drift {drift}");
            drifts.push(drift);
        }
        // Tolerance proportionality: 1000x tighter rtol gives ~1000x less drift (within 3x).
        let ratio = drifts[0] / drifts[1];
        assert!((333.0..3000.0).contains(&ratio), "{ratio}");
    }

    #[test]
    fn dormand_prince_dense_output_is_accurate_between_steps() {
        // A large max step forces several outputs per step: each is interpolated.
        let m = Method::DormandPrince54 {
            rtol: 1e-8,
            atol: 1e-11,
            max_step_s: 10.0,
        };
        let tr = integrate(&m, oscillator, 0.0, &[1.0, 0.0], 10.0, 0.001).unwrap();
        assert!(tr.stats.steps_accepted * 20 < tr.len(), "{:?}", tr.stats);
        let worst = tr
            .times_s
            .iter()
            .zip(tr.component(0))
            .map(|(t, y)| (y - t.cos()).abs())
            .fold(0.0, f64::max);
        // The 4th-order interpolant's error is of the order of the local error (~tol).
        assert!(worst < 1e-6, "{worst}");
    }

    #[test]
    fn interpolated_rates_are_the_dense_outputs_derivative_and_cost_no_evaluation() {
        // The oscillator y = (cos t, -sin t) with DP54 steps far longer than the 1 ms grid: the
        // observer sees the states of `integrate` (the same dense output) and rates within the
        // interpolant's error of the exact y' = (-sin t, -cos t), for no rhs call per output.
        let m = Method::DormandPrince54 {
            rtol: 1e-8,
            atol: 1e-11,
            max_step_s: 10.0,
        };
        let stored = integrate(&m, oscillator, 0.0, &[1.0, 0.0], 10.0, 0.001).unwrap();
        let (mut rows, mut worst) = (0, 0.0_f64);
        let stats = integrate_observed_interpolated_rates(
            &m,
            oscillator,
            0.0,
            &[1.0, 0.0],
            10.0,
            0.001,
            |t, y, dy| {
                let want = stored.state(rows);
                for (a, b) in y.iter().zip(want) {
                    assert!((a - b).abs() <= 1e-15, "{t}: {a} vs {b}");
                }
                worst = worst.max((dy[0] + t.sin()).abs().max((dy[1] + t.cos()).abs()));
                rows += 1;
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(rows, stored.len());
        // Steps of ~0.5 s against a 1e-8 tolerance: the derivative of the fourth-order
        // interpolant is within ~1e-7 (measured 2e-8), where the state is within ~1e-8.
        assert!(worst < 1e-6, "{worst}");
        // One evaluation at t0 for the observer beyond the integration's own.
        assert_eq!(stats.rhs_evaluations, stored.stats.rhs_evaluations + 1);
        // Other methods: as integrate_observed_rates.
        let rk4 = Method::Rk4 { step_s: 0.005 };
        let a = integrate_observed_interpolated_rates(
            &rk4,
            oscillator,
            0.0,
            &[1.0, 0.0],
            1.0,
            0.01,
            |_, _, _| Ok(()),
        );
        let b =
            integrate_observed_rates(&rk4, oscillator, 0.0, &[1.0, 0.0], 1.0, 0.01, |_, _, _| {
                Ok(())
            });
        assert_eq!(a.unwrap(), b.unwrap());
    }

    /// y' = A y with eigenvalues -1 and -1e6: A = [[-1, 0], [1e6 - 1, -1e6]]... written so that
    /// y1 = e^-t, y2 = e^-t + (y2(0) - 1)·e^-1e6·t with y1(0) = 1.
    fn stiff_linear(_t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = -y[0];
        d[1] = -1e6 * (y[1] - y[0]) - y[0];
    }

    fn stiff_exact(t: f64) -> [f64; 2] {
        [(-t).exp(), (-t).exp() + (2.0 - 1.0) * (-1e6 * t).exp()]
    }

    #[test]
    fn stiff_linear_problem_matches_its_analytic_solution() {
        // Check: y2' = -1e6 (y2 - y1) - y1 with y2 = e^-t + c e^-1e6 t gives
        // -e^-t - 1e6 c e^-1e6t = -1e6 c e^-1e6t - e^-t. ✓
        let tr = integrate(&stiff(1e-6), stiff_linear, 0.0, &[1.0, 2.0], 10.0, 0.1).unwrap();
        for (i, &t) in tr.times_s.iter().enumerate() {
            let ex = stiff_exact(t);
            for (j, ex_j) in ex.iter().enumerate() {
                // Error-per-step control: the global error is about the number of steps
                // (~1e2 here) times rtol = 1e-6, so 1e-3 relative, plus atol.
                assert!(
                    (tr.state(i)[j] - ex_j).abs() < 1e-3 * ex_j.abs() + 1e-8,
                    "t {t} j {j}: {} vs {ex_j}",
                    tr.state(i)[j]
                );
            }
        }
        // Explicit DP54 is held to |hλ| ≲ 3.3 by stability: ≥ 10 s · 1e6 / 3.3 ≈ 3e6 steps,
        // which exceeds MAX_STEPS; over 0.01 s it needs ~3000. The stiff method's step is set
        // by accuracy on the slow e^-t alone: a 2nd-order step with local error ~h³/6 ≤ rtol has
        // h ≈ (6e-6)^(1/3) ≈ 0.018 s, so ~550 steps over 10 s (measured 474).
        eprintln!("stiff linear to 10 s: {:?}", tr.stats);
        assert!(tr.stats.steps_accepted < 1000, "{:?}", tr.stats);
        let dp_short = integrate(&dp(1e-6), stiff_linear, 0.0, &[1.0, 2.0], 0.01, 0.01).unwrap();
        eprintln!(
            "DP54 on the stiff linear system to 0.01 s: {:?}",
            dp_short.stats
        );
        assert!(dp_short.stats.steps_accepted > 2500, "{:?}", dp_short.stats);
    }

    fn robertson(_t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        d[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1];
        d[2] = 3e7 * y[1] * y[1];
    }

    #[test]
    fn stiff_method_solves_robertson_against_reference_values_with_far_fewer_steps_than_dp54() {
        // Reference at t = 40: the SUNDIALS CVODE examples manual (cvRobx) prints 0.71583,
        // 9.1856e-6, 0.28416; the digits below are the usual high-accuracy values (Radau IIA
        // at rtol 1e-12, e.g. SciPy solve_ivp(method="Radau"), as quoted with Hairer & Wanner,
        // "Solving ODEs II", §IV.1 for this problem).
        let reference = [
            0.715_827_068_719_4,
            9.185_534_764_558e-6,
            0.284_163_745_745_83,
        ];
        let m = Method::Stiff {
            rtol: 1e-6,
            atol: 1e-10,
            max_step_s: 100.0,
        };
        let tr = integrate(&m, robertson, 0.0, &[1.0, 0.0, 0.0], 40.0, 40.0).unwrap();
        let y = tr.state(1);
        for j in 0..3 {
            // rtol 1e-6 per step; a global error of 1e-4 relative is a generous multiple.
            assert!(
                (y[j] - reference[j]).abs() < 1e-4 * reference[j],
                "component {j}: {} vs {}",
                y[j],
                reference[j]
            );
        }
        let md = Method::DormandPrince54 {
            rtol: 1e-6,
            atol: 1e-10,
            max_step_s: 100.0,
        };
        let trd = integrate(&md, robertson, 0.0, &[1.0, 0.0, 0.0], 40.0, 40.0).unwrap();
        let yd = trd.state(1);
        assert!((yd[0] - reference[0]).abs() < 1e-4);
        eprintln!(
            "Robertson to t = 40: stiff {:?}, DP54 {:?}",
            tr.stats, trd.stats
        );
        assert!(
            tr.stats.steps_accepted * 20 < trd.stats.steps_accepted,
            "stiff {:?} dp {:?}",
            tr.stats,
            trd.stats
        );
    }

    #[test]
    fn stiff_method_converges_on_the_exponential_and_its_hermite_output_is_accurate() {
        let m = Method::Stiff {
            rtol: 1e-7,
            atol: 1e-10,
            max_step_s: 10.0,
        };
        let tr = integrate(&m, oscillator, 0.0, &[1.0, 0.0], 10.0, 0.001).unwrap();
        assert!(tr.stats.steps_accepted * 5 < tr.len());
        let worst = tr
            .times_s
            .iter()
            .zip(tr.component(0))
            .map(|(t, y)| (y - t.cos()).abs())
            .fold(0.0, f64::max);
        // Second-order steps at rtol 1e-7 over 10 s: global error ~1e-5.
        assert!(worst < 1e-4, "{worst}");
        let e6 = max_error_decay(&stiff(1e-6));
        let e9 = max_error_decay(&stiff(1e-9));
        assert!(e6 < 1e-4 && e9 < 1e-7 && e6 / e9 > 100.0, "{e6} {e9}");
    }

    #[test]
    fn non_finite_state_is_reported_as_divergence() {
        // y' = y², y(0) = 1 blows up at t = 1.
        let blow = |_t: f64, y: &[f64], d: &mut [f64]| d[0] = y[0] * y[0];
        for m in [Method::Rk4 { step_s: 0.01 }, dp(1e-6), stiff(1e-6)] {
            let r = integrate(&m, blow, 0.0, &[1.0], 2.0, 0.1);
            assert!(
                matches!(
                    r,
                    Err(SimError::Diverged { .. })
                        | Err(SimError::StepSizeTooSmall { .. })
                        | Err(SimError::TooManySteps { .. })
                ),
                "{m:?}: {r:?}"
            );
            if let Err(SimError::Diverged { t_s })
            | Err(SimError::StepSizeTooSmall { t_s })
            | Err(SimError::TooManySteps { t_s }) = r
            {
                assert!((0.9..=1.1).contains(&t_s), "{m:?}: {t_s}");
            }
        }
    }

    #[test]
    fn output_grid_includes_the_end_and_bad_settings_are_refused() {
        let tr = integrate(&dp(1e-6), decay, 0.0, &[1.0], 1.0, 0.1).unwrap();
        assert_eq!(tr.len(), 11);
        assert!((tr.times_s[10] - 1.0).abs() < 1e-12);
        let one = integrate(&dp(1e-6), decay, 2.0, &[1.0], 2.0, 0.1).unwrap();
        assert_eq!(one.len(), 1);
        for (m, name) in [
            (
                Method::DormandPrince54 {
                    rtol: 0.0,
                    atol: 1e-6,
                    max_step_s: 1.0,
                },
                "rtol",
            ),
            (
                Method::Stiff {
                    rtol: 1e-6,
                    atol: -1.0,
                    max_step_s: 1.0,
                },
                "atol",
            ),
            (
                Method::Stiff {
                    rtol: 1e-6,
                    atol: 1e-6,
                    max_step_s: f64::NAN,
                },
                "max_step_s",
            ),
        ] {
            let r = integrate(&m, decay, 0.0, &[1.0], 1.0, 0.1);
            assert!(
                matches!(r, Err(SimError::InvalidSettings { name: ref n, .. }) if n == name),
                "{r:?}"
            );
        }
        let r = integrate(&dp(1e-6), decay, 1.0, &[1.0], 0.0, 0.1);
        assert!(matches!(r, Err(SimError::InvalidSettings { .. })));
    }
}
