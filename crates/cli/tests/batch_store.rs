//! `wakey batch --shard I/N --storage URL` (docs/scale.md): outputs and resume state in an
//! object store, so that shards on different machines share one run. Against a folder
//! (`file://`, always) and against the S3 server of scripts/services.sh
//! (`WAKEY_TEST_STORAGE_URL`; without it SKIPPED, unless WAKEY_TEST_SHARED=1 makes that a
//! failure).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use wakey_server::store::{Objects, StorageUrl};

const JOBS: usize = 12;

fn wakey() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wakey"))
}

/// `batch: D done, S skipped …` → (D, S).
fn counts(stderr: &str) -> (usize, usize) {
    let line = stderr.lines().find(|l| l.starts_with("batch:")).unwrap_or_else(|| panic!("no summary: {stderr}"));
    let n: Vec<usize> = line.split(|c: char| !c.is_ascii_digit()).filter_map(|w| w.parse().ok()).take(2).collect();
    (n[0], n[1])
}

fn shards_in_a_store(url: &str) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(wakey().args(["sample", "-q", "-o"]).arg(d.join("s.gif")).status().unwrap().success());
    let mut csv = String::from("gif,text,output,size,trim\n");
    for k in 0..JOBS {
        csv.push_str(&format!("s.gif,W{k},out/{k}.gif,32,0..4\n"));
    }
    std::fs::write(d.join("jobs.csv"), &csv).unwrap();
    let store = Objects::open(&StorageUrl::parse(url).unwrap()).unwrap_or_else(|e| panic!("{}", e.message));
    let shard = |i: usize, n: usize| {
        let mut c = wakey();
        c.arg("batch").arg(d.join("jobs.csv")).args(["--jobs", "1", "--shard", &format!("{i}/{n}"), "--storage", url]);
        c
    };
    let mine = |i: usize| (0..JOBS).filter(|k| k % 4 == i).count();

    // Shard 1 alone, killed once it has finished a job; run again, it does only the rest.
    let mut run = shard(1, 4).stderr(Stdio::null()).spawn().unwrap();
    let t0 = Instant::now();
    while store.get(".wakey-done/out/1.gif").unwrap().is_none() {
        assert!(t0.elapsed() < Duration::from_secs(120), "shard 1 finished nothing");
        std::thread::sleep(Duration::from_millis(20));
    }
    run.kill().unwrap();
    run.wait().unwrap();
    let out = shard(1, 4).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let (redone, skipped) = counts(&err);
    assert_eq!(redone + skipped, mine(1), "{err}");
    // Nothing on stdout: the outputs went to the store, not to the temporary paths they were
    // rendered at.
    assert!(out.stdout.is_empty(), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(skipped >= 1, "what the killed shard finished is not done again: {err}");

    // All four at once, as four machines would run them: shard 1 finds its jobs done.
    let runs: Vec<_> = (0..4).map(|i| shard(i, 4).stderr(Stdio::piped()).spawn().unwrap()).collect();
    let mut done = skipped + redone;
    for (i, run) in runs.into_iter().enumerate() {
        let out = run.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "shard {i}: {err}");
        let (d_i, s_i) = counts(&err);
        if i == 1 {
            assert_eq!((d_i, s_i), (0, mine(1)), "{err}");
        } else {
            assert_eq!((d_i, s_i), (mine(i), 0), "{err}");
        }
        done += d_i;
    }
    assert_eq!(done, JOBS, "each job done once, besides the one the kill cut short");
    for k in 0..JOBS {
        let gif = store.get(&format!("out/{k}.gif")).unwrap().unwrap_or_else(|| panic!("out/{k}.gif is missing"));
        let frames = wakey::motion::decode_gif(&gif, &Default::default()).unwrap().frames.len();
        assert_eq!(frames, 4, "out/{k}.gif is whole");
    }
    assert!(!d.join("out").exists(), "nothing is written beside the CSV");
    // Another shard count, or the whole CSV, finds everything done.
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).args(["--shard", "0/2", "--storage", url]).output().unwrap();
    assert_eq!(counts(&String::from_utf8_lossy(&out.stderr)), (0, JOBS / 2));
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).args(["--storage", url]).output().unwrap();
    assert_eq!(counts(&String::from_utf8_lossy(&out.stderr)), (0, JOBS));
    // A changed row runs again.
    std::fs::write(d.join("jobs.csv"), csv.replace("W3,", "Changed,")).unwrap();
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).args(["--storage", url]).output().unwrap();
    assert_eq!(counts(&String::from_utf8_lossy(&out.stderr)), (1, JOBS - 1));
}

#[test]
fn shards_share_a_folder_store_and_a_killed_shard_resumes() {
    let store = tempfile::tempdir().unwrap();
    shards_in_a_store(&format!("file://{}", store.path().join("run").display()));
}

#[test]
fn shards_share_an_s3_store_and_a_killed_shard_resumes() {
    let Ok(base) = std::env::var("WAKEY_TEST_STORAGE_URL") else {
        if std::env::var_os("WAKEY_TEST_SHARED").is_some_and(|v| v == "1") {
            panic!("WAKEY_TEST_SHARED=1, but WAKEY_TEST_STORAGE_URL is not set: run `eval \"$(scripts/services.sh start)\"`");
        }
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "\n*** SKIPPED shards_share_an_s3_store_and_a_killed_shard_resumes: WAKEY_TEST_STORAGE_URL is not set.\n"
        );
        return;
    };
    let t = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_micros();
    shards_in_a_store(&format!("{}/batch-{}-{t}", base.trim_end_matches('/'), std::process::id()));
}

#[test]
fn outputs_outside_the_csv_folder_are_refused_with_storage() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert!(wakey().args(["sample", "-q", "-o"]).arg(d.join("s.gif")).status().unwrap().success());
    std::fs::write(d.join("jobs.csv"), "gif,text,output\ns.gif,Hi,/tmp/elsewhere.gif\n").unwrap();
    let url = format!("file://{}", d.join("store").display());
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).args(["--storage", &url]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("relative path"), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!Path::new("/tmp/elsewhere.gif").exists());
}
