//! The README's command table and the binary's clap definitions stay in step: every command
//! of `sp120 --help` has a row, every row's command exists, and every flag a row shows is one
//! its command's `--help` lists; the paragraph on the shared flags holds.

use std::collections::BTreeSet;
use std::process::Command;

fn help(path: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_sp120"))
        .args(path)
        .arg("--help")
        .output()
        .expect("run sp120");
    assert!(out.status.success(), "sp120 {path:?} --help failed");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The subcommands a `--help` lists (the `help` pseudo-command left out).
fn subcommands(help: &str) -> BTreeSet<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// The `sp120 ...` spans of the first column of the README's command table.
fn table_spans() -> Vec<String> {
    let readme = include_str!("../README.md");
    let section = readme
        .split("\n## Command line\n")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("README has a Command line section");
    let mut spans = Vec::new();
    for row in section.lines().filter(|l| l.starts_with("| `sp120 ")) {
        let first = row.trim_start_matches('|');
        // The first cell ends at the first `|` outside backticks that is not escaped.
        let mut cell = String::new();
        let mut ticks = false;
        let mut prev = ' ';
        for c in first.chars() {
            if c == '`' {
                ticks = !ticks;
            }
            if c == '|' && !ticks && prev != '\\' {
                break;
            }
            cell.push(c);
            prev = c;
        }
        spans.extend(
            cell.split('`')
                .skip(1)
                .step_by(2)
                .filter(|s| s.starts_with("sp120 "))
                .map(str::to_string),
        );
    }
    spans
}

fn flags(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let bytes: Vec<char> = text.chars().collect();
    for i in 0..bytes.len() {
        if bytes[i] == '-'
            && bytes.get(i + 1) == Some(&'-')
            && (i == 0 || !bytes[i - 1].is_alphanumeric() && bytes[i - 1] != '-')
        {
            let name: String = bytes[i + 2..]
                .iter()
                .take_while(|c| c.is_ascii_alphanumeric() || **c == '-')
                .collect();
            if !name.is_empty() {
                out.insert(format!("--{name}"));
            }
        }
    }
    out
}

#[test]
fn every_command_has_a_row_and_every_flag_shown_exists() {
    let top = subcommands(&help(&[]));
    let study = subcommands(&help(&["study"]));
    assert!(
        top.contains("run") && study.contains("slurm"),
        "{top:?} {study:?}"
    );
    let mut listed: BTreeSet<String> = BTreeSet::new();
    for span in table_spans() {
        let words: Vec<&str> = span.split_whitespace().skip(1).collect();
        let mut path = vec![words[0]];
        if words[0] == "study" {
            path.push(words[1]);
        }
        assert!(
            top.contains(path[0]),
            "README row `{span}`: no command `{}`",
            path[0]
        );
        if path.len() == 2 {
            assert!(
                study.contains(path[1]),
                "README row `{span}`: no `study {}`",
                path[1]
            );
        }
        listed.insert(path.join(" "));
        let text = help(&path);
        for flag in flags(&span) {
            assert!(
                text.contains(&format!("{flag} "))
                    || text.contains(&format!("{flag}\n"))
                    || text.contains(&format!("{flag}=")),
                "README row `{span}` shows {flag}, which `sp120 {} --help` does not list",
                path.join(" ")
            );
        }
    }
    for c in &top {
        let covered = if c == "study" {
            study.iter().all(|s| listed.contains(&format!("study {s}")))
        } else {
            listed.contains(c)
        };
        assert!(
            covered,
            "`sp120 {c}` (or one of its subcommands) has no row in the README's table"
        );
    }
}

#[test]
fn the_shared_flags_paragraph_holds() {
    for c in ["run", "compare", "regress", "kin", "fk", "config"] {
        let text = help(&[c]);
        for flag in ["--urdf", "--config", "--set"] {
            assert!(
                text.contains(flag),
                "`sp120 {c}` has no {flag}, which the README says it takes"
            );
        }
    }
    let robust = help(&["robust"]);
    assert!(robust.contains("--config") && robust.contains("--set"));
    // The README names every controller the binary accepts.
    let run = help(&["run"]);
    for c in ["switching", "fixed:i", "independent", "governed"] {
        assert!(run.contains(c), "`sp120 run --help` does not name `{c}`");
    }
}

#[test]
fn every_registered_controller_is_in_every_help_text_and_default_list() {
    use sp120::controller::{ControllerKind, CONTROLLER_FAMILIES};
    let names = ControllerKind::names();
    for f in &CONTROLLER_FAMILIES {
        assert!(names.contains(f.name), "{names}");
    }
    // Every command taking --controller or --controllers says so from the registry.
    for command in [
        "run",
        "live",
        "omct",
        "cueing-compare",
        "motion-tests",
        "compare",
    ] {
        // clap wraps help text at the terminal's width: compare with the spaces squeezed.
        let text: String = help(&[command])
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        assert!(
            text.contains(&names),
            "sp120 {command} --help lacks `{names}`:\n{text}"
        );
    }
    for (command, list) in [
        ("compare", ControllerKind::all_list()),
        ("motion-tests", ControllerKind::all_list()),
        ("live", ControllerKind::one_of_each_list()),
    ] {
        let text = help(&[command])
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        assert!(
            text.contains(&format!("[default: {list}]")),
            "{command}: {text}"
        );
    }
}

#[test]
fn every_registered_backend_is_offered_where_it_can_run() {
    use sp120::backend::BackendKind;
    // clap lists the possible values as `[possible values: a, b, c]`.
    let offered = |command: &str| -> Vec<String> {
        let text = help(&[command])
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        let at = text
            .find("--backend")
            .unwrap_or_else(|| panic!("{command}: no --backend"));
        let rest = &text[at..];
        let list = rest
            .split("[possible values: ")
            .nth(1)
            .and_then(|r| r.split(']').next())
            .unwrap_or_else(|| panic!("{command}: --backend lists no values"));
        list.split(", ").map(str::to_string).collect()
    };
    for command in ["run", "live"] {
        assert_eq!(offered(command), BackendKind::names(), "{command}");
    }
    for command in ["omct", "motion-tests", "cueing-compare"] {
        assert_eq!(
            offered(command),
            BackendKind::rerunnable_names(),
            "{command}"
        );
    }
    for k in BackendKind::ALL {
        assert_eq!(BackendKind::parse(k.name()), Some(k));
    }
    assert!(!BackendKind::rerunnable_names().contains(&"ethercat"));
}
