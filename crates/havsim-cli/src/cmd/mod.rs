//! One module per subcommand: parse arguments, call the job, format the result.

pub mod model;
pub mod transmissibility;

use std::path::PathBuf;

/// Model and glove selection, shared by every command that builds models.
#[derive(clap::Args, Debug, Clone)]
pub struct ModelArgs {
    /// Glove: `bare`, a built-in glove (`air-bladder`, `gel-filled`) or a glove file (TOML).
    /// Repeat for several; none means bare and both built-in gloves.
    #[arg(long = "glove", value_name = "NAME|FILE")]
    pub gloves: Vec<String>,
    /// A model file to use instead of the built-in bent-arm model (see docs/model.md).
    #[arg(long = "model", value_name = "FILE")]
    pub model_file: Option<PathBuf>,
}

impl ModelArgs {
    /// The models these arguments name.
    pub fn load(&self) -> anyhow::Result<Vec<havsim_model::Model>> {
        Ok(havsim::models::load_models(
            self.model_file.as_deref(),
            &self.gloves,
        )?)
    }
}
