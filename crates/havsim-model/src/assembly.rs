//! Assembly of M, C, K, k_in and c_in from a network (`model.md`, "Elements").
//!
//! Each element has deflection δ = vᵀq + Σ_j v_j·u_j over the handle inputs u_j (z_hh alone by
//! default). Its energy ½·k·δ² and Rayleigh function ½·c·δ̇² add k·v·vᵀ to K and c·v·vᵀ to C,
//! and −k·v·v_j to column j of k_in (−c·v·v_j to c_in), so that
//! M q̈ + C q̇ + K q = c_in u̇ + k_in u. That is all the assembly there is.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};

use crate::error::ModelError;
use crate::file::{Coefficient, CoordinateKind, Network, Parameter, Unit};

/// A coordinate of an assembled model.
#[derive(Debug, Clone, PartialEq)]
pub struct Coordinate {
    /// Name, e.g. `z_f`.
    pub name: String,
    /// Translation (m, kg) or rotation (rad, kg·m²).
    pub kind: CoordinateKind,
    /// The inertia parameters summed into `inertia`.
    pub inertia_terms: Vec<String>,
    /// Mass (kg) or rotational inertia (kg·m²).
    pub inertia: f64,
    /// The body site this coordinate reports, if any.
    pub site: Option<crate::Site>,
}

/// An element of an assembled model, with its resolved deflection vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// Name, e.g. `wrist`.
    pub name: String,
    /// Stiffness parameter name and value (N/m or N·m/rad).
    pub k_name: String,
    /// Stiffness value.
    pub k: f64,
    /// Damping parameter name.
    pub c_name: String,
    /// Damping value (N·s/m or N·m·s/rad).
    pub c: f64,
    /// Coefficients of the coordinates in δ (matrix order).
    pub v: DVector<f64>,
    /// Coefficient of each handle input (z_hh by default) in δ, in input order.
    pub v_inputs: Vec<f64>,
}

/// The second-order matrices of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrices {
    /// Mass matrix (diagonal).
    pub m: DMatrix<f64>,
    /// Damping matrix.
    pub c: DMatrix<f64>,
    /// Stiffness matrix.
    pub k: DMatrix<f64>,
    /// Stiffness input matrix, one column per handle input: force per unit displacement.
    pub k_in: DMatrix<f64>,
    /// Damping input matrix, one column per handle input: force per unit velocity.
    pub c_in: DMatrix<f64>,
}

pub(crate) struct Assembled {
    pub coordinates: Vec<Coordinate>,
    pub elements: Vec<Element>,
    pub matrices: Matrices,
}

/// Where to point an error about a parameter that is missing.
pub(crate) struct Lookup<'a> {
    pub params: &'a BTreeMap<String, Parameter>,
    pub model_file: &'a str,
    /// Where glove parameters should come from, for the error message.
    pub glove_file: Option<&'a str>,
}

impl Lookup<'_> {
    fn get(&self, name: &str, line: usize, what: &str) -> Result<&Parameter, ModelError> {
        self.params.get(name).ok_or_else(|| match self.glove_file {
            Some(g) => ModelError::new(
                g,
                None,
                format!(
                    "missing parameter '{name}' ({what}, used by {}:{line}); add it to the glove file",
                    self.model_file
                ),
            ),
            None => ModelError::new(
                self.model_file,
                Some(line),
                format!("{what} uses parameter '{name}', which is not defined in [parameters]"),
            ),
        })
    }
}

fn unit_error(p: &Parameter, name: &str, role: &str, expected: Unit) -> ModelError {
    ModelError::new(
        &p.file,
        Some(p.line),
        format!(
            "parameter '{name}' is used as {role} and must be in {}, not {}",
            expected.symbol(),
            p.unit.symbol()
        ),
    )
}

