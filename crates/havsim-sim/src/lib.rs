//! Time-domain simulation of the hand-arm model.
//!
//! The measured handle acceleration (m/s², one sample stream) drives the model's state space
//! ([`havsim_model::Model::state_space`]); the outputs are the accelerations at the chosen body
//! [`Site`]s (m/s²). The model is linear and time-invariant, so the step from one sample to the
//! next is computed *exactly* for an input linear between samples (first-order hold, one matrix
//! exponential), which is unconditionally stable on the stiff gloved model. A fitted
//! band correction (see `docs/simulation.md`) then makes the discrete response match the
//! frequency-domain transmissibility to ≤ 0.2 % in magnitude and phase over 6.3–1250 Hz at
//! sample rates from 10 kHz up, without latency.
//!
//! Plan once, then stream (rustfft style): [`Simulator::new`] does all the linear algebra into an
//! immutable, shareable [`SimulatorPlan`] (with the instruction set, an [`Isa`], chosen once);
//! [`Simulator::process`] consumes blocks of any length, allocates nothing, keeps only the state,
//! and returns results that do not depend on how the stream was cut into blocks.
//! [`MultiSimulator`] runs several models (bare and gloves) from one pass over the input. A
//! [`Planner`] caches plans by content, so that many streams of one model plan it once:
//!
//! ```
//! use havsim_model::Model;
//! use havsim_sim::Planner;
//! let planner = Planner::new();
//! let (bare, air) = (Model::for_glove("bare").unwrap(), Model::for_glove("air-bladder").unwrap());
//! let spec = [(&bare, bare.default_sites()), (&air, air.default_sites())];
//! let mut first = planner.multi_simulator(&spec, 10_000.0).unwrap();
//! let second = planner.multi_simulator(&spec, 10_000.0).unwrap(); // no planning: shared
//! assert!(std::sync::Arc::ptr_eq(first.plan(), second.plan()));
//! let mut out = vec![0.0; first.outputs().len() * 64];
//! first.process(&[0.5; 64], &mut out);
//! ```
//!
//! ```
//! use havsim_model::{Model, Site};
//! use havsim_sim::{Integrator, Simulator};
//! let model = Model::for_glove("bare").unwrap();
//! let sites = [Site::FINGERS, Site::PALM];
//! let mut sim = Simulator::new(&model, &sites, 10_000.0, Integrator::Exact).unwrap();
//! let input = vec![1.0; 256]; // handle acceleration, m/s²
//! let mut out = vec![0.0; sites.len() * input.len()]; // planar: fingers[..256], palm[..256]
//! sim.process(&input, &mut out);
//! let fingers = &out[..256];
//! assert!(fingers[255].is_finite());
//! ```

#![warn(missing_docs)]

mod expm;
mod isa;
mod kernels;
mod modal;
mod plan;
mod planner;

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use havsim_model::{Model, Site, StateSpace};

pub use expm::expm;
pub use isa::Isa;
pub use plan::{Accuracy, THIRD_OCTAVE_CENTRES_HZ};
pub use planner::Planner;

use kernels::{DenseKernel, DenseState, DopriKernel, DopriState};
use modal::{ModalBank, ModalForm, ModalState};
use plan::Plan;

pub use havsim_iso::bands::MIN_SAMPLE_RATE_HZ;

/// Sample rate from which the ≤ 0.5 % accuracy target is met (Hz); below it the simulator runs
/// but reports its measured accuracy in [`Simulator::warnings`].
pub const FULL_ACCURACY_SAMPLE_RATE_HZ: f64 = 10_000.0;

/// Accuracy target on the magnitude over 6.3–1250 Hz (fraction): 0.5 %.
pub const ACCURACY_TARGET: f64 = 0.005;

/// Highest sample rate accepted, Hz: 1 MHz (vibration recorders sample at ≤ 100 kHz).
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e6;

