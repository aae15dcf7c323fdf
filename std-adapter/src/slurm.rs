//! Slurm job arrays for sharded evaluations (`lense slurm`): an `sbatch` script whose array
//! task `i` runs `lense eval … --shard i/N --out DIR/shard-i`, a merge script that runs
//! `lense eval merge DIR/shard-0 … --out DIR/merged` once every task has succeeded
//! (`--dependency=afterok`), and `submit.sh`, which submits both; [`submit`] does the same
//! from lense. With a feature cache, a first array (`cache.sbatch`) computes each task's
//! share of the views' features into it (`--cache-only`), and the evaluation's tasks, which
//! wait for it, read every view's features from there: each view is described (the CNN
//! embeds it) once across the whole job. The nodes must see the lense binary, the dataset and `DIR` at the same paths
//! (a shared file system), as on any cluster.

use std::{
    path::{Path, PathBuf},
    process::Command,
};

/// Why a job could not be written or submitted.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    /// A file or folder could not be written.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// `sbatch` failed or could not be run.
    #[error("sbatch {script}: {message}")]
    Submit {
        /// The script submitted.
        script: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// A sharded evaluation as a Slurm job array.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrayJob {
    /// The lense binary the tasks run (absolute).
    pub lense: PathBuf,
    /// The arguments after `lense eval`, without `--shard` and `--out`
    /// (e.g. `offline DATASET --method good`).
    pub eval: Vec<String>,
    /// Number of shards, one array task each.
    pub shards: usize,
    /// The job's folder (absolute): scripts, `logs/`, `shard-I/`, `merged/`.
    pub dir: PathBuf,
    /// The folder the tasks run in (relative paths in `eval` are relative to it).
    pub workdir: PathBuf,
    /// Extra `#SBATCH` options of every job (`--partition=short`, `--time=1:00:00`, ...).
    pub sbatch_options: Vec<String>,
    /// The feature cache the tasks share (absolute), filled by a pre-pass array.
    pub feature_cache: Option<PathBuf>,
}

/// The files [`ArrayJob::write`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Scripts {
    /// The pre-pass array filling the feature cache, if there is one.
    pub cache: Option<PathBuf>,
    /// The array job (`#SBATCH --array=0-(N-1)`).
    pub array: PathBuf,
    /// The merge job.
    pub merge: PathBuf,
    /// Submits the array, then the merge with `--dependency=afterok:<array>`.
    pub submit: PathBuf,
}

/// `text` quoted for a POSIX shell.
fn quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn path(p: &Path) -> String {
    quote(&p.display().to_string())
}

impl ArrayJob {
    /// Folder of shard `i`'s partial result.
    pub fn shard_dir(&self, i: usize) -> PathBuf {
        self.dir.join(format!("shard-{i}"))
    }

    /// Folder of the merged results.
    pub fn merged_dir(&self) -> PathBuf {
        self.dir.join("merged")
    }

    fn header(&self, name: &str, log: &str) -> String {
        let mut text = format!(
            "#!/bin/bash\n#SBATCH --job-name={name}\n#SBATCH --output={}\n#SBATCH --chdir={}\n",
            self.dir.join("logs").join(log).display(),
            self.workdir.display()
        );
        for option in &self.sbatch_options {
            text += &format!("#SBATCH {option}\n");
        }
        text
    }

    /// `lense eval …` with the shared feature cache, if any.
    fn eval_command(&self) -> String {
        let mut args: Vec<String> = self.eval.iter().map(|a| quote(a)).collect();
        if let Some(cache) = &self.feature_cache {
            args.push(format!("--feature-cache {}", path(cache)));
        }
        format!("{} eval {}", path(&self.lense), args.join(" "))
    }

    /// The array job's script: task `$SLURM_ARRAY_TASK_ID` computes that shard.
    pub fn array_script(&self) -> String {
        let n = self.shards;
        format!(
            "{}#SBATCH --array=0-{}\nset -euo pipefail\nexec {} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --out {}/\"shard-$SLURM_ARRAY_TASK_ID\"\n",
            self.header("lense-eval", "shard-%a.out"),
            n.saturating_sub(1),
            self.eval_command(),
            path(&self.dir)
        )
    }

