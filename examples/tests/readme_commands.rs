//! Every command the README shows runs as written: a broken documented command cannot land.
//!
//! The README's shell blocks and its inline `cargo run …` / `ltc-fit …` spans are parsed; each is
//! resolved the way cargo resolves it (package, `--bin`, `--example`, the package's `default-run`;
//! "could not determine which binary to run" is a failure here too) and the binary this test run
//! built (`target/<profile>/…`, the same code as `--release`) is run with the documented
//! arguments. Only sizes and output paths are changed, by the explicit rules in [`adapt`]: a
//! 64² bake or a 1600-case accuracy report takes minutes, and outputs go to a temporary directory.
//! A command no rule knows fails the test, so new README commands must be added here.
//!
//! Binaries: `cargo test --workspace` (the README's test command) builds the examples and
//! ltc-fit's binaries; run alone, this test says which binary is missing.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `target/<profile>` of this test binary (`…/deps/readme_commands-hash`).
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent().and_then(Path::parent).expect("target/<profile>/deps").to_path_buf()
}

/// Shell lines of ```sh blocks, and inline code spans that start a command.
fn readme_commands(readme: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_sh = false;
    for line in readme.lines() {
        let t = line.trim();
        if t.starts_with("```") {
            in_sh = !in_sh && (t == "```sh" || t == "```bash" || t == "```shell");
            continue;
        }
        if in_sh {
            if !t.is_empty() && !t.starts_with('#') {
                out.push(t.to_owned());
            }
            continue;
        }
        for (i, span) in line.split('`').enumerate() {
            if i % 2 == 1 && (span.starts_with("cargo ") || span.starts_with("ltc-fit ")) {
                out.push(span.to_owned());
            }
        }
    }
    out
}

/// What a `cargo run` command runs: (binary path, its arguments).
fn resolve(words: &[&str]) -> Result<(PathBuf, Vec<String>), String> {
    let dash = words.iter().position(|w| *w == "--").unwrap_or(words.len());
    let (flags, args) = (&words[..dash], words.get(dash + 1..).unwrap_or(&[]));
    let value = |f: &str| flags.iter().position(|w| *w == f).and_then(|i| flags.get(i + 1)).copied();
    let args = args.iter().map(|s| (*s).to_owned()).collect();
    if let Some(example) = value("--example") {
        return Ok((profile_dir().join("examples").join(example), args));
    }
    let package = value("-p").or_else(|| value("--package")).ok_or("no -p/--example: which package?")?;
    let manifest = std::fs::read_to_string(root().join("crates").join(package).join("Cargo.toml"))
        .map_err(|e| format!("package {package}: {e}"))?;
    let several = root().join("crates").join(package).join("src/bin").read_dir().is_ok_and(|mut d| d.next().is_some());
    let bin = binary_for(package, &manifest, several, value("--bin"))?;
    Ok((profile_dir().join(bin), args))
}

/// The binary `cargo run -p package [--bin b]` runs, as cargo decides it: `--bin`, else the
/// manifest's `default-run`, else the package's only binary (`several`: it has `src/bin/*` too).
fn binary_for(package: &str, manifest: &str, several: bool, bin: Option<&str>) -> Result<String, String> {
    if let Some(b) = bin {
        return Ok(b.to_owned());
    }
    let default_run = manifest
        .lines()
        .find_map(|l| l.trim().strip_prefix("default-run"))
        .map(|v| v.trim_start_matches([' ', '=']).trim().trim_matches('"').to_owned());
    match default_run {
        Some(b) => Ok(b),
        None if several => {
            Err(format!("`cargo run -p {package}` fails: could not determine which binary to run (no default-run)"))
        }
        None => Ok(package.to_owned()),
    }
}

