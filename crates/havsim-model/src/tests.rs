//! Physics checks of `model.md` ("Checks the model must pass"), each with a real assertion.

use nalgebra::{Complex, DMatrix, DVector};

use crate::{Glove, Model, ModelFile, Site};

fn p(m: &Model, name: &str) -> f64 {
    m.parameters[name].value
}

fn bare() -> Model {
    Model::for_glove("bare").unwrap()
}

fn gloved(name: &str) -> Model {
    Model::for_glove(name).unwrap()
}

/// Bare K (or C, with the damping names) typed in from the paper's equation (1), signs restored,
/// the z_p-row erratum fixed (k2, not k1) and its z_ua–θ_b entry read as the shoulder spring's
/// (k_s·h; the extraction shows k_e·h, which the element list rules out).
#[allow(clippy::too_many_arguments)]
fn paper_eq1(
    m: &Model,
    k1: &str,
    k2: &str,
    k3: &str,
    kw: &str,
    ke: &str,
    ks: &str,
    kre: &str,
    krs: &str,
    krb: &str,
) -> DMatrix<f64> {
    let (k1, k2, k3, kw, ke, ks) = (p(m, k1), p(m, k2), p(m, k3), p(m, kw), p(m, ke), p(m, ks));
    let (kre, krs, krb) = (p(m, kre), p(m, krs), p(m, krb));
    let (lue, lus, h) = (p(m, "l_ue"), p(m, "l_us"), p(m, "h"));
    DMatrix::from_row_slice(
        6,
        6,
        &[
            k1 + k3,
            -k3,
            0.0,
            0.0,
            0.0,
            0.0,
            -k3,
            k2 + k3 + kw,
            -kw,
            0.0,
            0.0,
            0.0,
            0.0,
            -kw,
            kw + ke,
            -ke,
            ke * lue,
            0.0,
            0.0,
            0.0,
            -ke,
            ke + ks,
            ks * lus - ke * lue,
            -ks * h,
            0.0,
            0.0,
            ke * lue,
            ks * lus - ke * lue,
            kre + krs + ks * lus * lus + ke * lue * lue,
            -krs - ks * h * lus,
            0.0,
            0.0,
            0.0,
            -ks * h,
            -krs - ks * h * lus,
            krs + krb + ks * h * h,
        ],
    )
}

#[test]
fn bare_matrices_equal_paper_equation_1_entry_by_entry() {
    let m = bare();
    let k = paper_eq1(
        &m, "k1", "k2", "k3", "k_w", "k_e", "k_s", "k_re", "k_rs", "k_rb",
    );
    let c = paper_eq1(
        &m, "c1", "c2", "c3", "c_w", "c_e", "c_s", "c_re", "c_rs", "c_rb",
    );
    for i in 0..6 {
        for j in 0..6 {
            assert!(
                (m.matrices.k[(i, j)] - k[(i, j)]).abs() <= 1e-9 * k[(i, j)].abs().max(1.0),
                "K[{i},{j}]"
            );
            assert!(
                (m.matrices.c[(i, j)] - c[(i, j)]).abs() <= 1e-9 * c[(i, j)].abs().max(1.0),
                "C[{i},{j}]"
            );
        }
    }
    let mass = [
        p(&m, "m_f"),
        p(&m, "m_p"),
        p(&m, "m_fa"),
        p(&m, "m_ua"),
        p(&m, "J_ua"),
        p(&m, "J_b"),
    ];
    assert_eq!(
        m.matrices.m,
        DMatrix::from_diagonal(&DVector::from_row_slice(&mass))
    );
    // Force vector: k1 z_hh + c1 ż_hh on the fingers, k2 z_hh + c2 ż_hh on the palm.
    let mut k_in = DVector::zeros(6);
    k_in[0] = p(&m, "k1");
    k_in[1] = p(&m, "k2");
    let mut c_in = DVector::zeros(6);
    c_in[0] = p(&m, "c1");
    c_in[1] = p(&m, "c2");
    assert_eq!(m.matrices.k_in, k_in);
    assert_eq!(m.matrices.c_in, c_in);
}

#[test]
fn matrices_are_symmetric_and_mass_positive_definite() {
    for name in ["bare", "air-bladder", "gel-filled"] {
        let m = gloved(name);
        let mats = &m.matrices;
        assert_eq!(mats.k, mats.k.transpose(), "{name} K");
        assert_eq!(mats.c, mats.c.transpose(), "{name} C");
        assert!(mats.m.clone().cholesky().is_some(), "{name} M");
        assert_eq!(m.dof(), if name == "bare" { 6 } else { 8 });
        for (pname, param) in &m.parameters {
            assert!(param.value >= 0.0, "{name}: {pname}");
        }
    }
}