/// Largest measured magnitude error (fraction, 5 %) for which a simulator is planned; a worse
/// discretisation is an error ([`SimError::Inaccurate`]), never a number.
pub const MAX_MAGNITUDE_ERROR: f64 = 0.05;

/// Dopri5 is refused when the fastest mode times the sample interval, |λ|·T, exceeds this. At
/// rtol 1e-11 its steps are limited by accuracy, ~150 per unit of |λ|·T per sample (k = 1e10 N/m
/// at |λ|·T = 38: 4 s for 200 samples); the built-in models are at ≤ 2 at 10 kHz, 8 at 2.5 kHz.
pub const DOPRI5_MAX_STIFFNESS: f64 = 20.0;

/// How the state is advanced from one sample to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Integrator {
    /// Exact first-order-hold step in real modal (2×2 block-diagonal) form: O(n) per sample.
    /// Falls back to [`Integrator::ExactDense`] if the model's state matrix is defective.
    #[default]
    Exact,
    /// The same exact step with the dense n×n matrices: O(n²) per sample. For verification
    /// and benchmarks; results equal `Exact` to rounding.
    ExactDense,
    /// Reference: ode_solvers' adaptive Dopri5, restarted on every sample interval with the
    /// input linear inside it (rtol 1e-11). Slow (allocates per sample); for checking `Exact`.
    /// ode_solvers' Dop853 is not offered: in 0.6.2 its coefficient c12 is 0 instead of 1, which
    /// breaks any time-dependent input.
    Dopri5,
}

impl Integrator {
    /// The name [`FromStr`] accepts.
    pub fn as_str(self) -> &'static str {
        match self {
            Integrator::Exact => "exact",
            Integrator::ExactDense => "exact-dense",
            Integrator::Dopri5 => "dopri5",
        }
    }
}

impl fmt::Display for Integrator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Integrator {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Integrator, SimError> {
        match s {
            "exact" => Ok(Integrator::Exact),
            "exact-dense" => Ok(Integrator::ExactDense),
            "dopri5" => Ok(Integrator::Dopri5),
            "dop853" => Err(SimError::UnknownIntegrator(
                "dop853 is not offered: ode_solvers 0.6.2's Dop853 has a wrong coefficient (c12 = 0) and mishandles time-dependent input; use exact or dopri5".into(),
            )),
            other => Err(SimError::UnknownIntegrator(format!(
                "unknown integrator '{other}'; integrators are exact, exact-dense, dopri5"
            ))),
        }
    }
}

