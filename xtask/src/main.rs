//! `cargo xtask fixtures | regress [--bless] [FILTER] | bench [FILTER]` — the project's
//! harness, an ordinary binary so it needs nothing but cargo.

mod bench;
mod fixtures;
mod regress;
mod superpixels;

use std::path::PathBuf;

use anyhow::{Result, bail};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = project_root();
    match args.first().map(String::as_str) {
        Some("fixtures") => fixtures::run(&root),
        Some("regress") => regress::run(&root, &args[1..]),
        Some("bench") => bench::run(&root, &args[1..]),
        _ => bail!(
            "usage: cargo xtask <command>\n  fixtures            write generated fixtures to fixtures/generated/\n  regress [--bless] [FILTER]  run fixtures/regress.toml on the release binary\n  bench [FILTER] [--report-only]  run the criterion suites, write target/bench-report.md"
        ),
    }
}

/// The workspace root (xtask lives one level below it).
pub fn project_root() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    dir.parent().map(PathBuf::from).unwrap_or(dir)
}

/// Where the shared third-party fixtures are: `CVTMESH_FIXTURES`, else `../shared/fixtures`.
pub fn shared_fixtures(root: &std::path::Path) -> PathBuf {
    std::env::var_os("CVTMESH_FIXTURES").map(PathBuf::from).unwrap_or_else(|| root.join("../shared/fixtures"))
}

/// True under CI, where a missing shared fixture is a failure rather than a skip.
pub fn is_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}
