//! Road inputs: ISO 8608 random roads and deterministic profiles (steps, bumps, sines, tables).
//!
//! **Wheel placement.** A model places wheel `i` at `x = v·t - l_i`, `l_i` its distance behind
//! the front axle, so each axle sees the front axle's input delayed by `l_i / v` (the wheelbase
//! delay). The vertical road velocity under a wheel is `slope(x)·v`
//! ([`RoadProfile::velocity_m_per_s`]). Every profile is defined for negative `x` too (flat for
//! the deterministic ones before their feature, the random road everywhere).
//!
//! **ISO 8608 classes.** `Gd(n) = Gd(n0)·(n/n0)^-2` with `n0 = 0.1` cycles/m; the class value
//! [`RoadClass::gd_n0_m3`] is the class's **geometric mean** (A = 16·10⁻⁶ m³, each class 4×
//! the previous), not its upper bound (the Agostinacchio et al. 2014 convention, k = 3…9, gives
//! the upper bounds, twice the means, i.e. √2 × the rms).
//!
//! **Synthesis** (sum of harmonics, Da Silva 2004 as in physics.md §2.2):
//! `z(x) = Σ_i A_i cos(2π n_i x - φ_i)` over `N` equal bins of `[n_min, n_max]`, `n_i` the bin
//! centres, `φ_i ~ U(0, 2π)` from `ChaCha8Rng::seed_from_u64(seed)`. The amplitude is
//! `A_i = √(2 ∫_bin Gd(n) dn) = √(2 Gd(n0) n0² (1/n_a - 1/n_b))`, the exact bin integral
//! rather than `Gd(n_i)·Δn`, so the variance equals `∫ Gd dn` over the band for any `N`. The
//! pattern of the harmonics recurs every `1/Δn = N/(n_max - n_min)` m (with every phase
//! advanced by the same angle): choose `N` so that this exceeds the distance driven.
//!
//! **Left and right tracks** ([`TrackCorrelation`]): identical, independent (second phase
//! set), or coherent at low frequency as in herbertmartinsgomes/Road-Profile-Generation-by-ISO-
//! 8608: `c_R = √γ·c_L + √(1-γ)·c_indep` per harmonic with `γ(n) = n_c²/(n_c² + n²)`, which is
//! then the magnitude-squared coherence of the two tracks (each track keeps the class PSD in
//! expectation). The left track is the same for a seed whatever the correlation option.
//!
//! **Evaluation.** With `n_i = n_c + iΔn` (`n_c` the first bin centre),
//! `z(x) = Re[e^{j2π n_c x} S(x)]`, `S(x) = Σ c_i e^{j2π iΔn x}` periodic in `1/Δn`. `S` and
//! `S'` are tabulated once per track by two inverse FFTs at `M ≥ 16 N` nodes per period
//! (at least 16 nodes per period of `S`'s fastest term) and interpolated by cubic Hermite, so a
//! call costs O(1) instead of O(N); `slope` is the exact derivative of the interpolated `z`.
//! The interpolation error is of order `(2π/16)⁴/384 ≈ 6·10⁻⁵` of the amplitude of the fastest
//! terms ([`RandomRoad::elevation_direct_m`] is the plain sum, for checks).

use super::error::SimError;
use nalgebra::Complex;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use std::f64::consts::PI;

/// ISO 8608 reference spatial frequency `n0` (cycles/m).
pub const N0_CYCLES_PER_M: f64 = 0.1;

/// An ISO 8608 road class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RoadClass {
    /// Very good.
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H.
    H,
}

impl RoadClass {
    /// Every class, A to H.
    pub const ALL: [RoadClass; 8] = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
        RoadClass::F,
        RoadClass::G,
        RoadClass::H,
    ];

    /// The class of a letter (`"A"` to `"H"`, either case).
    pub fn from_letter(s: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|c| c.letter().eq_ignore_ascii_case(s.trim()))
    }

    /// The class letter.
    pub fn letter(self) -> &'static str {
        ["A", "B", "C", "D", "E", "F", "G", "H"][self as usize]
    }

    /// `Gd(n0)` at `n0 = 0.1` cycles/m (m³): the class's **geometric mean**, `16·4^k·10⁻⁶` for
    /// the k-th class from A (A 16, B 64, C 256, D 1024 ... H 262144 ·10⁻⁶ m³). Class bounds
    /// are half and twice this.
    pub fn gd_n0_m3(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }
}

/// A side of the vehicle (a wheel track).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// Left track.
    Left,
    /// Right track.
    Right,
}

impl Side {
    fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// How the right track of a random road relates to the left one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrackCorrelation {
    /// Both tracks are the same profile (pure heave and pitch, no roll input).
    Identical,
    /// Independent phases (conservative: the largest roll input).
    Independent,
    /// Magnitude-squared coherence `γ(n) = n_c²/(n_c² + n²)`: long waves shared, short waves
    /// independent (physics.md §2.2 (iii), there with `n_c = 0.01` cycles/m).
    LowFrequencyCoherent {
        /// `n_c` (cycles/m).
        cutoff_cycles_per_m: f64,
    },
}

/// How many synthesised roads [`RandomRoad::shared`] keeps (a job uses one; a few jobs run at
/// once).
pub const SHARED_ROADS: usize = 4;

/// The settings of an ISO 8608 random road.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomRoadSpec {
    /// Roughness class (its geometric-mean `Gd(n0)`).
    pub class: RoadClass,
    /// Lowest spatial frequency (cycles/m), > 0.
    pub n_min_cycles_per_m: f64,
    /// Highest spatial frequency (cycles/m), > `n_min`.
    pub n_max_cycles_per_m: f64,
    /// Number of harmonics, 1 to [`MAX_COMPONENTS`].
    pub components: usize,
    /// Left/right relation.
    pub correlation: TrackCorrelation,
    /// Seed of the phases.
    pub seed: u64,
}

/// Most harmonics a random road takes (its tables then take 16 MiB per track).
pub const MAX_COMPONENTS: usize = 32_768;
/// Table nodes per harmonic, at least (16 nodes per period of the fastest term of `S`).
const NODES_PER_COMPONENT: usize = 16;

/// A synthesised ISO 8608 road, two tracks.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomRoad {
    spec: RandomRoadSpec,
    /// Bin centres `n_i` (cycles/m).
    freqs: Vec<f64>,
    /// Complex amplitudes `A_i e^{-jφ_i}` per track: `z = Re Σ c_i e^{j 2π n_i x}`.
    coeffs: [Vec<Complex<f64>>; 2],
    period_m: f64,
    dx_m: f64,
    /// First bin centre `n_c` (cycles/m), the carrier of `z = Re[e^{j2π n_c x} S(x)]`.
    carrier_cycles_per_m: f64,
    /// `S` and `S'` tabulated per track over one period.
    s: [Vec<Complex<f64>>; 2],
    ds: [Vec<Complex<f64>>; 2],
}

