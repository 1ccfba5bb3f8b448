//! The layer rule of README.md's "How it is built": a module of `src/` imports only modules of
//! strictly lower layers. The table in the README is the one place the layers are written down.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Module name -> layer, from the README's table between the `layers` markers.
fn layer_table() -> BTreeMap<String, usize> {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
        .expect("README.md");
    let start = readme
        .find("<!-- layers:start -->")
        .expect("layers:start marker");
    let end = readme
        .find("<!-- layers:end -->")
        .expect("layers:end marker");
    let mut table = BTreeMap::new();
    for row in readme[start..end].lines().filter(|l| l.starts_with('|')) {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let Ok(layer) = cells[1].parse::<usize>() else {
            continue; // the header and the separator
        };
        for module in cells[2].split(',') {
            let name = module.trim().trim_matches('`').to_string();
            assert!(
                table.insert(name.clone(), layer).is_none(),
                "{name} twice in the layer table"
            );
        }
    }
    table
}

/// Every `.rs` file below `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src") {
        let path = entry.expect("entry").path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level modules of the crate that `text` names as `crate::NAME`, including those in
/// a braced `use crate::{a, b::c}` list, with comments and the `#[cfg(test)]` tail left out.
fn imports(text: &str) -> Vec<String> {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let code: String = code
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let mut names = Vec::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("crate::") {
        rest = &rest[at + "crate::".len()..];
        if let Some(list) = rest.strip_prefix('{') {
            let mut depth = 0usize;
            let mut item = String::new();
            for ch in list.chars() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        names.push(std::mem::take(&mut item));
                        continue;
                    }
                    _ => {}
                }
                item.push(ch);
            }
            names.push(item);
        } else {
            names.push(rest.to_string());
        }
    }
    names
        .iter()
        .map(|n| {
            n.trim()
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect::<String>()
        })
        .filter(|n| !n.is_empty())
        .collect()
}

/// The top-level module a file under `src/` belongs to; `None` for lib.rs and the binary.
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    match first.as_str() {
        "lib.rs" | "bin" => None,
        f => Some(f.trim_end_matches(".rs").to_string()),
    }
}

#[test]
fn no_module_imports_a_higher_or_equal_layer() {
    let table = layer_table();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut broken = Vec::new();
    for file in &files {
        let Some(module) = module_of(&src, file) else {
            continue;
        };
        let Some(&own) = table.get(&module) else {
            broken.push(format!(
                "module `{module}` is not in README.md's layer table"
            ));
            continue;
        };
        let text = std::fs::read_to_string(file).expect("source");
        for dep in imports(&text) {
            if dep == module || dep == "self" {
                continue;
            }
            match table.get(&dep) {
                Some(&layer) if layer < own => {}
                Some(&layer) => broken.push(format!(
                    "{} (layer {own}) imports `{dep}` (layer {layer})",
                    file.strip_prefix(&src).unwrap_or(file).display()
                )),
                None => broken.push(format!(
                    "{} imports `{dep}`, which is not in the layer table",
                    file.strip_prefix(&src).unwrap_or(file).display()
                )),
            }
        }
    }
    broken.sort();
    broken.dedup();
    assert!(
        broken.is_empty(),
        "layer rule broken:\n{}",
        broken.join("\n")
    );
}

#[test]
fn every_listed_module_exists_and_lib_declares_it() {
    let lib = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs"))
        .expect("lib.rs");
    for module in layer_table().keys() {
        assert!(
            lib.contains(&format!("pub mod {module};")),
            "README's layer table lists `{module}`, which src/lib.rs does not declare"
        );
    }
}

#[test]
fn the_import_scanner_sees_braced_and_inline_paths() {
    let text = "use crate::{a, b::{c, d}, e::f};\nfn g() { crate::h::i(); } // crate::j\n\
                #[cfg(test)]\nmod tests { use crate::k; }";
    assert_eq!(imports(text), ["a", "b", "e", "h"]);
}
