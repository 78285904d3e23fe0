//! Ctrl-C (SIGINT) and SIGTERM handling: no partial output file, ever.
//!
//! Outputs are written to a temporary file and renamed into place
//! ([`crate::output::write_atomically`]), so a killed process leaves the previous output or the
//! complete new one. What a plain kill would leave behind is the temporary file itself; the
//! handler installed here removes the temporary files still being written before it exits
//! with status 130.
//!
//! A signal that arrives just after the output was renamed into place still exits with 130;
//! the output is then the complete new one.
//!
//! `quadfit fair` asks for a *graceful* stop ([`set_graceful`]): the first signal only sets a
//! flag, the run stops after the current step, writes the last good state (output, log) and
//! exits with status 130; a second signal exits at once as above.
//!
//! The handler runs on its own thread (signal-hook's iterator), so it may lock a mutex and
//! touch the file system. Elsewhere than Unix nothing is installed and the default handling
//! applies (the rename still keeps the output whole).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// Exit status after an interruption (128 + SIGINT, the shell convention).
pub const EXIT_INTERRUPTED: u8 = 130;

static SIGNALS: AtomicUsize = AtomicUsize::new(0);
static GRACEFUL: AtomicBool = AtomicBool::new(false);
static TEMP_FILES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Installs the handler (once, at start-up). Failure to install is not an error: the default
/// handling still never leaves a partial output, only possibly a temporary file.
pub fn install() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
            let _ = std::thread::Builder::new()
                .name("signals".into())
                .spawn(move || {
                    for _ in signals.forever() {
                        on_signal();
                    }
                });
        }
    }
}

fn on_signal() {
    let count = SIGNALS.fetch_add(1, Ordering::SeqCst) + 1;
    if GRACEFUL.load(Ordering::SeqCst) && count == 1 {
        eprintln!("interrupted: stopping after the current step (interrupt again to abort)");
        return;
    }
    remove_temp_files();
    eprintln!("error: interrupted; outputs not yet complete were discarded");
    std::process::exit(i32::from(EXIT_INTERRUPTED));
}

fn remove_temp_files() {
    let files = TEMP_FILES.lock().unwrap_or_else(|e| e.into_inner());
    for f in files.iter() {
        let _ = std::fs::remove_file(f);
    }
}

/// From now on the first signal only requests a stop ([`requested`]).
pub fn set_graceful() {
    GRACEFUL.store(true, Ordering::SeqCst);
}

/// Whether a stop was requested.
pub fn requested() -> bool {
    SIGNALS.load(Ordering::SeqCst) > 0
}

/// Registers a temporary file for removal by the handler until the guard is dropped.
pub fn track_temp_file(path: &Path) -> TempFileGuard {
    let mut files = TEMP_FILES.lock().unwrap_or_else(|e| e.into_inner());
    files.push(path.to_path_buf());
    TempFileGuard {
        path: path.to_path_buf(),
    }
}

/// Unregisters its temporary file when dropped (see [`track_temp_file`]).
#[derive(Debug)]
pub struct TempFileGuard {
    path: PathBuf,
}

impl Drop for TempFileGuard {
    fn drop(&mut self) {
        let mut files = TEMP_FILES.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = files.iter().position(|f| *f == self.path) {
            files.swap_remove(i);
        }
    }
}
