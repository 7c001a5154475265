//! Loading an environment file: includes (relative paths, cycle detection),
//! shared-object plugins, kind lookup in the registry, params resolution, and
//! the cross-checks (unique ids, references), each failure a located
//! [`ConfigError`].

mod plugins;
mod rig;
mod scenario_check;
mod system;
mod world_check;

use super::diagnostic::ConfigError;
use super::environment::*;
use super::overlay::{overlay_option, Written};
use crate::params::span::{
    clean_path, take_inner_error, FileId, Location, RawParams, SourceGuard, Spanned,
};
use crate::registry::{Family, LinkFamily, Registry};
use crate::world::World;
use std::path::{Path, PathBuf};

/// Loads an environment file and everything it includes, loads the plugins it
/// lists into `registry`, and resolves it.
pub fn load(path: &Path, registry: &mut Registry) -> Result<Environment, ConfigError> {
    let text = read_source(path).map_err(|e| {
        ConfigError::new(format!("cannot read environment file: {e}")).in_file(path)
    })?;
    load_str(path, &text, registry)
}

/// The most objects a world may hold: each is a collider of the simulated
/// rig and an entry of the map, and 60 000 made the pairwise checks take
/// minutes.
pub const MAX_OBJECTS: usize = 1000;

/// How deep includes may nest: a 2 200-deep chain overflowed the stack.
pub const MAX_INCLUDE_DEPTH: usize = 32;

/// Largest environment file read, bytes: far beyond any hand-written one
/// (`/dev/zero` as an include was read without end).
pub const MAX_SOURCE_BYTES: u64 = 4 << 20;

/// The text of an environment file: a regular file (a FIFO blocked the
/// loader) of at most [`MAX_SOURCE_BYTES`], in UTF-8, a leading byte-order
/// mark dropped.
fn read_source(path: &Path) -> Result<String, String> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("not a regular file (a directory, a FIFO or a device)".into());
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_SOURCE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_SOURCE_BYTES {
        return Err(format!(
            "larger than {} MiB; an environment file is text of a few kB",
            MAX_SOURCE_BYTES >> 20
        ));
    }
    let text = String::from_utf8(bytes).map_err(|e| format!("not UTF-8 text: {e}"))?;
    Ok(text
        .strip_prefix('\u{feff}')
        .map(str::to_string)
        .unwrap_or(text))
}

/// Like [`load`], with the top file's text given; includes and plugin paths
/// are relative to `path`'s folder.
pub fn load_str(
    path: &Path,
    text: &str,
    registry: &mut Registry,
) -> Result<Environment, ConfigError> {
    load_explained(path, text, registry).map(|(environment, _)| environment)
}

/// Where a loaded environment came from: every file read, and where each
/// value written was written.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sources {
    /// Every environment file read: the one loaded first, then its
    /// includes in the order they were read.
    pub files: Vec<PathBuf>,
    /// Each value's field path (`world.grasped.mass`; a list is one value)
    /// and the file it was written in, in path order.
    pub origins: Vec<(String, PathBuf)>,
}

/// Like [`load`], with the files read and where each value written came
/// from (`mmt check --explain`, a run's provenance).
pub fn load_with_sources(
    path: &Path,
    registry: &mut Registry,
) -> Result<(Environment, Sources), ConfigError> {
    let text = read_source(path).map_err(|e| {
        ConfigError::new(format!("cannot read environment file: {e}")).in_file(path)
    })?;
    load_explained(path, &text, registry)
}

fn load_explained(
    path: &Path,
    text: &str,
    registry: &mut Registry,
) -> Result<(Environment, Sources), ConfigError> {
    let mut loader = Loader {
        files: Vec::new(),
        stack: Vec::new(),
    };
    let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    loader.stack.push(canonical);
    let mut layers = Vec::new();
    loader.parse_tree(path, text.to_string(), &mut layers)?;
    let mut merged = Merged::default();
    for layer in layers {
        merged.apply(layer);
    }
    let origins = merged
        .origins
        .iter()
        .map(|(field, file)| (field.to_string(), loader.files[file].path.clone()))
        .collect();
    let files = loader.files.iter().map(|f| f.path.clone()).collect();
    Ok((
        loader.resolve(merged, registry)?,
        Sources { files, origins },
    ))
}

struct SourceFile {
    path: PathBuf,
    text: String,
}

struct Loader {
    files: Vec<SourceFile>,
    stack: Vec<PathBuf>,
}

/// One file's sections as written, with its text parsed as a value (which
/// fields it wrote, [`super::overlay`]).
struct Layer {
    file: FileId,
    doc: EnvironmentDoc,
    written: ron::Value,
}

