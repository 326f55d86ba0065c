//! Many inputs, one command: which files a batch reads and where each
//! output goes, decided before anything is read or written.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, ErrorKind, Result};
use crate::gltf_io::OutputFormat;

/// One file of a batch: its input and where its output goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// The input file, as found.
    pub input: PathBuf,
    /// The output file.
    pub output: PathBuf,
}

/// Every `.gltf` and `.glb` file named in `inputs` or below the folders
/// named, each folder in name order, with the folder it was found in
/// (`None` for a file named directly). Symbolic links to folders are not
/// followed, and the folder `skip` (an output folder inside an input
/// folder) is never entered. A path that cannot be read is returned as it
/// is, so that it is reported.
pub fn find_inputs(inputs: &[PathBuf], skip: Option<&Path>) -> Vec<(PathBuf, Option<PathBuf>)> {
    let skip = skip.and_then(|s| s.canonicalize().ok());
    let is_skipped = |dir: &Path| {
        skip.as_deref()
            .is_some_and(|s| dir.canonicalize().is_ok_and(|d| d == s))
    };
    fn walk(dir: &Path, top: &Path, is_skipped: &dyn Fn(&Path) -> bool, out: &mut Vec<(PathBuf, Option<PathBuf>)>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            out.push((dir.to_path_buf(), None));
            return;
        };
        let mut entries: Vec<_> = entries.filter_map(|e| e.ok()).collect();
        entries.sort_by_key(|e| e.file_name());
        for e in entries {
            let p = e.path();
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                if !is_skipped(&p) {
                    walk(&p, top, is_skipped, out);
                }
            } else if is_asset_name(&p) {
                out.push((p, Some(top.to_path_buf())));
            }
        }
    }
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            if !is_skipped(p) {
                walk(p, p, &is_skipped, &mut out);
            }
        } else {
            out.push((p.clone(), None));
        }
    }
    out
}

/// Whether `path` ends in `.gltf` or `.glb` (any case).
pub fn is_asset_name(path: &Path) -> bool {
    path.extension()
        .and_then(|x| x.to_str())
        .is_some_and(|x| x.eq_ignore_ascii_case("gltf") || x.eq_ignore_ascii_case("glb"))
}

/// The jobs of a batch writing into the folder `output`: each input goes
/// to its path relative to the folder it was found in (a file named
/// directly to its file name), in its own format unless `to` says
/// otherwise. Fails, before anything is written, when two inputs would
/// write the same file (a `.gltf` output also writes the `.bin` beside it).
pub fn plan(found: &[(PathBuf, Option<PathBuf>)], output: &Path, to: Option<OutputFormat>) -> Result<Vec<Job>> {
    let mut jobs = Vec::with_capacity(found.len());
    let mut written: BTreeMap<PathBuf, &Path> = BTreeMap::new();
    for (input, top) in found {
        let relative = match top {
            Some(top) => input.strip_prefix(top).unwrap_or(input).to_path_buf(),
            None => input.file_name().map(PathBuf::from).unwrap_or_else(|| input.clone()),
        };
        let mut out = output.join(relative);
        let format = to
            .or_else(|| OutputFormat::from_path(input))
            .unwrap_or(OutputFormat::Glb);
        out.set_extension(match format {
            OutputFormat::Glb => "glb",
            OutputFormat::Gltf => "gltf",
        });
        let mut files = vec![out.clone()];
        if format == OutputFormat::Gltf {
            files.push(out.with_extension("bin"));
        }
        for file in files {
            if let Some(other) = written.insert(file.clone(), input) {
                return Err(Error::new(ErrorKind::Usage(format!(
                    "{} and {} would both write {}",
                    other.display(),
                    input.display(),
                    file.display()
                ))));
            }
        }
        jobs.push(Job {
            input: input.clone(),
            output: out,
        });
    }
    Ok(jobs)
}

/// A Makefile rule (the syntax of `cc -MD`) saying that `target` is made
/// from `sources`: spaces, `#` and `$` escaped.
pub fn depfile_rule(target: &Path, sources: &[PathBuf]) -> String {
    let escape = |p: &Path| {
        let s = p.display().to_string();
        let mut out = String::with_capacity(s.len());
        for c in s.chars() {
            match c {
                ' ' | '#' => {
                    out.push('\\');
                    out.push(c);
                }
                '$' => out.push_str("$$"),
                _ => out.push(c),
            }
        }
        out
    };
    let mut rule = format!("{}:", escape(target));
    for s in sources {
        rule.push_str(" \\\n  ");
        rule.push_str(&escape(s));
    }
    rule.push('\n');
    rule
}

#[cfg(test)]
mod tests {
    use super::*;

    fn found(list: &[(&str, Option<&str>)]) -> Vec<(PathBuf, Option<PathBuf>)> {
        list.iter()
            .map(|(p, t)| (PathBuf::from(p), t.map(PathBuf::from)))
            .collect()
    }

    #[test]
    fn outputs_keep_the_path_below_their_folder_and_their_format() {
        let jobs = plan(
            &found(&[
                ("lib/a/x.gltf", Some("lib")),
                ("lib/y.glb", Some("lib")),
                ("z.gltf", None),
            ]),
            Path::new("out"),
            None,
        )
        .unwrap();
        let outputs: Vec<&Path> = jobs.iter().map(|j| j.output.as_path()).collect();
        assert_eq!(
            outputs,
            [
                Path::new("out/a/x.gltf"),
                Path::new("out/y.glb"),
                Path::new("out/z.gltf")
            ]
        );
        let jobs = plan(&found(&[("z.gltf", None)]), Path::new("out"), Some(OutputFormat::Glb)).unwrap();
        assert_eq!(jobs[0].output, Path::new("out/z.glb"));
    }

    #[test]
    fn two_inputs_writing_one_file_are_refused() {
        let e = plan(&found(&[("a/x.gltf", None), ("b/x.gltf", None)]), Path::new("o"), None).unwrap_err();
        assert_eq!(e.to_string(), "a/x.gltf and b/x.gltf would both write o/x.gltf");
        // x.glb and x.gltf differ, unless both become GLB.
        assert!(plan(&found(&[("x.glb", None), ("x.gltf", None)]), Path::new("o"), None).is_ok());
        assert!(
            plan(
                &found(&[("x.glb", None), ("x.gltf", None)]),
                Path::new("o"),
                Some(OutputFormat::Glb)
            )
            .is_err()
        );
    }

    #[test]
    fn depfile_rules_escape_what_make_would_split() {
        let rule = depfile_rule(
            Path::new("out/a b.glb"),
            &[PathBuf::from("in/a b.gltf"), PathBuf::from("in/$x#.bin")],
        );
        assert_eq!(rule, "out/a\\ b.glb: \\\n  in/a\\ b.gltf \\\n  in/$$x\\#.bin\n");
    }
}
