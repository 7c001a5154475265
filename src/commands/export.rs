//! `mmt export RUN.mcap --csv DIR`: one plain CSV file per log topic, for
//! MATLAB, pandas and spreadsheets. Every column that has a unit carries it
//! in its name, SI, as an identifier (`t_s`, `force_x_N`,
//! `velocity_x_m_per_s`, `torque_x_N_m`); vectors become `_x`, `_y`, `_z` columns;
//! each estimate of a tick is a row of `estimates.csv`. θ in `estimates.csv`
//! and `switches.csv` is written under the names and units its submodel
//! declares (`m_kg`, `mu`), a column per distinct parameter of the run's
//! submodels, empty where a row's submodel has no such parameter; a log
//! without the names (written before they were recorded) keeps `theta_i`.

use super::Failure;
use crate::recording;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Options of `mmt export`.
pub struct ExportOptions {
    pub recording: PathBuf,
    pub csv: Option<PathBuf>,
    /// Also (or only) a ROS 2 bag, in this folder ([`crate::ros2`]).
    pub ros2: Option<PathBuf>,
}

/// A cell: numbers as written (shortest round trip); the csv writer quotes
/// what needs quoting (RFC 4180).
fn cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Bool(b) => (*b as u8).to_string(),
        Value::Number(n) => n.to_string(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The SI unit of a log message's field, by its name (`src/log.rs` lists
/// them); None for a count, a flag, a name or a dimensionless value.
fn unit_of(field: &str) -> Option<&'static str> {
    Some(match field {
        "t" | "robot_t" => "s",
        "position" | "virtual_position" | "robot_held" => "m",
        "velocity" => "m/s",
        "force" | "error" => "N",
        "torque" => "N·m",
        "mass" => "kg",
        _ => return None,
    })
}

/// A column's name: the field's, and its unit as an identifier when it has
/// one (`force_x_N`).
fn column(field: &str, name: String) -> String {
    match unit_of(field) {
        Some(unit) => parameter_column(&name, unit),
        None => name,
    }
}

