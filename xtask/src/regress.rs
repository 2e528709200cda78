//! `cargo xtask regress [--bless] [FILTER]`: runs every case of `fixtures/regress.toml` on the
//! release binary and compares report fields with their expectations.
//!
//! A case is
//! ```toml
//! [[case]]
//! name = "mesh-info cube"
//! args = ["mesh-info", "{fixtures}/meshes/cad/cube-meshed.off"]   # {fixtures} {generated} {out}
//! exit = 0                                                          # default 0
//! expect = { faces = 1728, genus = 0, "bbox.max.0" = { value = 1.0, abs = 1e-9 }, seconds = { max = 10 } }
//! ```
//! An expectation is an exact value (integers, booleans, strings, null), `{ value, abs, rel }`
//! for floats, or `{ min, max }` for a range. A case with a non-zero `exit` must also print
//! exactly one line on stderr and no panic message. `--bless` rewrites exact values and
//! `value`s with what the run produced (ranges are left alone: they are judgements).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde_json::Value;

struct Row {
    case: String,
    metric: String,
    expected: String,
    got: String,
    pass: bool,
}

pub fn run(root: &Path, args: &[String]) -> Result<()> {
    let bless = args.iter().any(|a| a == "--bless");
    let filter = args.iter().find(|a| !a.starts_with("--")).cloned();
    let toml_path = root.join("fixtures/regress.toml");
    let text = std::fs::read_to_string(&toml_path).with_context(|| format!("reading {}", toml_path.display()))?;
    let doc: toml::Table = toml::from_str(&text).with_context(|| format!("parsing {}", toml_path.display()))?;
    let cases = doc.get("case").and_then(|c| c.as_array()).cloned().unwrap_or_default();

    let generated = root.join("fixtures/generated");
    // The newest generated fixtures: an older directory lacking them is regenerated.
    if ![
        "label_300.nii.gz",
        "rgba_gradient.png",
        "one_pixel.png",
        "open_sphere.off",
        "nonmanifold_fin.off",
        "l_shape.off",
    ]
    .iter()
    .all(|f| generated.join(f).is_file())
    {
        println!("generating fixtures first (cargo xtask fixtures)");
        crate::fixtures::run(root)?;
    }
    build_release(root)?;
    let exe = root.join("target/release/cvtmesh");
    let fixtures = crate::shared_fixtures(root);
    let have_fixtures = fixtures.join("MANIFEST.md").is_file();
    if !have_fixtures && crate::is_ci() {
        bail!("shared fixtures not found at {} (set CVTMESH_FIXTURES); under CI this is a failure", fixtures.display());
    }
    let out_root = root.join("target/regress");
    let _ = std::fs::remove_dir_all(&out_root);

    let mut rows = Vec::new();
    let mut skipped = 0;
    let mut blessed: Vec<(usize, Value)> = Vec::new();
    for (ci, case) in cases.iter().enumerate() {
        let name = case.get("name").and_then(|v| v.as_str()).unwrap_or("unnamed").to_string();
        if filter.as_ref().is_some_and(|f| !name.contains(f.as_str())) {
            continue;
        }
        let raw_args: Vec<String> = case
            .get("args")
            .and_then(|a| a.as_array())
            .map(|a| a.iter().filter_map(|s| s.as_str().map(String::from)).collect())
            .unwrap_or_default();
        if raw_args.iter().any(|a| a.contains("{fixtures}")) && !have_fixtures {
            println!("skipped {name}: shared fixtures not found at {}", fixtures.display());
            skipped += 1;
            continue;
        }
        let out = out_root.join(sanitize(&name));
        std::fs::create_dir_all(&out)?;
        let subst = |a: &String| {
            a.replace("{fixtures}", &fixtures.to_string_lossy())
                .replace("{generated}", &generated.to_string_lossy())
                .replace("{out}", &out.to_string_lossy())
        };
        let report_path = out.join("report.json");
        let mut cmd = Command::new(&exe);
        cmd.args(raw_args.iter().map(subst)).arg("--quiet").arg("--report").arg(&report_path);
        let start = Instant::now();
        let output = cmd.output().with_context(|| format!("running {}", exe.display()))?;
        let seconds = start.elapsed().as_secs_f64();
        let want_exit = case.get("exit").and_then(|v| v.as_integer()).unwrap_or(0);
        let got_exit = output.status.code().map(i64::from).unwrap_or(-1);
        let stderr = String::from_utf8_lossy(&output.stderr).to_string();
        rows.push(Row {
            case: name.clone(),
            metric: "exit".into(),
            expected: want_exit.to_string(),
            got: got_exit.to_string(),
            pass: want_exit == got_exit,
        });
        if want_exit != 0 {
            let lines = stderr.lines().count();
            let clean = lines == 1 && !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE");
            rows.push(Row {
                case: name.clone(),
                metric: "stderr".into(),
                expected: "one line, no panic".into(),
                got: stderr.trim().chars().take(90).collect(),
                pass: clean,
            });
            continue;
        }
        if got_exit != 0 {
            println!("{name}: stderr: {}", stderr.trim());
        }
        let mut report: Value = std::fs::read_to_string(&report_path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(Value::Null);
        if let Value::Object(m) = &mut report {
            m.entry("seconds").or_insert(Value::from(seconds));
        }
        if let Some(expect) = case.get("expect").and_then(|e| e.as_table()) {
            for (key, want) in expect {
                let got = lookup(&report, key);
                let (pass, expected) = check(want, got.as_ref());
                rows.push(Row {
                    case: name.clone(),
                    metric: key.clone(),
                    expected,
                    got: got.as_ref().map_or("missing".into(), short),
                    pass,
                });
            }
        }
        if bless {
            blessed.push((ci, report));
        }
    }
    print_table(&rows);
    if bless {
        bless_file(&toml_path, &text, &blessed)?;
        println!("blessed {} case(s) in {}", blessed.len(), toml_path.display());
        return Ok(());
    }
    let failed = rows.iter().filter(|r| !r.pass).count();
    println!("\n{} checks, {} failed, {} case(s) skipped", rows.len(), failed, skipped);
    if failed > 0 {
        bail!("{failed} regression check(s) failed");
    }
    Ok(())
}

fn build_release(root: &Path) -> Result<()> {
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(root)
        .args(["build", "--release", "--quiet", "--bin", "cvtmesh"])
        .status()
        .context("running cargo build --release")?;
    if !status.success() {
        bail!("release build failed");
    }
    Ok(())
}

fn sanitize(name: &str) -> PathBuf {
    PathBuf::from(name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect::<String>())
}

/// `a.b.0.c` into the report.
fn lookup(v: &Value, path: &str) -> Option<Value> {
    let mut cur = v;
    for part in path.split('.') {
        cur = match cur {
            Value::Object(m) => m.get(part)?,
            Value::Array(a) => a.get(part.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(cur.clone())
}

fn short(v: &Value) -> String {
    let s = match v {
        Value::Number(n) => n.as_f64().map_or(n.to_string(), |f| {
            if f.fract() == 0.0 && f.abs() < 1e15 { n.to_string() } else { format!("{f:.6e}") }
        }),
        other => other.to_string(),
    };
    if s.len() > 40 { format!("{}…", &s[..40]) } else { s }
}

fn as_f64(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// (pass, expected as text)
fn check(want: &toml::Value, got: Option<&Value>) -> (bool, String) {
    let got_f = got.and_then(|g| g.as_f64());
    if let Some(t) = want.as_table() {
        if let Some(v) = t.get("value").and_then(as_f64) {
            let abs = t.get("abs").and_then(as_f64).unwrap_or(0.0);
            let rel = t.get("rel").and_then(as_f64).unwrap_or(0.0);
            let tol = abs + rel * v.abs();
            let pass = got_f.is_some_and(|g| (g - v).abs() <= tol);
            return (pass, format!("{v} ± {tol:.2e}"));
        }
        let min = t.get("min").and_then(as_f64);
        let max = t.get("max").and_then(as_f64);
        let pass = got_f.is_some_and(|g| min.is_none_or(|m| g >= m) && max.is_none_or(|m| g <= m));
        let text = match (min, max) {
            (Some(a), Some(b)) => format!("[{a}, {b}]"),
            (Some(a), None) => format!(">= {a}"),
            (None, Some(b)) => format!("<= {b}"),
            (None, None) => "?".into(),
        };
        return (pass, text);
    }
    let want_json: Value = match want {
        toml::Value::String(s) if s == "null" => Value::Null,
        toml::Value::String(s) => Value::from(s.clone()),
        toml::Value::Integer(i) => Value::from(*i),
        toml::Value::Float(f) => Value::from(*f),
        toml::Value::Boolean(b) => Value::from(*b),
        other => Value::from(other.to_string()),
    };
    let pass = match (&want_json, got) {
        (Value::Number(a), Some(Value::Number(b))) => a.as_f64() == b.as_f64(),
        (a, Some(b)) => a == b,
        (Value::Null, None) => false,
        _ => false,
    };
    (pass, short(&want_json))
}

fn print_table(rows: &[Row]) {
    let w =
        |f: fn(&Row) -> &str, h: &str| rows.iter().map(|r| f(r).chars().count()).chain([h.len()]).max().unwrap_or(4);
    let (wc, wm, we, wg) =
        (w(|r| &r.case, "case"), w(|r| &r.metric, "metric"), w(|r| &r.expected, "expected"), w(|r| &r.got, "got"));
    println!("{:<wc$}  {:<wm$}  {:<we$}  {:<wg$}  pass", "case", "metric", "expected", "got");
    for r in rows {
        println!(
            "{:<wc$}  {:<wm$}  {:<we$}  {:<wg$}  {}",
            r.case,
            r.metric,
            r.expected,
            r.got,
            if r.pass { "ok" } else { "FAIL" }
        );
    }
}

fn to_edit(v: &Value) -> Option<toml_edit::Value> {
    Some(match v {
        Value::Bool(b) => (*b).into(),
        Value::Number(n) => match n.as_i64() {
            Some(i) => i.into(),
            None => n.as_f64()?.into(),
        },
        Value::String(s) => s.as_str().into(),
        Value::Null => "null".into(),
        _ => return None,
    })
}

fn bless_file(path: &Path, text: &str, runs: &[(usize, Value)]) -> Result<()> {
    let mut doc: toml_edit::DocumentMut = text.parse().context("parsing regress.toml for --bless")?;
    let cases = doc["case"].as_array_of_tables_mut().context("regress.toml has no [[case]] array")?;
    for (ci, report) in runs {
        let Some(case) = cases.get_mut(*ci) else { continue };
        let Some(expect) = case.get_mut("expect").and_then(|e| e.as_inline_table_mut()) else { continue };
        let keys: Vec<String> = expect.iter().map(|(k, _)| k.to_string()).collect();
        for key in keys {
            let Some(got) = lookup(report, &key).and_then(|g| to_edit(&g)) else { continue };
            let Some(item) = expect.get_mut(&key) else { continue };
            if let Some(t) = item.as_inline_table_mut() {
                if t.contains_key("value") {
                    t.insert("value", got);
                }
            } else {
                *item = got;
            }
        }
    }
    std::fs::write(path, doc.to_string()).with_context(|| format!("writing {}", path.display()))
}
