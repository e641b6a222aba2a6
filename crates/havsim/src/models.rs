//! Choosing the models a job runs: the bare hand and each glove.

use std::path::Path;

use havsim_model::{Glove, Model, ModelError, ModelFile};

/// Builds one model per glove spec (`bare`, a built-in glove name, or a glove file), from the
/// built-in bent-arm model or from `model_file` (a path, or a built-in
/// model's name such as `dong2013-xh`). An empty `gloves` means
/// [`havsim_model::default_gloves`]: the bare hand and every built-in glove.
pub fn load_models(model_file: Option<&Path>, gloves: &[String]) -> Result<Vec<Model>, ModelError> {
    let file = match model_file {
        Some(p) => ModelFile::resolve(p)?,
        None => ModelFile::builtin(),
    };
    models_from(&file, gloves)
}

/// As [`load_models`], from a model file already read (the Python package keeps one in its
/// `Model`).
pub fn models_from(file: &ModelFile, gloves: &[String]) -> Result<Vec<Model>, ModelError> {
    let specs: Vec<String> = if gloves.is_empty() {
        havsim_model::default_gloves()
            .into_iter()
            .map(String::from)
            .collect()
    } else {
        gloves.to_vec()
    };
    let mut models: Vec<Model> = Vec::with_capacity(specs.len());
    for spec in &specs {
        let glove = Glove::resolve(spec)?;
        let model = Model::build(file, glove.as_ref())?;
        if models.iter().any(|m| m.name == model.name) {
            return Err(ModelError {
                file: spec.clone(),
                line: None,
                message: format!(
                    "glove '{}' is named twice; name each glove once",
                    model.name
                ),
            });
        }
        models.push(model);
    }
    Ok(models)
}