/// Why a simulator could not be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The sample rate is below [`MIN_SAMPLE_RATE_HZ`].
    #[error(
        "sample rate {sample_rate_hz} Hz is too low: the W_h band reaches 1400 Hz, so havsim needs at least {min} Hz (10 kHz or more for 0.5 % accuracy)",
        min = MIN_SAMPLE_RATE_HZ
    )]
    SampleRateTooLow {
        /// The rate asked for, Hz.
        sample_rate_hz: f64,
    },
    /// The sample rate is not a finite positive number.
    #[error("sample rate {0} Hz is not a finite positive number")]
    InvalidSampleRate(f64),
    /// The sample rate is above [`MAX_SAMPLE_RATE_HZ`].
    #[error(
        "sample rate {sample_rate_hz:e} Hz is too high: havsim simulates at most 1e6 Hz (1 MHz; is the rate in the file right?)"
    )]
    SampleRateTooHigh {
        /// The rate asked for, Hz.
        sample_rate_hz: f64,
    },
    /// Planning failed numerically (non-finite matrices, a decomposition that did not converge).
    #[error(
        "the {model} model cannot be simulated: {reason}; check its parameters against the ranges in docs/limits.md"
    )]
    Numerical {
        /// The model (`bare` or the glove's name).
        model: String,
        /// What failed.
        reason: String,
    },
    /// The discretisation misses the model's frequency response by more than
    /// [`MAX_MAGNITUDE_ERROR`].
    #[error(
        "the {model} model cannot be simulated at {sample_rate_hz} Hz: the discrete simulation would be {pct:.1} % off the model's frequency response (worst at {worst_freq_hz} Hz, {worst_site}; the limit is 5 %); {hint}",
        pct = 100.0 * max_magnitude_error
    )]
    Inaccurate {
        /// The model.
        model: String,
        /// The sample rate, Hz.
        sample_rate_hz: f64,
        /// Worst magnitude error, fraction (infinite when the response is not finite).
        max_magnitude_error: f64,
        /// Where, Hz.
        worst_freq_hz: f64,
        /// At which site.
        worst_site: Site,
        /// What to do.
        hint: String,
    },
    /// Dopri5 would need far too many steps (a stiff model); the exact step handles it.
    #[error(
        "the {model} model is too stiff for --integrator dopri5 at {sample_rate_hz} Hz (its fastest mode has |λ| = {fastest:.3e} 1/s: about {steps:.0e} Dopri5 steps per sample); use --integrator exact"
    )]
    TooStiffForDopri5 {
        /// The model.
        model: String,
        /// The sample rate, Hz.
        sample_rate_hz: f64,
        /// Largest |λ| of A, 1/s.
        fastest: f64,
        /// Estimated steps per sample.
        steps: f64,
    },
    /// Dopri5 failed while integrating.
    #[error(
        "the {model} model: Dopri5 failed at sample {sample}: {reason}; use --integrator exact"
    )]
    Integration {
        /// The model.
        model: String,
        /// 0-based sample index since the start (or the last reset).
        sample: u64,
        /// ode_solvers' message.
        reason: String,
    },
    /// No output site was asked for.
    #[error("no output sites: name at least one site to simulate")]
    NoSites,
    /// The model has no such site (e.g. a glove site on the bare model).
    #[error("{0}")]
    Site(String),
    /// An unknown integrator name.
    #[error("{0}")]
    UnknownIntegrator(String),
    /// The fused multi-model kernel needs the modal form, which this model lacks.
    #[error(
        "the {0} model's state matrix is defective (no modal form); simulate it with Simulator and Integrator::ExactDense"
    )]
    NoModalForm(String),
    /// Models simulated together must take the same inputs.
    #[error(
        "the {model} model takes {inputs} handle inputs and the first model {first}: models simulated together take the same inputs; simulate them separately"
    )]
    InputsDiffer {
        /// The model that differs.
        model: String,
        /// Its number of inputs.
        inputs: usize,
        /// The first model's.
        first: usize,
    },
}

/// Planning options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Fit the band correction (default true). Off, the simulator is the plain exact
    /// first-order-hold discretisation (−5.2 % at 1250 Hz at 10 kHz, so below ~11 kHz it needs a
    /// raised `max_magnitude_error`): useful to compare with other FOH simulators (scipy's
    /// `lsim`) or to see a step as an exact one-sample ramp.
    pub band_correction: bool,
    /// Largest measured magnitude error accepted (fraction; default [`MAX_MAGNITUDE_ERROR`]).
    /// Raise it only to study a discretisation, never for results.
    pub max_magnitude_error: f64,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            band_correction: true,
            max_magnitude_error: MAX_MAGNITUDE_ERROR,
        }
    }
}

#[derive(Debug, Clone)]
enum Kernel {
    Modal(ModalBank),
    Dense(DenseKernel),
    Dopri(Box<DopriKernel>),
}

#[derive(Debug, Clone)]
enum KernelState {
    Modal(ModalState),
    Dense(DenseState),
    Dopri(Box<DopriState>),
}

impl Kernel {
    fn state(&self) -> KernelState {
        match self {
            Kernel::Modal(k) => KernelState::Modal(k.state()),
            Kernel::Dense(k) => KernelState::Dense(k.state()),
            Kernel::Dopri(k) => KernelState::Dopri(Box::new(k.state())),
        }
    }
}

