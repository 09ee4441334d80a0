//! Records the commit the command line is built from, for its reports' provenance: sets
//! `FUZZY_SWARM_GIT_COMMIT` to `git rev-parse HEAD`, with `-dirty` where tracked files differ
//! from it. Where the sources are not a git checkout (or git is missing) it sets nothing, and
//! reports leave `git_commit` out.

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let Some(commit) = git(&["rev-parse", "HEAD"]) else {
        return;
    };
    // Run again when the sources the binary is built from change (so `-dirty` follows them),
    // when HEAD moves (a checkout, a commit on the branch) or the index changes (`git add`, a
    // commit); a path that does not exist would run it every time.
    for sources in ["src", "Cargo.toml", "../src", "../Cargo.toml"] {
        println!("cargo:rerun-if-changed={sources}");
    }
    let mut watched = vec!["HEAD".to_string(), "index".into(), "packed-refs".into()];
    watched.extend(git(&["symbolic-ref", "-q", "HEAD"]));
    for name in watched {
        if let Some(path) = git(&["rev-parse", "--git-path", &name])
            && Path::new(&path).exists()
        {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    // Plumbing that compares without rewriting the index (which would start the build
    // script again next time).
    let clean = Command::new("git")
        .args(["diff-index", "--quiet", "HEAD", "--"])
        .status()
        .is_ok_and(|s| s.success());
    let suffix = if clean { "" } else { "-dirty" };
    println!("cargo:rustc-env=FUZZY_SWARM_GIT_COMMIT={commit}{suffix}");
}
