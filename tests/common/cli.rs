//! The harness of the tests that run the built `revolve` binary (`tests/cli.rs`, `tests/robustness.rs`,
//! `tests/sheets.rs`, `tests/tolerance.rs`), as ripgrep's `tests/util.rs` is: a fresh temporary directory per
//! test, runs of the binary in it, and assertions on what a run did.

use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The built binary.
pub const BIN: &str = env!("CARGO_BIN_EXE_revolve");

/// A profile from the repository's gallery.
pub fn gallery(name: &str) -> String {
    format!("{}/profiles/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// A fresh, empty directory under the system's temporary directory, removed on drop.
pub struct Dir {
    root: PathBuf,
}

impl Dir {
    /// A directory unique to this test crate, process, test name and call.
    pub fn new(name: &str) -> Dir {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let root = std::env::temp_dir().join(format!(
            "revolve-{}-{}-{name}-{n}",
            env!("CARGO_CRATE_NAME"),
            std::process::id()
        ));
        let _ = fs::remove_dir_all(&root);
        fs::create_dir_all(&root).expect("create the test directory");
        Dir { root }
    }

    /// The directory itself.
    pub fn root(&self) -> &Path {
        &self.root
    }

    pub fn path(&self, rel: &str) -> PathBuf {
        self.root.join(rel)
    }

    pub fn write(&self, rel: &str, contents: impl AsRef<[u8]>) {
        fs::write(self.path(rel), contents).expect("write a fixture");
    }

    pub fn read(&self, rel: &str) -> Vec<u8> {
        fs::read(self.path(rel)).unwrap_or_else(|e| panic!("read {rel}: {e}"))
    }

    /// The permission bits of `rel`.
    pub fn mode(&self, rel: &str) -> u32 {
        fs::metadata(self.path(rel))
            .unwrap_or_else(|e| panic!("stat {rel}: {e}"))
            .permissions()
            .mode()
            & 0o7777
    }

    pub fn chmod(&self, rel: &str, mode: u32) {
        fs::set_permissions(self.path(rel), fs::Permissions::from_mode(mode)).expect("chmod");
    }

    /// The names in the directory (hidden ones included), sorted.
    pub fn listing(&self) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(&self.root)
            .expect("list the test directory")
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// The revolve temporaries (`.rv-…`) in the directory.
    pub fn temporaries(&self) -> Vec<String> {
        self.listing()
            .into_iter()
            .filter(|n| n.starts_with(".rv-"))
            .collect()
    }

    pub fn assert_no_temporaries(&self, what: &str) {
        let t = self.temporaries();
        assert!(t.is_empty(), "{what}: temporaries left behind: {t:?}");
    }

    /// `revolve ARGS` with this directory as the working directory, not yet started.
    pub fn command(&self, args: &[&str]) -> Command {
        let mut c = Command::new(BIN);
        c.args(args).current_dir(&self.root);
        c
    }

    /// Runs `revolve ARGS` with this directory as the working directory.
    pub fn run(&self, args: &[&str]) -> Run {
        let out = self.command(args).output().expect("run the revolve binary");
        Run::new(args, out)
    }

    /// Runs `revolve ARGS`, killing it and failing the test if it has not ended within `limit`.
    pub fn run_within(&self, args: &[&str], limit: Duration) -> Run {
        let mut child = self
            .command(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn the revolve binary");
        let start = Instant::now();
        while child.try_wait().expect("poll the child").is_none() {
            if start.elapsed() > limit {
                let _ = child.kill();
                let _ = child.wait();
                panic!("revolve {args:?} still running after {limit:?}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Run::new(args, child.wait_with_output().expect("collect the output"))
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.root);
    }
}

/// What one run of the binary did.
pub struct Run {
    pub args: Vec<String>,
    /// The exit code; `None` if a signal ended the run.
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    /// The run of `revolve ARGS` that gave `out`.
    pub fn new(args: &[&str], out: Output) -> Run {
        Run {
            args: args.iter().map(|a| a.to_string()).collect(),
            code: out.status.code(),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }

    /// Asserts success with nothing on stderr.
    pub fn ok(&self) -> &Run {
        assert_eq!(
            self.code,
            Some(0),
            "revolve {:?} failed:\nstdout: {}\nstderr: {}",
            self.args,
            self.stdout,
            self.stderr
        );
        assert_eq!(self.stderr, "", "revolve {:?} wrote to stderr", self.args);
        self
    }

    /// Asserts a clean failure with exit code 1: see [`Run::fails_with`].
    pub fn fails(&self, needles: &[&str]) -> &Run {
        self.fails_with(1, needles)
    }

    /// Asserts a clean failure: exit code `code` (so not a panic's 101, an abort's 134 or a signal), no
    /// panic message, nothing on stdout, and an `error:` message on stderr containing every one of `needles`.
    pub fn fails_with(&self, code: i32, needles: &[&str]) -> &Run {
        assert_eq!(
            self.code,
            Some(code),
            "revolve {:?}: expected exit code {code} (None is a signal, 101 a panic):\nstdout: {}\nstderr: {}",
            self.args,
            self.stdout,
            self.stderr
        );
        assert!(
            !self.stderr.contains("panicked"),
            "revolve {:?}: {}",
            self.args,
            self.stderr
        );
        assert_eq!(
            self.stdout, "",
            "revolve {:?} printed on failure",
            self.args
        );
        assert!(
            self.stderr.starts_with("error: "),
            "revolve {:?}: {}",
            self.args,
            self.stderr
        );
        for needle in needles {
            assert!(
                self.stderr.contains(needle),
                "revolve {:?}: stderr does not name {needle:?}:\n{}",
                self.args,
                self.stderr
            );
        }
        self
    }

    /// The one line on stdout (a run's summary), asserting there is exactly one.
    pub fn line(&self) -> &str {
        let lines: Vec<&str> = self.stdout.lines().collect();
        assert_eq!(
            lines.len(),
            1,
            "revolve {:?}: one summary line: {:?}",
            self.args,
            self.stdout
        );
        lines[0]
    }

    /// The `(vertices, triangles)` of the one summary line on stdout.
    pub fn counts(&self) -> (usize, usize) {
        let line = self.line();
        (
            number_before(line, " vertices,") as usize,
            number_before(line, " triangles") as usize,
        )
    }
}

/// The number just before `word` in `line`.
pub fn number_before(line: &str, word: &str) -> u64 {
    let at = line
        .find(word)
        .unwrap_or_else(|| panic!("{word:?} in {line:?}"));
    let head = line[..at].trim_end();
    head[head
        .rfind(|c: char| !c.is_ascii_digit())
        .map_or(0, |i| i + 1)..]
        .parse()
        .unwrap_or_else(|_| panic!("a number before {word:?} in {line:?}"))
}