fn check_rate(fs: f64) -> Result<(), SimError> {
    if !fs.is_finite() || fs <= 0.0 {
        return Err(SimError::InvalidSampleRate(fs));
    }
    if fs < MIN_SAMPLE_RATE_HZ {
        return Err(SimError::SampleRateTooLow { sample_rate_hz: fs });
    }
    if fs > MAX_SAMPLE_RATE_HZ {
        return Err(SimError::SampleRateTooHigh { sample_rate_hz: fs });
    }
    Ok(())
}

/// Plans `ss` (the model's chosen sites) against the model's own second-order frequency
/// response (which stays accurate on stiff gloves where the state-space one does not, see
/// [`Plan::new`]) and checks the result: finite, and within `options.max_magnitude_error`.
fn plan_checked(
    model: &Model,
    ss: &StateSpace,
    fs: f64,
    options: Options,
) -> Result<Plan, SimError> {
    let numerical = |reason: String| SimError::Numerical {
        model: model.name.clone(),
        reason,
    };
    let rows: Vec<usize> = ss
        .outputs
        .iter()
        .map(|&s| model.coordinate_of(s))
        .collect::<Option<_>>()
        .ok_or_else(|| numerical("an output site has no coordinate".into()))?;
    let truth = |f: f64| {
        let q = model.input_responses(f)?;
        Some(q.select_rows(&rows))
    };
    let plan = Plan::new(ss, fs, options.band_correction, &truth).map_err(numerical)?;
    let acc = plan.accuracy;
    let err = acc.max_magnitude_error;
    if err.is_nan() || err > options.max_magnitude_error {
        let hint = if fs < FULL_ACCURACY_SAMPLE_RATE_HZ {
            "sample at 10 kHz or more (the W_h band reaches 1400 Hz)".to_string()
        } else {
            "the model is too stiff for this sample rate (modes far above the Nyquist frequency, e.g. glove stiffness or damping far beyond real materials); check its parameters".to_string()
        };
        return Err(SimError::Inaccurate {
            model: model.name.clone(),
            sample_rate_hz: fs,
            max_magnitude_error: acc.max_magnitude_error,
            worst_freq_hz: acc.worst_freq_hz,
            worst_site: acc.worst_site,
            hint,
        });
    }
    Ok(plan)
}

/// Refuses Dopri5 on models it would need (nearly) forever for.
fn check_dopri5(model: &Model, ss: &StateSpace, fs: f64) -> Result<(), SimError> {
    let n = ss.a.nrows();
    let fastest =
        ss.a.clone()
            .try_schur(f64::EPSILON, 1000 + 200 * n)
            .map(|s| {
                s.complex_eigenvalues()
                    .iter()
                    .map(|l| l.norm())
                    .fold(0.0, f64::max)
            })
            .unwrap_or(f64::INFINITY);
    let stiffness = fastest / fs;
    if stiffness.is_nan() || stiffness > DOPRI5_MAX_STIFFNESS {
        return Err(SimError::TooStiffForDopri5 {
            model: model.name.clone(),
            sample_rate_hz: fs,
            fastest,
            steps: stiffness * 150.0,
        });
    }
    Ok(())
}

fn warnings_for(name: &str, fs: f64, acc: &Accuracy) -> Vec<String> {
    let mut w = Vec::new();
    let pct = 100.0 * acc.max_magnitude_error;
    let deg = acc.max_phase_error_rad.to_degrees();
    if fs < FULL_ACCURACY_SAMPLE_RATE_HZ {
        w.push(format!(
            "{name}: sample rate {fs} Hz is below 10 kHz: simulated site accelerations are within {pct:.2} % in magnitude and {deg:.2}° in phase of the model's frequency response over 6.3–1250 Hz (worst at {} Hz, {}); sample at 10 kHz or more for errors below 0.5 %",
            acc.worst_freq_hz, acc.worst_site
        ));
    } else if acc.max_magnitude_error > ACCURACY_TARGET {
        w.push(format!(
            "{name}: at {fs} Hz the simulation is within only {pct:.2} % in magnitude ({deg:.2}° in phase) of the model's frequency response over 6.3–1250 Hz (worst at {} Hz, {})",
            acc.worst_freq_hz, acc.worst_site
        ));
    }
    w
}

