//! The `sph` command-line tool: a thin layer that parses, validates and calls
//! the library.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    quiet_on_closed_stdout();
    // First, so that a signal arriving while the command line is parsed is
    // already a request to stop, not the default end of the process.
    cli::install_signals();
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) => return cli::usage_error(e),
    };
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if cli::reported_elsewhere(&e) => ExitCode::from(2),
        Err(e) => {
            eprintln!("error: {}", cli::one_line(&e));
            ExitCode::from(2)
        }
    }
}

/// A reader that closes our standard output early (`sph … | head`) ends the
/// program quietly, as it ends other tools, instead of with a panic report.
fn quiet_on_closed_stdout() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            // 128 + SIGPIPE: what a shell reports for a tool stopped by a closed pipe.
            std::process::exit(141);
        }
        report(info)
    }));
}