#[test]
fn closed_form_estimates_match_the_paper() {
    let want = [
        ("bare", 144.64, 57.68),
        ("air-bladder", 148.83, 57.46),
        ("gel-filled", 155.38, 54.97),
    ];
    for (name, fingers, palm) in want {
        let est = crate::paper::resonance_estimates(&gloved(name));
        assert_eq!(est.len(), 2);
        assert!(
            (est[0].freq_hz - fingers).abs() < 0.01,
            "{name} {}",
            est[0].freq_hz
        );
        assert!(
            (est[1].freq_hz - palm).abs() < 0.01,
            "{name} {}",
            est[1].freq_hz
        );
    }
}

#[test]
fn bare_undamped_modes_include_the_paper_resonances() {
    let modes = bare().modes();
    let f: Vec<f64> = modes.undamped.iter().map(|m| m.freq_hz).collect();
    let near = |target: f64, tol: f64| f.iter().any(|&x| (x - target).abs() < tol);
    assert!(near(12.0, 2.5), "{f:?}");
    assert!(near(145.0, 5.0), "{f:?}");
    assert!(near(57.0, 3.0), "{f:?}");
    // the trunk mode set by J_ua, h, J_b
    assert!(near(4.5, 1.0), "{f:?}");
    assert_eq!(modes.undamped.len(), 6);
    // every mode is damped and stable
    for d in &modes.damped {
        assert!(d.damping_ratio > 0.0 && d.damping_ratio < 1.0);
    }
}

#[test]
fn gloved_model_has_a_stiff_skin_mode_near_2_khz() {
    let f: Vec<f64> = gloved("air-bladder")
        .modes()
        .undamped
        .iter()
        .map(|m| m.freq_hz)
        .collect();
    let top = f.iter().cloned().fold(0.0, f64::max);
    assert!(top > 1500.0 && top < 2500.0, "{f:?}");
}

/// Hand-typed bare model of `model.md`, solved independently of files and assembly.
fn independent_bare_response(m: &Model, f: f64) -> DVector<Complex<f64>> {
    let k = paper_eq1(
        m, "k1", "k2", "k3", "k_w", "k_e", "k_s", "k_re", "k_rs", "k_rb",
    );
    let c = paper_eq1(
        m, "c1", "c2", "c3", "c_w", "c_e", "c_s", "c_re", "c_rs", "c_rb",
    );
    let mass = [
        p(m, "m_f"),
        p(m, "m_p"),
        p(m, "m_fa"),
        p(m, "m_ua"),
        p(m, "J_ua"),
        p(m, "J_b"),
    ];
    let w = 2.0 * std::f64::consts::PI * f;
    let a = DMatrix::from_fn(6, 6, |i, j| {
        let mm = if i == j { mass[i] } else { 0.0 };
        Complex::new(k[(i, j)] - w * w * mm, w * c[(i, j)])
    });
    let mut rhs = DVector::zeros(6);
    rhs[0] = Complex::new(p(m, "k1"), w * p(m, "c1"));
    rhs[1] = Complex::new(p(m, "k2"), w * p(m, "c2"));
    a.lu().solve(&rhs).unwrap()
}

#[test]
fn transmissibility_equals_independent_and_state_space_computations() {
    let m = bare();
    let ss = m
        .state_space(&[Site::FINGERS, Site::PALM, Site::FOREARM])
        .unwrap();
    for f in [2.0, 12.0, 57.0, 145.0, 400.0, 1250.0, 2000.0] {
        let q = independent_bare_response(&m, f);
        let y = ss.freqresp(f).unwrap();
        for (r, (site, i)) in [(Site::FINGERS, 0), (Site::PALM, 1), (Site::FOREARM, 2)]
            .into_iter()
            .enumerate()
        {
            let t = m.transmissibility(site, f).unwrap();
            assert!((t - q[i]).norm() <= 1e-9 * q[i].norm(), "{site} {f} Hz");
            assert!(
                (t - y[r]).norm() <= 1e-7 * q[i].norm(),
                "{site} {f} Hz state space"
            );
        }
    }
    for g in ["air-bladder", "gel-filled"] {
        let m = gloved(g);
        let sites = m.sites();
        assert_eq!(sites.len(), 5);
        let ss = m.state_space(&sites).unwrap();
        for f in [5.0, 100.0, 1000.0] {
            let y = ss.freqresp(f).unwrap();
            for (r, s) in sites.iter().enumerate() {
                let t = m.transmissibility(*s, f).unwrap();
                assert!((t - y[r]).norm() <= 1e-7 * t.norm(), "{g} {s} {f}");
            }
        }
    }
}