fn state_space(model: &Model, sites: &[Site]) -> Result<StateSpace, SimError> {
    if sites.is_empty() {
        return Err(SimError::NoSites);
    }
    model.state_space(sites).map_err(SimError::Site)
}

/// The immutable plan of one model's simulation: discretised matrices, modal or dense form,
/// band correction, accuracy, warnings and the instruction set, chosen once. Share it behind an
/// `Arc` ([`Simulator::from_plan`]) to run many streams without copying matrices.
#[derive(Debug)]
pub struct SimulatorPlan {
    kernel: Kernel,
    integrator: Integrator,
    sites: Vec<Site>,
    n_inputs: usize,
    sample_rate_hz: f64,
    accuracy: Accuracy,
    warnings: Vec<String>,
}

impl SimulatorPlan {
    /// Plans the simulation of `model` at `sites` for input at `sample_rate_hz` with the kernel
    /// built for `isa`. Errors below [`MIN_SAMPLE_RATE_HZ`], for an empty or unknown site.
    pub fn new(
        model: &Model,
        sites: &[Site],
        sample_rate_hz: f64,
        integrator: Integrator,
        options: Options,
        isa: Isa,
    ) -> Result<SimulatorPlan, SimError> {
        check_rate(sample_rate_hz)?;
        let ss = state_space(model, sites)?;
        let fs = sample_rate_hz;
        let name = &model.name;
        if integrator == Integrator::Dopri5 {
            check_dopri5(model, &ss, fs)?;
        }
        let plan = plan_checked(model, &ss, fs, options)?;
        let kernel = match integrator {
            Integrator::Exact => match ModalForm::new(&plan) {
                Some(m) => Kernel::Modal(ModalBank::new(&[m], isa)),
                None => Kernel::Dense(DenseKernel::new(&plan)),
            },
            Integrator::ExactDense => Kernel::Dense(DenseKernel::new(&plan)),
            Integrator::Dopri5 => Kernel::Dopri(Box::new(DopriKernel::new(&plan, name))),
        };
        Ok(SimulatorPlan {
            kernel,
            integrator,
            sites: ss.outputs.clone(),
            n_inputs: ss.n_inputs(),
            sample_rate_hz: fs,
            accuracy: plan.accuracy,
            warnings: warnings_for(name, fs, &plan.accuracy),
        })
    }

    /// The output sites, in output order.
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }

    /// Number of input channels (the model's handle inputs; 1 for today's models).
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Input sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// The integrator in use.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// The instruction set of the modal kernel (`None` for the dense and Dopri5 kernels, which
    /// are plain Rust).
    pub fn isa(&self) -> Option<Isa> {
        match &self.kernel {
            Kernel::Modal(k) => Some(k.isa()),
            _ => None,
        }
    }

    /// Measured accuracy of this discretisation against the model's frequency response.
    pub fn accuracy(&self) -> Accuracy {
        self.accuracy
    }

    /// Human-readable warnings (empty at 10 kHz and above for the built-in models). Below
    /// 10 kHz: the measured accuracy the user gets.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

/// Simulates one model: handle acceleration in, site accelerations out. A shared
/// [`SimulatorPlan`] and this stream's state; cloning copies only the state.
#[derive(Debug, Clone)]
pub struct Simulator {
    plan: Arc<SimulatorPlan>,
    state: KernelState,
}

impl Simulator {
    /// Plans the simulation of `model` at `sites` for input sampled at `sample_rate_hz`, with
    /// the band correction on. Errors below [`MIN_SAMPLE_RATE_HZ`], for an empty or unknown site.
    pub fn new(
        model: &Model,
        sites: &[Site],
        sample_rate_hz: f64,
        integrator: Integrator,
    ) -> Result<Simulator, SimError> {
        Simulator::with_options(model, sites, sample_rate_hz, integrator, Options::default())
    }

