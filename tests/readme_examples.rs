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