/// Wheels that follow each other along one path at fixed distances behind the first (a
/// vehicle's axles): [`RandomRoad::elevations_following_m`] takes the road's carrier once for
/// all of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Followers<const N: usize> {
    behind_m: [f64; N],
    /// `e^{-j2π n_c l_k}`: the carrier's turn over each follower's distance behind.
    turn: [Complex<f64>; N],
}

impl RandomRoad {
    /// Synthesises the road of `spec`; refuses bad bands, component counts or cutoffs.
    pub fn new(spec: &RandomRoadSpec) -> Result<Self, SimError> {
        let (lo, hi) = (spec.n_min_cycles_per_m, spec.n_max_cycles_per_m);
        if !(lo.is_finite() && lo > 0.0) {
            return Err(out_of_range(
                "n_min_cycles_per_m",
                lo,
                f64::MIN_POSITIVE,
                hi,
            ));
        }
        if !(hi.is_finite() && hi > lo) {
            return Err(out_of_range("n_max_cycles_per_m", hi, lo, f64::MAX));
        }
        if !(1..=MAX_COMPONENTS).contains(&spec.components) {
            return Err(out_of_range(
                "components",
                spec.components as f64,
                1.0,
                MAX_COMPONENTS as f64,
            ));
        }
        if let TrackCorrelation::LowFrequencyCoherent {
            cutoff_cycles_per_m: nc,
        } = spec.correlation
            && !(nc.is_finite() && nc > 0.0)
        {
            return Err(out_of_range(
                "cutoff_cycles_per_m",
                nc,
                f64::MIN_POSITIVE,
                f64::MAX,
            ));
        }
        let n = spec.components;
        let dn = (hi - lo) / n as f64;
        let period_m = 1.0 / dn;
        let m = (NODES_PER_COMPONENT * n).next_power_of_two();

        let gd0 = spec.class.gd_n0_m3();
        let n0 = N0_CYCLES_PER_M;
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        let phase_l: Vec<f64> = (0..n).map(|_| 2.0 * PI * rng.random::<f64>()).collect();
        let phase_r: Vec<f64> = (0..n).map(|_| 2.0 * PI * rng.random::<f64>()).collect();
        let mut freqs = Vec::with_capacity(n);
        let mut left = Vec::with_capacity(n);
        let mut right = Vec::with_capacity(n);
        for i in 0..n {
            let (na, nb) = (lo + i as f64 * dn, lo + (i + 1) as f64 * dn);
            let ni = 0.5 * (na + nb);
            let amp = (2.0 * gd0 * n0 * n0 * (1.0 / na - 1.0 / nb)).sqrt();
            let cl = Complex::from_polar(amp, -phase_l[i]);
            let ci = Complex::from_polar(amp, -phase_r[i]);
            let cr = match spec.correlation {
                TrackCorrelation::Identical => cl,
                TrackCorrelation::Independent => ci,
                TrackCorrelation::LowFrequencyCoherent {
                    cutoff_cycles_per_m: nc,
                } => {
                    let g = nc * nc / (nc * nc + ni * ni);
                    cl * g.sqrt() + ci * (1.0 - g).sqrt()
                }
            };
            freqs.push(ni);
            left.push(cl);
            right.push(cr);
        }

        let dx_m = period_m / m as f64;
        let twiddles = twiddles(m);
        let tabulate = |c: &[Complex<f64>]| {
            let mut sb = vec![Complex::new(0.0, 0.0); m];
            let mut db = vec![Complex::new(0.0, 0.0); m];
            for (i, &ci) in c.iter().enumerate() {
                sb[i] = ci;
                db[i] = ci * Complex::new(0.0, 2.0 * PI * i as f64 * dn);
            }
            inverse_fft(&mut sb, &twiddles);
            inverse_fft(&mut db, &twiddles);
            (sb, db)
        };
        let (sl, dl) = tabulate(&left);
        let (sr, dr) = if spec.correlation == TrackCorrelation::Identical {
            (sl.clone(), dl.clone())
        } else {
            tabulate(&right)
        };
        Ok(Self {
            spec: spec.clone(),
            freqs,
            coeffs: [left, right],
            period_m,
            dx_m,
            carrier_cycles_per_m: lo + 0.5 * dn,
            s: [sl, sr],
            ds: [dl, dr],
        })
    }

    /// The settings it was built from.
    pub fn spec(&self) -> &RandomRoadSpec {
        &self.spec
    }

    /// The distance after which the harmonics' pattern recurs, `N/(n_max - n_min)` (m).
    pub fn period_m(&self) -> f64 {
        self.period_m
    }

    /// The expected rms elevation of either track, `[Gd(n0) n0² (1/n_min - 1/n_max)]^½` (m).
    pub fn rms_expected_m(&self) -> f64 {
        let n0 = N0_CYCLES_PER_M;
        (self.spec.class.gd_n0_m3()
            * n0
            * n0
            * (1.0 / self.spec.n_min_cycles_per_m - 1.0 / self.spec.n_max_cycles_per_m))
            .sqrt()
    }

