// Records the git commit of the build for the manifest ("git commit when known").
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    let s = String::from_utf8_lossy(&out.stdout).trim().to_string();
    (out.status.success() && !s.is_empty()).then_some(s)
}

fn main() {
    // Rerun when HEAD moves. Ask git where HEAD and the branch refs live: in a worktree `.git`
    // is a file, and watching a path that does not exist makes every build stale.
    match (
        git(&["rev-parse", "--git-path", "HEAD"]),
        git(&["rev-parse", "--git-common-dir"]),
    ) {
        (Some(head), Some(common)) => {
            println!("cargo:rerun-if-changed={head}");
            println!("cargo:rerun-if-changed={common}/refs/heads");
        }
        _ => println!("cargo:rerun-if-changed=build.rs"),
    }
    if let Some(commit) = git(&["rev-parse", "HEAD"]) {
        println!("cargo:rustc-env=GYROMC_GIT_COMMIT={commit}");
    }
}
