//! `wakey batch` and the output options of `animate`/`render`, run as a user would.

use std::path::Path;

use assert_cmd::Command;

fn wakey() -> Command {
    Command::cargo_bin("wakey").unwrap()
}

fn frames_of(path: &Path) -> usize {
    wakey::motion::decode_gif(&std::fs::read(path).unwrap(), &Default::default()).unwrap().frames.len()
}

fn mtime(p: &Path) -> std::time::SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn batch_runs_jobs_reports_failures_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    wakey().args(["sample", "-q", "-o"]).arg(d.join("s.gif")).assert().success();
    std::fs::create_dir(d.join("out")).unwrap();
    let csv = "gif,text,output,color,ping-pong,size,trim\n\
               s.gif,Hi,out/hi.gif,tomato,true,48,\n\
               s.gif,\"Yo, you\",out/yo.apng,,,40,0..6\n\
               missing.gif,Nope,out/nope.gif,,,48,\n\
               s.gif,Bad,out/bad.gif,notacolour,,48,\n";
    std::fs::write(d.join("jobs.csv"), csv).unwrap();
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).args(["--jobs", "2"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "two jobs fail: {err}");
    assert!(err.contains("2 done, 0 skipped") && err.contains("2 failed"), "{err}");
    assert!(err.contains("line 4") && err.contains("missing.gif"), "{err}");
    assert!(err.contains("lines 4, 5"), "{err}");
    // Ping-pong over 24 frames: 24 + 22.
    assert_eq!(frames_of(&d.join("out/hi.gif")), 46);
    assert!(d.join("out/yo.apng").exists());
    assert!(!d.join("out/nope.gif").exists());

    // Fix one row and run again: only the failed rows run; the done ones are skipped.
    let before = mtime(&d.join("out/hi.gif"));
    std::fs::write(d.join("jobs.csv"), csv.replace("notacolour", "navy")).unwrap();
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("1 done, 2 skipped") && err.contains("1 failed"), "{err}");
    assert_eq!(mtime(&d.join("out/hi.gif")), before, "a finished job is not redone");
    assert!(d.join("out/bad.gif").exists());

    // An output removed (or a row changed) runs again; --force runs everything.
    std::fs::remove_file(d.join("out/yo.apng")).unwrap();
    let csv2 = "gif,text,output,size\ns.gif,Hi,out/hi.gif,48\ns.gif,Yo,out/yo.apng,40\n";
    std::fs::write(d.join("jobs.csv"), csv2).unwrap();
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("2 done, 0 skipped"), "the first row changed (no more ping-pong): {err}");
    assert_eq!(frames_of(&d.join("out/hi.gif")), 24);
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).arg("--force").output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("2 done, 0 skipped"));
}

#[test]
fn batch_shards_run_each_job_once_and_a_killed_shard_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    wakey().args(["sample", "-q", "-o"]).arg(d.join("s.gif")).assert().success();
    let mut csv = String::from("gif,text,output,size,trim\n");
    for k in 0..10 {
        csv.push_str(&format!("s.gif,W{k},out/{k}.gif,32,0..4\n"));
    }
    std::fs::write(d.join("jobs.csv"), &csv).unwrap();
    std::fs::create_dir(d.join("out")).unwrap();
    let shard = |i: usize, n: usize| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_wakey"));
        c.arg("batch").arg(d.join("jobs.csv")).args(["--jobs", "1", "--shard", &format!("{i}/{n}")]);
        c
    };
    // Four shards at once, as four workers would run them: rows k with k % 4 == i.
    let runs: Vec<_> = (0..4).map(|i| shard(i, 4).stderr(std::process::Stdio::piped()).spawn().unwrap()).collect();
    for (i, run) in runs.into_iter().enumerate() {
        let out = run.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "shard {i}: {err}");
        let mine = (0..10).filter(|k| k % 4 == i).count();
        assert!(err.contains(&format!("{mine} done, 0 skipped")), "{err}");
        assert!(err.contains(&format!("0 failed, of shard {i}/4's {mine} jobs")), "{err}");
        let state = std::fs::read_to_string(d.join(format!(".jobs.csv.wakey-done.{i}-of-4"))).unwrap();
        assert_eq!(state.lines().count(), mine, "shard {i} records its own jobs only");
    }
    for k in 0..10 {
        assert_eq!(frames_of(&d.join(format!("out/{k}.gif"))), 4, "row {k} written once, whole");
    }
    // Kill a shard while it runs, then run it again: what it finished is skipped, the rest runs.
    std::fs::remove_file(d.join(".jobs.csv.wakey-done.1-of-4")).unwrap();
    for k in [1, 5, 9] {
        std::fs::remove_file(d.join(format!("out/{k}.gif"))).unwrap();
    }
    let mut run = shard(1, 4).stderr(std::process::Stdio::null()).spawn().unwrap();
    let state = d.join(".jobs.csv.wakey-done.1-of-4");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&state).map_or(true, |s| s.is_empty()) && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    run.kill().unwrap();
    run.wait().unwrap();
    let out = shard(1, 4).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let summary = err.lines().find(|l| l.starts_with("batch:")).unwrap_or_default();
    let counts: Vec<usize> =
        summary.split(|c: char| !c.is_ascii_digit()).filter_map(|w| w.parse().ok()).take(2).collect();
    assert_eq!(counts[0] + counts[1], 3, "done + skipped is the shard's 3 jobs: {err}");
    assert!(counts[1] >= 1, "the job finished before the kill is not redone: {err}");
    for k in 0..10 {
        assert_eq!(frames_of(&d.join(format!("out/{k}.gif"))), 4, "row {k} after the re-run");
    }
    // A later run over the whole CSV, or with another shard count, finds everything done.
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).args(["--shard", "0/2"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("0 done, 5 skipped"));
    let out = wakey().arg("batch").arg(d.join("jobs.csv")).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("0 done, 10 skipped"));
    // A bad shard is a usage error, before anything runs.
    for bad in ["4/4", "1", "a/2", "0/0"] {
        let out = wakey().arg("batch").arg(d.join("jobs.csv")).args(["--shard", bad]).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "--shard {bad}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("expected I/N"), "--shard {bad}");
    }
}

