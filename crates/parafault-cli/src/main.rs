//! `parafault`: the command-line front of the parafault library.
//!
//! A straight pipeline: clap arguments -> validated inputs (`input.rs`) -> library calls
//! -> one exporter per output format (text table or JSON). Bad input exits with code 2
//! and one line on stderr that names the flag or model key to fix; other failures exit 1.

mod atomic;
mod cli;
mod commands;
mod input;
mod output;
mod plot;
mod progress;

use std::process::ExitCode;

use clap::Parser;

use crate::cli::{Cli, Command};
use crate::input::BadInput;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Models => commands::models::run(),
        Command::Check(a) => commands::check::run(&a),
        Command::Recover(a) => commands::recover::run(&a),
        Command::Simulate(a) => commands::simulate::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("error: {msg}");
            if e.downcast_ref::<BadInput>().is_some() || e.chain().any(|c| c.is::<BadInput>()) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