/// Rewrites a documented command's arguments for the test: outputs into `tmp`, sizes down.
/// `None`: the command is checked another way (returned reason).
fn adapt(command: &str, mut args: Vec<String>, tmp: &Path) -> Result<Vec<String>, &'static str> {
    let set = |args: &mut Vec<String>, flag: &str, v: String| match args.iter().position(|a| a == flag) {
        Some(i) => args[i + 1] = v,
        None => args.extend([flag.to_owned(), v]),
    };
    let tmp_s = |name: &str| tmp.join(name).display().to_string();
    if command.contains("--example render") {
        args.retain(|a| a != "[scene.gltf]");
        set(&mut args, "--out", tmp_s("out.png"));
        set(&mut args, "--width", "64".into());
        set(&mut args, "--height", "36".into());
    } else if command.contains("--example roughness_strip") {
        set(&mut args, "--out", tmp_s("roughness.png"));
        set(&mut args, "--width", "32".into());
        set(&mut args, "--height", "36".into());
    } else if command.contains("--example make_default_scene") {
        // Writes the shipped scenes: into `tmp` here (`shipped_scenes.rs` compares them).
        set(&mut args, "--out", tmp_s("scenes"));
    } else if command.contains("--example byo_pipeline") {
        set(&mut args, "--out", tmp_s("byo.png"));
        set(&mut args, "--width", "64".into());
        set(&mut args, "--height", "36".into());
    } else if command.contains("--example demo") && command.contains("--compare") {
        set(&mut args, "--compare", tmp_s("compare.png"));
        set(&mut args, "--panel", "160x120".into());
        set(&mut args, "--passes", "1".into());
    } else if command.contains("--example demo") && command.contains("--screenshot") {
        set(&mut args, "--screenshot", tmp_s("demo.png"));
        set(&mut args, "--size", "320x200".into());
        set(&mut args, "--passes", "1".into());
    } else if command.contains("--example demo") {
        // The interactive window needs a display and a person: check that it starts and parses.
        return Ok(vec!["--help".into()]);
    } else if command.contains("--bin ltc-accuracy") {
        set(&mut args, "--cases", "2".into());
        set(&mut args, "--samples", "4096".into());
        set(&mut args, "--out", tmp_s("ACCURACY.md"));
    } else if command.starts_with("ltc-fit ") || command.contains("-p ltc-fit") {
        set(&mut args, "--size", "4".into());
        set(&mut args, "--samples", "64".into());
        set(&mut args, "--out", tmp_s("tables"));
        args.push("--quiet".into());
    } else {
        return Err("no rule for this command: add one to readme_commands.rs");
    }
    Ok(args)
}

#[test]
fn every_readme_command_runs_as_written() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let commands = readme_commands(&readme);
    assert!(commands.len() >= 6, "parsed only {commands:?}");
    let tmp = std::env::temp_dir().join(format!("ltc-readme-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let ci = std::fs::read_to_string(root().join(".ci/run")).expect(".ci/run");
    let mut failures = Vec::new();
    for command in &commands {
        let words: Vec<&str> = command.split_whitespace().collect();
        if command == "cargo test --workspace" {
            // The command running this test; CI must call it unchanged.
            assert!(ci.lines().any(|l| l.trim() == command), ".ci/run does not call `{command}`");
            continue;
        }
        let resolved = match words.first() {
            Some(&"cargo") if words.get(1) == Some(&"run") => resolve(&words[2..]),
            Some(&"ltc-fit") => {
                Ok((profile_dir().join("ltc-fit"), words[1..].iter().map(|s| (*s).to_owned()).collect()))
            }
            _ => Err("not a cargo run / ltc-fit command: add a rule".to_owned()),
        };
        let (bin, args) = match resolved {
            Ok(r) => r,
            Err(e) => {
                failures.push(format!("`{command}`: {e}"));
                continue;
            }
        };
        let args = match adapt(command, args, &tmp) {
            Ok(a) => a,
            Err(e) => {
                failures.push(format!("`{command}`: {e}"));
                continue;
            }
        };
        assert!(
            bin.exists(),
            "`{command}` needs {} — build it first (`cargo test --workspace` builds every example and binary)",
            bin.display()
        );
        let start = std::time::Instant::now();
        let out = Command::new(&bin).args(&args).current_dir(root()).output().expect("spawn");
        eprintln!("`{command}` → {} {} ({:.1} s)", bin.display(), args.join(" "), start.elapsed().as_secs_f64());
        if !out.status.success() {
            failures.push(format!(
                "`{command}` ({} {}) failed: {}\n{}",
                bin.display(),
                args.join(" "),
                out.status,
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    // The outputs the commands promise exist.
    for f in [
        "out.png",
        "demo.png",
        "compare.png",
        "roughness.png",
        "byo.png",
        "scenes/default.gltf",
        "tables/ltc_1.f32",
        "ACCURACY.md",
    ] {
        if !tmp.join(f).exists() {
            failures.push(format!("no {f} written"));
        }
    }
    std::fs::remove_dir_all(&tmp).ok();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn a_package_with_two_binaries_and_no_default_run_is_caught() {
    // The resolution refuses what cargo refuses (the README's `cargo run -p ltc-fit` failed so
    // before ltc-fit had a default-run), and follows default-run and --bin.
    let without = "[package]\nname = \"ltc-fit\"\n";
    assert!(binary_for("ltc-fit", without, true, None).unwrap_err().contains("could not determine"));
    assert_eq!(binary_for("ltc-fit", without, false, None).unwrap(), "ltc-fit");
    assert_eq!(binary_for("ltc-fit", without, true, Some("ltc-accuracy")).unwrap(), "ltc-accuracy");
    let shipped = std::fs::read_to_string(root().join("crates/ltc-fit/Cargo.toml")).unwrap();
    assert_eq!(binary_for("ltc-fit", &shipped, true, None).unwrap(), "ltc-fit");
    assert!(resolve(&["--release", "--"]).is_err(), "no package, no example");
}