    /// [`Simulator::new`] with explicit [`Options`].
    pub fn with_options(
        model: &Model,
        sites: &[Site],
        sample_rate_hz: f64,
        integrator: Integrator,
        options: Options,
    ) -> Result<Simulator, SimError> {
        let plan = SimulatorPlan::new(
            model,
            sites,
            sample_rate_hz,
            integrator,
            options,
            Isa::detect(),
        )?;
        Ok(Simulator::from_plan(Arc::new(plan)))
    }

    /// A new stream, at rest, of a shared plan.
    pub fn from_plan(plan: Arc<SimulatorPlan>) -> Simulator {
        let state = plan.kernel.state();
        Simulator { plan, state }
    }

    /// The shared plan.
    pub fn plan(&self) -> &Arc<SimulatorPlan> {
        &self.plan
    }

    /// The output sites, in output order.
    pub fn sites(&self) -> &[Site] {
        self.plan.sites()
    }

    /// Input sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.plan.sample_rate_hz()
    }

    /// The integrator in use.
    pub fn integrator(&self) -> Integrator {
        self.plan.integrator()
    }

    /// Measured accuracy of this discretisation against the model's frequency response.
    pub fn accuracy(&self) -> Accuracy {
        self.plan.accuracy()
    }

    /// Human-readable warnings (empty at 10 kHz and above for the built-in models). Below
    /// 10 kHz: the measured accuracy the user gets.
    pub fn warnings(&self) -> &[String] {
        self.plan.warnings()
    }

    /// Consumes `input` (handle acceleration, m/s², the next samples of the stream) and writes
    /// the site accelerations (m/s²) planar: site `s` of this block at
    /// `output[s·input.len() .. (s+1)·input.len()]`.
    ///
    /// Blocks may have any length (including 0 and 1); the result does not depend on how the
    /// stream is split. No allocation (except with [`Integrator::Dopri5`]). The stream starts at
    /// rest with zero input before its first sample.
    ///
    /// # Panics
    /// If `output.len() != sites().len() * input.len()`, or the model has several inputs (use
    /// [`Simulator::process_inputs`]).
    pub fn process(&mut self, input: &[f64], output: &mut [f64]) {
        self.process_inputs(&[input], output)
    }

    /// [`Simulator::process`] for a model with several handle inputs: one slice per input
    /// (in [`Model::inputs`] order), all of one length; output planar as there.
    ///
    /// # Panics
    /// If the number of slices is not [`SimulatorPlan::n_inputs`], their lengths differ, or
    /// `output.len() != sites().len() * length`.
    pub fn process_inputs(&mut self, inputs: &[&[f64]], output: &mut [f64]) {
        let len = inputs.first().map_or(0, |u| u.len());
        assert!(
            inputs.len() == self.plan.n_inputs && inputs.iter().all(|u| u.len() == len),
            "give {} input slices of one length",
            self.plan.n_inputs
        );
        assert_eq!(
            output.len(),
            self.plan.sites.len() * len,
            "output must hold {} sites × {} samples (planar)",
            self.plan.sites.len(),
            len
        );
        match (&self.plan.kernel, &mut self.state) {
            (Kernel::Modal(k), KernelState::Modal(s)) => k.process(s, inputs, output),
            (Kernel::Dense(k), KernelState::Dense(s)) => k.process(s, inputs, output),
            (Kernel::Dopri(k), KernelState::Dopri(s)) => k.process(s, inputs, output),
            // the state is made by the plan's own kernel (from_plan), so the kinds always match
            _ => unreachable!("a simulator's state belongs to its plan's kernel"),
        }
    }

    /// Whether every sample so far was computed: `Err` once Dopri5 failed on an interval (its
    /// outputs are NaN from there on). The exact kernels cannot fail after planning.
    pub fn status(&self) -> Result<(), SimError> {
        match (&self.plan.kernel, &self.state) {
            (Kernel::Dopri(k), KernelState::Dopri(s)) => k.status(s),
            _ => Ok(()),
        }
    }

    /// Back to rest (zero state, zero input history), as if newly planned.
    pub fn reset(&mut self) {
        match &mut self.state {
            KernelState::Modal(s) => s.reset(),
            KernelState::Dense(s) => s.reset(),
            KernelState::Dopri(s) => s.reset(),
        }
    }
}

