//! `havsim`: hand-arm vibration simulator. A thin shell over the `havsim` jobs crate.

mod cmd;
mod output;
mod plot;

use clap::{Parser, Subcommand};

/// Hand-arm vibration simulator: replays tool-handle acceleration through a biodynamic model of
/// the bent hand-arm, bare or gloved, and reports ISO 5349 weighted vibration at the fingers, palm
/// and forearm, daily exposure A(8), and which glove helps where.
///
/// Transmitted values at the fingers, palm and forearm are model estimates for research and glove
/// selection; the A(8) for compliance is always the handle's.
#[derive(Parser)]
#[command(name = "havsim", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Frequency response |T_site(f)| of the bare hand and gloves (the seed paper's Fig. 4).
    Transmissibility(cmd::transmissibility::Args),
    /// The model: coordinates, parameters, natural frequencies, damping ratios.
    Model(cmd::model::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Transmissibility(a) => cmd::transmissibility::run(a),
        Command::Model(a) => cmd::model::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("havsim: error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