pub(crate) fn assemble(
    network: &Network,
    inputs: &[String],
    lookup: &Lookup<'_>,
) -> Result<Assembled, ModelError> {
    let file = lookup.model_file;
    let n = network.coordinates.len();
    if n == 0 {
        return Err(ModelError::new(
            file,
            None,
            "the network has no coordinates",
        ));
    }
    let index: BTreeMap<&str, usize> = network
        .coordinates
        .iter()
        .enumerate()
        .map(|(i, c)| (c.name.as_str(), i))
        .collect();

    let mut coordinates = Vec::with_capacity(n);
    let mut m = DMatrix::zeros(n, n);
    for (i, spec) in network.coordinates.iter().enumerate() {
        let expected = match spec.kind {
            CoordinateKind::Translation => Unit::Kilogram,
            CoordinateKind::Rotation => Unit::KilogramMetreSquared,
        };
        let mut inertia = 0.0;
        for name in &spec.inertia {
            let p = lookup.get(name, spec.line, &format!("coordinate '{}'", spec.name))?;
            if p.unit != expected {
                return Err(unit_error(p, name, "an inertia", expected));
            }
            inertia += p.value;
        }
        if inertia.is_nan() || inertia <= 0.0 {
            return Err(ModelError::new(
                file,
                Some(spec.line),
                format!(
                    "coordinate '{}' has zero inertia ({} = 0), so the mass matrix is singular; give it a mass > 0",
                    spec.name,
                    spec.inertia.join(" + ")
                ),
            ));
        }
        m[(i, i)] = inertia;
        coordinates.push(Coordinate {
            name: spec.name.clone(),
            kind: spec.kind,
            inertia_terms: spec.inertia.clone(),
            inertia,
            site: spec.site,
        });
    }

    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    let mut k_in = DMatrix::zeros(n, inputs.len());
    let mut c_in = DMatrix::zeros(n, inputs.len());
    let mut connected = vec![false; n];
    let mut elements = Vec::with_capacity(network.elements.len());
    for spec in &network.elements {
        let what = format!("element '{}'", spec.name);
        let mut v = DVector::zeros(n);
        let mut v_inputs = vec![0.0; inputs.len()];
        // An element is rotational when it acts on rotations alone with plain numbers; a lever
        // arm (a length parameter) turns a rotation into a displacement.
        let mut translational = false;
        for (coord, coef) in &spec.deflection {
            let value = match coef {
                Coefficient::Number(x) => *x,
                Coefficient::Parameter { sign, name } => {
                    let p = lookup.get(name, spec.line, &what)?;
                    if p.unit != Unit::Metre {
                        return Err(unit_error(p, name, "a lever arm", Unit::Metre));
                    }
                    translational = true;
                    sign * p.value
                }
            };
            if let Some(j) = inputs.iter().position(|i| i == coord) {
                v_inputs[j] += value;
                translational = true;
            } else if let Some(&i) = index.get(coord.as_str()) {
                v[i] += value;
                if network.coordinates[i].kind == CoordinateKind::Translation {
                    translational = true;
                }
            }
        }
        let (k_unit, c_unit) = if translational {
            (Unit::NewtonPerMetre, Unit::NewtonSecondPerMetre)
        } else {
            (Unit::NewtonMetrePerRadian, Unit::NewtonMetreSecondPerRadian)
        };
        let kp = lookup.get(&spec.k, spec.line, &what)?;
        if kp.unit != k_unit {
            return Err(unit_error(kp, &spec.k, "a stiffness", k_unit));
        }
        let cp = lookup.get(&spec.c, spec.line, &what)?;
        if cp.unit != c_unit {
            return Err(unit_error(cp, &spec.c, "a damping", c_unit));
        }
        for i in 0..n {
            if v[i] != 0.0 && (kp.value > 0.0 || cp.value > 0.0) {
                connected[i] = true;
            }
        }
        k += kp.value * &v * v.transpose();
        c += cp.value * &v * v.transpose();
        for (j, &v_input) in v_inputs.iter().enumerate() {
            let mut k_col = k_in.column_mut(j);
            k_col -= kp.value * v_input * &v;
            let mut c_col = c_in.column_mut(j);
            c_col -= cp.value * v_input * &v;
        }
        elements.push(Element {
            name: spec.name.clone(),
            k_name: spec.k.clone(),
            k: kp.value,
            c_name: spec.c.clone(),
            c: cp.value,
            v,
            v_inputs,
        });
    }
    if let Some(i) = connected.iter().position(|&x| !x) {
        return Err(ModelError::new(
            file,
            Some(network.coordinates[i].line),
            format!(
                "coordinate '{}' is not held by any element with k or c > 0: it would float freely",
                network.coordinates[i].name
            ),
        ));
    }
    Ok(Assembled {
        coordinates,
        elements,
        matrices: Matrices {
            m,
            c,
            k,
            k_in,
            c_in,
        },
    })
}
