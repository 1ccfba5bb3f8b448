//! A study on a Slurm cluster: a job array whose task `i` runs shard `i/N` of the study into
//! `DIR/parts/i`, and a merge job, dependent on the whole array succeeding, that joins the
//! parts into `DIR` and writes the report. The scripts only call `sp120 study run --shard`,
//! `merge` and `report`, so any array scheduler (Kubernetes Indexed Jobs, PBS, LSF) can do
//! the same with its own task index.
//!
//! The paths in the scripts are absolute, so the output directory, the spec, its records and
//! the binary must be on a file system every node sees at the same path.

use std::path::{Path, PathBuf};

use super::StudyError;

/// What to submit and how.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmJob {
    /// The study spec (made absolute by [`SlurmJob::new`]).
    pub spec: PathBuf,
    /// The study's output directory (absolute).
    pub out: PathBuf,
    /// Tasks in the array, each one shard.
    pub tasks: usize,
    /// CPUs per task; each task runs that many points at once.
    pub cpus_per_task: usize,
    /// The `sp120` binary the nodes run (absolute).
    pub binary: PathBuf,
    /// `--partition`, if not the cluster's default.
    pub partition: Option<String>,
    /// `--time` per task (Slurm's formats, e.g. `30:00`), if not the partition's default.
    pub time_limit: Option<String>,
}

/// The files [`SlurmJob::write`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmFiles {
    /// The job-array script.
    pub array: PathBuf,
    /// The merge job's script.
    pub merge: PathBuf,
    /// Submits both, the merge dependent on the array (`bash submit.sh`).
    pub submit: PathBuf,
}

/// `text` as one word for `bash`, in single quotes.
fn quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn absolute(path: &Path) -> Result<PathBuf, StudyError> {
    std::path::absolute(path).map_err(|source| StudyError::Io {
        what: "resolving",
        path: path.to_path_buf(),
        source,
    })
}

/// A `#SBATCH` value cannot be quoted: refuse what the directive's parser would split.
fn directive(name: &str, value: &str) -> Result<String, StudyError> {
    if value.is_empty() || value.chars().any(|c| c.is_whitespace() || c == '#') {
        return Err(StudyError::Mismatch {
            path: format!("--{name}"),
            reason: format!("`{value}` cannot go on an #SBATCH line (empty, a space or a #)"),
        });
    }
    Ok(format!("#SBATCH --{name}={value}\n"))
}

impl SlurmJob {
    /// A job of `tasks` tasks for the spec, output and binary given (made absolute).
    pub fn new(spec: &Path, out: &Path, tasks: usize, binary: &Path) -> Result<Self, StudyError> {
        if tasks == 0 {
            return Err(StudyError::Shard("0 tasks".into()));
        }
        Ok(Self {
            spec: absolute(spec)?,
            out: absolute(out)?,
            tasks,
            cpus_per_task: 1,
            binary: absolute(binary)?,
            partition: None,
            time_limit: None,
        })
    }

    /// The job name: `sp120-` and the spec's stem, in the characters Slurm shows plainly.
    pub fn name(&self) -> String {
        let stem = self
            .spec
            .file_stem()
            .map_or("study".into(), |s| s.to_string_lossy().into_owned());
        let clean: String = stem
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        format!("sp120-{clean}")
    }

    fn part(&self, task: &str) -> String {
        format!(
            "{}/{task}",
            quote(&self.out.join("parts").display().to_string())
        )
    }

    fn bin(&self) -> String {
        quote(&self.binary.display().to_string())
    }

    /// The job-array script: task `i` runs shard `i/N` (resuming, so a requeued task only
    /// runs what it had not finished).
    pub fn array_script(&self) -> Result<String, StudyError> {
        let mut s = format!(
            "#!/bin/bash\n# Written by `sp120 study slurm`: shard $SLURM_ARRAY_TASK_ID/{n} of {spec}.\n",
            n = self.tasks,
            spec = self.spec.display()
        );
        s += &directive("job-name", &self.name())?;
        s += &directive("array", &format!("1-{}", self.tasks))?;
        s += &directive("cpus-per-task", &self.cpus_per_task.max(1).to_string())?;
        s += &directive("ntasks", "1")?;
        if let Some(p) = &self.partition {
            s += &directive("partition", p)?;
        }
        if let Some(t) = &self.time_limit {
            s += &directive("time", t)?;
        }
        s += &format!(
            "set -euo pipefail\nexec {bin} study run {spec} --out {part} \
             --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --resume\n",
            bin = self.bin(),
            spec = quote(&self.spec.display().to_string()),
            part = self.part("\"$SLURM_ARRAY_TASK_ID\""),
            n = self.tasks,
        );
        Ok(s)
    }