#[test]
fn static_gain_equals_the_stiffness_solution() {
    // The arm is grounded at the pelvis (k_rb) and through the upper-arm rotation (k_re), so the
    // static transmissibility is K⁻¹·k_in, a little below 1, not 1.
    for g in ["bare", "air-bladder", "gel-filled"] {
        let m = gloved(g);
        let q0 = m.matrices.k.clone().lu().solve(&m.matrices.k_in).unwrap();
        for s in m.sites() {
            let t = m.transmissibility(s, 1e-6).unwrap();
            let i = m.coordinate_of(s).unwrap();
            assert!((t.re - q0[i]).abs() < 1e-6 && t.im.abs() < 1e-6, "{g} {s}");
            assert!(q0[i] > 0.5 && q0[i] < 1.0, "{g} {s} {}", q0[i]);
        }
    }
}

#[test]
fn magnitudes_match_the_independent_python_reference() {
    // tests/reference/model_freqresp.py: matrices typed from the paper's eq. (1) and (5).
    let csv = include_str!("../../../tests/reference/transmissibility.csv");
    let mut n = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let m = gloved(f[0]);
        let site: Site = f[1].parse().unwrap();
        let freq: f64 = f[2].parse().unwrap();
        let want: f64 = f[3].parse().unwrap();
        let phase: f64 = f[4].parse().unwrap();
        let t = m.transmissibility(site, freq).unwrap();
        assert!(
            (t.norm() - want).abs() <= 1e-8 * want,
            "{line}: {}",
            t.norm()
        );
        let dphi = (t.arg().to_degrees() - phase + 540.0).rem_euclid(360.0) - 180.0;
        assert!(dphi.abs() < 1e-6, "{line}: phase {}", t.arg().to_degrees());
        n += 1;
    }
    assert_eq!(n, 3 * 9 + 2 * 5 * 9);
}

#[test]
fn rigid_glove_limit_gives_the_bare_model() {
    let text = r#"
[glove]
name = "rigid"
[parameters]
m1 = { value = 1e-6, unit = "kg" }
m2 = { value = 0, unit = "kg" }
m3 = { value = 0, unit = "kg" }
m4 = { value = 1e-6, unit = "kg" }
m5 = { value = 0, unit = "kg" }
m6 = { value = 0, unit = "kg" }
c4 = { value = 0, unit = "N s/m" }
c5 = { value = 0, unit = "N s/m" }
c6 = { value = 0, unit = "N s/m" }
c7 = { value = 0, unit = "N s/m" }
k4 = { value = 1e12, unit = "N/m" }
k5 = { value = 1e12, unit = "N/m" }
k6 = { value = 0, unit = "N/m" }
k7 = { value = 0, unit = "N/m" }
"#;
    // the smallest mass and stiffest spring a file accepts (Unit::range)
    let glove = Glove::parse(text, "rigid.toml").unwrap();
    let mut file = ModelFile::builtin();
    // skin masses -> 0
    for name in ["m_tf", "m_tp"] {
        file.parameters.get_mut(name).unwrap().value = 1e-9;
    }
    let rigid = Model::build(&file, Some(&glove)).unwrap();
    let b = bare();
    for f in [3.0, 12.0, 57.0, 145.0, 500.0, 1250.0] {
        for s in [Site::FINGERS, Site::PALM, Site::FOREARM] {
            let tb = b.transmissibility(s, f).unwrap();
            let tr = rigid.transmissibility(s, f).unwrap();
            assert!((tb - tr).norm() < 1e-5 * tb.norm(), "{s} {f}: {tb} vs {tr}");
        }
    }
}

fn mag(m: &Model, s: Site, f: f64) -> f64 {
    m.transmissibility(s, f).unwrap().norm()
}

/// Local maxima of |T| over a fine log sweep.
fn peaks(m: &Model, s: Site) -> Vec<f64> {
    let n = 4000;
    let f: Vec<f64> = (0..n)
        .map(|i| 2.0 * 1000f64.powf(i as f64 / (n - 1) as f64))
        .collect();
    let t: Vec<f64> = f.iter().map(|&f| mag(m, s, f)).collect();
    (1..n - 1)
        .filter(|&i| t[i] > t[i - 1] && t[i] > t[i + 1])
        .map(|i| f[i])
        .collect()
}

