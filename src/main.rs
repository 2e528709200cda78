//! The `cvtmesh` command-line tool: one subcommand per capability, each with a `--report`
//! JSON that is the library's output struct.
//!
//! Exit codes: 0 success, 2 bad input or usage, 1 internal failure. Errors are one line on
//! stderr; a panic is caught and reported as an internal error in one line.

#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod cmd;
mod outcome;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic".into());
        let loc = info.location().map(|l| format!(" ({}:{})", l.file(), l.line())).unwrap_or_default();
        eprintln!("cvtmesh: internal error: {}{loc}", msg.replace('\n', " "));
    }));
    let cli = match cmd::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version are successes printed to stdout; everything else is a usage
            // error, reported on one line like every other error.
            if !e.use_stderr() {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            let text = e.render().to_string();
            // The message is the first paragraph (e.g. "required arguments were not provided:"
            // and the list on the following lines).
            let first: Vec<&str> = text.lines().take_while(|l| !l.trim().is_empty()).map(str::trim).collect();
            let first = first.join(" ");
            eprintln!("cvtmesh: {} (see cvtmesh --help)", first.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    match std::panic::catch_unwind(|| cmd::run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("cvtmesh: {}", outcome::one_line(&e));
            ExitCode::from(outcome::exit_code(&e))
        }
        Err(_) => ExitCode::from(1),
    }
}