/// One output row of a [`MultiSimulator`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Output {
    /// Index of the model in the list given to [`MultiSimulator::new`].
    pub model: usize,
    /// The site.
    pub site: Site,
}

/// The immutable plan of a [`MultiSimulator`]: every model's modal form in one SIMD bank, the
/// output rows, accuracies, warnings and the instruction set.
#[derive(Debug)]
pub struct MultiPlan {
    bank: ModalBank,
    outputs: Vec<Output>,
    sample_rate_hz: f64,
    accuracy: Vec<Accuracy>,
    warnings: Vec<String>,
    /// With two models or more: the first ⌈n/2⌉ models and the rest as plans of their own.
    halves: Option<Box<[Arc<MultiPlan>; 2]>>,
}

impl MultiPlan {
    /// Plans `models`, each with its sites, for input at `sample_rate_hz`, with the kernel built
    /// for `isa`. The models must take the same number of inputs.
    pub fn new(
        models: &[(&Model, &[Site])],
        sample_rate_hz: f64,
        options: Options,
        isa: Isa,
    ) -> Result<MultiPlan, SimError> {
        check_rate(sample_rate_hz)?;
        if models.is_empty() {
            return Err(SimError::NoSites);
        }
        let mut forms = Vec::new();
        let mut outputs: Vec<Vec<Output>> = Vec::new();
        let mut accuracy = Vec::new();
        let mut warnings: Vec<Vec<String>> = Vec::new();
        for (i, (model, sites)) in models.iter().enumerate() {
            let ss = state_space(model, sites)?;
            if ss.n_inputs() != models[0].0.inputs().len() {
                return Err(SimError::InputsDiffer {
                    model: model.name.clone(),
                    inputs: ss.n_inputs(),
                    first: models[0].0.inputs().len(),
                });
            }
            let plan = plan_checked(model, &ss, sample_rate_hz, options)?;
            let form =
                ModalForm::new(&plan).ok_or_else(|| SimError::NoModalForm(model.name.clone()))?;
            forms.push(form);
            outputs.push(
                sites
                    .iter()
                    .map(|&site| Output { model: i, site })
                    .collect(),
            );
            accuracy.push(plan.accuracy);
            warnings.push(warnings_for(&model.name, sample_rate_hz, &plan.accuracy));
        }
        let part = |r: std::ops::Range<usize>, halves| MultiPlan {
            bank: ModalBank::new(&forms[r.clone()], isa),
            outputs: outputs[r.clone()].concat(),
            sample_rate_hz,
            accuracy: accuracy[r.clone()].to_vec(),
            warnings: warnings[r].concat(),
            halves,
        };
        let n = forms.len();
        let halves = (n >= 2).then(|| {
            let at = n - n / 2;
            Box::new([Arc::new(part(0..at, None)), Arc::new(part(at..n, None))])
        });
        Ok(part(0..n, halves))
    }

    /// The models in two halves, the first ⌈n/2⌉ and the rest, each a plan of its own (for
    /// running them on two cores); `None` with one model. Each model's rows are computed with
    /// the same operations as in the whole plan, so they are bit for bit the same; outputs keep
    /// the model indices of the whole plan.
    pub fn halves(&self) -> Option<&[Arc<MultiPlan>; 2]> {
        self.halves.as_deref()
    }

