//! The README's examples run as written. Every ```sh block that follows a line starting
//! `<!-- example:` is run line by line with bash, from a temporary directory outside the
//! repository that holds only a link to its `assets/` (what a user's checkout gives them),
//! with the built `sp120` first on the PATH. Each line must succeed; a trailing comment
//! `# -> TEXT` is output the line must print (TEXT up to a parenthesis).

use std::path::Path;
use std::process::Command;

/// The example lines: (README line number, command, expected output).
fn examples() -> Vec<(usize, String, Option<String>)> {
    let readme = include_str!("../README.md");
    let mut out = Vec::new();
    let mut lines = readme.lines().enumerate().peekable();
    while let Some((_, line)) = lines.next() {
        if !line.starts_with("<!-- example:") {
            continue;
        }
        assert_eq!(
            lines.next().map(|(_, l)| l),
            Some("```sh"),
            "an example marker must precede a ```sh block"
        );
        for (n, line) in lines.by_ref() {
            if line.starts_with("```") {
                break;
            }
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let (command, comment) = match line.split_once(" # ") {
                Some((c, m)) => (c.trim(), Some(m.trim())),
                None => (line, None),
            };
            let expect = comment
                .and_then(|m| m.strip_prefix("-> "))
                .map(|e| e.split(" (").next().unwrap_or(e).trim().to_string());
            out.push((n + 1, command.to_string(), expect));
        }
    }
    out
}

#[test]
fn the_readme_examples_run_as_written_from_outside_the_repository() {
    let examples = examples();
    assert!(examples.len() >= 10, "{examples:?}");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("sp120-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_sp120"), bin.join("sp120")).unwrap();
    std::os::unix::fs::symlink(root.join("assets"), dir.join("assets")).unwrap();
    let work = dir.join("work");
    std::fs::create_dir_all(&work).unwrap();
    std::os::unix::fs::symlink(root.join("assets"), work.join("assets")).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    for (line, command, expect) in &examples {
        let out = Command::new("bash")
            .args(["-o", "pipefail", "-c", command])
            .current_dir(&work)
            .env("PATH", &path)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "README line {line}: `{command}` failed: {}{stdout}",
            String::from_utf8_lossy(&out.stderr)
        );
        if let Some(e) = expect {
            assert!(
                stdout.contains(e.as_str()),
                "README line {line}: `{command}` printed\n{stdout}\nwithout `{e}`"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_readme_cueing_comparison_is_the_committed_one_and_regenerates_from_its_csv_files() {
    // README's "Comparing cueing algorithms" quotes assets/cueing/comparison/comparison.md
    // between its markers; that file is what the committed comparison.csv and omct.csv give
    // (`sp120 cueing-compare --regenerate`), so the report code is checked without running
    // the flights again.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/cueing/comparison");
    let committed = std::fs::read_to_string(dir.join("comparison.md")).unwrap();
    let readme = include_str!("../README.md");
    let quoted = readme
        .split("<!-- cueing-compare: assets/cueing/comparison/comparison.md -->\n")
        .nth(1)
        .and_then(|rest| rest.split("<!-- end cueing-compare -->").next())
        .expect("README.md has the cueing comparison between its markers");
    assert_eq!(
        quoted.trim(),
        committed.trim(),
        "README's cueing comparison is not assets/cueing/comparison/comparison.md"
    );
    assert_eq!(
        sp120::cueing_compare::report_markdown(&dir).unwrap(),
        committed,
        "comparison.md is stale: `sp120 cueing-compare --regenerate --out assets/cueing/comparison`"
    );
    // Every preset ran every flight, once.
    let csv = std::fs::read_to_string(dir.join("comparison.csv")).unwrap();
    let rows: Vec<(String, String)> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let mut c = l.split(',');
            (c.next().unwrap().into(), c.next().unwrap().into())
        })
        .collect();
    let mut presets: Vec<&String> = rows.iter().map(|r| &r.0).collect();
    let mut flights: Vec<&String> = rows.iter().map(|r| &r.1).collect();
    presets.dedup();
    flights.sort();
    flights.dedup();
    assert_eq!(flights.len(), 6, "{flights:?}");
    assert_eq!(rows.len(), presets.len() * flights.len());
}
