//! One persistent worker thread that runs one job at a time for its owner, handed over
//! through a one-place mailbox: the job moves to the worker and back, so the worker works
//! on data it owns (no borrowing across threads, no `unsafe`).
//!
//! Each side waits by spinning for at most [`SPIN`] and then sleeping on a condition
//! variable: the worker after it has handed a job back (so a job posted soon after the last
//! one starts at once, without the worker being woken), the owner after it has done its own
//! share of the work (so a job that ends soon after is collected without the owner being
//! woken). A worker left without a job for longer than [`SPIN`] sleeps until the next one
//! is posted, so a thread spins at most [`SPIN`] after each job and never while idle.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a side spins on the mailbox before it sleeps. Waking a thread asleep for 100 µs
/// or more takes 24–40 µs on the 2-core KVM guest of docs/PERFORMANCE.md (the simulator),
/// most of a 128-environment part's time; 50 µs covers back-to-back batches and a caller's
/// short work between them (a Python caller drawing the next actions), and bounds what a
/// thread spins after each job. Not tuned further.
pub(crate) const SPIN: Duration = Duration::from_micros(50);

/// The mailbox's phases, kept in [`Shared::phase`].
const IDLE: u8 = 0;
const POSTED: u8 = 1;
const DONE: u8 = 2;
const EXIT: u8 = 3;

struct Mailbox<J> {
    job: Option<J>,
    panic: Option<Box<dyn Any + Send>>,
    worker_sleeps: bool,
    owner_sleeps: bool,
}

struct Shared<J> {
    /// The phase, written only with `mailbox` locked; read without the lock while spinning.
    phase: AtomicU8,
    mailbox: Mutex<Mailbox<J>>,
    to_worker: Condvar,
    to_owner: Condvar,
}

impl<J> Shared<J> {
    fn lock(&self) -> MutexGuard<'_, Mailbox<J>> {
        // A panicking job is caught outside the lock, so the lock is never poisoned; if it
        // were, the mailbox is still consistent (every write under it is a single store).
        self.mailbox.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Spins for at most [`SPIN`] until `ready(phase)`.
    fn spin_until(&self, ready: impl Fn(u8) -> bool) {
        let start = Instant::now();
        loop {
            for _ in 0..64 {
                if ready(self.phase.load(Ordering::Acquire)) {
                    return;
                }
                std::hint::spin_loop();
            }
            if start.elapsed() >= SPIN {
                return;
            }
        }
    }
}

/// A worker thread running `work` on the jobs its owner posts.
pub(crate) struct Worker<J: Send + 'static> {
    shared: Arc<Shared<J>>,
    thread: Option<JoinHandle<()>>,
}

impl<J: Send + 'static> Worker<J> {
    /// Starts a thread named `name` that runs `work` on each posted job.
    pub(crate) fn spawn(name: String, work: fn(&mut J)) -> std::io::Result<Self> {
        let shared = Arc::new(Shared {
            phase: AtomicU8::new(IDLE),
            mailbox: Mutex::new(Mailbox {
                job: None,
                panic: None,
                worker_sleeps: false,
                owner_sleeps: false,
            }),
            to_worker: Condvar::new(),
            to_owner: Condvar::new(),
        });
        let theirs = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name(name)
            .spawn(move || serve(&theirs, work))?;
        Ok(Self {
            shared,
            thread: Some(thread),
        })
    }

    /// Hands `job` to the worker, which starts on it at once if it is still spinning after
    /// its last job, or when woken otherwise. Each `post` must be followed by a
    /// [`Worker::collect`] before the next.
    pub(crate) fn post(&self, job: J) {
        let mut m = self.shared.lock();
        m.job = Some(job);
        self.shared.phase.store(POSTED, Ordering::Release);
        let wake = m.worker_sleeps;
        drop(m);
        if wake {
            self.shared.to_worker.notify_one();
        }
    }

    /// Waits for the posted job and takes it back (`None` only if nothing was posted),
    /// with the payload of a panic of `work` on it, for the owner to resume once it has
    /// put the job's data back.
    pub(crate) fn collect(&self) -> (Option<J>, Option<Box<dyn Any + Send>>) {
        self.shared.spin_until(|p| p == DONE);
        let mut m = self.shared.lock();
        while self.shared.phase.load(Ordering::Acquire) == POSTED {
            m.owner_sleeps = true;
            m = self
                .shared
                .to_owner
                .wait(m)
                .unwrap_or_else(PoisonError::into_inner);
            m.owner_sleeps = false;
        }
        self.shared.phase.store(IDLE, Ordering::Release);
        (m.job.take(), m.panic.take())
    }
}

impl<J: Send + 'static> Drop for Worker<J> {
    fn drop(&mut self) {
        let m = self.shared.lock();
        self.shared.phase.store(EXIT, Ordering::Release);
        let wake = m.worker_sleeps;
        drop(m);
        if wake {
            self.shared.to_worker.notify_one();
        }
        if let Some(t) = self.thread.take() {
            // The thread only returns (its jobs' panics are caught), so there is no error
            // to pass on.
            let _ = t.join();
        }
    }
}

