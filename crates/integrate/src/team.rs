//! A team of threads that stay awake between the short parallel phases of a
//! step.
//!
//! A step at N = 1e4 is a few hundred microseconds split into a dozen
//! phases. A pool whose idle workers go to sleep between them (rayon's)
//! pays a wake-up per phase, which on a virtual machine costs as much as
//! the phase saves (ARCHITECTURE.md, "Threads"). The team's helpers instead
//! spin on an epoch counter while the leader runs the serial glue, so a
//! phase starts within a cache-line transfer. The team exists only for a
//! batch of steps ([`Team::scope`]); a helper that waits long (the leader
//! rebuilding the neighbour list) yields its core.
//!
//! The one `unsafe` of the crate is here: a helper calls a job that borrows
//! the leader's stack, which is sound because [`Team::run`] returns only
//! after every helper is done with it (as in `std::thread::scope`).
#![allow(unsafe_code)]

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Spins before a waiting thread starts yielding its core.
const SPINS_BEFORE_YIELD: u32 = 1 << 14;

/// A job of the team: called once per member with the member's index.
type Job<'a> = &'a (dyn Fn(usize) + Sync);

/// The leader's handle on the team. With one member, [`Team::run`] just
/// calls the job.
pub(crate) struct Team<'a> {
    members: usize,
    shared: Option<&'a Shared>,
}

/// What the leader and the helpers share.
struct Shared {
    /// Bumped by the leader to publish a job.
    epoch: AtomicUsize,
    /// Helpers done with the current job.
    done: AtomicUsize,
    stop: AtomicBool,
    /// Set by a helper whose job panicked (the leader then panics too,
    /// rather than wait for it forever).
    panicked: AtomicBool,
    /// The current job, a `Job` with its lifetime erased (see `run`).
    job: std::sync::Mutex<Option<JobPtr>>,
}

#[derive(Clone, Copy)]
struct JobPtr(*const (dyn Fn(usize) + Sync));

// SAFETY: the pointer is only dereferenced while `run` keeps the job alive,
// and the job is `Sync`.
unsafe impl Send for JobPtr {}

impl Team<'_> {
    /// Runs `body` with a team of `members` threads (the caller is member 0),
    /// and stops the helpers when it returns.
    pub fn scope<R>(members: usize, body: impl FnOnce(&Team<'_>) -> R) -> R {
        if members <= 1 {
            return body(&Team {
                members: 1,
                shared: None,
            });
        }
        let shared = Shared {
            epoch: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            panicked: AtomicBool::new(false),
            job: std::sync::Mutex::new(None),
        };
        std::thread::scope(|scope| {
            for member in 1..members {
                let shared = &shared;
                scope.spawn(move || helper(shared, member));
            }
            // Stops the helpers also when `body` panics.
            struct Stop<'s>(&'s Shared);
            impl Drop for Stop<'_> {
                fn drop(&mut self) {
                    self.0.stop.store(true, Ordering::Release);
                }
            }
            let _stop = Stop(&shared);
            body(&Team {
                members,
                shared: Some(&shared),
            })
        })
    }

    /// Number of members.
    pub fn members(&self) -> usize {
        self.members
    }

    /// Calls `job(member)` on every member at once and returns when all
    /// are done.
    pub fn run(&self, job: Job<'_>) {
        let Some(shared) = self.shared else {
            job(0);
            return;
        };
        // SAFETY: the helpers dereference the pointer only between the
        // epoch bump below and their `done` increment, and this function
        // does not return (so `job` stays alive) before every helper has
        // incremented `done`.
        let erased: JobPtr = JobPtr(unsafe {
            std::mem::transmute::<*const (dyn Fn(usize) + Sync + '_), *const (dyn Fn(usize) + Sync)>(
                job as *const _,
            )
        });
        *shared.job.lock().expect("team job lock") = Some(erased);
        shared.done.store(0, Ordering::Relaxed);
        shared.epoch.fetch_add(1, Ordering::Release);
        job(0);
        let helpers = self.members - 1;
        let mut spins = 0u32;
        while shared.done.load(Ordering::Acquire) < helpers {
            pause(&mut spins);
        }
        assert!(
            !shared.panicked.load(Ordering::Acquire),
            "a helper thread of the step panicked"
        );
    }
}

