//! `wakey batch jobs.csv`: many `animate` jobs from a CSV file, in parallel on every core,
//! with one progress bar, a summary, failures reported without stopping the others, and
//! resumption after an interruption.
//!
//! Resumption: a job is skipped when its output exists and a state file beside the CSV
//! (`.jobs.csv.wakey-done`) records the job's fingerprint (its whole command line plus the
//! size and modification time of its GIF). Outputs are written atomically, so an interrupted
//! job leaves no output behind and simply runs again; a changed row or GIF runs again too.
//!
//! Sharding (`--shard I/N`): a process runs the rows whose position (from 0, in CSV order)
//! is I modulo N, and records them in its own state file (`.jobs.csv.wakey-done.I-of-N`), so
//! N processes never write one file. Every state file beside the CSV counts as done, so a
//! killed shard re-run skips what it finished, and so does a later run with another N.
//!
//! With `--storage s3://BUCKET/PREFIX` (or `file:///DIR`) the outputs go to the object store
//! at their path relative to the CSV's folder, and the resume state too: a marker object
//! `.wakey-done/<that path>` holding the job's machine-independent fingerprint, written after
//! the output. Shards on different machines then share one run ([`to_store`]).

use std::collections::HashSet;
use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use crate::args::{BatchArgs, Shard};
use crate::ui::Ui;

/// One row turned into an `animate` command line.
#[derive(Debug, Clone, PartialEq)]
pub struct JobLine {
    /// 1-based line in the CSV, for messages.
    pub line: usize,
    pub output: PathBuf,
    pub gif: PathBuf,
    pub argv: Vec<OsString>,
}

/// Parses CSV (RFC 4180: quoted fields may hold commas, quotes doubled, and newlines) into
/// rows, each with the line it starts on.
pub fn parse_csv(text: &str) -> Result<Vec<(usize, Vec<String>)>> {
    let mut rows = Vec::new();
    let (mut row, mut field) = (Vec::new(), String::new());
    let (mut line, mut start_line) = (1usize, 1usize);
    let mut chars = text.strip_prefix('\u{feff}').unwrap_or(text).chars().peekable();
    let mut quoted = false;
    let mut any = false;
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                '"' => quoted = false,
                '\n' => {
                    line += 1;
                    field.push('\n');
                }
                c => field.push(c),
            }
            continue;
        }
        match c {
            '"' if field.is_empty() => quoted = true,
            ',' => row.push(std::mem::take(&mut field)),
            '\r' => {}
            '\n' => {
                row.push(std::mem::take(&mut field));
                if row.iter().any(|f| !f.trim().is_empty()) {
                    rows.push((start_line, std::mem::take(&mut row)));
                }
                row.clear();
                line += 1;
                start_line = line;
                any = false;
                continue;
            }
            c => field.push(c),
        }
        any = true;
    }
    if quoted {
        bail!("line {start_line}: a quoted field is not closed");
    }
    if any || !field.is_empty() || !row.is_empty() {
        row.push(field);
        if row.iter().any(|f| !f.trim().is_empty()) {
            rows.push((start_line, row));
        }
    }
    Ok(rows)
}

fn truthy(v: &str) -> Option<bool> {
    match v.trim().to_ascii_lowercase().as_str() {
        "" | "false" | "no" | "0" | "off" => Some(false),
        "true" | "yes" | "1" | "on" => Some(true),
        _ => None,
    }
}

/// Flags of `animate` that take no value: `--ping-pong`, `--interpolate` and the schema's
/// booleans (`--couple-glyphs`, `--no-guard`).
fn is_flag(name: &str) -> bool {
    name == "ping-pong"
        || name == "interpolate"
        || wakey::PARAMS
            .iter()
            .filter(|p| p.kind == wakey::settings::Kind::Bool)
            .any(|p| crate::args::flag_of(p).trim_start_matches("--") == name)
}
/// Options whose values are paths, resolved against the CSV's folder.
const PATHS: [&str; 4] = ["font", "keypoints-file", "svg", "gif"];

