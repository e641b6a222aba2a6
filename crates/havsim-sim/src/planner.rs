//! A planner with a cache of plans keyed by content (RustFFT's `FftPlanner`, for simulators).
//!
//! Planning (matrix exponentials, modal form, band-correction fit) costs milliseconds per model,
//! so a batch of many short clips should plan each model once. The key is what the plan is made
//! of: every model's matrices bit for bit, its output rows and site names, its name (which the
//! plan's warnings and errors carry), the sample rate, the options and the integrator. Two
//! models that share a name but not their matrices get two plans.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use havsim_model::{Model, Site};

use crate::{
    Integrator, Isa, MultiPlan, MultiSimulator, Options, SimError, Simulator, SimulatorPlan,
};

/// What a plan is made of, bit for bit.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct Key {
    words: Vec<u64>,
    names: Vec<String>,
}

impl Key {
    fn new(fs: f64, options: Options, integrator: Option<Integrator>) -> Key {
        let integrator = match integrator {
            None => 0,
            Some(Integrator::Exact) => 1,
            Some(Integrator::ExactDense) => 2,
            Some(Integrator::Dopri5) => 3,
        };
        Key {
            words: vec![
                fs.to_bits(),
                u64::from(options.band_correction),
                options.max_magnitude_error.to_bits(),
                integrator,
            ],
            names: Vec::new(),
        }
    }

    fn push_model(&mut self, model: &Model, sites: &[Site]) {
        let m = &model.matrices;
        self.names.push(model.name.clone());
        self.names.extend(model.inputs().iter().cloned());
        for x in [&m.m, &m.c, &m.k, &m.k_in, &m.c_in] {
            self.words.push(x.nrows() as u64);
            self.words.push(x.ncols() as u64);
            self.words.extend(x.iter().map(|v| v.to_bits()));
        }
        self.words.push(sites.len() as u64);
        for &s in sites {
            let row = model.coordinate_of(s).map_or(u64::MAX, |i| i as u64);
            self.words.push(row);
            self.names.push(s.as_str().to_string());
        }
    }
}

type Slot<T> = Arc<OnceLock<Result<Arc<T>, SimError>>>;

/// Plans simulators for one instruction set and keeps every plan it made, keyed by content.
/// Shareable across threads (`Arc<Planner>`): a plan asked for by several threads at once is
/// made once, the others wait for it.
#[derive(Debug)]
pub struct Planner {
    isa: Isa,
    multi: Mutex<HashMap<Key, Slot<MultiPlan>>>,
    single: Mutex<HashMap<Key, Slot<SimulatorPlan>>>,
}

impl Default for Planner {
    fn default() -> Planner {
        Planner::new()
    }
}

/// The slot of `key`, made empty if new. The map lock is held only for the lookup, never while
/// planning.
fn slot<T>(map: &Mutex<HashMap<Key, Slot<T>>>, key: Key) -> Slot<T> {
    // a panic elsewhere while holding the lock cannot corrupt the map (one insert), so use it
    let mut map = map.lock().unwrap_or_else(|e| e.into_inner());
    map.entry(key).or_default().clone()
}

impl Planner {
    /// A planner for the best instruction set of this CPU.
    pub fn new() -> Planner {
        Planner::with_isa(Isa::detect())
    }

    /// A planner whose kernels use `isa` (e.g. [`Isa::scalar`] to test the portable kernel).
    pub fn with_isa(isa: Isa) -> Planner {
        Planner {
            isa,
            multi: Mutex::default(),
            single: Mutex::default(),
        }
    }

    /// The instruction set of the kernels this planner makes.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// The fused plan of `models` (each with its sites) at `sample_rate_hz`, planned once.
    pub fn plan_multi(
        &self,
        models: &[(&Model, &[Site])],
        sample_rate_hz: f64,
        options: Options,
    ) -> Result<Arc<MultiPlan>, SimError> {
        let mut key = Key::new(sample_rate_hz, options, None);
        for (m, sites) in models {
            key.push_model(m, sites);
        }
        slot(&self.multi, key)
            .get_or_init(|| MultiPlan::new(models, sample_rate_hz, options, self.isa).map(Arc::new))
            .clone()
    }

    /// A new stream of the fused plan of `models` (band correction on): what
    /// [`MultiSimulator::new`] gives, planned once per content.
    pub fn multi_simulator(
        &self,
        models: &[(&Model, &[Site])],
        sample_rate_hz: f64,
    ) -> Result<MultiSimulator, SimError> {
        self.plan_multi(models, sample_rate_hz, Options::default())
            .map(MultiSimulator::from_plan)
    }

    /// The plan of one model's simulation, planned once.
    pub fn plan(
        &self,
        model: &Model,
        sites: &[Site],
        sample_rate_hz: f64,
        integrator: Integrator,
        options: Options,
    ) -> Result<Arc<SimulatorPlan>, SimError> {
        let mut key = Key::new(sample_rate_hz, options, Some(integrator));
        key.push_model(model, sites);
        slot(&self.single, key)
            .get_or_init(|| {
                SimulatorPlan::new(model, sites, sample_rate_hz, integrator, options, self.isa)
                    .map(Arc::new)
            })
            .clone()
    }

    /// A new stream of one model's plan (band correction on): what [`Simulator::new`] gives,
    /// planned once per content.
    pub fn simulator(
        &self,
        model: &Model,
        sites: &[Site],
        sample_rate_hz: f64,
        integrator: Integrator,
    ) -> Result<Simulator, SimError> {
        self.plan(model, sites, sample_rate_hz, integrator, Options::default())
            .map(Simulator::from_plan)
    }

    /// How many plans (and planning errors) are cached.
    pub fn len(&self) -> usize {
        fn n<T>(m: &Mutex<HashMap<Key, T>>) -> usize {
            m.lock().map_or_else(|e| e.into_inner().len(), |m| m.len())
        }
        n(&self.multi) + n(&self.single)
    }

    /// Whether nothing has been planned yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