    /// The pre-pass array's script (with a feature cache): task `$SLURM_ARRAY_TASK_ID`
    /// computes that share of the views' features into the cache.
    pub fn cache_script(&self) -> String {
        let n = self.shards;
        format!(
            "{}#SBATCH --array=0-{}\nset -euo pipefail\nexec {} --cache-only --shard \"$SLURM_ARRAY_TASK_ID/{n}\"\n",
            self.header("lense-cache", "cache-%a.out"),
            n.saturating_sub(1),
            self.eval_command(),
        )
    }

    /// The merge job's script: every shard's folder named, so a missing one is an error.
    pub fn merge_script(&self) -> String {
        let shards: Vec<String> = (0..self.shards).map(|i| path(&self.shard_dir(i))).collect();
        format!(
            "{}set -euo pipefail\nexec {} eval merge {} --out {}\n",
            self.header("lense-merge", "merge.out"),
            path(&self.lense),
            shards.join(" "),
            path(&self.merged_dir())
        )
    }

    /// `submit.sh`: the pre-pass, the array once it succeeded, then the merge once every
    /// task succeeded.
    pub fn submit_script(&self, scripts: &Scripts) -> String {
        let mut text = String::from("#!/bin/bash\nset -euo pipefail\n");
        let after = match &scripts.cache {
            Some(cache) => {
                text += &format!(
                    "cache=$(sbatch --parsable {})\ncache=${{cache%%;*}}\necho \"feature cache job $cache\"\n",
                    path(cache)
                );
                "--dependency=afterok:\"$cache\" "
            }
            None => "",
        };
        text += &format!(
            "array=$(sbatch --parsable {after}{})\narray=${{array%%;*}}\n\
             merge=$(sbatch --parsable --dependency=afterok:\"$array\" {})\nmerge=${{merge%%;*}}\n\
             echo \"array job $array, merge job $merge (results: {})\"\n",
            path(&scripts.array),
            path(&scripts.merge),
            self.merged_dir().display()
        );
        text
    }

    /// Writes `array.sbatch`, `merge.sbatch` and `submit.sh` into the job's folder (and
    /// creates `logs/`).
    pub fn write(&self) -> Result<Scripts, SlurmError> {
        let fail = |path: &Path, e: std::io::Error| SlurmError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let logs = self.dir.join("logs");
        std::fs::create_dir_all(&logs).map_err(|e| fail(&logs, e))?;
        let scripts = Scripts {
            cache: self
                .feature_cache
                .as_ref()
                .map(|_| self.dir.join("cache.sbatch")),
            array: self.dir.join("array.sbatch"),
            merge: self.dir.join("merge.sbatch"),
            submit: self.dir.join("submit.sh"),
        };
        let texts = [
            (&scripts.array, self.array_script()),
            (&scripts.merge, self.merge_script()),
            (&scripts.submit, self.submit_script(&scripts)),
        ];
        let cache = scripts.cache.as_ref().map(|c| (c, self.cache_script()));
        for (file, text) in texts.into_iter().chain(cache) {
            std::fs::write(file, text).map_err(|e| fail(file, e))?;
        }
        Ok(scripts)
    }
}

/// The job ids of a submitted evaluation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Submitted {
    /// The feature-cache pre-pass, if there is one.
    pub cache: Option<String>,
    /// The array job.
    pub array: String,
    /// The merge job, which waits for the array.
    pub merge: String,
}

fn sbatch(script: &Path, extra: &[String]) -> Result<String, SlurmError> {
    let fail = |message: String| SlurmError::Submit {
        script: script.to_path_buf(),
        message,
    };
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(extra)
        .arg(script)
        .output()
        .map_err(|e| fail(format!("{e} (is Slurm's sbatch on PATH?)")))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        return Err(fail(format!("{}: {}", output.status, stderr.trim())));
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let id = stdout.trim().split(';').next().unwrap_or_default();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(fail(format!("no job id in its answer `{}`", stdout.trim())));
    }
    Ok(id.to_string())
}