    /// The harmonics of a track: bin-centre frequency (cycles/m), amplitude (m), phase
    /// `φ` (rad) of `A cos(2π n x - φ)`.
    pub fn harmonics(&self, side: Side) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        self.freqs
            .iter()
            .zip(&self.coeffs[side.index()])
            .map(|(&n, c)| (n, c.norm(), -c.arg()))
    }

    /// The road of `spec`, synthesised once and shared: the samples of a job drive the road of
    /// the job's settings and seed, so they share its synthesis (two inverse FFTs of up to 32 k
    /// points) instead of repeating it per sample. The last [`SHARED_ROADS`] roads are kept.
    pub fn shared(spec: &RandomRoadSpec) -> Result<std::sync::Arc<Self>, SimError> {
        use std::sync::{Arc, Mutex, PoisonError};
        static ROADS: Mutex<Vec<(RandomRoadSpec, Arc<RandomRoad>)>> = Mutex::new(Vec::new());
        let lock = || ROADS.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((_, road)) = lock().iter().find(|(s, _)| s == spec) {
            return Ok(Arc::clone(road));
        }
        let road = Arc::new(Self::new(spec)?);
        let mut roads = lock();
        if roads.len() >= SHARED_ROADS {
            roads.remove(0);
        }
        roads.push((spec.clone(), Arc::clone(&road)));
        Ok(road)
    }

    /// Elevation (m) at distance `x_m`, interpolated from the table.
    pub fn elevation_m(&self, side: Side, x_m: f64) -> f64 {
        self.hermite(side, x_m).0
    }

    /// Elevations (m) of the left and right tracks at distance `x_m`: [`elevation_m`] of both
    /// sides, sharing the table position and the carrier (a vehicle's axle stands on both).
    ///
    /// [`elevation_m`]: Self::elevation_m
    pub fn elevations_m(&self, x_m: f64) -> [f64; 2] {
        let carrier = Complex::from_polar(1.0, 2.0 * PI * self.carrier_cycles_per_m * x_m);
        self.tracks_at(x_m, carrier)
    }

    /// Wheels that follow a leader along one path `behind_m[k]` behind it (a vehicle's axles),
    /// for [`elevations_following_m`](Self::elevations_following_m).
    pub fn followers<const N: usize>(&self, behind_m: [f64; N]) -> Followers<N> {
        let w = 2.0 * PI * self.carrier_cycles_per_m;
        Followers {
            behind_m,
            turn: behind_m.map(|l| Complex::from_polar(1.0, -(w * l))),
        }
    }

    /// Elevations (m) of both tracks under each follower when the leader is at `x_m`:
    /// [`elevations_m`](Self::elevations_m) at `x_m - l_k`, with the carrier evaluated once,
    /// at the leader, and turned by each follower's fixed offset
    /// (`e^{j2π n_c (x - l)} = e^{j2π n_c x} e^{-j2π n_c l}`): one `sincos` a position for all
    /// of them. Equal to rounding of the carrier's angle (a few ulp of `2π n_c x`); exactly
    /// equal for a follower at 0.
    pub fn elevations_following_m<const N: usize>(
        &self,
        x_m: f64,
        followers: &Followers<N>,
    ) -> [[f64; 2]; N] {
        let lead = Complex::from_polar(1.0, 2.0 * PI * self.carrier_cycles_per_m * x_m);
        std::array::from_fn(|k| {
            self.tracks_at(x_m - followers.behind_m[k], lead * followers.turn[k])
        })
    }

    /// Both tracks' elevations at `x_m` given the carrier there.
    fn tracks_at(&self, x_m: f64, carrier: Complex<f64>) -> [f64; 2] {
        let Some((k, k1, t)) = self.table_position(x_m) else {
            return [0.0; 2];
        };
        let b = hermite_basis(t, self.dx_m);
        [0, 1].map(|i| {
            let (s, ds) = (&self.s[i], &self.ds[i]);
            let value = s[k] * b[0] + ds[k] * b[1] + s[k1] * b[2] + ds[k1] * b[3];
            (carrier * value).re
        })
    }

    /// `dz/dx` at `x_m`: the derivative of the interpolant [`elevation_m`](Self::elevation_m).
    pub fn slope(&self, side: Side, x_m: f64) -> f64 {
        self.hermite(side, x_m).1
    }

    /// Elevation by the plain sum of harmonics, O(N) per call (for checks).
    pub fn elevation_direct_m(&self, side: Side, x_m: f64) -> f64 {
        let x = x_m;
        self.freqs
            .iter()
            .zip(&self.coeffs[side.index()])
            .map(|(&n, c)| (c * Complex::from_polar(1.0, 2.0 * PI * n * x)).re)
            .sum()
    }

    /// Slope by the plain sum of harmonics, O(N) per call (for checks).
    pub fn slope_direct(&self, side: Side, x_m: f64) -> f64 {
        let x = x_m;
        self.freqs
            .iter()
            .zip(&self.coeffs[side.index()])
            .map(|(&n, c)| {
                (c * Complex::new(0.0, 2.0 * PI * n) * Complex::from_polar(1.0, 2.0 * PI * n * x))
                    .re
            })
            .sum()
    }

    fn hermite(&self, side: Side, x_m: f64) -> (f64, f64) {
        let Some((k, k1, t)) = self.table_position(x_m) else {
            return (0.0, 0.0);
        };
        let (s, ds) = (&self.s[side.index()], &self.ds[side.index()]);
        let h = self.dx_m;
        let b = hermite_basis(t, h);
        let value = s[k] * b[0] + ds[k] * b[1] + s[k1] * b[2] + ds[k1] * b[3];
        let t2 = t * t;
        let deriv = s[k] * ((6.0 * t2 - 6.0 * t) / h)
            + ds[k] * (3.0 * t2 - 4.0 * t + 1.0)
            + s[k1] * ((-6.0 * t2 + 6.0 * t) / h)
            + ds[k1] * (3.0 * t2 - 2.0 * t);
        let w = 2.0 * PI * self.carrier_cycles_per_m;
        let carrier = Complex::from_polar(1.0, w * x_m);
        let z = (carrier * value).re;
        let dz = (carrier * (value * Complex::new(0.0, w) + deriv)).re;
        (z, dz)
    }

    /// The table interval holding distance `x_m` (the road repeats every period): its ends `k`
    /// and `k1` and the position `t` in [0, 1] between them; `None` for a non-finite distance.
    fn table_position(&self, x_m: f64) -> Option<(usize, usize, f64)> {
        if !x_m.is_finite() {
            return None;
        }
        let m = self.s[0].len();
        let u = x_m.rem_euclid(self.period_m) / self.dx_m;
        let k = (u.floor() as usize).min(m - 1);
        let t = (u - k as f64).clamp(0.0, 1.0);
        Some((k, (k + 1) % m, t))
    }
}

/// The cubic Hermite basis at `t` in [0, 1] of an interval of length `h`: the weights of the
/// values and slopes at its two ends, `[h00, h h10, h01, h h11]`.
fn hermite_basis(t: f64, h: f64) -> [f64; 4] {
    let (t2, t3) = (t * t, t * t * t);
    [
        2.0 * t3 - 3.0 * t2 + 1.0,
        (t3 - 2.0 * t2 + t) * h,
        -2.0 * t3 + 3.0 * t2,
        (t3 - t2) * h,
    ]
}

fn out_of_range(name: &str, value: f64, min: f64, max: f64) -> SimError {
    SimError::OutOfRange {
        name: name.to_string(),
        value,
        min,
        max,
    }
}

/// `e^{+j 2π k/m}` for `k < m/2`.
fn twiddles(m: usize) -> Vec<Complex<f64>> {
    (0..m / 2)
        .map(|k| Complex::from_polar(1.0, 2.0 * PI * k as f64 / m as f64))
        .collect()
}

