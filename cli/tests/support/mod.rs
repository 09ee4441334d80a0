//! Helpers shared by the tests that drive the `fuzzy-swarm` binary as a child process.
#![allow(dead_code)] // each test file uses some of them

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

/// A child process that is killed when the guard is dropped, so a failed assertion (a
/// panic) never leaves a run going behind the test.
pub struct Killed(Option<Child>);

impl Killed {
    /// Guards `child`.
    pub fn new(child: Child) -> Self {
        Self(Some(child))
    }

    /// The child's process id.
    pub fn id(&self) -> u32 {
        self.0.as_ref().expect("the child is still guarded").id()
    }

    /// Whether the child has ended (`Some(status)`), without waiting.
    pub fn ended(&mut self) -> Option<std::process::ExitStatus> {
        self.0.as_mut().expect("the child is still guarded").try_wait().unwrap()
    }

    /// Sends SIGINT (what Ctrl-C sends) to the child.
    pub fn interrupt(&self) {
        let status = std::process::Command::new("kill")
            .args(["-INT", &self.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success(), "kill -INT failed");
    }

    /// Waits for the child to end and collects its output; panics (killing it) when it has
    /// not ended within `limit`.
    pub fn output_within(mut self, limit: Duration) -> Output {
        let deadline = Instant::now() + limit;
        while self.ended().is_none() {
            assert!(Instant::now() < deadline, "the child did not end within {limit:?}");
            std::thread::sleep(Duration::from_millis(20));
        }
        self.0.take().unwrap().wait_with_output().unwrap()
    }
}

impl Drop for Killed {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// The repository's root, where `scenes/`, `sweeps/` and `tests/` are: the command line's
/// tests run from `cli/`, its users from the root.
pub fn repo_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("cli/ is inside the repository")
}

/// `path` (relative to the repository's root) as the tests can open it.
pub fn repo(path: impl AsRef<Path>) -> PathBuf {
    repo_root().join(path)
}

/// The `fuzzy-swarm` binary, run from the repository's root (so `scenes/...` arguments and the
/// paths in its messages are those a user types there).
pub fn fuzzy_swarm() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_fuzzy-swarm"));
    command.current_dir(repo_root());
    command
}