/// Column names and values of one flat JSON object (3-vectors split in x/y/z,
/// other arrays by index), each name with its unit.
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
                    columns.push(column(k, format!("{k}_{suffix}")));
                    values.push(cell(x));
                }
            }
            _ => {
                columns.push(column(k, k.clone()));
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

/// The CSV rows of one message of `topic`: one per estimate for
/// `/estimates` (under the tick's time), else one.
fn rows_of(
    topic: &str,
    object: &serde_json::Map<String, Value>,
    parameters: &[Vec<(String, String)>],
) -> Vec<(Vec<String>, Vec<String>)> {
    // The 3D view's scenes are drawings, not a table.
    if topic.starts_with("/foxglove/") {
        return Vec::new();
    }
    if topic == "/estimates" {
        return object
            .get("estimates")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
            .map(|e| {
                let (mut c, mut x) = (vec![column("t", "t".into())], vec![cell(&object["t"])]);
                if let Value::Object(e) = e {
                    flatten(e, &mut c, &mut x);
                    let submodel = e.get("submodel").and_then(Value::as_u64);
                    name_theta(&mut c, &mut x, parameters, submodel);
                }
                (c, x)
            })
            .collect();
    }
    let (mut c, mut x) = (Vec::new(), Vec::new());
    flatten(object, &mut c, &mut x);
    if topic == "/switches" {
        let submodel = object.get("submodel").and_then(Value::as_u64);
        name_theta(&mut c, &mut x, parameters, submodel);
    }
    vec![(c, x)]
}

fn file_of(topic: &str) -> String {
    format!("{}.csv", topic.trim_start_matches('/').replace('/', "_"))
}

/// One topic's table: its header (every column any row has, in the order
/// they first appear) and, in the second pass, its open file.
#[derive(Default)]
struct Table {
    header: Vec<String>,
    rows: usize,
    out: Option<csv::Writer<BufWriter<File>>>,
}

pub fn run(o: &ExportOptions) -> Result<(), Failure> {
    let fail = |message: String, code: u8| Failure {
        message: format!("error: {message}"),
        code,
    };
    if let Some(out) = &o.ros2 {
        let exported = crate::ros2::export(&o.recording, out).map_err(|e| fail(e, 2))?;
        let total: u64 = exported.counts.values().sum();
        println!(
            "wrote a ROS 2 bag of {total} messages on {} topics to {}",
            exported.counts.len(),
            out.display()
        );
    }
    let Some(csv) = &o.csv else {
        return Ok(());
    };
    // Two passes over the log as a stream: the headers, then the rows, so
    // that memory does not grow with the log's length.
    let mut tables: BTreeMap<String, Table> = BTreeMap::new();
    let meta = recording::stream(&o.recording, |meta, topic, _, v| {
        let Value::Object(object) = v else {
            return Ok(());
        };
        let table = tables.entry(topic.to_string()).or_default();
        for (columns, _) in rows_of(topic, &object, &meta.parameters) {
            for c in columns {
                if !table.header.contains(&c) {
                    table.header.push(c);
                }
            }
            table.rows += 1;
        }
        Ok(())
    })
    .map_err(|e| fail(e, 2))?;
    std::fs::create_dir_all(csv)
        .map_err(|e| fail(format!("cannot create {}: {e}", csv.display()), 1))?;
    let write_error =
        |path: &Path, e: std::io::Error| format!("cannot write {}: {e}", path.display());
    for (topic, table) in tables.iter_mut().filter(|(_, t)| t.rows > 0) {
        let path = csv.join(file_of(topic));
        let file = File::create(&path).map_err(|e| fail(write_error(&path, e), 1))?;
        let mut out = csv::Writer::from_writer(BufWriter::with_capacity(1 << 16, file));
        out.write_record(&table.header)
            .map_err(|e| fail(write_error(&path, e.into()), 1))?;
        table.out = Some(out);
    }
    recording::stream(&o.recording, |meta, topic, _, v| {
        let Value::Object(object) = v else {
            return Ok(());
        };
        let Some(table) = tables.get_mut(topic) else {
            return Ok(());
        };
        let Some(out) = table.out.as_mut() else {
            return Ok(());
        };
        for (columns, values) in rows_of(topic, &object, &meta.parameters) {
            let line: Vec<&str> = table
                .header
                .iter()
                .map(|h| {
                    columns
                        .iter()
                        .position(|c| c == h)
                        .map_or("", |i| values[i].as_str())
                })
                .collect();
            out.write_record(&line)
                .map_err(|e| format!("cannot write {}: {e}", file_of(topic)))?;
        }
        Ok(())
    })
    .map_err(|e| fail(e, 1))?;
    let mut summary = Vec::new();
    for (topic, table) in &mut tables {
        if let Some(mut out) = table.out.take() {
            out.flush()
                .map_err(|e| fail(format!("cannot write {}: {e}", file_of(topic)), 1))?;
            summary.push(format!("{}: {} rows", file_of(topic), table.rows));
        }
    }
    if !meta.submodels.is_empty() {
        let failed = |e: csv::Error| fail(format!("cannot write submodels.csv: {e}"), 1);
        let mut ids = csv::Writer::from_path(csv.join("submodels.csv")).map_err(failed)?;
        ids.write_record(["submodel", "id"]).map_err(failed)?;
        for (i, s) in meta.submodels.iter().enumerate() {
            ids.write_record([i.to_string().as_str(), s])
                .map_err(failed)?;
        }
        ids.flush().map_err(|e| failed(e.into()))?;
        summary.push(format!("submodels.csv: {} rows", meta.submodels.len()));
    }
    println!("wrote {}:\n  {}", csv.display(), summary.join("\n  "));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_with_separators_quotes_and_line_ends_round_trips_through_a_csv_reader() {
        let awkward = ["a,b", "say \"hi\"", "two\nlines", "cr\r", ""];
        let mut w = csv::Writer::from_writer(Vec::new());
        let cells: Vec<String> = awkward.iter().map(|s| cell(&Value::from(*s))).collect();
        w.write_record(&cells).unwrap();
        let bytes = w.into_inner().unwrap();
        let mut r = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(bytes.as_slice());
        let back: Vec<String> = r
            .records()
            .next()
            .unwrap()
            .unwrap()
            .iter()
            .map(String::from)
            .collect();
        assert_eq!(back, awkward);
    }

    #[test]
    fn parameter_columns_carry_their_unit_as_an_identifier() {
        assert_eq!(parameter_column("m", "kg"), "m_kg");
        assert_eq!(parameter_column("mu", "-"), "mu");
        assert_eq!(parameter_column("b", "N·s/m"), "b_N_s_per_m");
        assert_eq!(parameter_column("k", "N/m"), "k_N_per_m");
    }

    #[test]
    fn every_column_with_a_unit_names_it() {
        let object = serde_json::json!({"t": 0.5, "force": [1, 2, 3], "clutch": false, "robot_t": 0.4, "velocity": [0, 0, 1], "zone": "Free"});
        let (mut c, mut v) = (Vec::new(), Vec::new());
        flatten(object.as_object().unwrap(), &mut c, &mut v);
        assert_eq!(
            c,
            [
                "t_s",
                "clutch",
                "force_x_N",
                "force_y_N",
                "force_z_N",
                "robot_t_s",
                "velocity_x_m_per_s",
                "velocity_y_m_per_s",
                "velocity_z_m_per_s",
                "zone"
            ]
        );
        assert_eq!(v[0], "0.5");
        assert_eq!(column("torque", "torque_x".into()), "torque_x_N_m");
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