    /// The output rows in order: model 0's sites, then model 1's, …
    pub fn outputs(&self) -> &[Output] {
        &self.outputs
    }

    /// Number of input channels every model takes.
    pub fn n_inputs(&self) -> usize {
        self.bank.n_inputs()
    }

    /// Input sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// The instruction set of the kernel.
    pub fn isa(&self) -> Isa {
        self.bank.isa()
    }

    /// Measured accuracy per model (see [`Simulator::accuracy`]).
    pub fn accuracy(&self) -> &[Accuracy] {
        &self.accuracy
    }

    /// Warnings of all models (see [`Simulator::warnings`]).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
}

/// Several models (e.g. bare and two gloves) driven by the same input in one pass, with the
/// exact modal kernel; all models' 2×2 blocks are stepped together in SIMD lanes. A shared
/// [`MultiPlan`] and this stream's state; cloning copies only the state.
#[derive(Debug, Clone)]
pub struct MultiSimulator {
    plan: Arc<MultiPlan>,
    state: ModalState,
}

impl MultiSimulator {
    /// Plans `models`, each with its sites, for input at `sample_rate_hz` (band correction on).
    pub fn new(models: &[(&Model, &[Site])], sample_rate_hz: f64) -> Result<Self, SimError> {
        MultiSimulator::with_options(models, sample_rate_hz, Options::default())
    }

    /// [`MultiSimulator::new`] with explicit [`Options`].
    pub fn with_options(
        models: &[(&Model, &[Site])],
        sample_rate_hz: f64,
        options: Options,
    ) -> Result<Self, SimError> {
        let plan = MultiPlan::new(models, sample_rate_hz, options, Isa::detect())?;
        Ok(MultiSimulator::from_plan(Arc::new(plan)))
    }

    /// A new stream, at rest, of a shared plan.
    pub fn from_plan(plan: Arc<MultiPlan>) -> MultiSimulator {
        let state = plan.bank.state();
        MultiSimulator { plan, state }
    }

    /// The shared plan.
    pub fn plan(&self) -> &Arc<MultiPlan> {
        &self.plan
    }

    /// The output rows in order: model 0's sites, then model 1's, …
    pub fn outputs(&self) -> &[Output] {
        self.plan.outputs()
    }

    /// Row index of (`model`, `site`) in the output, if simulated.
    pub fn row(&self, model: usize, site: Site) -> Option<usize> {
        self.plan
            .outputs
            .iter()
            .position(|o| o.model == model && o.site == site)
    }

    /// Input sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.plan.sample_rate_hz()
    }

    /// Measured accuracy per model (see [`Simulator::accuracy`]).
    pub fn accuracy(&self) -> &[Accuracy] {
        self.plan.accuracy()
    }

    /// Warnings of all models (see [`Simulator::warnings`]).
    pub fn warnings(&self) -> &[String] {
        self.plan.warnings()
    }

    /// Like [`Simulator::process`]: row `r` (see [`MultiSimulator::outputs`]) of this block at
    /// `output[r·input.len() .. (r+1)·input.len()]`. No allocation.
    ///
    /// # Panics
    /// If `output.len() != outputs().len() * input.len()`, or the models take several inputs.
    pub fn process(&mut self, input: &[f64], output: &mut [f64]) {
        self.process_inputs(&[input], output)
    }

    /// [`MultiSimulator::process`] with one slice per input (see [`Simulator::process_inputs`]).
    ///
    /// # Panics
    /// As [`Simulator::process_inputs`].
    pub fn process_inputs(&mut self, inputs: &[&[f64]], output: &mut [f64]) {
        debug_assert_eq!(self.plan.bank.n_rows(), self.plan.outputs.len());
        self.plan.bank.process(&mut self.state, inputs, output);
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.state.reset();
    }
}
#[cfg(test)]
mod plan_state_tests;
#[cfg(test)]
mod robustness_tests;
#[cfg(test)]
mod tests;