/// A helper's loop: wait for a new epoch, run the job, report done.
fn helper(shared: &Shared, member: usize) {
    let mut seen = 0;
    loop {
        let mut spins = 0u32;
        let epoch = loop {
            if shared.stop.load(Ordering::Acquire) {
                return;
            }
            let e = shared.epoch.load(Ordering::Acquire);
            if e != seen {
                break e;
            }
            pause(&mut spins);
        };
        seen = epoch;
        let job = shared.job.lock().expect("team job lock").expect("a job");
        // SAFETY: see `Team::run`.
        let job = unsafe { &*job.0 };
        if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(member))).is_err() {
            shared.panicked.store(true, Ordering::Release);
        }
        shared.done.fetch_add(1, Ordering::Release);
    }
}

/// One round of waiting: spin, then yield once the wait has been long.
#[inline]
fn pause(spins: &mut u32) {
    if *spins < SPINS_BEFORE_YIELD {
        *spins += 1;
        std::hint::spin_loop();
    } else {
        std::thread::yield_now();
    }
}

/// Largest number of stripes a [`Handout`] holds.
pub(crate) const MAX_ITEMS: usize = 12;

/// Work items, one per stripe, for the members to take: the safe way to hand
/// each member `&mut` pieces of the same arrays.
pub(crate) struct Handout<T>([std::sync::Mutex<Option<T>>; MAX_ITEMS]);

impl<T> Handout<T> {
    /// The items in stripe order (at most [`MAX_ITEMS`]; `None` for a
    /// stripe without one).
    pub fn new(items: impl IntoIterator<Item = Option<T>>) -> Self {
        let mut items = items.into_iter();
        let out = Self(std::array::from_fn(|_| {
            std::sync::Mutex::new(items.next().flatten())
        }));
        assert!(items.next().is_none(), "more than {MAX_ITEMS} stripes");
        out
    }

    /// Item `s`; each is taken once.
    pub fn take(&self, s: usize) -> T {
        self.0[s]
            .lock()
            .expect("handout lock")
            .take()
            .expect("each stripe is taken once")
    }
}

/// The disks a colour phase lets one stripe write: `main` from index
/// `base`, and `wrap` from `wrap_base` (stripe 0's reach across the
/// periodic edge to the last stripe; empty otherwise).
pub(crate) struct Window<'a, T> {
    main: &'a mut [T],
    base: usize,
    wrap: &'a mut [T],
    wrap_base: usize,
}

impl<'a, T> Window<'a, T> {
    pub fn new(main: &'a mut [T], base: usize, wrap: &'a mut [T], wrap_base: usize) -> Self {
        Self {
            main,
            base,
            wrap,
            wrap_base,
        }
    }

    /// Disk `i`'s element; panics outside the window (a list that breaks
    /// the colouring, which `Stripes::assign` rules out).
    #[inline(always)]
    pub fn at(&mut self, i: usize) -> &mut T {
        let k = i.wrapping_sub(self.base);
        if k < self.main.len() {
            &mut self.main[k]
        } else {
            &mut self.wrap[i.wrapping_sub(self.wrap_base)]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    #[test]
    fn every_member_runs_every_job_once() {
        for members in 1..=3 {
            let calls: Vec<AtomicU64> = (0..members).map(|_| AtomicU64::new(0)).collect();
            Team::scope(members, |team| {
                assert_eq!(team.members(), members);
                for _ in 0..100 {
                    team.run(&|m| {
                        calls[m].fetch_add(1, Ordering::Relaxed);
                    });
                }
            });
            assert!(calls.iter().all(|c| c.load(Ordering::Relaxed) == 100));
        }
    }

    #[test]
    fn a_panicking_helper_fails_the_leader_instead_of_hanging_it() {
        let outcome = std::panic::catch_unwind(|| {
            Team::scope(2, |team| {
                team.run(&|m| assert!(m == 0, "helper fails"));
            })
        });
        assert!(outcome.is_err());
    }
}
