//! 10 000 mutated environment files through the loader: it never panics, and
//! every failure is a located diagnostic that renders.

use mmt_framework::config;
use mmt_framework::registry::Registry;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Fragments that make mutations look like RON, so that they reach deep
/// into the parser and the checks instead of failing on the first byte.
const TOKENS: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "//",
    "/*",
    "*/",
    "-",
    "1e400",
    "-0.5",
    "0",
    "NaN",
    "inf",
    "kind",
    "params",
    "id",
    "include",
    "plugins",
    "\"rls\"",
    "\"inertial\"",
    "Some(",
    "None",
    "All",
    "Detected",
    "lambda: 2.0",
    "(lambda: 0.5)",
    "\"../thesis/lab.ron\"",
    "\"reactive.ron\"",
    "é",
    "\u{0}",
    "#![enable(implicit_some)]",
    "r#\"",
    "b'x'",
    "'c'",
    "true",
    "{",
    "}",
    "\n",
];

#[derive(Clone, Debug)]
enum Mutation {
    Delete { at: usize, len: usize },
    Insert { at: usize, token: usize },
    Duplicate { at: usize, len: usize },
    Swap { a: usize, b: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(at, token)| Mutation::Insert { at, token }),
        (any::<usize>(), 1usize..60).prop_map(|(at, len)| Mutation::Duplicate { at, len }),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::Swap { a, b }),
    ]
}

fn boundary(text: &str, at: usize) -> usize {
    let mut i = at % (text.len() + 1);
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut s = text.to_string();
    match *m {
        Mutation::Delete { at, len } => {
            let a = boundary(&s, at);
            let b = boundary(&s, a + len);
            if b > a {
                s.replace_range(a..b, "");
            }
        }
        Mutation::Insert { at, token } => {
            let a = boundary(&s, at);
            s.insert_str(a, TOKENS[token]);
        }
        Mutation::Duplicate { at, len } => {
            let a = boundary(&s, at);
            let b = boundary(&s, a + len).max(a);
            let piece = s[a..b].to_string();
            s.insert_str(b, &piece);
        }
        Mutation::Swap { a, b } => {
            let (a, b) = (boundary(&s, a), boundary(&s, b));
            let (lo, hi) = (a.min(b), a.max(b));
            if let (Some(x), Some(y)) = (s[lo..].chars().next(), s[hi..].chars().next()) {
                if hi > lo && lo + x.len_utf8() <= hi {
                    s.replace_range(hi..hi + y.len_utf8(), &x.to_string());
                    s.replace_range(lo..lo + x.len_utf8(), &y.to_string());
                }
            }
        }
    }
    s
}

struct Base {
    path: PathBuf,
    text: String,
}

fn bases() -> Vec<Base> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let reactive = root.join("environments/thesis/reactive.ron");
    let lab = root.join("environments/thesis/lab.ron");
    // A self-contained file: the lab with the reactive system inlined.
    let system = std::fs::read_to_string(root.join("environments/systems/reactive.ron")).unwrap();
    let system = &system[system.find("    system:").unwrap()..system.rfind(')').unwrap()];
    let lab_text = std::fs::read_to_string(&lab).unwrap();
    let inlined = lab_text.replace("    run:", &format!("{system}    run:"));
    vec![
        Base {
            text: std::fs::read_to_string(&reactive).unwrap(),
            path: reactive,
        },
        Base {
            text: inlined,
            path: lab,
        },
    ]
}

static REGISTRY: Mutex<Option<Registry>> = Mutex::new(None);

fn check(base: &Base, mutations: &[Mutation]) -> Result<(), TestCaseError> {
    let text = mutations
        .iter()
        .fold(base.text.clone(), |t, m| apply(&t, m));
    let mut guard = REGISTRY.lock().unwrap_or_else(|p| p.into_inner());
    let registry = guard.get_or_insert_with(|| mmt_all::registry().unwrap());
    match config::load_str(&base.path, &text, registry) {
        Ok(env) => {
            // A mutation that still loads must still print back faithfully.
            let again = config::load_str(&base.path, &env.to_ron(), registry);
            prop_assert!(again.as_ref().is_ok_and(|a| *a == env), "{text}");
        }
        Err(e) => {
            prop_assert!(e.file.is_some(), "no file in {}", e.summary());
            prop_assert!(!e.message.is_empty());
            prop_assert!(!e.render().is_empty());
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 5_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_includer_files_never_panic(mutations in prop::collection::vec(mutation(), 1..6)) {
        let bases = bases();
        check(&bases[0], &mutations)?;
    }

    #[test]
    fn mutated_self_contained_files_never_panic(mutations in prop::collection::vec(mutation(), 1..6)) {
        let bases = bases();
        check(&bases[1], &mutations)?;
    }
}

/// The mutations start from files that load, so they probe every stage.
#[test]
fn the_unmutated_bases_load() {
    let mut registry = mmt_all::registry().unwrap();
    for base in bases() {
        let env = config::load_str(&base.path, &base.text, &mut registry)
            .unwrap_or_else(|e| panic!("{}", e.render()));
        assert_eq!(env.system.submodels.len(), 3);
    }
}