/// The worker's loop: wait for a job (spin, then sleep), run it, hand it back.
fn serve<J>(shared: &Shared<J>, work: fn(&mut J)) {
    loop {
        shared.spin_until(|p| p == POSTED || p == EXIT);
        let mut m = shared.lock();
        loop {
            match shared.phase.load(Ordering::Acquire) {
                POSTED => break,
                EXIT => return,
                _ => {
                    m.worker_sleeps = true;
                    m = shared
                        .to_worker
                        .wait(m)
                        .unwrap_or_else(PoisonError::into_inner);
                    m.worker_sleeps = false;
                }
            }
        }
        let job = m.job.take();
        drop(m);
        let (job, panic) = match job {
            Some(mut job) => {
                let r = catch_unwind(AssertUnwindSafe(|| work(&mut job)));
                (Some(job), r.err())
            }
            None => (None, None),
        };
        let mut m = shared.lock();
        if shared.phase.load(Ordering::Acquire) == EXIT {
            return; // the owner is gone (it dropped the worker without collecting)
        }
        m.job = job;
        m.panic = panic;
        shared.phase.store(DONE, Ordering::Release);
        let wake = m.owner_sleeps;
        drop(m);
        if wake {
            shared.to_owner.notify_one();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A test job: numbers the worker adds one to (and panics on reaching 100).
    #[derive(Debug, PartialEq)]
    struct Numbers(Vec<u32>);

    fn add_one(job: &mut Numbers) {
        for x in job.0.iter_mut() {
            *x += 1;
        }
        if job.0.first() == Some(&100) {
            panic!("job 100");
        }
    }

    #[test]
    fn jobs_go_to_the_worker_and_come_back_changed_in_order() {
        let w = Worker::spawn("handoff-test-order".into(), add_one).unwrap();
        let mut v = Numbers(vec![0, 10, 20]);
        for round in 1..=50 {
            w.post(v);
            let (job, panic) = w.collect();
            assert!(panic.is_none());
            v = job.unwrap();
            assert_eq!(v.0, [round, 10 + round, 20 + round]);
            if round % 10 == 0 {
                // A pause long past the spin, so the worker is asleep when the next job comes.
                std::thread::sleep(SPIN * 20);
            }
        }
    }

    #[test]
    fn a_panicking_job_comes_back_with_its_payload_and_the_worker_goes_on() {
        let w = Worker::spawn("handoff-test-panic".into(), add_one).unwrap();
        w.post(Numbers(vec![99]));
        let (job, panic) = w.collect();
        let message = panic.and_then(|p| p.downcast_ref::<&str>().map(|s| s.to_string()));
        assert_eq!(message.as_deref(), Some("job 100"));
        assert_eq!(job, Some(Numbers(vec![100])), "the data comes back");
        w.post(Numbers(vec![1]));
        assert_eq!(w.collect().0, Some(Numbers(vec![2])));
    }

    #[test]
    fn a_worker_dropped_with_a_job_in_flight_stops() {
        let w = Worker::spawn("handoff-test-drop".into(), add_one).unwrap();
        w.post(Numbers(vec![1; 1000]));
        drop(w); // joins the thread: the test hangs if it does not stop
    }

    /// The states (from /proc, Linux only) of this process's threads named `name`.
    #[cfg(target_os = "linux")]
    fn states(name: &str) -> Vec<char> {
        let mut out = Vec::new();
        for t in std::fs::read_dir("/proc/self/task").unwrap() {
            let dir = t.unwrap().path();
            let comm = std::fs::read_to_string(dir.join("comm")).unwrap_or_default();
            if comm.trim_end() != name {
                continue;
            }
            let stat = std::fs::read_to_string(dir.join("stat")).unwrap_or_default();
            // The state follows the parenthesised name: "tid (comm) S ...".
            let state = stat
                .rsplit_once(") ")
                .and_then(|(_, rest)| rest.chars().next());
            out.extend(state);
        }
        out
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn an_idle_worker_sleeps_and_a_dropped_one_is_gone() {
        // Thread names are cut to 15 bytes by Linux.
        let name = "handoff-idle";
        let w = Worker::spawn(name.into(), add_one).unwrap();
        for _ in 0..20 {
            w.post(Numbers(vec![0; 8]));
            assert!(w.collect().0.is_some());
        }
        // Spinning shows as running (R); it must end within the spin, so give a loaded
        // machine seconds to schedule the thread past it.
        let start = Instant::now();
        while states(name) != ['S'] {
            assert!(
                start.elapsed() < Duration::from_secs(5),
                "the worker still runs 5 s after its last job: {:?}",
                states(name)
            );
            std::thread::sleep(Duration::from_millis(1));
        }
        drop(w);
        assert!(states(name).is_empty(), "the thread has ended");
    }
}