/// Unnormalised inverse DFT in place, `X_k = Σ_i x_i e^{+j 2π i k/m}`, radix 2 (`m` a power of
/// two), with `twiddles(m)`.
fn inverse_fft(buf: &mut [Complex<f64>], tw: &[Complex<f64>]) {
    let m = buf.len();
    if m <= 1 {
        return;
    }
    debug_assert!(m.is_power_of_two());
    let bits = m.trailing_zeros();
    for i in 0..m {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if j > i {
            buf.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= m {
        let stride = m / len;
        for start in (0..m).step_by(len) {
            for k in 0..len / 2 {
                let w = tw[k * stride];
                let a = buf[start + k];
                let b = buf[start + k + len / 2] * w;
                buf[start + k] = a + b;
                buf[start + k + len / 2] = a - b;
            }
        }
        len *= 2;
    }
}

/// A road input under the wheels.
#[derive(Debug, Clone, PartialEq)]
pub enum RoadProfile {
    /// Level road.
    Flat,
    /// Step of `height_m` at distance `at_m`, rising over `rise_m` as a half-cosine
    /// `h (1 - cos(π (x - at)/rise))/2`. With `rise_m = 0` it is a true step: the elevation
    /// jumps at `at_m` and the slope is 0 everywhere (a true step has no slope, so a model
    /// using `slope·v` for the road velocity sees no velocity impulse; give a short rise
    /// instead).
    Step {
        /// Height (m), may be negative.
        height_m: f64,
        /// Where the rise starts (m).
        at_m: f64,
        /// Length of the rise (m), ≥ 0.
        rise_m: f64,
    },
    /// `h sin(π (x - at)/L)` for `x` in `[at, at + L]`, flat elsewhere.
    HalfSineBump {
        /// Height (m), negative for a pothole.
        height_m: f64,
        /// Length `L` (m), > 0.
        length_m: f64,
        /// Where it starts (m).
        at_m: f64,
    },
    /// `A sin(2π x/λ)` everywhere.
    Sine {
        /// Amplitude `A` (m).
        amplitude_m: f64,
        /// Wavelength `λ` (m), > 0.
        wavelength_m: f64,
    },
    /// An ISO 8608 random road, two tracks.
    Random(RandomRoad),
    /// A road file given by the user: distance and elevation, linear interpolation, flat
    /// beyond the ends (the end elevations held). Build it with [`RoadProfile::table`], which
    /// validates; at a node the slope is that of the segment ahead.
    Table {
        /// Distances (m), strictly increasing.
        x_m: Vec<f64>,
        /// Elevations (m).
        z_m: Vec<f64>,
    },
    /// `profile` under the wheels of `side` only, flat under the other side (e.g. paper 001's
    /// left-front step). The random road already has two tracks; wrapping it keeps one.
    OneSide {
        /// The side that sees `profile`.
        side: Side,
        /// The profile of that side.
        profile: Box<RoadProfile>,
    },
}

impl RoadProfile {
    /// A validated [`RoadProfile::Table`]: equal lengths, at least 2 points, finite values,
    /// strictly increasing distances.
    pub fn table(x_m: Vec<f64>, z_m: Vec<f64>) -> Result<Self, SimError> {
        let p = RoadProfile::Table { x_m, z_m };
        p.validate()?;
        Ok(p)
    }

    /// `profile` on `side` only.
    pub fn one_side(side: Side, profile: RoadProfile) -> Self {
        RoadProfile::OneSide {
            side,
            profile: Box::new(profile),
        }
    }

    /// Checks the fields (the random road was checked when built).
    pub fn validate(&self) -> Result<(), SimError> {
        let finite = |name: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(out_of_range(name, v, f64::MIN, f64::MAX))
            }
        };
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(out_of_range(name, v, f64::MIN_POSITIVE, f64::MAX))
            }
        };
        match self {
            RoadProfile::Flat | RoadProfile::Random(_) => Ok(()),
            RoadProfile::Step {
                height_m,
                at_m,
                rise_m,
            } => {
                finite("height_m", *height_m)?;
                finite("at_m", *at_m)?;
                if !(rise_m.is_finite() && *rise_m >= 0.0) {
                    return Err(out_of_range("rise_m", *rise_m, 0.0, f64::MAX));
                }
                Ok(())
            }
            RoadProfile::HalfSineBump {
                height_m,
                length_m,
                at_m,
            } => {
                finite("height_m", *height_m)?;
                finite("at_m", *at_m)?;
                positive("length_m", *length_m)
            }
            RoadProfile::Sine {
                amplitude_m,
                wavelength_m,
            } => {
                finite("amplitude_m", *amplitude_m)?;
                positive("wavelength_m", *wavelength_m)
            }
            RoadProfile::Table { x_m, z_m } => {
                if x_m.len() != z_m.len() {
                    return Err(SimError::InvalidSettings {
                        name: "z_m".into(),
                        reason: format!(
                            "{} elevations for {} distances: the lengths must be equal",
                            z_m.len(),
                            x_m.len()
                        ),
                    });
                }
                if x_m.len() < 2 {
                    return Err(SimError::InvalidSettings {
                        name: "x_m".into(),
                        reason: format!("{} points: a road table needs at least 2", x_m.len()),
                    });
                }
                for (i, (&x, &z)) in x_m.iter().zip(z_m).enumerate() {
                    finite(&format!("x_m[{i}]"), x)?;
                    finite(&format!("z_m[{i}]"), z)?;
                    if i > 0 && x <= x_m[i - 1] {
                        return Err(SimError::InvalidSettings {
                            name: format!("x_m[{i}]"),
                            reason: format!(
                                "distances must increase strictly: {x} follows {}",
                                x_m[i - 1]
                            ),
                        });
                    }
                }
                Ok(())
            }
            RoadProfile::OneSide { profile, .. } => profile.validate(),
        }
    }

    /// Elevation (m) under `side` at distance `x_m`.
    pub fn elevation_m(&self, side: Side, x_m: f64) -> f64 {
        self.eval(side, x_m).0
    }

    /// `dz/dx` under `side` at `x_m`.
    pub fn slope(&self, side: Side, x_m: f64) -> f64 {
        self.eval(side, x_m).1
    }

    /// Vertical road velocity `slope·v` (m/s) under a wheel at `x_m` moving at `speed_m_per_s`.
    pub fn velocity_m_per_s(&self, side: Side, x_m: f64, speed_m_per_s: f64) -> f64 {
        self.slope(side, x_m) * speed_m_per_s
    }

    fn eval(&self, side: Side, x: f64) -> (f64, f64) {
        match self {
            RoadProfile::Flat => (0.0, 0.0),
            RoadProfile::Step {
                height_m: h,
                at_m: at,
                rise_m: r,
            } => {
                if x < *at {
                    (0.0, 0.0)
                } else if x >= at + r {
                    (*h, 0.0)
                } else {
                    let a = PI * (x - at) / r;
                    (0.5 * h * (1.0 - a.cos()), 0.5 * h * PI / r * a.sin())
                }
            }
            RoadProfile::HalfSineBump {
                height_m: h,
                length_m: l,
                at_m: at,
            } => {
                if x < *at || x > at + l {
                    (0.0, 0.0)
                } else {
                    let a = PI * (x - at) / l;
                    (h * a.sin(), h * PI / l * a.cos())
                }
            }
            RoadProfile::Sine {
                amplitude_m: a,
                wavelength_m: w,
            } => {
                let k = 2.0 * PI / w;
                (a * (k * x).sin(), a * k * (k * x).cos())
            }
            RoadProfile::Random(r) => r.hermite(side, x),
            RoadProfile::Table { x_m, z_m } => table_eval(x_m, z_m, x),
            RoadProfile::OneSide { side: s, profile } => {
                if *s == side {
                    profile.eval(side, x)
                } else {
                    (0.0, 0.0)
                }
            }
        }
    }
}

