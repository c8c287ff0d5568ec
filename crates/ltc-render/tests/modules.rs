//! ltc-render's modules depend on each other without cycles (issue 11: the renderer ⇄ scene ⇄
//! light_texture cycle is gone and must stay gone). The graph is read from the sources: every
//! `crate::name` outside comments and `#[cfg(test)]` modules, with the names `lib.rs`
//! re-exports resolved to the module that defines them.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn strip_comments(code: &str) -> String {
    code.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// Identifiers following `crate::` in `code`.
fn crate_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        out.push(name);
    }
    out
}

fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let modules: BTreeSet<String> = std::fs::read_dir(src())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter_map(|f| f.strip_suffix(".rs").map(str::to_owned))
        .filter(|m| m != "lib")
        .collect();
    // `pub use module::{A, B};` in lib.rs: A and B live in `module`.
    let lib = strip_comments(&std::fs::read_to_string(src().join("lib.rs")).unwrap());
    let mut reexports = BTreeMap::new();
    for stmt in lib.split(';') {
        let Some(rest) = stmt.trim().strip_prefix("pub use ") else { continue };
        let Some((module, names)) = rest.split_once("::") else { continue };
        for n in names.trim_matches(|c| c == '{' || c == '}' || char::is_whitespace(c)).split(',') {
            reexports.insert(n.trim().to_owned(), module.trim().to_owned());
        }
    }
    let mut g = BTreeMap::new();
    for m in &modules {
        let code = std::fs::read_to_string(src().join(format!("{m}.rs"))).unwrap();
        let code = strip_comments(code.split("#[cfg(test)]").next().unwrap_or(""));
        let deps = crate_paths(&code)
            .into_iter()
            .filter_map(|n| if modules.contains(&n) { Some(n) } else { reexports.get(&n).cloned() })
            .filter(|d| d != m)
            .collect();
        g.insert(m.clone(), deps);
    }
    g
}

/// A cycle of `g`, if it has one (depth-first search for a back edge).
fn find_cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit<'a>(
        n: &'a str,
        g: &'a BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| *p == n) {
            return Some(path[i..].iter().map(|s| (*s).to_owned()).chain([n.to_owned()]).collect());
        }
        if done.contains(n) {
            return None;
        }
        path.push(n);
        for d in g.get(n).into_iter().flatten() {
            if let Some(c) = visit(d, g, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(n);
        None
    }
    let mut done = BTreeSet::new();
    g.keys().find_map(|m| visit(m, g, &mut Vec::new(), &mut done))
}

#[test]
fn no_module_cycles() {
    let g = graph();
    assert!(g.len() > 15 && g["renderer"].contains("scene"), "the graph was not read: {g:?}");
    if let Some(cycle) = find_cycle(&g) {
        panic!("module cycle in ltc-render: {}", cycle.join(" → "));
    }
}

#[test]
fn the_cycle_check_sees_a_cycle() {
    // The check itself can fail: the parse finds `crate::` paths outside comments, and a
    // three-module cycle in a hand-made graph is found (and a chain is not one).
    let code = "use crate::scene::Scene; // crate::renderer\nfn f() { crate::error::captured(); }";
    assert_eq!(crate_paths(&strip_comments(code)), ["scene", "error"]);
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.insert("a".into(), ["b".to_owned()].into());
    g.insert("b".into(), ["c".to_owned()].into());
    g.insert("c".into(), BTreeSet::new());
    assert_eq!(find_cycle(&g), None);
    g.get_mut("c").unwrap().insert("a".into());
    assert_eq!(find_cycle(&g).map(|c| c.len()), Some(4), "a → b → c → a");
}
