//! Ctrl-C (SIGINT) and SIGTERM during a closed loop: the first asks the run to stop at the next
//! step, the second exits at once.
//!
//! Consumes: the process's SIGINT and SIGTERM while an [`Interrupt`] is alive. Produces: a flag
//! the run's observer reads ([`Interrupt::requested`]); a second signal ends the process with
//! exit code 130 without waiting. Dropping the [`Interrupt`] restores the previous handling.

use std::io;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use signal_hook::SigId;
use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::flag;

/// The exit code of an interrupted run, and of the immediate exit on a second signal
/// (128 + SIGINT, what shells report for Ctrl-C).
pub(super) const INTERRUPTED_EXIT: i32 = 130;

/// SIGINT and SIGTERM handlers installed for the lifetime of the value.
pub(super) struct Interrupt {
    flag: Arc<AtomicBool>,
    ids: Vec<SigId>,
}

impl Interrupt {
    /// Installs the handlers: per signal, first "exit at once if the flag is already set",
    /// then "set the flag" (signal-hook runs actions in registration order).
    pub(super) fn install() -> io::Result<Self> {
        let flag = Arc::new(AtomicBool::new(false));
        let mut ids = Vec::with_capacity(4);
        for sig in [SIGINT, SIGTERM] {
            ids.push(flag::register_conditional_shutdown(
                sig,
                INTERRUPTED_EXIT,
                Arc::clone(&flag),
            )?);
            ids.push(flag::register(sig, Arc::clone(&flag))?);
        }
        Ok(Self { flag, ids })
    }

    /// Whether a signal arrived.
    pub(super) fn requested(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }
}

impl Drop for Interrupt {
    fn drop(&mut self) {
        for id in self.ids.drain(..) {
            signal_hook::low_level::unregister(id);
        }
    }
}
