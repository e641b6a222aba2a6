//! Bad model and glove files: each gets an error naming the file, the line and what is wrong.

use crate::{Glove, Model, ModelError, ModelFile};

const MODEL: &str = include_str!("../data/bent-arm.toml");
const AIR: &str = include_str!("../data/gloves/air-bladder.toml");

fn model_err(text: &str) -> ModelError {
    match ModelFile::parse(text, "my-model.toml").and_then(|f| Model::build(&f, None)) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

fn glove_err(text: &str) -> ModelError {
    let file = ModelFile::builtin();
    match Glove::parse(text, "my-glove.toml").and_then(|g| Model::build(&file, Some(&g))) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e,
    }
}

fn line_containing(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn builtin_files_are_valid() {
    for g in ["bare", "air-bladder", "gel-filled"] {
        assert!(Model::for_glove(g).is_ok(), "{g}");
    }
}

#[test]
fn malformed_toml_names_file_and_line() {
    let text = MODEL.replace("m_p  = { value = 0.466,", "m_p  = { value = 0.466");
    let e = model_err(&text);
    assert_eq!(e.file, "my-model.toml");
    assert_eq!(
        e.line,
        Some(line_containing(&text, "m_p  = { value = 0.466"))
    );
    assert!(e.to_string().starts_with("my-model.toml:"), "{e}");
}

#[test]
fn unknown_coordinate_in_a_deflection() {
    let text = MODEL.replacen(
        "deflection = { z_p = 1, z_fa = -1 }",
        "deflection = { z_p = 1, z_wrist = -1 }",
        1,
    );
    let e = model_err(&text);
    assert!(e.message.contains("unknown coordinate 'z_wrist'"), "{e}");
    assert_eq!(e.line, Some(line_containing(&text, "z_wrist")));
}

#[test]
fn missing_parameter_in_the_model() {
    let text = MODEL.replace(
        "k_w  = { value = 13480,  unit = \"N/m\", source = \"Sabu 2022 Table 1: wrist\" }\n",
        "",
    );
    let e = model_err(&text);
    assert!(
        e.message.contains("'k_w'") && e.message.contains("not defined"),
        "{e}"
    );
    assert_eq!(e.line, Some(line_containing(&text, "name = \"wrist\"")));
}

#[test]
fn missing_parameter_value_is_a_parse_error_with_line() {
    let text = MODEL.replace("c3   = { value = 2.09,   unit", "c3   = { unit");
    let e = model_err(&text);
    assert!(e.message.contains("value"), "{e}");
    assert_eq!(e.line, Some(line_containing(&text, "c3   = { unit")));
}

#[test]
fn negative_parameter() {
    let text = MODEL.replace("value = 4123,", "value = -4123,");
    let e = model_err(&text);
    assert!(e.message.contains("'k_e' is negative"), "{e}");
    assert_eq!(e.line, Some(line_containing(&text, "-4123")));
}

#[test]
fn zero_mass_makes_the_mass_matrix_singular() {
    let text = MODEL.replace("value = 1.09,", "value = 0,");
    let e = model_err(&text);
    assert!(
        e.message.contains("zero inertia") && e.message.contains("singular"),
        "{e}"
    );
    assert_eq!(e.line, Some(line_containing(&text, "name = \"z_fa\"")));
}

#[test]
fn unknown_and_wrong_units() {
    let e = model_err(&MODEL.replace(
        "value = 4123,   unit = \"N/m\"",
        "value = 4123,   unit = \"N/cm\"",
    ));
    assert!(e.message.contains("unknown unit 'N/cm'"), "{e}");
    let e = model_err(&MODEL.replace(
        "value = 4123,   unit = \"N/m\"",
        "value = 4123,   unit = \"N s/m\"",
    ));
    assert!(
        e.message
            .contains("'k_e' is used as a stiffness and must be in N/m"),
        "{e}"
    );
}

#[test]
fn glove_missing_parameter_names_the_glove_file() {
    let text: String = AIR
        .lines()
        .filter(|l| !l.starts_with("k6"))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = glove_err(&text);
    assert_eq!(e.file, "my-glove.toml");
    assert!(e.message.contains("missing parameter 'k6'"), "{e}");
}

#[test]
fn glove_unknown_parameter_is_caught() {
    let text = format!("{AIR}k8 = {{ value = 1, unit = \"N/m\" }}\n");
    let e = glove_err(&text);
    assert!(e.message.contains("unknown glove parameter 'k8'"), "{e}");
    assert_eq!(e.line, Some(line_containing(&text, "k8 =")));
}

#[test]
fn glove_cannot_override_body_parameters() {
    let text = format!("{AIR}k1 = {{ value = 1, unit = \"N/m\" }}\n");
    let e = glove_err(&text);
    assert!(e.message.contains("'k1' is a body parameter"), "{e}");
}

#[test]
fn glove_zero_skin_mass_is_singular() {
    // m_tp + m4 = 0.004 + 0 is fine; m1 = 0 with skin m_tf set to 0 in a model is not.
    let text = MODEL.replace("m_tf = { value = 0.003,", "m_tf = { value = 0,");
    let file = ModelFile::parse(&text, "my-model.toml").unwrap();
    let glove = Glove::builtin("air-bladder").unwrap();
    let e = Model::build(&file, Some(&glove)).unwrap_err();
    assert!(e.message.contains("'z_tf' has zero inertia"), "{e}");
}

#[test]
fn unknown_glove_name() {
    let e = Glove::resolve("leather").unwrap_err();
    assert!(
        e.message.contains("no such glove") && e.message.contains("air-bladder"),
        "{e}"
    );
}

#[test]
fn unreadable_glove_file() {
    let dir = std::env::temp_dir().join(format!("havsim-model-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "[glove]\nname = 3\n").unwrap();
    let e = Glove::resolve(path.to_str().unwrap()).unwrap_err();
    assert_eq!(e.line, Some(2), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn coordinate_held_by_nothing_is_an_error() {
    let text = MODEL.replacen(
        "{ name = \"trunk rotation at pelvis\",    k = \"k_rb\", c = \"c_rb\", deflection = { theta_b = 1 } },\n]",
        "]",
        1,
    );
    // without the pelvis, theta_b is still held by the shoulder; K stays definite
    assert!(
        ModelFile::parse(&text, "x")
            .and_then(|f| Model::build(&f, None))
            .is_ok()
    );
    let text = MODEL.replacen("  { name = \"z_ua\",     kind = \"translation\", inertia = [\"m_ua\"] },\n", "  { name = \"z_ua\",     kind = \"translation\", inertia = [\"m_ua\"] },\n  { name = \"z_x\", kind = \"translation\", inertia = [\"m_ua\"] },\n", 1);
    let e = model_err(&text);
    assert!(e.message.contains("'z_x' is not held"), "{e}");
}

#[test]
fn glove_that_does_not_touch_the_handle_is_refused() {
    let text: String = AIR
        .lines()
        .map(|l| {
            if ["k4 ", "k5 ", "c4 ", "c5 "]
                .iter()
                .any(|p| l.starts_with(p))
            {
                format!(
                    "{} = {{ value = 0, unit = \"{}\" }}\n",
                    &l[..2],
                    if l.starts_with('k') { "N/m" } else { "N s/m" }
                )
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let e = glove_err(&text);
    assert!(e.message.contains("connects the body to the handle"), "{e}");
}

#[test]
fn glove_cannot_be_called_bare() {
    let e = Glove::parse(
        &AIR.replace("name = \"air-bladder\"", "name = \"bare\""),
        "g.toml",
    )
    .unwrap_err();
    assert!(e.message.contains("reserved"), "{e}");
}

/// A chain of `n` masses on springs, the first one on the handle.
fn chain_model(n: usize) -> String {
    let mut t = String::from(
        "[model]\nname = \"chain\"\n[parameters]\nm = { value = 0.1, unit = \"kg\" }\nk = { value = 1e4, unit = \"N/m\" }\nc = { value = 10, unit = \"N s/m\" }\n[bare]\ncoordinates = [\n",
    );
    for i in 0..n {
        let site = if i == 0 { ", site = \"fingers\"" } else { "" };
        t +=
            &format!("  {{ name = \"z{i}\", kind = \"translation\", inertia = [\"m\"]{site} }},\n");
    }
    t += "]\nelements = [\n  { name = \"e0\", k = \"k\", c = \"c\", deflection = { z0 = 1, z_hh = -1 } },\n";
    for i in 1..n {
        t += &format!(
            "  {{ name = \"e{i}\", k = \"k\", c = \"c\", deflection = {{ z{i} = 1, z{} = -1 }} }},\n",
            i - 1
        );
    }
    t + "]\n"
}

#[test]
fn regression_absurd_parameter_magnitudes_hang_the_planner() {
    // 1e300 N/m, 1e-300 kg, 1e300 kg: each names the file and the line, and the range
    for (name, old, new) in [
        ("k1", "value = 9216,", "value = 1e300,"),
        ("m_f", "value = 0.019,", "value = 1e-300,"),
        ("m_b", "value = 29.51,", "value = 1e300,"),
        ("c1", "value = 23.85,", "value = 1e10,"),
        ("l_us", "value = 0.1156,", "value = 1e5,"),
    ] {
        let text = MODEL.replacen(old, new, 1);
        assert_ne!(text, MODEL, "{name}");
        let e = model_err(&text);
        assert_eq!(e.file, "my-model.toml");
        assert_eq!(e.line, Some(line_containing(&text, new)), "{e}");
        assert!(
            e.message.contains(name) && e.message.contains("range"),
            "{e}"
        );
    }
    // a glove's k = 1e300 and c = 1e15 (D5, D6, D12)
    for (old, new) in [
        ("k4 = { value = 327301,", "k4 = { value = 1e300,"),
        ("c4 = { value = 57,", "c4 = { value = 1e15,"),
        ("m4 = { value = 0.0673,", "m4 = { value = 1e-300,"),
    ] {
        let text = AIR.replacen(old, new, 1);
        assert_ne!(text, AIR, "{old}");
        let e = glove_err(&text);
        assert_eq!(e.line, Some(line_containing(&text, new)), "{e}");
        assert!(e.message.contains("range"), "{e}");
    }
    // zero stays allowed (glove masses and k6 are 0 in the built-in gloves)
    assert!(Model::for_glove("gel-filled").is_ok());
}

#[test]
fn regression_absurd_deflection_coefficient() {
    let text = MODEL.replacen(
        "deflection = { z_f = 1, z_hh = -1 }",
        "deflection = { z_f = 1e300, z_hh = -1 }",
        1,
    );
    assert_ne!(text, MODEL);
    let e = model_err(&text);
    assert_eq!(e.line, Some(line_containing(&text, "1e300")), "{e}");
}

#[test]
fn regression_hundred_dof_model_takes_minutes() {
    assert!(
        ModelFile::parse(&chain_model(crate::MAX_COORDINATES), "c.toml")
            .and_then(|f| Model::build(&f, None))
            .is_ok()
    );
    let text = chain_model(100);
    let e = model_err(&text);
    assert!(
        e.message.contains("100 coordinates") && e.message.contains("40"),
        "{e}"
    );
    assert_eq!(e.line, Some(line_containing(&text, "\"z40\"")), "{e}");
}

#[test]
fn regression_unbounded_model_file_read() {
    // /dev/zero (D8) is not a regular file; a 17 MB file is over the cap
    if std::path::Path::new("/dev/zero").exists() {
        let e = ModelFile::from_path(std::path::Path::new("/dev/zero")).unwrap_err();
        assert!(e.message.contains("not a regular file"), "{e}");
        let e = Glove::resolve("/dev/zero").unwrap_err();
        assert!(e.message.contains("not a regular file"), "{e}");
    }
    let dir = std::env::temp_dir().join(format!("havsim-model-big-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("big.toml");
    let mut text = AIR.to_string();
    text.push_str(&"#".repeat(crate::MAX_FILE_BYTES as usize + 1 - text.len()));
    std::fs::write(&path, &text).unwrap();
    let e = Glove::resolve(path.to_str().unwrap()).unwrap_err();
    assert!(e.message.contains("16 MB"), "{e}");
    // just under the cap is read
    std::fs::write(&path, &text[..crate::MAX_FILE_BYTES as usize]).unwrap();
    assert!(Glove::resolve(path.to_str().unwrap()).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sites_are_names_the_file_declares() {
    use crate::Site;
    // a new site name, on the forearm; the fallback order is the bare network's coordinates,
    // then the gloved network's own sites
    let text = MODEL
        .replace(
            "sites = [\"fingers\", \"palm\", \"forearm\", \"glove-fingers\", \"glove-palm\"]\n",
            "",
        )
        .replace("default_sites = [\"fingers\", \"palm\", \"forearm\"]\n", "")
        .replace("site = \"forearm\"", "site = \"lower-arm\"");
    let file = ModelFile::parse(&text, "my-model.toml").unwrap();
    let lower_arm = Site::new("lower-arm").unwrap();
    let names = |s: &[Site]| s.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(" ");
    assert_eq!(
        names(&file.sites),
        "fingers palm lower-arm glove-fingers glove-palm"
    );
    assert_eq!(names(&file.default_sites), "fingers palm lower-arm");
    let bare = Model::build(&file, None).unwrap();
    assert!(bare.coordinate_of(lower_arm).is_some());
    assert_eq!("lower-arm".parse::<Site>(), Ok(lower_arm));
    let e = bare.state_space(&[Site::GLOVE_PALM]).unwrap_err();
    assert!(e.ends_with("its sites are fingers, palm, lower-arm"), "{e}");
    // the built-in file's explicit lists mean what the fallback meant
    let builtin = ModelFile::builtin();
    assert_eq!(
        names(&builtin.sites),
        "fingers palm forearm glove-fingers glove-palm"
    );
    assert_eq!(names(&builtin.default_sites), "fingers palm forearm");
    assert_eq!(builtin.inputs, ["z_hh"]);
}

#[test]
fn bad_site_lists_and_inputs_name_the_key() {
    for (from, to, want) in [
        (
            "site = \"forearm\"",
            "site = \"Fore arm\"",
            "not a site name",
        ),
        (
            "default_sites = [\"fingers\", \"palm\", \"forearm\"]",
            "default_sites = [\"elbow\"]",
            "key 'model.default_sites': no coordinate reports site 'elbow'",
        ),
        (
            "default_sites = [\"fingers\", \"palm\", \"forearm\"]",
            "default_sites = []",
            "the list is empty",
        ),
        (
            "\"glove-fingers\", \"glove-palm\"]",
            "\"glove-fingers\"]",
            "site 'glove-palm' of a coordinate is not listed",
        ),
        (
            "sites = [\"fingers\", \"palm\"",
            "sites = [\"fingers\", \"fingers\", \"palm\"",
            "listed twice",
        ),
        (
            "inputs = [\"z_hh\"]",
            "inputs = [\"z_hh\", \"z_hh\"]",
            "named twice",
        ),
        ("inputs = [\"z_hh\"]", "inputs = []", "give from 1 to 6"),
        (
            "inputs = [\"z_hh\"]",
            "inputs = [\"z_hh\", \"z_f\"]",
            "a handle input, not a coordinate",
        ),
        (
            "inputs = [\"z_hh\"]",
            "inputs = [\"z_x\"]",
            "unknown coordinate 'z_hh'",
        ),
    ] {
        assert!(MODEL.contains(from), "{from}");
        let e = model_err(&MODEL.replacen(from, to, 1));
        assert!(e.to_string().contains(want), "{to}: {e}");
        assert!(e.line.is_some(), "{to}: {e}");
    }
}
