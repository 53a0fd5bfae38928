//! Shared by the benches whose tables appear in the docs (`closed_loop`, `paper`, `monitor`, `lp`).
//!
//! A run writes everything it measured as one JSON file, and every table shown is rendered from
//! such a file. With `BENCH_DOCS=1` the rendered markdown replaces the text between the markers
//! `<!-- bench:KEY:begin -->` and `<!-- bench:KEY:end -->` in the documents that show it, and
//! the JSON is copied to `docs/bench/KEY.json`, so a table in the docs is always what a run
//! measured and can be re-rendered from the file next to it.

use std::path::{Path, PathBuf};

use serde_json::Value;

/// The crate's root directory.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Writes `value` as pretty JSON to `path`, creating its directory.
pub fn write_json(path: &Path, value: &Value) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let text = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    std::fs::write(path, text + "\n").map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads the JSON file at `path`.
pub fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// With `BENCH_DOCS=1`: puts `table` between the markers of `key` in each of `docs` (paths
/// relative to the crate root; a document without both markers is an error) and copies the
/// JSON at `json` to `docs/bench/KEY.json`. Without it, does nothing.
pub fn publish(key: &str, docs: &[&str], table: &str, json: &Path) -> Result<(), String> {
    if std::env::var("BENCH_DOCS").map_or(true, |v| v != "1") {
        return Ok(());
    }
    let begin = format!("<!-- bench:{key}:begin -->");
    let end = format!("<!-- bench:{key}:end -->");
    for doc in docs {
        let path = root().join(doc);
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{doc}: {e}"))?;
        let (Some(b), Some(e)) = (text.find(&begin), text.find(&end)) else {
            return Err(format!("{doc}: no `{begin}` … `{end}` markers"));
        };
        if e < b {
            return Err(format!("{doc}: `{end}` comes before `{begin}`"));
        }
        let spliced = format!("{}{begin}\n{table}{}", &text[..b], &text[e..]);
        std::fs::write(&path, spliced).map_err(|e| format!("{doc}: {e}"))?;
        println!("table `{key}` written into {doc}");
    }
    let copy = root().join("docs/bench").join(format!("{key}.json"));
    let value = read_json(json)?;
    write_json(&copy, &value)?;
    println!("{} copied to {}", json.display(), copy.display());
    Ok(())
}

/// With the environment variable `env_var` naming a run's JSON file: re-renders that run with
/// `render`, prints it and publishes it ([`publish`]), and returns what that gave; `None` when
/// the variable is not set (the bench then runs).
#[allow(dead_code)] // as `finish`
pub fn rerender(
    key: &str,
    env_var: &str,
    docs: &[&str],
    render: fn(&Value) -> String,
) -> Option<Result<(), String>> {
    let path = PathBuf::from(std::env::var(env_var).ok()?);
    Some(read_json(&path).and_then(|run| {
        let table = render(&run);
        print!("{table}");
        publish(key, docs, &table, &path)
    }))
}

/// The end of a bench run: writes `run` as JSON to the path in the environment variable
/// `env_var` (default `target/bench/KEY.json`), prints where and the markdown `render` makes
/// of it, and publishes that ([`publish`]).
#[allow(dead_code)] // every bench compiles this module; `lp` and `monitor` write elsewhere, and
// `closed_loop` re-renders several runs at once
pub fn finish(
    key: &str,
    env_var: &str,
    docs: &[&str],
    run: &Value,
    render: fn(&Value) -> String,
) -> Result<(), String> {
    let out = std::env::var(env_var).map_or_else(
        |_| root().join("target/bench").join(format!("{key}.json")),
        PathBuf::from,
    );
    write_json(&out, run)?;
    println!("run written to {}", out.display());
    let table = render(run);
    print!("{table}");
    publish(key, docs, &table, &out)
}

/// Today's date (UTC) as `YYYY-MM-DD`.
#[allow(dead_code)] // every bench compiles this module; `monitor` does not stamp runs
pub fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    // Days since 1970-01-01 to a civil date (proleptic Gregorian).
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}

/// The 1-, 5- and 15-minute load averages from `/proc/loadavg` (`None` where it is missing).
#[allow(dead_code)] // as `today`
pub fn load_average() -> Option<String> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|l| l.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

/// The checked-out commit, short form.
#[allow(dead_code)] // as `today`
pub fn commit() -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(root())
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}