/// Submits `scripts`: the feature-cache pre-pass if any, the array (after it), then the
/// merge with `--dependency=afterok:<array>`.
pub fn submit(scripts: &Scripts) -> Result<Submitted, SlurmError> {
    let cache = match &scripts.cache {
        Some(script) => Some(sbatch(script, &[])?),
        None => None,
    };
    let after: Vec<String> = cache
        .iter()
        .map(|id| format!("--dependency=afterok:{id}"))
        .collect();
    let array = sbatch(&scripts.array, &after)?;
    let merge = sbatch(&scripts.merge, &[format!("--dependency=afterok:{array}")])?;
    Ok(Submitted {
        cache,
        array,
        merge,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job() -> ArrayJob {
        ArrayJob {
            lense: "/opt/lense".into(),
            eval: vec![
                "offline".into(),
                "my data".into(),
                "--method".into(),
                "it's".into(),
            ],
            shards: 3,
            dir: "/shared/job".into(),
            workdir: "/home/me".into(),
            sbatch_options: vec!["--time=1:00:00".into()],
            feature_cache: None,
        }
    }

    #[test]
    fn array_script_runs_one_shard_per_task() {
        let text = job().array_script();
        assert!(
            text.starts_with("#!/bin/bash\n#SBATCH --job-name=lense-eval\n"),
            "{text}"
        );
        assert!(text.contains("#SBATCH --array=0-2\n"), "{text}");
        assert!(text.contains("#SBATCH --time=1:00:00\n"), "{text}");
        assert!(text.contains("#SBATCH --chdir=/home/me\n"), "{text}");
        assert!(
            text.contains(
                "exec '/opt/lense' eval 'offline' 'my data' '--method' 'it'\\''s' --shard \
                 \"$SLURM_ARRAY_TASK_ID/3\" --out '/shared/job'/\"shard-$SLURM_ARRAY_TASK_ID\"\n"
            ),
            "{text}"
        );
    }

    #[test]
    fn merge_waits_for_every_shard() {
        let j = job();
        let text = j.merge_script();
        assert!(
            text.contains(
                "exec '/opt/lense' eval merge '/shared/job/shard-0' '/shared/job/shard-1' \
                 '/shared/job/shard-2' --out '/shared/job/merged'\n"
            ),
            "{text}"
        );
        let dir = tempfile::tempdir().unwrap();
        let j = ArrayJob {
            dir: dir.path().to_path_buf(),
            ..j
        };
        let scripts = j.write().unwrap();
        let submit = std::fs::read_to_string(&scripts.submit).unwrap();
        assert!(
            submit.contains("sbatch --parsable --dependency=afterok:\"$array\""),
            "{submit}"
        );
        assert!(dir.path().join("logs").is_dir());
        assert_eq!(scripts.cache, None);
    }

    #[test]
    fn a_feature_cache_adds_a_pre_pass_the_shards_wait_for() {
        let dir = tempfile::tempdir().unwrap();
        let j = ArrayJob {
            dir: dir.path().to_path_buf(),
            feature_cache: Some("/shared/cache".into()),
            ..job()
        };
        let scripts = j.write().unwrap();
        let cache = std::fs::read_to_string(scripts.cache.as_ref().unwrap()).unwrap();
        assert!(
            cache.contains(
                "--feature-cache '/shared/cache' --cache-only --shard \"$SLURM_ARRAY_TASK_ID/3\""
            ),
            "{cache}"
        );
        assert!(
            j.array_script()
                .contains("--feature-cache '/shared/cache' --shard")
        );
        let submit = std::fs::read_to_string(&scripts.submit).unwrap();
        assert!(
            submit.contains("array=$(sbatch --parsable --dependency=afterok:\"$cache\" "),
            "{submit}"
        );
    }
}