/// Sections merged over includes, in include order: a later file's section
/// is laid over the earlier one field by field ([`super::overlay`]).
#[derive(Default)]
struct Merged {
    plugins: Vec<Spanned<String>>,
    world: Option<WorldDoc>,
    system: Option<SystemDoc>,
    rig: Option<RigDoc>,
    link: Option<EntryDoc>,
    scenario: Option<ScenarioDoc>,
    run: Option<RunSettings>,
    origins: super::overlay::Origins,
    /// The last file that wrote each section: where a diagnostic about
    /// what the merged section lacks points.
    written_in: std::collections::BTreeMap<&'static str, FileId>,
}

impl Merged {
    fn apply(&mut self, layer: Layer) {
        let Layer { file, doc, written } = layer;
        let w = Written::new(Some(&written));
        let o = &mut self.origins;
        self.plugins.extend(doc.plugins);
        overlay_option(&mut self.world, doc.world, w.get("world"), o, "world");
        overlay_option(&mut self.system, doc.system, w.get("system"), o, "system");
        overlay_option(&mut self.rig, doc.rig, w.get("rig"), o, "rig");
        overlay_option(&mut self.link, doc.link, w.get("link"), o, "link");
        overlay_option(
            &mut self.scenario,
            doc.scenario,
            w.get("scenario"),
            o,
            "scenario",
        );
        overlay_option(&mut self.run, doc.run, w.get("run"), o, "run");
        for section in ["world", "system", "rig", "link", "scenario", "run"] {
            o.record(section, w.get(section), file);
            if w.has(section) {
                self.written_in.insert(section, file);
            }
        }
    }
}

fn join_path(prefix: &str, rest: &str) -> String {
    match (prefix.is_empty(), rest.is_empty()) {
        (true, _) => rest.to_string(),
        (_, true) => prefix.to_string(),
        _ if rest.starts_with('[') => format!("{prefix}{rest}"),
        _ => format!("{prefix}.{rest}"),
    }
}

impl Loader {
    fn error_at(&self, location: &Option<Location>, message: impl Into<String>) -> ConfigError {
        let e = ConfigError::new(message);
        match location {
            Some(loc) if loc.file < self.files.len() => {
                let f = &self.files[loc.file];
                e.at(&f.path, &f.text, loc.range.clone())
            }
            _ => e,
        }
    }

    /// Where `section:` is written in `file`, for a diagnostic about the
    /// section as a whole (the first `section` followed by a colon that is
    /// not part of a longer name).
    fn section_at(&self, file: Option<&FileId>, section: &str) -> Option<Location> {
        let file = *file?;
        let text = &self.files.get(file)?.text;
        let word = |c: char| c.is_alphanumeric() || c == '_';
        text.match_indices(section).find_map(|(at, _)| {
            let before = text[..at].chars().next_back();
            let after = text[at + section.len()..].trim_start().chars().next();
            (!before.is_some_and(word) && after == Some(':')).then(|| Location {
                file,
                range: at..at + section.len(),
            })
        })
    }

    fn dir_of(&self, file: FileId) -> PathBuf {
        self.files[file]
            .path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }

    /// Parses `path` and, first, everything it includes, into `layers` in
    /// the order they apply (includes in order, then the file itself).
    fn parse_tree(
        &mut self,
        path: &Path,
        text: String,
        layers: &mut Vec<Layer>,
    ) -> Result<(), ConfigError> {
        let id = self.files.len();
        self.files.push(SourceFile {
            path: path.to_path_buf(),
            text,
        });
        let doc = self.parse_file(id)?;
        // The document parsed, so the text is valid RON.
        let written = crate::params::ron_options()
            .from_str(&self.files[id].text)
            .unwrap_or(ron::Value::Unit);
        for include in &doc.include {
            let target = self.dir_of(id).join(&include.value);
            let canonical = target.canonicalize().map_err(|e| {
                self.error_at(
                    &include.location,
                    format!("cannot include `{}`: {e}", include.value),
                )
                .field("include")
                .label("this include")
                .help("include paths are relative to the file that lists them")
            })?;
            if let Some(pos) = self.stack.iter().position(|p| *p == canonical) {
                let chain: Vec<String> = self.stack[pos..]
                    .iter()
                    .chain(std::iter::once(&canonical))
                    .map(|p| {
                        p.file_name().map_or_else(
                            || p.display().to_string(),
                            |n| n.to_string_lossy().into_owned(),
                        )
                    })
                    .collect();
                return Err(self
                    .error_at(
                        &include.location,
                        format!("include cycle: {}", chain.join(" -> ")),
                    )
                    .field("include")
                    .label("this include closes the cycle"));
            }
            if self.stack.len() >= MAX_INCLUDE_DEPTH {
                return Err(self
                    .error_at(
                        &include.location,
                        format!("includes nest more than {MAX_INCLUDE_DEPTH} deep"),
                    )
                    .field("include")
                    .label("this include is one too deep"));
            }
            let text = read_source(&target).map_err(|e| {
                self.error_at(
                    &include.location,
                    format!("cannot read included file `{}`: {e}", include.value),
                )
                .field("include")
            })?;
            self.stack.push(canonical);
            self.parse_tree(&target, text, layers)?;
            self.stack.pop();
        }
        layers.push(Layer {
            file: id,
            doc,
            written,
        });
        Ok(())
    }