    /// The merge job's script: every part joined into the output directory, then the report.
    pub fn merge_script(&self) -> Result<String, StudyError> {
        let mut s = format!(
            "#!/bin/bash\n# Written by `sp120 study slurm`: the {n} parts of {spec} joined, then the report.\n",
            n = self.tasks,
            spec = self.spec.display()
        );
        s += &directive("job-name", &format!("{}-merge", self.name()))?;
        s += &directive("ntasks", "1")?;
        if let Some(p) = &self.partition {
            s += &directive("partition", p)?;
        }
        let parts: Vec<String> = (1..=self.tasks)
            .map(|i| self.part(&i.to_string()))
            .collect();
        s += &format!(
            "set -euo pipefail\n{bin} study merge {parts} --out {out}\nexec {bin} study report {out}\n",
            bin = self.bin(),
            parts = parts.join(" "),
            out = quote(&self.out.display().to_string()),
        );
        Ok(s)
    }

    /// Submits the array, then the merge with `--dependency=afterok` on it; writes the job
    /// ids to `array.jobid` and `merge.jobid` beside itself.
    pub fn submit_script(&self) -> String {
        let logs = quote(&self.out.join("slurm").display().to_string());
        format!(
            "#!/bin/bash\n# Written by `sp120 study slurm`: submits the array and its merge.\n\
             set -euo pipefail\ncd \"$(dirname \"$0\")\"\n\
             array=$(sbatch --parsable --output={logs}/task-%a.log array.sbatch)\n\
             array=${{array%%;*}}\n\
             merge=$(sbatch --parsable --dependency=afterok:\"$array\" --output={logs}/merge.log merge.sbatch)\n\
             merge=${{merge%%;*}}\n\
             echo \"$array\" > array.jobid\necho \"$merge\" > merge.jobid\n\
             echo \"array job $array ({n} tasks), merge job $merge after it\"\n",
            n = self.tasks
        )
    }

    /// Writes the three scripts into `out/slurm/`, atomically.
    pub fn write(&self) -> Result<SlurmFiles, StudyError> {
        let dir = self.out.join("slurm");
        std::fs::create_dir_all(&dir).map_err(|source| StudyError::Io {
            what: "creating",
            path: dir.clone(),
            source,
        })?;
        let files = SlurmFiles {
            array: dir.join("array.sbatch"),
            merge: dir.join("merge.sbatch"),
            submit: dir.join("submit.sh"),
        };
        for (path, text) in [
            (&files.array, self.array_script()?),
            (&files.merge, self.merge_script()?),
            (&files.submit, self.submit_script()),
        ] {
            crate::atomic::write(path, text.as_bytes()).map_err(|e| StudyError::Io {
                what: "writing",
                path: path.clone(),
                source: e.source,
            })?;
        }
        Ok(files)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job() -> SlurmJob {
        SlurmJob::new(
            Path::new("/s/my study.toml"),
            Path::new("/o/it's here"),
            3,
            Path::new("/b/sp120"),
        )
        .unwrap()
    }

    #[test]
    fn the_array_runs_one_shard_per_task_with_paths_quoted() {
        let s = job().array_script().unwrap();
        assert!(s.contains("#SBATCH --array=1-3\n"), "{s}");
        assert!(s.contains("#SBATCH --job-name=sp120-my_study\n"));
        assert!(s.contains(
            "exec '/b/sp120' study run '/s/my study.toml' --out '/o/it'\\''s here/parts'/\"$SLURM_ARRAY_TASK_ID\" --shard \"$SLURM_ARRAY_TASK_ID/3\""
        ), "{s}");
    }

    #[test]
    fn the_merge_names_every_part_and_the_submit_chains_them() {
        let j = job();
        let m = j.merge_script().unwrap();
        for i in 1..=3 {
            assert!(m.contains(&format!("'/o/it'\\''s here/parts'/{i}")), "{m}");
        }
        assert!(!m.contains("parts'/4"));
        assert!(j
            .submit_script()
            .contains("--dependency=afterok:\"$array\""));
    }

    #[test]
    fn a_directive_value_that_would_split_is_refused() {
        let mut j = job();
        j.partition = Some("two words".into());
        assert!(j.array_script().is_err());
        assert!(SlurmJob::new(Path::new("a"), Path::new("b"), 0, Path::new("c")).is_err());
    }
}