fn table_eval(xs: &[f64], zs: &[f64], x: f64) -> (f64, f64) {
    let n = xs.len().min(zs.len());
    match n {
        0 => return (0.0, 0.0),
        1 => return (zs[0], 0.0),
        _ => {}
    }
    if x.is_nan() || x < xs[0] {
        return (zs[0], 0.0);
    }
    if x >= xs[n - 1] {
        return (zs[n - 1], 0.0);
    }
    // First node beyond x: x lies in [xs[j-1], xs[j]).
    let j = xs[..n].partition_point(|&xi| xi <= x).clamp(1, n - 1);
    let (x0, x1, z0, z1) = (xs[j - 1], xs[j], zs[j - 1], zs[j]);
    let slope = (z1 - z0) / (x1 - x0);
    (z0 + slope * (x - x0), slope)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn spec(
        class: RoadClass,
        lo: f64,
        hi: f64,
        n: usize,
        corr: TrackCorrelation,
    ) -> RandomRoadSpec {
        RandomRoadSpec {
            class,
            n_min_cycles_per_m: lo,
            n_max_cycles_per_m: hi,
            components: n,
            correlation: corr,
            seed: 7,
        }
    }

    #[test]
    fn class_values_are_the_geometric_means_of_the_iso_8608_bounds() {
        // physics.json iso8608.classes: bounds (lower, upper) in 1e-6 m³ for B..G.
        let bounds = [
            (32.0f64, 128.0f64),
            (128.0, 512.0),
            (512.0, 2048.0),
            (2048.0, 8192.0),
            (8192.0, 32768.0),
            (32768.0, 131072.0),
        ];
        for (c, (lo, hi)) in RoadClass::ALL[1..7].iter().zip(bounds) {
            let mean = f64::sqrt(lo * hi) * 1e-6;
            assert!((c.gd_n0_m3() / mean - 1.0).abs() < 1e-12, "{}", c.letter());
        }
        assert!((RoadClass::A.gd_n0_m3() - 16e-6).abs() < 1e-18);
        assert!((RoadClass::H.gd_n0_m3() - 262_144e-6).abs() < 1e-12);
        for c in RoadClass::ALL {
            assert_eq!(RoadClass::from_letter(c.letter()), Some(c));
            assert_eq!(RoadClass::from_letter(&c.letter().to_lowercase()), Some(c));
        }
        assert_eq!(RoadClass::from_letter("I"), None);
    }

    #[test]
    fn closed_form_rms_matches_the_physics_table_for_every_class() {
        // physics.json rms_mm_band_0.011_2.83_cpm and _0.05_2.83_cpm, rounded to 0.01 mm.
        let wide = [3.81, 7.61, 15.23, 30.45, 60.9, 121.81, 243.61, 487.22];
        let narrow = [1.77, 3.55, 7.09, 14.18, 28.37, 56.74, 113.47, 226.94];
        for (i, c) in RoadClass::ALL.into_iter().enumerate() {
            for (lo, want) in [(0.011, wide[i]), (0.05, narrow[i])] {
                let r =
                    RandomRoad::new(&spec(c, lo, 2.83, 64, TrackCorrelation::Identical)).unwrap();
                let mm = 1000.0 * r.rms_expected_m();
                assert!(
                    (mm - want).abs() <= 0.005 + 1e-9,
                    "{} {lo}: {mm}",
                    c.letter()
                );
            }
        }
    }

    #[test]
    fn a_synthesised_road_has_the_class_rms_over_one_period() {
        // Over whole periods 1/Δn the difference-frequency cross terms vanish; the
        // sum-frequency ones fall as 1/(π (n_i + n_j) L) (about 1 % over one 710 m period,
        // dominated by the long waves), so the mean square is taken over 10 periods: 0.3 %.
        let s = spec(
            RoadClass::C,
            0.011,
            2.83,
            2000,
            TrackCorrelation::Independent,
        );
        let r = RandomRoad::new(&s).unwrap();
        let want = 15.23e-3; // physics.md table, class C, 0.011-2.83 cycles/m
        let m = 400_000;
        let dx = 10.0 * r.period_m() / m as f64;
        for side in [Side::Left, Side::Right] {
            let ms: f64 = (0..m)
                .map(|k| r.elevation_m(side, k as f64 * dx).powi(2))
                .sum::<f64>()
                / m as f64;
            let rms = ms.sqrt();
            assert!(
                (rms / r.rms_expected_m() - 1.0).abs() < 0.003,
                "{side:?} {rms}"
            );
            assert!((rms / want - 1.0).abs() < 0.0035, "{side:?} {rms}");
        }
    }

    #[test]
    fn the_interpolated_road_equals_the_plain_sum_of_harmonics() {
        let s = spec(
            RoadClass::D,
            0.02,
            3.0,
            500,
            TrackCorrelation::LowFrequencyCoherent {
                cutoff_cycles_per_m: 0.05,
            },
        );
        let r = RandomRoad::new(&s).unwrap();
        let slope_rms = {
            // rms slope = [Σ A²/2 (2π n)²]^½
            let v: f64 = r
                .harmonics(Side::Left)
                .map(|(n, a, _)| 0.5 * (a * 2.0 * PI * n).powi(2))
                .sum();
            v.sqrt()
        };
        for k in 0..400 {
            let x = -50.0 + 1.37 * k as f64;
            for side in [Side::Left, Side::Right] {
                let dz = (r.elevation_m(side, x) - r.elevation_direct_m(side, x)).abs();
                let ds = (r.slope(side, x) - r.slope_direct(side, x)).abs();
                // Hermite error: 6e-5 of the fastest terms' amplitude; stated bound 1e-4 rms.
                assert!(dz < 1e-4 * r.rms_expected_m(), "{side:?} {x}: {dz}");
                assert!(ds < 2e-3 * slope_rms, "{side:?} {x}: {ds}");
            }
        }
    }

    #[test]
    fn both_tracks_at_once_are_each_track_s_elevation() {
        let r = RandomRoad::new(&spec(
            RoadClass::B,
            0.02,
            2.83,
            256,
            TrackCorrelation::Independent,
        ))
        .unwrap();
        for k in 0..500 {
            let x = -3.0 + 0.0137 * k as f64 * k as f64;
            let both = r.elevations_m(x);
            assert_eq!(
                both,
                [r.elevation_m(Side::Left, x), r.elevation_m(Side::Right, x)]
            );
        }
        assert_eq!(r.elevations_m(f64::NAN), [0.0; 2]);
    }

    #[test]
    fn followers_see_the_road_at_their_distance_behind_to_rounding_of_the_carrier() {
        let r = RandomRoad::new(&spec(
            RoadClass::B,
            0.02,
            2.83,
            1024,
            TrackCorrelation::Independent,
        ))
        .unwrap();
        let behind = [0.0, 2.3, 4.0, 117.9];
        let f = r.followers(behind);
        // The carrier's angle 2π n_c x is rounded to an ulp of itself (2.8e-14 rad at
        // x = 2000 m, n_c = 0.0214 /m), once in each form and in the turn's angle: a few
        // times that, times the largest |S| (a few rms), bounds the difference.
        let tol = 1e-12 * r.rms_expected_m();
        for k in 0..400 {
            let x = -3.0 + 0.0125 * k as f64 * k as f64;
            let all = r.elevations_following_m(x, &f);
            assert_eq!(all[0], r.elevations_m(x), "the leader itself, x = {x}");
            for (l, got) in behind.iter().zip(all) {
                let want = r.elevations_m(x - l);
                for side in 0..2 {
                    assert!((got[side] - want[side]).abs() <= tol, "x = {x}, l = {l}");
                }
            }
        }
        assert_eq!(r.elevations_following_m(f64::NAN, &f), [[0.0; 2]; 4]);
    }

    #[test]
    fn a_shared_road_is_the_road_of_its_spec_built_once() {
        // Seeds no other test uses; another test would have to share four other roads
        // between the two calls on one line to evict this one.
        let s = spec(RoadClass::C, 0.05, 2.0, 200, TrackCorrelation::Independent);
        let s = RandomRoadSpec { seed: 90_001, ..s };
        let (a, again) = (
            RandomRoad::shared(&s).unwrap(),
            RandomRoad::shared(&s).unwrap(),
        );
        assert!(std::sync::Arc::ptr_eq(&a, &again));
        assert_eq!(*a, RandomRoad::new(&s).unwrap());
        let other = RandomRoad::shared(&RandomRoadSpec {
            seed: 90_002,
            ..s.clone()
        })
        .unwrap();
        assert_ne!(*a, *other);
        // A spec the road refuses is refused the same way.
        let bad = RandomRoadSpec { components: 0, ..s };
        assert_eq!(
            RandomRoad::shared(&bad).unwrap_err(),
            RandomRoad::new(&bad).unwrap_err()
        );
    }

    #[test]
    fn same_seed_same_road_other_seed_other_road() {
        let s = spec(RoadClass::B, 0.05, 2.0, 300, TrackCorrelation::Independent);
        let a = RandomRoad::new(&s).unwrap();
        let b = RandomRoad::new(&s).unwrap();
        assert_eq!(a, b);
        let c = RandomRoad::new(&RandomRoadSpec {
            seed: 8,
            ..s.clone()
        })
        .unwrap();
        let differs = (0..100).any(|k| {
            let x = 0.7 * k as f64;
            (a.elevation_m(Side::Left, x) - c.elevation_m(Side::Left, x)).abs() > 1e-6
        });
        assert!(differs);
        // The left track does not depend on the correlation option.
        let d = RandomRoad::new(&RandomRoadSpec {
            correlation: TrackCorrelation::Identical,
            ..s
        })
        .unwrap();
        for k in 0..50 {
            let x = 1.3 * k as f64;
            assert!((a.elevation_m(Side::Left, x) - d.elevation_m(Side::Left, x)).abs() < 1e-15);
            assert!((d.elevation_m(Side::Left, x) - d.elevation_m(Side::Right, x)).abs() < 1e-15);
        }
    }

    /// Forward DFT through the inverse one: X = conj(IDFT(conj(x))).
    fn forward_fft(x: &[Complex<f64>]) -> Vec<Complex<f64>> {
        let mut b: Vec<Complex<f64>> = x.iter().map(|c| c.conj()).collect();
        let tw = twiddles(b.len());
        inverse_fft(&mut b, &tw);
        b.iter().map(|c| c.conj()).collect()
    }

    #[test]
    fn the_fft_equals_the_direct_dft() {
        let m = 64;
        let x: Vec<Complex<f64>> = (0..m)
            .map(|k| Complex::new((k as f64 * 0.37).sin(), (k * k % 7) as f64))
            .collect();
        let mut fast = x.clone();
        inverse_fft(&mut fast, &twiddles(m));
        for (k, f) in fast.iter().enumerate() {
            let direct: Complex<f64> = x
                .iter()
                .enumerate()
                .map(|(i, v)| v * Complex::from_polar(1.0, 2.0 * PI * (i * k) as f64 / m as f64))
                .sum();
            assert!((f - direct).norm() < 1e-10);
        }
    }

    /// Welch estimates (one-sided PSD, Hann window, 50 % overlap) of both tracks and their
    /// cross-spectrum, averaged over seeds, at the segment's bin frequencies.
    struct Welch {
        freqs: Vec<f64>,
        gl: Vec<f64>,
        gr: Vec<f64>,
        cross: Vec<Complex<f64>>,
    }

    fn welch(s: &RandomRoadSpec, seeds: u64, dx: f64, seg: usize) -> Welch {
        let window: Vec<f64> = (0..seg)
            .map(|j| 0.5 - 0.5 * (2.0 * PI * j as f64 / seg as f64).cos())
            .collect();
        let w2: f64 = window.iter().map(|w| w * w).sum();
        let half = seg / 2;
        let mut gl = vec![0.0; half];
        let mut gr = vec![0.0; half];
        let mut cross = vec![Complex::new(0.0, 0.0); half];
        let mut count = 0.0;
        for seed in 0..seeds {
            let r = RandomRoad::new(&RandomRoadSpec { seed, ..s.clone() }).unwrap();
            let n = (r.period_m() / dx) as usize;
            let zl: Vec<f64> = (0..n)
                .map(|k| r.elevation_m(Side::Left, k as f64 * dx))
                .collect();
            let zr: Vec<f64> = (0..n)
                .map(|k| r.elevation_m(Side::Right, k as f64 * dx))
                .collect();
            let mut start = 0;
            while start + seg <= n {
                let xl: Vec<Complex<f64>> = (0..seg)
                    .map(|j| Complex::new(zl[start + j] * window[j], 0.0))
                    .collect();
                let xr: Vec<Complex<f64>> = (0..seg)
                    .map(|j| Complex::new(zr[start + j] * window[j], 0.0))
                    .collect();
                let (fl, fr) = (forward_fft(&xl), forward_fft(&xr));
                for k in 1..half {
                    let scale = 2.0 * dx / w2;
                    gl[k] += scale * fl[k].norm_sqr();
                    gr[k] += scale * fr[k].norm_sqr();
                    cross[k] += fl[k] * fr[k].conj() * scale;
                }
                count += 1.0;
                start += half;
            }
        }
        Welch {
            freqs: (0..half).map(|k| k as f64 / (seg as f64 * dx)).collect(),
            gl: gl.iter().map(|g| g / count).collect(),
            gr: gr.iter().map(|g| g / count).collect(),
            cross: cross.iter().map(|c| c / count).collect(),
        }
    }

    /// Indices of the bins within an octave band around `centre`.
    fn band(freqs: &[f64], centre: f64) -> Vec<usize> {
        let (lo, hi) = (centre / 2f64.sqrt(), centre * 2f64.sqrt());
        (1..freqs.len())
            .filter(|&k| freqs[k] >= lo && freqs[k] < hi)
            .collect()
    }

    #[test]
    fn the_welch_psd_follows_the_class_line_across_the_band() {
        // Class C over 0.011-2.83 cycles/m; Welch with 102.4 m Hann segments (resolution
        // 0.0098 cycles/m) over 4 seeds × one 1419 m period each. Octave-band means of
        // estimate / Gd(n0)(n/n0)^-2 must lie within ±10 %: the statistical scatter of ~100
        // segments pooled over ≥ 7 bins is ~3 %, and Hann leakage on an n^-2 line adds < 2 %
        // from 0.1 cycles/m up.
        let s = spec(
            RoadClass::C,
            0.011,
            2.83,
            4000,
            TrackCorrelation::Independent,
        );
        let w = welch(&s, 4, 0.05, 2048);
        let gd = |n: f64| RoadClass::C.gd_n0_m3() * (n / N0_CYCLES_PER_M).powi(-2);
        for centre in [0.1, 0.2, 0.4, 0.8, 1.6] {
            let idx = band(&w.freqs, centre);
            for (name, g) in [("left", &w.gl), ("right", &w.gr)] {
                let ratio: f64 =
                    idx.iter().map(|&k| g[k] / gd(w.freqs[k])).sum::<f64>() / idx.len() as f64;
                assert!((ratio - 1.0).abs() < 0.10, "{name} {centre}: {ratio}");
            }
        }
        // Beyond n_max the road has no content.
        let idx = band(&w.freqs, 5.0);
        let above: f64 = idx.iter().map(|&k| w.gl[k] / gd(w.freqs[k])).sum::<f64>();
        assert!(above / (idx.len() as f64) < 0.01);
    }

    #[test]
    fn low_frequency_coherence_is_near_one_for_long_waves_and_near_zero_for_short() {
        // γ(n) = n_c²/(n_c² + n²) with n_c = 0.05 cycles/m: 0.94 at 0.0125, 0.0024 at 1.
        // Magnitude-squared coherence of the Welch estimate pooled over an octave band; its
        // bias for uncorrelated tracks is about 1/(segments) ≈ 0.01, its scatter a few %.
        let nc = 0.05;
        let s = spec(
            RoadClass::C,
            0.004,
            2.0,
            8000,
            TrackCorrelation::LowFrequencyCoherent {
                cutoff_cycles_per_m: nc,
            },
        );
        let w = welch(&s, 4, 0.2, 2048);
        let gamma = |n: f64| nc * nc / (nc * nc + n * n);
        for centre in [0.0125, 0.05, 0.2, 1.0] {
            let idx = band(&w.freqs, centre);
            let cross: Complex<f64> = idx.iter().map(|&k| w.cross[k]).sum();
            let gl: f64 = idx.iter().map(|&k| w.gl[k]).sum();
            let gr: f64 = idx.iter().map(|&k| w.gr[k]).sum();
            let coh = cross.norm_sqr() / (gl * gr);
            let want: f64 = idx.iter().map(|&k| gamma(w.freqs[k])).sum::<f64>() / idx.len() as f64;
            assert!((coh - want).abs() < 0.08, "{centre}: {coh} vs {want}");
        }
    }

    #[test]
    fn bad_random_road_settings_are_refused() {
        let good = spec(RoadClass::A, 0.01, 3.0, 100, TrackCorrelation::Independent);
        assert!(RandomRoad::new(&good).is_ok());
        for bad in [
            RandomRoadSpec {
                n_min_cycles_per_m: 0.0,
                ..good.clone()
            },
            RandomRoadSpec {
                n_max_cycles_per_m: 0.01,
                ..good.clone()
            },
            RandomRoadSpec {
                n_max_cycles_per_m: f64::NAN,
                ..good.clone()
            },
            RandomRoadSpec {
                components: 0,
                ..good.clone()
            },
            RandomRoadSpec {
                components: MAX_COMPONENTS + 1,
                ..good.clone()
            },
            RandomRoadSpec {
                correlation: TrackCorrelation::LowFrequencyCoherent {
                    cutoff_cycles_per_m: -1.0,
                },
                ..good.clone()
            },
        ] {
            assert!(
                matches!(RandomRoad::new(&bad), Err(SimError::OutOfRange { .. })),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn step_bump_sine_and_table_take_their_analytic_values() {
        let step = RoadProfile::Step {
            height_m: 0.05,
            at_m: 10.0,
            rise_m: 0.2,
        };
        assert!(step.elevation_m(Side::Left, 9.99).abs() < 1e-15);
        assert!((step.elevation_m(Side::Left, 10.1) - 0.025).abs() < 1e-12);
        assert!((step.elevation_m(Side::Right, 10.3) - 0.05).abs() < 1e-15);
        // Steepest at mid-rise: h π/(2 rise).
        assert!((step.slope(Side::Left, 10.1) - 0.05 * PI / 0.4).abs() < 1e-12);
        let true_step = RoadProfile::Step {
            height_m: 0.05,
            at_m: 10.0,
            rise_m: 0.0,
        };
        assert!((true_step.elevation_m(Side::Left, 10.0) - 0.05).abs() < 1e-15);
        assert!(true_step.slope(Side::Left, 10.0).abs() < 1e-15);
        let bump = RoadProfile::HalfSineBump {
            height_m: 0.08,
            length_m: 0.5,
            at_m: 2.0,
        };
        assert!((bump.elevation_m(Side::Left, 2.25) - 0.08).abs() < 1e-15);
        assert!((bump.slope(Side::Left, 2.0) - 0.08 * PI / 0.5).abs() < 1e-12);
        assert!(bump.elevation_m(Side::Left, 2.6).abs() < 1e-15);
        let sine = RoadProfile::Sine {
            amplitude_m: 0.01,
            wavelength_m: 4.0,
        };
        assert!((sine.elevation_m(Side::Left, 1.0) - 0.01).abs() < 1e-15);
        assert!(
            (sine.velocity_m_per_s(Side::Left, 0.0, 20.0) - 0.01 * PI / 2.0 * 20.0).abs() < 1e-12
        );
        let table = RoadProfile::table(vec![0.0, 1.0, 3.0], vec![0.0, 0.1, -0.1]).unwrap();
        assert!((table.elevation_m(Side::Left, 0.5) - 0.05).abs() < 1e-15);
        assert!((table.elevation_m(Side::Left, 2.0) - 0.0).abs() < 1e-15);
        assert!((table.slope(Side::Left, 2.0) + 0.1).abs() < 1e-15);
        // Flat beyond the ends, at the end elevations.
        assert!((table.elevation_m(Side::Left, -5.0) - 0.0).abs() < 1e-15);
        assert!((table.elevation_m(Side::Left, 9.0) + 0.1).abs() < 1e-15);
        assert!(table.slope(Side::Left, 9.0).abs() < 1e-15);
        // Paper 001's left-front step: the right side stays flat.
        let left = RoadProfile::one_side(Side::Left, step.clone());
        assert!((left.elevation_m(Side::Left, 11.0) - 0.05).abs() < 1e-15);
        assert!(left.elevation_m(Side::Right, 11.0).abs() < 1e-15);
        assert!(left.slope(Side::Right, 10.1).abs() < 1e-15);
    }

    #[test]
    fn bad_tables_and_profiles_are_refused_naming_the_field() {
        let name = |r: Result<RoadProfile, SimError>| match r {
            Err(SimError::InvalidSettings { name, .. })
            | Err(SimError::OutOfRange { name, .. }) => name,
            other => panic!("{other:?}"),
        };
        assert_eq!(name(RoadProfile::table(vec![0.0, 1.0], vec![0.0])), "z_m");
        assert_eq!(name(RoadProfile::table(vec![0.0], vec![0.0])), "x_m");
        assert_eq!(
            name(RoadProfile::table(vec![0.0, 2.0, 1.0], vec![0.0; 3])),
            "x_m[2]"
        );
        assert_eq!(
            name(RoadProfile::table(vec![0.0, 0.0], vec![0.0; 2])),
            "x_m[1]"
        );
        assert_eq!(
            name(RoadProfile::table(vec![0.0, 1.0], vec![0.0, f64::INFINITY])),
            "z_m[1]"
        );
        let bad_rise = RoadProfile::Step {
            height_m: 0.1,
            at_m: 0.0,
            rise_m: -1.0,
        };
        assert!(bad_rise.validate().is_err());
        let bad_len = RoadProfile::HalfSineBump {
            height_m: 0.1,
            length_m: 0.0,
            at_m: 0.0,
        };
        assert!(bad_len.validate().is_err());
        let bad_wave = RoadProfile::Sine {
            amplitude_m: 0.1,
            wavelength_m: f64::NAN,
        };
        assert!(
            RoadProfile::one_side(Side::Left, bad_wave)
                .validate()
                .is_err()
        );
        // An unvalidated empty table does not panic.
        let empty = RoadProfile::Table {
            x_m: vec![],
            z_m: vec![],
        };
        assert!(empty.elevation_m(Side::Left, 1.0).abs() < 1e-300);
    }

    fn fd_slope(p: &RoadProfile, side: Side, x: f64, h: f64) -> f64 {
        (p.elevation_m(side, x + h) - p.elevation_m(side, x - h)) / (2.0 * h)
    }

    proptest! {
        #[test]
        fn slopes_are_the_derivative_of_the_elevation(
            x in -5.0f64..40.0,
            height in -0.2f64..0.2,
            rise in 0.05f64..2.0,
            at in 0.0f64..20.0,
        ) {
            let h = 1e-6;
            let profiles = [
                RoadProfile::Step { height_m: height, at_m: at, rise_m: rise },
                RoadProfile::HalfSineBump { height_m: height, length_m: rise, at_m: at },
                RoadProfile::Sine { amplitude_m: height, wavelength_m: rise },
                RoadProfile::table(vec![at, at + rise, at + 3.0 * rise], vec![0.0, height, 0.3 * height]).unwrap(),
            ];
            for p in &profiles {
                // Skip the kinks (bump ends, table nodes) within the difference step.
                let kinks = [at, at + rise, at + 3.0 * rise];
                if kinks.iter().any(|k| (x - k).abs() < 10.0 * h) {
                    continue;
                }
                let fd = fd_slope(p, Side::Left, x, h);
                // Central difference: error O(h² z''') plus rounding 1e-16/h.
                prop_assert!((p.slope(Side::Left, x) - fd).abs() < 1e-6 * (1.0 + fd.abs()), "{p:?} at {x}");
            }
        }

        #[test]
        fn the_random_road_slope_is_the_derivative_of_its_elevation(x in -100.0f64..2000.0, seed in 0u64..1000) {
            let s = RandomRoadSpec { seed, ..spec(RoadClass::D, 0.011, 2.83, 400, TrackCorrelation::Independent) };
            let r = RoadProfile::Random(RandomRoad::new(&s).unwrap());
            for side in [Side::Left, Side::Right] {
                let fd = fd_slope(&r, side, x, 1e-5);
                prop_assert!((r.slope(side, x) - fd).abs() < 1e-5 * (1.0 + fd.abs()));
            }
        }
    }
}
