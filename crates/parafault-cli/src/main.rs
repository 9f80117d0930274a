//! `parafault`: the command-line front of the parafault library.
//!
//! A straight pipeline: clap arguments -> validated inputs (`input.rs`) -> calls to the
//! library's dimension-erased façade (`parafault::robot::Robot`)
//! -> one exporter per output format (text table or JSON). Bad input exits with code 2
//! and one line on stderr that names the flag or model key to fix; other failures exit 1.

mod atomic;
mod cli;
mod commands;
mod input;
mod output;
mod progress;

use std::process::ExitCode;

use clap::Parser;

use crate::cli::{Cli, Command};
use crate::input::BadInput;

/// A clap error (unknown flag, missing argument, value clap itself parses) as one line on
/// stderr with exit code 2, like every other bad input; help and version print as usual.
fn clap_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if !e.use_stderr() || e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        let _ = e.print();
        return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
    }
    let text = e.render().to_string();
    let line: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("Usage:") && !l.starts_with("For more"))
        .collect();
    let mut msg = String::new();
    for l in line {
        if !msg.is_empty() {
            msg.push_str(if l.starts_with("tip:") { "; " } else { " " });
        }
        msg.push_str(l);
    }
    eprintln!("{msg} (see --help)");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return clap_error(e),
    };
    let result = match cli.command {
        Command::Models => commands::models::run(),
        Command::Check(a) => commands::check::run(&a),
        Command::Recover(a) => commands::recover::run(&a),
        Command::Statics(a) => commands::statics::run(&a),
        Command::Inspect(a) => commands::inspect::run(&a),
        Command::Simulate(a) => commands::simulate::run(&a),
        Command::Map(a) => commands::map::run(&a),
        Command::MapMerge(a) => commands::map_merge::run(&a),
        Command::Completions(a) => commands::completions::completions(&a),
        Command::Man(a) => commands::completions::man(&a),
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