    fn parse_file(&self, id: FileId) -> Result<EnvironmentDoc, ConfigError> {
        let file = &self.files[id];
        let _guard = SourceGuard::enter(&file.text, id);
        let options = crate::params::ron_options();
        let mut de = ron::Deserializer::from_str_with_options(&file.text, &options)
            .map_err(|e| self.ron_error(id, "", e))?;
        let result: Result<EnvironmentDoc, _> = serde_path_to_error::deserialize(&mut de);
        match result {
            Ok(doc) => {
                de.end()
                    .map_err(|code| self.ron_error(id, "", de.span_error(code)))?;
                Ok(doc)
            }
            Err(err) => {
                let outer = clean_path(&err.path().to_string());
                if let Some(inner) = take_inner_error() {
                    let field = join_path(&outer, &inner.path);
                    return Err(self.error_at(&inner.location, inner.message).field(field));
                }
                let spanned = de.span_error(err.into_inner());
                Err(self.ron_error(id, &outer, spanned))
            }
        }
    }

    fn ron_error(&self, id: FileId, path: &str, e: ron::error::SpannedError) -> ConfigError {
        let text = &self.files[id].text;
        self.error_at(
            &Some(Location {
                file: id,
                range: crate::params::span::error_range(text, &e.span),
            }),
            e.code.to_string(),
        )
        .field(path)
    }

    fn resolve(&self, merged: Merged, registry: &mut Registry) -> Result<Environment, ConfigError> {
        let plugins = self.load_plugins(&merged.plugins, registry)?;
        let top = Some(Location {
            file: 0,
            range: 0..0,
        });
        let system = merged.system.as_ref().ok_or_else(|| {
            self.error_at(&top, "the environment has no `system` section")
                .help("add `system: (submodels: [...], estimator: (kind: \"rls\"))` or include a file that has one")
        })?;
        let world_doc = merged.world.as_ref().ok_or_else(|| {
            self.error_at(&top, "the environment has no `world` section")
                .help("add `world: (objects: [...])` or include a file that has one")
        })?;

        let system_at = self
            .section_at(merged.written_in.get("system"), "system")
            .or(top.clone());
        let submodels = self.resolve_submodels(system, registry, &system_at)?;
        let (estimator, detectors, policy) =
            self.resolve_estimation(system, registry, &system_at)?;
        let rig = self.resolve_rig(&merged, registry, &top)?;
        let link = match &merged.link {
            Some(l) => Some(self.entry::<LinkFamily>(registry, l, "link")?),
            None => None,
        };
        let world = self.resolve_world(world_doc, &submodels)?;
        let scenario = self.resolve_scenario(&merged, &world, &top)?;
        self.check_map(&system.map, &submodels, &world, &system_at)?;
        Ok(Environment {
            plugins,
            world,
            system: System {
                submodels,
                estimator,
                gating: system.gating,
                detectors,
                policy,
                rendering: system.rendering,
                map: system.map.clone(),
            },
            rig,
            link,
            scenario,
            run: merged.run.unwrap_or_default(),
        })
    }

