//! `havsim glove template`: a commented glove file to start from.

use std::process::ExitCode;

use anyhow::Result;

use crate::output;

/// A glove file to copy and edit: the air-bladder glove's values, every key explained.
pub const GLOVE_TEMPLATE: &str = r#"# A glove file for havsim (havsim docs model, "Glove files").
# Use it with --glove my-glove.toml, or in a scenario: gloves = ["bare", "my-glove.toml"].
# The values below are the air-bladder glove of Sabu et al. 2022, Table 2: replace them with yours.
#
# Units: kg or g for masses; N/m, kN/m or N/mm for stiffnesses; N s/m or N s/mm for dampings.
# Numbers may be written with or without a decimal point (57 or 57.0).

[glove]
name = "my-glove"                       # shown in every report
description = "prototype: air bladder"  # optional

[parameters]
# masses of the glove material, carried by ...
m1 = { value = 0,    unit = "g", source = "the finger skin" }
m2 = { value = 0,    unit = "g", source = "the handle, finger side (optional)" }
m3 = { value = 0,    unit = "g", source = "the handle, palm side (optional)" }
m4 = { value = 67.3, unit = "g", source = "the palm skin" }
m5 = { value = 0,    unit = "g", source = "the finger bones" }
m6 = { value = 10.7, unit = "g", source = "the palm bones" }
# stiffness and damping of the glove layers: 4 handle-finger, 5 handle-palm,
# 6 finger side, 7 palm side (havsim docs model, "Equations")
k4 = { value = 327.301, unit = "kN/m" }
k5 = { value = 177.385, unit = "kN/m" }
k6 = { value = 2116,    unit = "N/m" }
k7 = { value = 923,     unit = "N/m" }
c4 = { value = 57,      unit = "N s/m" }
c5 = { value = 86,      unit = "N s/m" }
c6 = { value = 0,       unit = "N s/m" }
c7 = { value = 0,       unit = "N s/m" }
"#;

/// Glove files.
#[derive(clap::Args, Debug)]
#[command(after_help = "EXAMPLES:
  havsim glove template > my-glove.toml
  havsim transmissibility --glove bare --glove my-glove.toml --freq 12,145,1250")]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(clap::Subcommand, Debug)]
enum Action {
    /// Print a commented glove file to start from (redirect it to a file).
    Template,
}

pub fn run(a: Args) -> Result<ExitCode> {
    match a.action {
        Action::Template => output::print(GLOVE_TEMPLATE)?,
    }
    Ok(ExitCode::SUCCESS)
}
