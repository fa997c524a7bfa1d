//! The hooks of fault injection that every commit step passes through. With the `fault`
//! feature (only dev-dependencies turn it on: the crash tests of the crates that commit
//! folders) a thread can arm them (`fault`) so that its next commits fail at a chosen
//! step, leaving the disk as a kill at that instant would; without it they are constants the
//! optimiser removes, so a release binary carries no way to make a write fail on purpose.

#[cfg(any(test, feature = "fault"))]
mod armed {
    use std::cell::Cell;

    thread_local! {
        pub(super) static LEFT: Cell<Option<u64>> = const { Cell::new(None) };
        pub(super) static NO_EXCHANGE: Cell<bool> = const { Cell::new(false) };
    }
}

/// After `steps` more steps of commits on this thread, the next step fails (and every one
/// after it, until [`disarm`]); `None` disarms.
#[cfg(any(test, feature = "fault"))]
pub fn arm(steps: Option<u64>) {
    armed::LEFT.with(|l| l.set(steps));
}

/// Stops injecting faults on this thread.
#[cfg(any(test, feature = "fault"))]
pub fn disarm() {
    arm(None);
}

/// Turns the atomic exchange of `Replace` off (`false`) or on on this thread, to test the
/// fallback's two renames where the exchange works.
#[cfg(any(test, feature = "fault"))]
pub fn allow_exchange(on: bool) {
    armed::NO_EXCHANGE.with(|x| x.set(!on));
}

/// Whether an armed count has been used up on this thread (the simulated kill happened:
/// nothing is cleaned up after it).
#[cfg_attr(
    not(any(test, feature = "fault", feature = "replace")),
    allow(dead_code)
)]
pub fn tripped() -> bool {
    #[cfg(any(test, feature = "fault"))]
    {
        armed::LEFT.with(|l| l.get() == Some(0))
    }
    #[cfg(not(any(test, feature = "fault")))]
    {
        false
    }
}

#[cfg_attr(
    not(all(feature = "replace", any(target_os = "linux", target_os = "android"))),
    allow(dead_code)
)]
pub(crate) fn exchange_allowed() -> bool {
    #[cfg(any(test, feature = "fault"))]
    {
        !armed::NO_EXCHANGE.with(std::cell::Cell::get)
    }
    #[cfg(not(any(test, feature = "fault")))]
    {
        true
    }
}

/// Counts a step; fails when the armed count is used up.
pub(crate) fn step() -> std::io::Result<()> {
    #[cfg(any(test, feature = "fault"))]
    {
        armed::LEFT.with(|l| match l.get() {
            Some(0) => Err(std::io::Error::other("injected fault (simulated kill)")),
            Some(n) => {
                l.set(Some(n - 1));
                Ok(())
            }
            None => Ok(()),
        })
    }
    #[cfg(not(any(test, feature = "fault")))]
    {
        Ok(())
    }
}