    /// `system.map` names world objects and submodels that exist, with
    /// values in range.
    fn check_map(
        &self,
        map: &crate::mapping::MapConfig,
        submodels: &[SubmodelEntry],
        world: &World,
        at: &Option<Location>,
    ) -> Result<(), ConfigError> {
        let refuse = |message: String, field: String, help: String| {
            Err(self.error_at(at, message).field(field).help(help))
        };
        for (i, e) in map.errors.iter().enumerate() {
            if !world.objects.iter().any(|o| o.id == e.object) {
                let ids: Vec<&str> = world.objects.iter().map(|o| o.id.as_str()).collect();
                return refuse(
                    format!(
                        "the map's error {i} names object `{}`, which the world does not have",
                        e.object
                    ),
                    format!("system.map.errors[{i}].object"),
                    format!(
                        "world object ids: {}{}",
                        ids.join(", "),
                        suggestion(&e.object, &ids)
                    ),
                );
            }
            let (x, y, z) = e.offset;
            if ![x, y, z].iter().all(|v| v.is_finite() && v.abs() <= 1.0) {
                return refuse(
                    format!("the map's error {i} offset ({x}, {y}, {z}) m is out of range"),
                    format!("system.map.errors[{i}].offset"),
                    "each component within [-1, 1] m".into(),
                );
            }
        }
        if let Some(p) = &map.perception {
            if map.prior == crate::mapping::Prior::Empty {
                return refuse(
                    "the map begins empty, so there is nothing perceived to be uncertain".into(),
                    "system.map.perception".into(),
                    "drop `perception`, or begin from the world's map (`prior: World`)".into(),
                );
            }
            if let Some((field, message)) = p.problem() {
                return refuse(
                    message,
                    format!("system.map.perception.{field}"),
                    "give a standard deviation in the allowed range".into(),
                );
            }
        }
        if map.prior == crate::mapping::Prior::Empty && !map.errors.is_empty() {
            return refuse(
                "the map begins empty, so it has no entries to be wrong".into(),
                "system.map.errors".into(),
                "drop `errors`, or begin from the world's map (`prior: World`)".into(),
            );
        }
        let Some(learn) = &map.learn else {
            return Ok(());
        };
        if let Some(problem) = learn.problem() {
            let (field, message) = problem
                .split_once(": ")
                .unwrap_or(("system.map.learn", &problem));
            return refuse(
                message.into(),
                field.into(),
                "give a value in the allowed range, or leave the field out for its default".into(),
            );
        }
        let ids: Vec<&str> = submodels.iter().map(|s| s.id.as_str()).collect();
        for (field, id) in [
            ("surface", Some(&learn.surface)),
            ("cavity", learn.cavity.as_ref()),
        ] {
            let Some(id) = id else { continue };
            if !ids.contains(&id.as_str()) {
                return refuse(
                    format!("the learned map assigns its {field}s submodel `{id}`, which the system does not declare"),
                    format!("system.map.learn.{field}"),
                    format!("declared submodel ids: {}{}", ids.join(", "), suggestion(id, &ids)),
                );
            }
        }
        Ok(())
    }

    /// An id as the terminal and the report print it: no control
    /// characters (an escape sequence in an id was printed raw).
    fn check_id(&self, id: &Spanned<String>, field: &str) -> Result<(), ConfigError> {
        if id.value.is_empty() || id.value.chars().any(char::is_control) {
            return Err(self
                .error_at(
                    &id.location,
                    format!(
                        "the id \"{}\" is empty or holds a control character",
                        id.value.escape_debug()
                    ),
                )
                .field(field.to_string())
                .label("not a printable id")
                .help("ids are names people read in reports and on the terminal: letters, digits, `_`, `-`, spaces"));
        }
        Ok(())
    }

    fn entry<F: Family>(
        &self,
        registry: &Registry,
        e: &EntryDoc,
        field: &str,
    ) -> Result<PluginEntry, ConfigError> {
        let (kind, params) =
            self.resolve_entry::<F>(registry, &e.kind, &e.params, &e.earlier, field)?;
        Ok(PluginEntry { kind, params })
    }