#[test]
fn batch_refuses_a_malformed_csv_before_running_anything() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("j.csv"), "text,output\nHi,a.gif\n").unwrap();
    let out = wakey().arg("batch").arg(dir.path().join("j.csv")).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no 'gif' column"));
}

#[test]
fn output_options_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    wakey().args(["sample", "-q", "-o"]).arg(d.join("s.gif")).assert().success();
    wakey()
        .args(["animate", "-q", "--size", "48", "--text", "Hi", "--gif"])
        .arg(d.join("s.gif"))
        .arg("-o")
        .arg(d.join("p.json"))
        .assert()
        .success();
    // --format overrides the extension; timing and composition apply.
    wakey()
        .args(["render", "-q", "--format", "gif", "--trim", "2..8", "--compose", "left", "--gif"])
        .arg(d.join("s.gif"))
        .arg(d.join("p.json"))
        .arg("-o")
        .arg(d.join("x.bin"))
        .assert()
        .success();
    assert_eq!(frames_of(&d.join("x.bin")), 6);
    // Clear errors for options that do not fit.
    let err = |args: &[&str]| {
        let out = wakey().args(["render", "-q"]).arg(d.join("p.json")).args(args).output().unwrap();
        // Options that do not fit the format: a usage error (2) naming the flag, never a crash.
        let text = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {text}");
        let flag = args.iter().find(|a| a.starts_with("--")).unwrap();
        assert!(text.contains(flag), "{args:?}: {text}");
        text
    };
    assert!(err(&["-o", "/tmp/never.svg", "--compose", "left"]).contains("raster"));
    assert!(err(&["-o", "/tmp/never.gif", "--compose", "left"]).contains("--gif"));
    assert!(err(&["-o", "/tmp/never.gif", "--quality", "50"]).contains("WebP"));
    assert!(err(&["-o", "/tmp/never.gif", "--trim", "9..3"]).contains("start before its end"));
    assert!(err(&["-o", "/tmp/never.gif", "--speed", "0"]).contains("speed"));
    assert!(err(&["-o", "/tmp/never.gif", "--matte", "nope"]).contains("nope"));
    assert!(err(&["-o", "/tmp/never.gif", "--crf", "20"]).contains("MP4"));
    assert!(err(&["-o", "/tmp/never.gif", "--interpolate"]).contains("vector"));
    assert!(err(&["-o", "/tmp/never.tgs", "--quality", "50", "--preset", "telegram"]).contains("preset"));
    // Without ffmpeg on the PATH, video output says how to install it.
    let out = wakey()
        .env("WAKEY_FFMPEG", "/nonexistent/ffmpeg")
        .args(["render", "-q"])
        .arg(d.join("p.json"))
        .arg("-o")
        .arg(d.join("v.mp4"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("apt install ffmpeg"));
}

/// An output that is a device or a pipe (`-o /dev/null`, a FIFO) is written into, not
/// replaced by a renamed file: as root, replacing /dev/null breaks every program after.
/// Checked on a FIFO of the test's own, so that a failure cannot touch /dev/null.
#[cfg(unix)]
#[test]
fn an_output_that_is_a_pipe_is_written_into_not_replaced() {
    use std::io::Read;
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("out.gif");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success(), "mkfifo");
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            std::fs::File::open(fifo).unwrap().read_to_end(&mut bytes).unwrap();
            bytes
        })
    };
    wakey().args(["-q", "sample", "-o"]).arg(&fifo).assert().success();
    // Checked before waiting for the reader, which a replaced FIFO would leave blocked.
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "still a FIFO");
    let bytes = reader.join().unwrap();
    assert!(bytes.starts_with(b"GIF89a") && bytes.len() > 10_000, "the reader got the GIF ({} bytes)", bytes.len());
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 1, "no temporary file left: {left:?}");
}