/// The jobs of a CSV: each row as an `animate` command line.
pub fn jobs_from_csv(text: &str, base: &Path) -> Result<Vec<JobLine>> {
    let rows = parse_csv(text)?;
    let Some(((_, header), rows)) = rows.split_first() else {
        bail!("the CSV is empty: it needs a header row (gif,text,output,...) and one row per job");
    };
    let names: Vec<String> =
        header.iter().map(|h| h.trim().trim_start_matches('-').to_ascii_lowercase().replace('_', "-")).collect();
    for need in ["gif", "output"] {
        if !names.iter().any(|n| n == need) {
            bail!("the CSV header has no '{need}' column (it needs gif, text, output)");
        }
    }
    let mut seen = HashSet::new();
    for n in &names {
        if !n.is_empty() && !seen.insert(n.clone()) {
            bail!("the CSV header names '{n}' twice");
        }
    }
    let resolve = |v: &str| {
        let p = Path::new(v.trim());
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        }
    };
    let mut jobs = Vec::new();
    let mut outputs = HashSet::new();
    for (line, row) in rows {
        if row.len() > names.len() {
            bail!("line {line}: {} fields, but the header has {}", row.len(), names.len());
        }
        let mut argv: Vec<OsString> = vec!["wakey".into(), "animate".into()];
        let (mut gif, mut output) = (None, None);
        for (name, value) in names.iter().zip(row) {
            if name.is_empty() || value.trim().is_empty() {
                continue;
            }
            if is_flag(name) {
                match truthy(value) {
                    Some(true) => argv.push(format!("--{name}").into()),
                    Some(false) => {}
                    None => bail!("line {line}: '{name}' takes true or false, got '{value}'"),
                }
                continue;
            }
            argv.push(format!("--{name}").into());
            if name == "output" {
                let p = resolve(value);
                output = Some(p.clone());
                argv.push(p.into());
            } else if PATHS.contains(&name.as_str()) {
                let p = resolve(value);
                if name == "gif" {
                    gif = Some(p.clone());
                }
                argv.push(p.into());
            } else {
                // As given: text keeps its spaces.
                argv.push(value.into());
            }
        }
        let (Some(gif), Some(output)) = (gif, output) else {
            bail!("line {line}: the gif and output cells must not be empty");
        };
        if !outputs.insert(output.clone()) {
            bail!("line {line}: the output '{}' is written by an earlier row too", output.display());
        }
        jobs.push(JobLine { line: *line, output, gif, argv });
    }
    Ok(jobs)
}

/// The fingerprint that marks a job as done: its command line and its GIF's size and time.
fn fingerprint(job: &JobLine) -> String {
    let meta = std::fs::metadata(&job.gif).ok();
    let stamp = meta
        .map(|m| {
            let t = m.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok());
            format!("{}:{}", m.len(), t.map(|d| d.as_nanos()).unwrap_or(0))
        })
        .unwrap_or_default();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for a in &job.argv {
        for b in a.as_encoded_bytes().iter().chain(b"\0") {
            h = (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}-{stamp}")
}

fn state_path(csv: &Path, shard: Option<Shard>) -> PathBuf {
    let name = csv.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "jobs.csv".into());
    match shard {
        None => csv.with_file_name(format!(".{name}.wakey-done")),
        Some(s) => csv.with_file_name(format!(".{name}.wakey-done.{}-of-{}", s.index, s.count)),
    }
}

/// The fingerprints in every state file of this CSV: the unsharded one and each shard's.
fn read_done(csv: &Path) -> HashSet<String> {
    let name = csv.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "jobs.csv".into());
    let prefix = format!(".{name}.wakey-done");
    let dir = csv.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut done = HashSet::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let file = entry.file_name();
        let file = file.to_string_lossy();
        if file == prefix || file.starts_with(&format!("{prefix}.")) {
            if let Ok(s) = std::fs::read_to_string(entry.path()) {
                done.extend(s.lines().map(str::to_string));
            }
        }
    }
    done
}

pub fn batch(ui: &Ui, a: BatchArgs) -> Result<()> {
    let text = String::from_utf8(crate::inputs::read_input(&a.csv, "job list")?)
        .with_context(|| format!("the job list '{}' is not UTF-8 text", a.csv.display()))?;
    let base = a.csv.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut jobs =
        jobs_from_csv(&text, &base).with_context(|| format!("cannot read the jobs in '{}'", a.csv.display()))?;
    if let Some(s) = a.shard {
        jobs = jobs.into_iter().enumerate().filter(|(k, _)| k % s.count == s.index).map(|(_, j)| j).collect();
    }
    if let Some(url) = &a.storage {
        return to_store(ui, &a, url, &jobs, &base);
    }
    let state = state_path(&a.csv, a.shard);
    let done = if a.force { HashSet::new() } else { read_done(&a.csv) };
    let (todo, skipped): (Vec<&JobLine>, Vec<&JobLine>) =
        jobs.iter().partition(|j| !(j.output.exists() && done.contains(&fingerprint(j))));
    let workers = worker_count(a.jobs, todo.len());

    let bar = batch_bar(ui, todo.len());
    let state_file = Mutex::new(
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&state)
            .with_context(|| format!("cannot write the batch state '{}'", state.display()))?,
    );
    let next = AtomicUsize::new(0);
    let failures: Mutex<Vec<(usize, String)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = todo.get(i) else { break };
                // A panic in one job must not take the others down.
                let r = std::panic::catch_unwind(|| crate::cmd::animate::run_argv(&job.argv, true))
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("the job crashed (a bug: please report it)")));
                match r {
                    Ok(()) => {
                        // One write per line, so the line is never split.
                        let line = format!("{}\n", fingerprint(job));
                        let mut f = state_file.lock().unwrap_or_else(|e| e.into_inner());
                        let _ = f.write_all(line.as_bytes());
                        let _ = f.flush();
                    }
                    Err(e) => {
                        let msg = format!("{e:#}");
                        bar.suspend(|| eprintln!("line {}: {}: {msg}", job.line, job.output.display()));
                        failures.lock().unwrap_or_else(|e| e.into_inner()).push((job.line, msg));
                    }
                }
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    summary(&a, jobs.len(), todo.len(), skipped.len(), failures.into_inner().unwrap_or_else(|e| e.into_inner()))
}