    fn resolve_entry<F: Family>(
        &self,
        registry: &Registry,
        kind: &Spanned<String>,
        params: &Option<RawParams>,
        earlier: &[RawParams],
        field: &str,
    ) -> Result<(String, String), ConfigError> {
        let Some(entry) = registry.get::<F>(&kind.value) else {
            let kinds = registry.table::<F>().kinds();
            let help = if kinds.is_empty() {
                format!("no {} kinds are registered", F::NAME)
            } else {
                format!(
                    "registered {} kinds: {}{}",
                    F::NAME,
                    kinds.join(", "),
                    suggestion(&kind.value, &kinds)
                )
            };
            return Err(self
                .error_at(
                    &kind.location,
                    format!("unknown {} kind `{}`", F::NAME, kind.value),
                )
                .field(format!("{field}.kind"))
                .label("unknown kind")
                .help(help));
        };
        let resolve = |params: &Option<RawParams>, text: Option<&str>| {
            (entry.factory.resolve)(text).map_err(|e| {
                let location = params
                    .as_ref()
                    .and_then(|p| p.location.clone())
                    .map(|l| Location {
                        file: l.file,
                        range: l.range.start + e.range.start
                            ..l.range.start + e.range.end.max(e.range.start + 1),
                    });
                self.error_at(&location, e.message)
                    .field(join_path(&format!("{field}.params"), &e.path))
                    .help(param_help(entry.factory.params, &e.path))
            })
        };
        let resolved = resolve(params, params.as_ref().map(|p| p.text.as_str()))?;
        let docs = entry.factory.params;
        if earlier.is_empty() {
            let resolved = self.anchor_paths(docs, &resolved, params, earlier);
            return Ok((kind.value.clone(), resolved));
        }
        // Each layer on its own, so that an error names the file it is in;
        // then the fields of all, the latest writer of each winning.
        for layer in earlier {
            let layer = Some(layer.clone());
            resolve(&layer, layer.as_ref().map(|p| p.text.as_str()))?;
        }
        let mut fields: Vec<(String, String)> = Vec::new();
        for layer in earlier.iter().chain(params) {
            for (k, v) in crate::params::span::raw_fields(&layer.text).unwrap_or_default() {
                match fields.iter_mut().find(|(name, _)| *name == k) {
                    Some(field) => field.1 = v,
                    None => fields.push((k, v)),
                }
            }
        }
        let text: Vec<String> = fields.iter().map(|(k, v)| format!("{k}: {v}")).collect();
        let merged = format!("({})", text.join(", "));
        // Each layer resolved alone, so the union can fail only on what
        // fields say together; it is put where the last layer was written.
        let resolved = (entry.factory.resolve)(Some(&merged)).map_err(|e| {
            let location = params.as_ref().and_then(|p| p.location.clone());
            self.error_at(
                &location,
                format!("{} (with the params of the files it overrides)", e.message),
            )
            .field(join_path(&format!("{field}.params"), &e.path))
            .help(param_help(entry.factory.params, &e.path))
        })?;
        let resolved = self.anchor_paths(docs, &resolved, params, earlier);
        Ok((kind.value.clone(), resolved))
    }

    /// `resolved` with every parameter documented as a path (`range:
    /// "path"`) that is given relative made relative to the folder of the
    /// file that wrote it (the last of `earlier` and `params` to), the one
    /// path rule of environment files: a run reads the same file from any
    /// working directory.
    fn anchor_paths(
        &self,
        docs: &[crate::params::ParamDoc],
        resolved: &str,
        params: &Option<RawParams>,
        earlier: &[RawParams],
    ) -> String {
        let is_path = |name: &str| docs.iter().any(|d| d.name == name && d.range == "path");
        let Ok(fields) = crate::params::span::raw_fields(resolved) else {
            return resolved.to_string();
        };
        if !fields.iter().any(|(k, _)| is_path(k)) {
            return resolved.to_string();
        }
        let writes = |layer: &RawParams, name: &str| {
            crate::params::span::raw_fields(&layer.text)
                .is_ok_and(|f| f.iter().any(|(k, _)| k == name))
        };
        let mut changed = false;
        let text: Vec<String> = fields
            .into_iter()
            .map(|(k, v)| {
                let writer = (earlier.iter().chain(params)).rfind(|l| writes(l, &k));
                let dir = writer
                    .and_then(|l| l.location.as_ref())
                    .map(|l| self.dir_of(l.file));
                match (is_path(&k), dir, ron::from_str::<String>(&v)) {
                    (true, Some(dir), Ok(p)) if !p.is_empty() && Path::new(&p).is_relative() => {
                        changed = true;
                        let anchored = dir.join(&p).display().to_string();
                        format!("{k}: {anchored:?}")
                    }
                    _ => format!("{k}: {v}"),
                }
            })
            .collect();
        match changed {
            true => format!("({})", text.join(", ")),
            false => resolved.to_string(),
        }
    }
}

fn suggestion(word: &str, candidates: &[&str]) -> String {
    candidates
        .iter()
        .map(|c| (strsim::jaro_winkler(word, c), *c))
        .filter(|(score, _)| *score > 0.7)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| format!("; did you mean `{c}`?"))
        .unwrap_or_default()
}

fn param_help(params: &[crate::params::ParamDoc], path: &str) -> String {
    let head = path.split(['.', '[']).next().unwrap_or("");
    match params.iter().find(|p| p.name == head) {
        Some(p) => format!("`{}` [{}] allowed {}: {}", p.name, p.unit, p.range, p.doc),
        None => {
            let names: Vec<&str> = params.iter().map(|p| p.name).collect();
            format!("parameters of this kind: {}", names.join(", "))
        }
    }
}