#[test]
fn paper_finding_bare_fingers_peak_near_12_and_145_hz() {
    let pk = peaks(&bare(), Site::FINGERS);
    assert!(pk.iter().any(|&f| (f - 12.0).abs() < 3.0), "{pk:?}");
    assert!(pk.iter().any(|&f| (f - 145.0).abs() < 10.0), "{pk:?}");
}

#[test]
fn paper_finding_gloves_change_little_below_100_hz() {
    // "Little" in absolute terms: the three finger curves stay within 0.2 of each other (the
    // gel glove's largest departure is 0.17 near 46 Hz, by the finger anti-resonance).
    let b = bare();
    for g in ["air-bladder", "gel-filled"] {
        let m = gloved(g);
        for i in 0..200 {
            let f = 2.0 * 50f64.powf(i as f64 / 199.0);
            let d = (mag(&m, Site::FINGERS, f) - mag(&b, Site::FINGERS, f)).abs();
            assert!(d < 0.2, "{g} fingers {f} Hz differs by {d}");
        }
    }
}

#[test]
fn paper_finding_gloves_slightly_raise_palm_and_forearm_at_low_frequency() {
    let b = bare();
    for g in ["air-bladder", "gel-filled"] {
        let m = gloved(g);
        for s in [Site::PALM, Site::FOREARM] {
            for f in [8.0, 12.0, 16.0, 20.0] {
                let r = mag(&m, s, f) / mag(&b, s, f);
                assert!(r > 1.0 && r < 1.1, "{g} {s} {f} Hz ratio {r}");
            }
        }
    }
}

/// Lowest frequency above 200 Hz from which the glove's finger transmissibility stays below bare.
fn finger_crossover_hz(glove: &Model, b: &Model) -> f64 {
    let f: Vec<f64> = (0..400)
        .map(|i| 200.0 * 10f64.powf(i as f64 / 399.0))
        .collect();
    let mut cross = f64::NAN;
    for &x in f.iter().rev() {
        if mag(glove, Site::FINGERS, x) < mag(b, Site::FINGERS, x) {
            cross = x;
        } else {
            break;
        }
    }
    cross
}

#[test]
fn paper_finding_gloves_cut_finger_vibration_at_high_frequency_air_bladder_most() {
    let b = bare();
    let air = gloved("air-bladder");
    let gel = gloved("gel-filled");
    // The paper reads the cut from about 350 Hz; the model as restated in model.md crosses
    // below bare at about 500 Hz (air) and 640 Hz (gel): see docs/model.md, "Findings".
    let ca = finger_crossover_hz(&air, &b);
    let cg = finger_crossover_hz(&gel, &b);
    assert!(ca > 450.0 && ca < 560.0, "air crossover {ca}");
    assert!(cg > 580.0 && cg < 700.0, "gel crossover {cg}");
    for f in [700.0, 800.0, 1000.0, 1250.0, 1600.0, 2000.0] {
        let tb = mag(&b, Site::FINGERS, f);
        let ta = mag(&air, Site::FINGERS, f);
        let tg = mag(&gel, Site::FINGERS, f);
        assert!(ta < tb && tg < tb, "{f} Hz: bare {tb} air {ta} gel {tg}");
        assert!(ta < tg, "{f} Hz: air {ta} should be below gel {tg}");
    }
    // by 1250 Hz the air-bladder glove removes about 14 % at the finger bones
    let cut = 1.0 - mag(&air, Site::FINGERS, 1250.0) / mag(&b, Site::FINGERS, 1250.0);
    assert!(cut > 0.1 && cut < 0.2, "{cut}");
}

#[test]
fn paper_finding_gloves_cut_forearm_high_frequency_gel_best_below_400_hz() {
    let b = bare();
    let air = gloved("air-bladder");
    let gel = gloved("gel-filled");
    // The paper: the gel glove cuts the forearm's high-frequency transmissibility most. In the
    // model the gel glove is below the air glove from 150 to about 330 Hz, both gloves are below bare
    // from about 450 Hz, and above about 450 Hz the air glove is lowest (docs/model.md).
    for f in [150.0, 200.0, 250.0, 300.0] {
        assert!(
            mag(&gel, Site::FOREARM, f) < mag(&air, Site::FOREARM, f),
            "{f} Hz"
        );
    }
    for f in [500.0, 630.0, 800.0, 1000.0, 1250.0] {
        let tb = mag(&b, Site::FOREARM, f);
        assert!(
            mag(&gel, Site::FOREARM, f) < tb && mag(&air, Site::FOREARM, f) < tb,
            "{f} Hz"
        );
        assert!(
            mag(&air, Site::FOREARM, f) < mag(&gel, Site::FOREARM, f),
            "{f} Hz"
        );
    }
}