/// Prints the summary line; an error naming the failed lines when any failed.
fn summary(a: &BatchArgs, jobs: usize, todo: usize, skipped: usize, failures: Vec<(usize, String)>) -> Result<()> {
    let ok = todo - failures.len();
    let of = match a.shard {
        Some(s) => format!("of shard {}/{}'s {} jobs", s.index, s.count, jobs),
        None => format!("of {} jobs", jobs),
    };
    eprintln!("batch: {ok} done, {skipped} skipped (already done), {} failed, {of}", failures.len());
    if !failures.is_empty() {
        let mut lines: Vec<usize> = failures.iter().map(|f| f.0).collect();
        lines.sort_unstable();
        bail!(
            "{} of {} jobs failed (CSV lines {}); run the same command again to retry only those",
            failures.len(),
            jobs,
            lines.iter().map(|l| l.to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
}

/// `--storage`: each job renders into a temporary folder, then its output goes to the store
/// at its path relative to the CSV's folder, and then a marker at `.wakey-done/<that path>`
/// holding the job's fingerprint. The marker is written after the output, so a marker means
/// the output is there; a job killed before its marker runs again and writes the same key.
/// The fingerprint is machine-independent: the command line with paths relative to the
/// CSV's folder, and the GIF's SHA-256.
#[cfg(feature = "serve")]
fn to_store(ui: &Ui, a: &BatchArgs, url: &str, jobs: &[JobLine], base: &Path) -> Result<()> {
    use wakey_server::store::{sha256_hex, Objects, StorageUrl};
    let url = StorageUrl::parse(url).map_err(crate::limits::Usage)?;
    let store = Objects::open(&url).map_err(|e| anyhow::anyhow!("{}", e.message))?;
    let key_of = |job: &JobLine| -> Result<String> {
        let key =
            job.output.strip_prefix(base).ok().map(|r| r.to_string_lossy().replace(std::path::MAIN_SEPARATOR, "/"));
        match key {
            Some(k) if wakey_server::store::is_key(&k) => Ok(k),
            _ => bail!(
                "line {}: with --storage the output must be a relative path under the CSV's folder, not '{}'",
                job.line,
                job.output.display()
            ),
        }
    };
    let fingerprint = |job: &JobLine| -> Result<String> {
        let gif = std::fs::read(&job.gif).with_context(|| format!("cannot read the GIF '{}'", job.gif.display()))?;
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for arg in &job.argv {
            let p = Path::new(arg);
            let rel = p.strip_prefix(base).map(|r| r.as_os_str().to_owned()).unwrap_or_else(|_| arg.clone());
            for b in rel.as_encoded_bytes().iter().chain(b"\0") {
                h = (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3);
            }
        }
        Ok(format!("{h:016x}-{}", sha256_hex(&gif)))
    };
    let marker = |key: &str| format!(".wakey-done/{key}");
    let mut todo = Vec::new();
    let mut skipped = 0;
    for job in jobs {
        let key = key_of(job)?;
        let fp = fingerprint(job)?;
        let done = !a.force
            && store
                .get(&marker(&key))
                .map_err(|e| anyhow::anyhow!("{}", e.message))?
                .is_some_and(|m| m == fp.as_bytes());
        if done {
            skipped += 1;
        } else {
            todo.push((job, key, fp));
        }
    }
    let tmp = tempfile::tempdir().context("cannot make a temporary folder for the outputs")?;
    let workers = worker_count(a.jobs, todo.len());
    let bar = batch_bar(ui, todo.len());
    let next = AtomicUsize::new(0);
    let failures: Mutex<Vec<(usize, String)>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some((job, key, fp)) = todo.get(i) else { break };
                let name = job.output.file_name().map(|n| n.to_os_string()).unwrap_or_else(|| "out".into());
                let local = tmp.path().join(format!("{i}")).join(name);
                let one = || -> Result<()> {
                    std::fs::create_dir_all(local.parent().unwrap_or(tmp.path()))?;
                    let argv: Vec<OsString> =
                        job.argv
                            .iter()
                            .map(|arg| {
                                if Path::new(arg) == job.output {
                                    local.clone().into_os_string()
                                } else {
                                    arg.clone()
                                }
                            })
                            .collect();
                    std::panic::catch_unwind(|| crate::cmd::animate::run_argv(&argv, false))
                        .unwrap_or_else(|_| Err(anyhow::anyhow!("the job crashed (a bug: please report it)")))?;
                    let bytes = std::fs::read(&local).context("the job wrote no output")?;
                    store.put(key, &bytes).map_err(|e| anyhow::anyhow!("{}", e.message))?;
                    store.put(&marker(key), fp.as_bytes()).map_err(|e| anyhow::anyhow!("{}", e.message))?;
                    let _ = std::fs::remove_file(&local);
                    Ok(())
                };
                if let Err(e) = one() {
                    let msg = format!("{e:#}");
                    bar.suspend(|| eprintln!("line {}: {key}: {msg}", job.line));
                    failures.lock().unwrap_or_else(|e| e.into_inner()).push((job.line, msg));
                }
                bar.inc(1);
            });
        }
    });
    bar.finish_and_clear();
    summary(a, jobs.len(), todo.len(), skipped, failures.into_inner().unwrap_or_else(|e| e.into_inner()))
}

