//! One writer per run directory: an exclusive advisory lock (`flock` on Unix, through
//! `std::fs::File::try_lock`) on `<dir>/.activeforce.lock`, held for as long as the
//! [`RunLock`] lives. The operating system releases it when the process ends, however it
//! ends, so a killed run never leaves a stale lock; the file's text (pid and start time)
//! only names the holder in the error a second writer gets. Readers take no lock.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::error::{Error, Result};

/// The lock file's name inside a run directory.
pub const LOCK_FILE: &str = ".activeforce.lock";

/// The exclusive lock on a run directory; dropping it releases the lock.
#[derive(Debug)]
pub struct RunLock {
    _file: File,
    dir: PathBuf,
}

impl RunLock {
    /// Creates `dir` if needed and takes its lock, or fails at once with
    /// [`Error::InUse`] naming the holder when another process (or another `RunLock`)
    /// has it.
    pub fn acquire(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| Error::io(&path, e))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut text = String::new();
                // The holder may be between taking the lock and writing its line.
                let _ = file.read_to_string(&mut text);
                let holder = text.lines().next().filter(|l| !l.is_empty()).unwrap_or("another process").to_string();
                return Err(Error::InUse { dir: dir.to_path_buf(), holder });
            }
            Err(TryLockError::Error(e)) => return Err(Error::io(&path, e)),
        }
        let started = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
        let line = format!("pid {} (started at unix time {started})\n", std::process::id());
        file.set_len(0)
            .and_then(|()| file.seek(SeekFrom::Start(0)))
            .and_then(|_| file.write_all(line.as_bytes()))
            .and_then(|()| file.flush())
            .map_err(|e| Error::io(&path, e))?;
        Ok(Self { _file: file, dir: dir.to_path_buf() })
    }

    /// The locked directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lock tests run one at a time: a child spawned by one test inherits, between
    /// fork and exec, the descriptors the other has open, and so briefly its lock.
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

    #[test]
    fn a_second_writer_is_refused_until_the_first_lets_go() {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let first = RunLock::acquire(&dir).unwrap();
        let e = RunLock::acquire(&dir).unwrap_err().to_string();
        let pid = format!("pid {}", std::process::id());
        assert!(e.starts_with(&format!("{} is in use by {pid} (started at unix time", dir.display())), "{e}");
        assert!(e.ends_with("; wait for it or choose another --out"), "{e}");
        drop(first);
        let again = RunLock::acquire(&dir).unwrap();
        assert_eq!(again.dir(), dir);
    }

    /// Not a test: the child process of the test below, which holds the lock until killed.
    #[test]
    #[ignore = "run by a_killed_writer_leaves_no_lock_behind as its child process"]
    fn hold_the_lock_when_asked() {
        let dir = std::env::var("ACTIVEFORCE_TEST_HOLD_LOCK").expect("run by the test below");
        let _lock = RunLock::acquire(Path::new(&dir)).unwrap();
        println!("holding");
        std::thread::sleep(std::time::Duration::from_secs(120));
    }

    #[test]
    fn a_killed_writer_leaves_no_lock_behind() {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "lock::tests::hold_the_lock_when_asked", "--ignored", "--test-threads=1"])
            .env("ACTIVEFORCE_TEST_HOLD_LOCK", &dir)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let held_by_child = format!("pid {}", child.id());
        // Wait by reading the lock file, never by taking the lock: a parent holding it
        // even briefly would make the child's own acquire fail.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        while !std::fs::read_to_string(dir.join(LOCK_FILE)).is_ok_and(|t| t.starts_with(&held_by_child)) {
            assert!(std::time::Instant::now() < deadline, "the child never took the lock");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let refused = RunLock::acquire(&dir).unwrap_err().to_string();
        assert!(refused.contains(&held_by_child), "{refused}");
        child.kill().unwrap(); // SIGKILL on Unix: no destructor runs
        child.wait().unwrap();
        assert!(dir.join(LOCK_FILE).exists(), "the lock file stays; only the lock goes");
        RunLock::acquire(&dir).expect("the kernel released the dead writer's lock");
    }
}
