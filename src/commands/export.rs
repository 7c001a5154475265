//! `mmt export RUN.mcap --csv DIR`: one plain CSV file per log topic, for
//! MATLAB, pandas and spreadsheets. Vectors become `_x`, `_y`, `_z` columns;
//! each estimate of a tick is a row of `estimates.csv`.

use super::Failure;
use crate::recording::Recording;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of `mmt export`.
pub struct ExportOptions {
    pub recording: PathBuf,
    pub csv: PathBuf,
}

/// A cell: numbers as written (shortest round trip), strings quoted when needed.
fn cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Bool(b) => (*b as u8).to_string(),
        Value::Number(n) => n.to_string(),
        Value::String(s) if s.contains([',', '"', '\n']) => {
            format!("\"{}\"", s.replace('"', "\"\""))
        }
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Column names and values of one flat JSON object (3-vectors split in x/y/z,
/// other arrays by index).
fn flatten(
    object: &serde_json::Map<String, Value>,
    columns: &mut Vec<String>,
    values: &mut Vec<String>,
) {
    // Time first, then the rest by name.
    let time = object.get_key_value("t");
    for (k, v) in time
        .into_iter()
        .chain(object.iter().filter(|(k, _)| *k != "t"))
    {
        match v {
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    let suffix = if a.len() == 3 {
                        ["x", "y", "z"][i].to_string()
                    } else {
                        i.to_string()
                    };
                    columns.push(format!("{k}_{suffix}"));
                    values.push(cell(x));
                }
            }
            _ => {
                columns.push(k.clone());
                values.push(cell(v));
            }
        }
    }
}

fn write_table(path: &Path, rows: &[(Vec<String>, Vec<String>)]) -> Result<usize, String> {
    let Some((header, _)) = rows.iter().max_by_key(|(c, _)| c.len()) else {
        return Ok(0);
    };
    let mut text = header.join(",");
    text.push('\n');
    for (columns, values) in rows {
        let line: Vec<&str> = header
            .iter()
            .map(|h| {
                columns
                    .iter()
                    .position(|c| c == h)
                    .map_or("", |i| values[i].as_str())
            })
            .collect();
        let _ = writeln!(text, "{}", line.join(","));
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(rows.len())
}

pub fn run(o: &ExportOptions) -> Result<(), Failure> {
    let fail = |message: String, code: u8| Failure {
        message: format!("error: {message}"),
        code,
    };
    let recording = Recording::read(&o.recording).map_err(|e| fail(e, 2))?;
    std::fs::create_dir_all(&o.csv)
        .map_err(|e| fail(format!("cannot create {}: {e}", o.csv.display()), 1))?;
    let mut summary = Vec::new();
    for (topic, messages) in &recording.topics {
        let mut rows = Vec::with_capacity(messages.len());
        for (_, v) in messages {
            let Value::Object(object) = v else { continue };
            if topic == "/estimates" {
                // One row per estimate, under the tick's time.
                for e in object
                    .get("estimates")
                    .and_then(Value::as_array)
                    .into_iter()
                    .flatten()
                {
                    let (mut c, mut x) = (vec!["t".to_string()], vec![cell(&object["t"])]);
                    if let Value::Object(e) = e {
                        flatten(e, &mut c, &mut x);
                    }
                    rows.push((c, x));
                }
                continue;
            }
            let (mut c, mut x) = (Vec::new(), Vec::new());
            flatten(object, &mut c, &mut x);
            rows.push((c, x));
        }
        let file = format!("{}.csv", topic.trim_start_matches('/').replace('/', "_"));
        let n = write_table(&o.csv.join(&file), &rows).map_err(|e| fail(e, 1))?;
        summary.push(format!("{file}: {n} rows"));
    }
    if !recording.submodels.is_empty() {
        let ids: String = recording
            .submodels
            .iter()
            .enumerate()
            .map(|(i, s)| format!("{i},{s}\n"))
            .collect();
        std::fs::write(o.csv.join("submodels.csv"), format!("submodel,id\n{ids}"))
            .map_err(|e| fail(format!("cannot write submodels.csv: {e}"), 1))?;
        summary.push(format!("submodels.csv: {} rows", recording.submodels.len()));
    }
    println!("wrote {}:\n  {}", o.csv.display(), summary.join("\n  "));
    Ok(())
}
