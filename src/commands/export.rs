//! `mmt export RUN.mcap --csv DIR`: one plain CSV file per log topic, for
//! MATLAB, pandas and spreadsheets. Vectors become `_x`, `_y`, `_z` columns;
//! each estimate of a tick is a row of `estimates.csv`. θ in `estimates.csv`
//! and `switches.csv` is written under the names and units its submodel
//! declares (`m_kg`, `mu`), a column per distinct parameter of the run's
//! submodels, empty where a row's submodel has no such parameter; a log
//! without the names (written before they were recorded) keeps `theta_i`.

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

/// A parameter's column: its name, and its unit made an identifier
/// (`m_kg`, `b_N_s_per_m`); a dimensionless one (`-`) is its name alone.
fn parameter_column(name: &str, unit: &str) -> String {
    if unit.is_empty() || unit == "-" {
        return name.to_string();
    }
    let mut u = String::new();
    for c in unit.replace('/', "_per_").chars() {
        let c = if c.is_ascii_alphanumeric() { c } else { '_' };
        if !(c == '_' && (u.is_empty() || u.ends_with('_'))) {
            u.push(c);
        }
    }
    format!("{name}_{}", u.trim_end_matches('_'))
}

/// Renames the `theta_i` columns of a row of `submodel` to its parameters'
/// names, dropping the padding past its last parameter (a switch carries
/// the full θ buffer).
fn name_theta(
    columns: &mut Vec<String>,
    values: &mut Vec<String>,
    parameters: &[Vec<(String, String)>],
    submodel: Option<u64>,
) {
    let Some(names) = submodel.and_then(|s| parameters.get(s as usize)) else {
        return;
    };
    let mut i = 0;
    while i < columns.len() {
        let index = columns[i]
            .strip_prefix("theta_")
            .and_then(|k| k.parse::<usize>().ok());
        match index {
            Some(k) if k < names.len() => {
                columns[i] = parameter_column(&names[k].0, &names[k].1);
                i += 1;
            }
            Some(_) => {
                columns.remove(i);
                values.remove(i);
            }
            None => i += 1,
        }
    }
}

fn write_table(path: &Path, rows: &[(Vec<String>, Vec<String>)]) -> Result<usize, String> {
    if rows.is_empty() {
        return Ok(0);
    }
    // Every column any row has, in the order they first appear.
    let mut header: Vec<&String> = Vec::new();
    for (columns, _) in rows {
        for c in columns {
            if !header.contains(&c) {
                header.push(c);
            }
        }
    }
    let header: Vec<String> = header.into_iter().cloned().collect();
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
                        let submodel = e.get("submodel").and_then(Value::as_u64);
                        name_theta(&mut c, &mut x, &recording.parameters, submodel);
                    }
                    rows.push((c, x));
                }
                continue;
            }
            let (mut c, mut x) = (Vec::new(), Vec::new());
            flatten(object, &mut c, &mut x);
            if topic == "/switches" {
                let submodel = object.get("submodel").and_then(Value::as_u64);
                name_theta(&mut c, &mut x, &recording.parameters, submodel);
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_columns_carry_their_unit_as_an_identifier() {
        assert_eq!(parameter_column("m", "kg"), "m_kg");
        assert_eq!(parameter_column("mu", "-"), "mu");
        assert_eq!(parameter_column("b", "N·s/m"), "b_N_s_per_m");
        assert_eq!(parameter_column("k", "N/m"), "k_N_per_m");
    }

    #[test]
    fn theta_is_renamed_by_the_rows_submodel_and_its_padding_dropped() {
        let parameters = vec![
            vec![("m".to_string(), "kg".to_string())],
            vec![
                ("k".to_string(), "N/m".to_string()),
                ("m".to_string(), "kg".to_string()),
            ],
        ];
        let mut columns: Vec<String> = ["t", "submodel", "theta_0", "theta_1", "theta_2"]
            .map(String::from)
            .to_vec();
        let mut values: Vec<String> = ["0.1", "1", "400", "0.35", "0"].map(String::from).to_vec();
        name_theta(&mut columns, &mut values, &parameters, Some(1));
        assert_eq!(columns, ["t", "submodel", "k_N_per_m", "m_kg"]);
        assert_eq!(values, ["0.1", "1", "400", "0.35"]);
        // Without names (an older log) θ stays by index.
        let mut c2: Vec<String> = ["theta_0"].map(String::from).to_vec();
        let mut v2: Vec<String> = ["0.5"].map(String::from).to_vec();
        name_theta(&mut c2, &mut v2, &[], Some(0));
        assert_eq!(c2, ["theta_0"]);
    }
}
