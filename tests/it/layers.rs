//! The house's layers (docs/ARCHITECTURE.md, src/lib.rs): each top-level
//! module uses only the modules below it, so there is no import cycle between them. Read
//! from the source itself: every `crate::name` path outside comments, and every name in a
//! `use crate::{…}` group.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Lowest first. A module may use only those before it.
const LAYERS: &[&str] = &[
    "problem",
    "domain",
    "model",
    "ingest",
    "synth",
    "pipeline",
    "demo",
    "plot",
    "db",
    "requests",
    "jobs",
    "auth",
    "telemetry",
    "app",
    "service",
    "http",
    "api",
    "web",
    "router",
    "server",
    "cli",
];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src is readable") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn ident_at(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The top-level modules a source text names, outside comments.
fn used_modules(text: &str) -> BTreeSet<String> {
    let code: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = BTreeSet::new();
    let mut rest = code.as_str();
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let close = group.find('}').unwrap_or(group.len());
            for part in group[..close].split(',') {
                let name = ident_at(part.trim());
                if !name.is_empty() {
                    out.insert(name.to_string());
                }
            }
        } else {
            let name = ident_at(rest);
            if !name.is_empty() {
                out.insert(name.to_string());
            }
        }
    }
    out
}

/// Each top-level module of `src/` with the top-level modules its files name.
fn module_deps() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut deps: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(&src).expect("under src");
        let top = rel
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .map(|s| s.trim_end_matches(".rs").to_string())
            .expect("a name");
        if top == "lib" || top == "main" {
            continue;
        }
        // The whole file, its unit tests and `test_support.rs` included: a test that needs a
        // module above its own has its support in the wrong place.
        let text = std::fs::read_to_string(f).expect("readable");
        let used = used_modules(&text);
        deps.entry(top.clone())
            .or_default()
            .extend(used.into_iter().filter(|m| *m != top));
    }
    deps
}

#[test]
fn each_top_level_module_uses_only_the_layers_below_it() {
    let deps = module_deps();
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    let mut wrong = Vec::new();
    for (module, used) in &deps {
        let Some(r) = rank(module) else {
            wrong.push(format!("`{module}` is not in LAYERS: place it in the list"));
            continue;
        };
        for u in used {
            match rank(u) {
                Some(ru) if ru < r => {}
                Some(_) => wrong.push(format!("`{module}` uses `{u}`, which is not below it")),
                None => wrong.push(format!("`{module}` uses `{u}`, which is not in LAYERS")),
            }
        }
    }
    assert!(wrong.is_empty(), "layering broken:\n{}", wrong.join("\n"));
    // The test reads what it should: the front ends' known uses are seen.
    assert!(deps["web"].contains("service") && deps["router"].contains("web"));
}

/// The front ends reach the database only through the use cases: neither the API, the
/// pages nor the command line names `crate::db` (docs/ARCHITECTURE.md, "One way in").
#[test]
fn the_front_ends_reach_the_database_only_through_service() {
    let deps = module_deps();
    for front in ["api", "web", "cli"] {
        assert!(
            !deps[front].contains("db"),
            "`{front}` uses `crate::db`: call (or add) a function of `crate::service` instead"
        );
        assert!(
            deps[front].contains("service"),
            "the scan sees {front}'s uses"
        );
    }
    assert!(
        !deps["db"].contains("requests"),
        "`db` uses the wire types of `requests`: store types of its own (or of `model`)"
    );
}

#[test]
fn the_scan_sees_paths_and_groups_but_not_comments() {
    let used = used_modules(
        "use crate::{db, model::back};\n// crate::web is only mentioned\nlet x = crate::plot::draw();\n",
    );
    let want: BTreeSet<String> = ["db", "model", "plot"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(used, want);
}