#[cfg(not(feature = "serve"))]
fn to_store(_: &Ui, _: &BatchArgs, _: &str, _: &[JobLine], _: &Path) -> Result<()> {
    Err(crate::limits::Usage("--storage needs a build of wakey with the `serve` feature".into()).into())
}

/// `--jobs`, or one a core, and never more than there are jobs (at least 1).
fn worker_count(jobs: Option<usize>, todo: usize) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)).clamp(1, todo.max(1))
}

/// The batch's progress bar over `todo` jobs (hidden with `--quiet`).
fn batch_bar(ui: &Ui, todo: usize) -> ProgressBar {
    let bar = if ui.quiet() { ProgressBar::hidden() } else { ProgressBar::new(todo as u64) };
    bar.set_style(
        ProgressStyle::with_template("{msg:>10} [{bar:30}] {pos}/{len} {elapsed} (eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message("batch");
    bar
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_quotes_commas_and_newlines() {
        let rows = parse_csv("a,b\r\n\"x, y\",\"say \"\"hi\"\"\"\n\n\"two\nlines\",z").unwrap();
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[1], (2, vec!["x, y".to_string(), "say \"hi\"".to_string()]));
        assert_eq!(rows[2], (4, vec!["two\nlines".to_string(), "z".to_string()]));
        assert!(parse_csv("a,\"b").is_err());
        assert_eq!(parse_csv("\u{feff}gif\n").unwrap()[0].1, ["gif"]);
    }

    #[test]
    fn rows_become_animate_command_lines() {
        let csv = "gif,text,output,--color,ping_pong,Size\n\
                   dog.gif,Hello world,out/a.gif,tomato,true,\n\
                   /abs/cat.gif,Bye,b.mp4,,no,80\n";
        let jobs = jobs_from_csv(csv, Path::new("/base")).unwrap();
        assert_eq!(jobs.len(), 2);
        let argv: Vec<String> = jobs[0].argv.iter().map(|a| a.to_string_lossy().into_owned()).collect();
        assert_eq!(
            argv,
            [
                "wakey",
                "animate",
                "--gif",
                "/base/dog.gif",
                "--text",
                "Hello world",
                "--output",
                "/base/out/a.gif",
                "--color",
                "tomato",
                "--ping-pong"
            ]
        );
        assert_eq!(jobs[1].gif, Path::new("/abs/cat.gif"));
        assert!(jobs[1].argv.iter().any(|a| a == "--size") && !jobs[1].argv.iter().any(|a| a == "--ping-pong"));
        assert_eq!(jobs[1].line, 3);
    }

    #[test]
    fn bad_csvs_are_refused_with_the_line() {
        let base = Path::new(".");
        assert!(jobs_from_csv("", base).is_err());
        assert!(jobs_from_csv("text,output\nhi,a.gif\n", base).unwrap_err().to_string().contains("gif"));
        let e = jobs_from_csv("gif,text,output\na.gif,hi,\n", base).unwrap_err().to_string();
        assert!(e.contains("line 2"), "{e}");
        let e = jobs_from_csv("gif,text,output\na.gif,hi,x.gif\nb.gif,yo,x.gif\n", base).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("earlier"), "{e}");
        assert!(jobs_from_csv("gif,output,ping-pong\na.gif,x.gif,maybe\n", base).is_err());
        assert!(jobs_from_csv("gif,output\na.gif,x.gif,extra\n", base).is_err());
        assert!(jobs_from_csv("gif,output,gif\n", base).is_err());
    }
}
