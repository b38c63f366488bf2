//! A sweep on a Slurm cluster: `serpens sweep plan --slurm` writes the plan and two `sbatch`
//! scripts, a job array whose task `i` runs `serpens sweep case DIR --index i` (each task writes
//! its own result file atomically) and a job that runs `serpens sweep collect DIR` after the
//! array has ended (`--dependency=afterany`). `collect` merges into the same `cases.jsonl` and
//! `results.csv` as a local run and lists the cases without a result (node lost, time limit);
//! `plan --missing` writes an array of just those.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::case::run_case;
use super::store::{self, write_atomic, Plan};
use super::{io, Sweep, SweepError};

/// Options of `serpens sweep plan --slurm`.
#[derive(Debug, Clone, Default)]
pub struct SlurmOptions {
    /// At most this many array tasks at once (`%K`).
    pub array_max: Option<u32>,
    pub partition: Option<String>,
    /// Time limit of one task (`--time`, e.g. `00:10:00`).
    pub time: Option<String>,
    /// Plan only the cases without a result.
    pub missing: bool,
    /// The `serpens` binary the nodes run (default: this one).
    pub serpens: Option<PathBuf>,
    pub keep_passed: bool,
}

/// What `plan` wrote.
#[derive(Debug, Clone)]
pub struct Planned {
    /// Case indices in the array.
    pub indices: Vec<u64>,
    pub array_script: PathBuf,
    pub collect_script: PathBuf,
}

/// `0-9,12,15-20`: indices as Slurm array ranges.
pub fn array_ranges(indices: &[u64]) -> String {
    let mut out = Vec::new();
    let mut k = 0;
    while k < indices.len() {
        let start = indices[k];
        let mut end = start;
        while k + 1 < indices.len() && indices[k + 1] == end + 1 {
            k += 1;
            end = indices[k];
        }
        out.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        k += 1;
    }
    out.join(",")
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', "'\\''"))
}

fn header(s: &mut String, name: &str, log: &Path, opts: &SlurmOptions) {
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(s, "#SBATCH --job-name={name}");
    let _ = writeln!(s, "#SBATCH --output={}", log.display());
    let _ = writeln!(s, "#SBATCH --ntasks=1");
    if let Some(p) = &opts.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
}

/// Writes the plan (or checks it, for `--missing`) and the two scripts into `dir`.
pub fn plan(sweep: &Sweep, dir: &Path, opts: &SlurmOptions) -> Result<Planned, SweepError> {
    let plan = Plan::new(sweep, opts.keep_passed);
    plan.write_or_check(dir, sweep)?;
    let dir = dir.canonicalize().map_err(|e| io(dir, e))?;
    let indices: Vec<u64> = plan
        .cases
        .iter()
        .map(|c| c.index)
        .filter(|i| !opts.missing || store::read_result(&dir, *i).is_none())
        .collect();
    if indices.is_empty() {
        return Err(SweepError::Other(format!(
            "{}: every case has a result; nothing to plan",
            dir.display()
        )));
    }
    let serpens = match &opts.serpens {
        Some(p) => p.clone(),
        None => std::env::current_exe().map_err(|e| io(Path::new("serpens"), e))?,
    };
    let slurm = dir.join("slurm");
    std::fs::create_dir_all(&slurm).map_err(|e| io(&slurm, e))?;
    let mut array = String::new();
    header(
        &mut array,
        "serpens-sweep",
        &slurm.join("case-%a.out"),
        opts,
    );
    let mut spec = array_ranges(&indices);
    if let Some(k) = opts.array_max {
        let _ = write!(spec, "%{k}");
    }
    let _ = writeln!(array, "#SBATCH --array={spec}");
    if let Some(t) = &opts.time {
        let _ = writeln!(array, "#SBATCH --time={t}");
    }
    let _ = writeln!(
        array,
        "exec {} sweep case {} --index \"$SLURM_ARRAY_TASK_ID\"",
        quote(&serpens),
        quote(&dir)
    );
    let mut collect = String::new();
    header(
        &mut collect,
        "serpens-collect",
        &slurm.join("collect.out"),
        opts,
    );
    let _ = writeln!(collect, "#SBATCH --time=00:10:00");
    let _ = writeln!(
        collect,
        "exec {} sweep collect {}",
        quote(&serpens),
        quote(&dir)
    );
    let array_script = slurm.join("array.sbatch");
    let collect_script = slurm.join("collect.sbatch");
    write_atomic(&array_script, array.as_bytes())?;
    write_atomic(&collect_script, collect.as_bytes())?;
    Ok(Planned {
        indices,
        array_script,
        collect_script,
    })
}

fn sbatch(args: &[&str]) -> Result<String, SweepError> {
    let out = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .map_err(|e| SweepError::Other(format!("sbatch: {e} (is Slurm installed here?)")))?;
    if !out.status.success() {
        return Err(SweepError::Other(format!(
            "sbatch {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    // `--parsable` prints `jobid` or `jobid;cluster`.
    let text = String::from_utf8_lossy(&out.stdout);
    Ok(text.trim().split(';').next().unwrap_or("").to_string())
}

/// Submits the array, then the collect job to run after it: the two job ids.
pub fn submit(p: &Planned) -> Result<(String, String), SweepError> {
    let array = sbatch(&[&p.array_script.display().to_string()])?;
    let dep = format!("--dependency=afterany:{array}");
    let collect = sbatch(&[&dep, &p.collect_script.display().to_string()])?;
    Ok((array, collect))
}

/// `serpens sweep case DIR --index i`: runs one planned case and writes its result file.
pub fn case(dir: &Path, index: u64) -> Result<super::CaseRecord, SweepError> {
    let plan = Plan::read(dir)?;
    let (sweep, trees) = plan.sweep(dir)?;
    plan.check_case(&sweep, index)?;
    let record = run_case(&sweep, &trees, index, dir, plan.keep_passed);
    store::write_result(dir, &record)?;
    Ok(record)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_become_array_ranges() {
        assert_eq!(array_ranges(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_ranges(&[0, 2, 3, 4, 7]), "0,2-4,7");
        assert_eq!(array_ranges(&[5]), "5");
    }
}
