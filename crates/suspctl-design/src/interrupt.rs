//! A caller's interrupt check for long work (a Python caller's signals,
//! a tool's cancel button): installed on the calling thread for the length
//! of a call ([`Interrupt::during`]) and asked at the checkpoints of the
//! work that thread does, so the work stops within a piece's time.

use crate::{DesignError, Result};
use std::cell::RefCell;
use std::sync::Arc;

/// A check: `true` asks the work to stop.
type Check = Arc<dyn Fn() -> bool + Send + Sync>;

thread_local! {
    /// The check installed on this thread, and whether it has asked to stop (it stays stopped).
    static CURRENT: RefCell<Option<(Check, bool)>> = const { RefCell::new(None) };
}

/// `Err(DesignError::Interrupted)` if the interrupt installed on this thread
/// asks to stop, or has asked before during this call; `Ok` without one.
/// Long loops call it between pieces of work.
pub(crate) fn checkpoint() -> Result<()> {
    let Some((check, stopped)) = CURRENT.with(|c| c.borrow().clone()) else {
        return Ok(());
    };
    // Asked outside the borrow: the check may run the caller's code.
    if stopped || check() {
        CURRENT.with(|c| {
            if let Some(cur) = c.borrow_mut().as_mut() {
                cur.1 = true;
            }
        });
        return Err(DesignError::Interrupted);
    }
    Ok(())
}

/// Puts back the interrupt a call found installed, also when the call panics.
struct Restore(Option<(Check, bool)>);

impl Drop for Restore {
    fn drop(&mut self) {
        let previous = self.0.take();
        CURRENT.with(|c| *c.borrow_mut() = previous);
    }
}

/// The caller's check: `true` stops the work with [`DesignError::Interrupted`].
///
/// Long work (the mpQP search, merging, the search tree, verification)
/// asks it between pieces, on the thread that called it (worker threads do
/// not ask), within [`Interrupt::during`]; the check itself decides how
/// often it looks (a signal check may throttle by time). The default never
/// stops. Two interrupts compare equal: a check does not change what is computed.
#[derive(Clone, Default)]
pub struct Interrupt(Option<Arc<dyn Fn() -> bool + Send + Sync>>);

impl Interrupt {
    /// An interrupt asking `check`.
    pub fn new(check: impl Fn() -> bool + Send + Sync + 'static) -> Self {
        Self(Some(Arc::new(check)))
    }

    /// Runs `work` on this thread with this interrupt asked at its
    /// checkpoints; the interrupt installed before is put back after.
    pub fn during<T>(&self, work: impl FnOnce() -> T) -> T {
        let mine = self.0.clone().map(|c| (c, false));
        let _restore = Restore(CURRENT.with(|c| c.replace(mine)));
        work()
    }
}

impl std::fmt::Debug for Interrupt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.is_some() {
            "Interrupt(checked)"
        } else {
            "Interrupt(never)"
        })
    }
}

impl PartialEq for Interrupt {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn an_interrupt_stops_the_work_of_its_thread_when_its_check_says_so_and_stays_stopped() {
        assert!(checkpoint().is_ok());
        let asked = Arc::new(AtomicUsize::new(0));
        let count = asked.clone();
        let third = Interrupt::new(move || count.fetch_add(1, Ordering::Relaxed) == 2);
        let seen = third.during(|| {
            let outer: Vec<bool> = (0..4).map(|_| checkpoint().is_ok()).collect();
            // Another thread's work is not asked.
            let other = std::thread::spawn(checkpoint).join().map(|r| r.is_ok());
            (outer, other.ok())
        });
        assert_eq!(seen, (vec![true, true, false, false], Some(true)));
        assert_eq!(asked.load(Ordering::Relaxed), 3, "no check once stopped");
        // Put back after the call: none installed again.
        assert!(checkpoint().is_ok());
        // A nested call's interrupt is its own; the outer one is back after it.
        let never = Interrupt::new(|| false);
        let always = Interrupt::new(|| true);
        never.during(|| {
            assert_eq!(always.during(checkpoint), Err(DesignError::Interrupted));
            assert!(checkpoint().is_ok());
        });
    }
}
