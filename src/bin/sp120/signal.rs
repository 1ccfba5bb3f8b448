//! Ctrl-C and SIGTERM: one process-wide stop flag that the closed loop checks once per cycle,
//! so a signal ends a run normally (`stopped_early`) and its recording is flushed and closed.

use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

static STOP: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();

/// The stop flag, with the handler for SIGINT, SIGTERM (and SIGHUP) installed on first use.
pub fn stop_flag() -> anyhow::Result<&'static AtomicBool> {
    let installed = INSTALLED.get_or_init(|| {
        ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::SeqCst))
            .map_err(|e| e.to_string())
    });
    match installed {
        Ok(()) => Ok(&STOP),
        Err(e) => anyhow::bail!("cannot install the Ctrl-C/SIGTERM handler: {e}"),
    }
}

/// Blocks until the next Ctrl-C or SIGTERM (the flag is cleared first).
pub fn wait_for_stop(flag: &AtomicBool) {
    use std::sync::atomic::Ordering;
    flag.store(false, Ordering::SeqCst);
    while !flag.load(Ordering::SeqCst) {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}
