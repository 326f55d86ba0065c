//! Parallel work whose results are taken in order, with a bounded number
//! of them made ahead. Knows nothing of files.

use std::collections::BTreeMap;
use std::sync::{Condvar, Mutex, MutexGuard};

/// The threads to evaluate on: those of the rayon pool this runs in, or,
/// outside one, as many as rayon's global pool would have
/// (`RAYON_NUM_THREADS` when it is a positive number, else the machine's
/// parallelism), without starting that pool: work that runs on threads
/// of its own should not also start threads that spin while looking for
/// work.
pub fn available_threads() -> usize {
    if rayon::current_thread_index().is_some() {
        return rayon::current_num_threads();
    }
    let configured = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|n| n.parse::<usize>().ok());
    match configured {
        Some(n) if n > 0 => n,
        _ => machine_threads(),
    }
}

/// The machine's parallelism (`std::thread::available_parallelism`, 1
/// where it is unknown), found once per process: each call of
/// `available_parallelism` reads the cgroup files again, a fraction of a
/// millisecond at the start of every run.
pub fn machine_threads() -> usize {
    static THREADS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *THREADS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The processor a thread runs on, where the system says (Linux with
/// glibc; elsewhere nothing, and [`Cpu::leave`] does nothing).
///
/// A thread started by a busy thread is often placed on the starter's
/// processor, beside it, and the scheduler can take tens of milliseconds
/// to move one of them to an idle processor: on two cores, the threads of
/// a Minkowski `resample` of the benchmark's 4× asset waited 6 to 13 ms so
/// in 7 of 16 runs. [`Cpu::leave`] moves the new thread off at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Cpu(Option<usize>);

impl Cpu {
    /// The processor the calling thread runs on now.
    pub(crate) fn current() -> Cpu {
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        {
            // SAFETY: takes nothing; returns −1 on failure.
            let cpu = unsafe { libc::sched_getcpu() };
            Cpu(usize::try_from(cpu).ok())
        }
        #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
        Cpu(None)
    }

    /// Moves the calling thread to another processor it may run on, if
    /// there is one, and lets it run on every processor it could before:
    /// a hint for where it starts, which the scheduler is free to change.
    pub(crate) fn leave(self) {
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        if let (Some(cpu), Some(allowed)) = (self.0, affinity::get())
            && cpu < libc::CPU_SETSIZE as usize
        {
            let mut elsewhere = allowed;
            // SAFETY: `cpu` is below the set's size; counting reads the set.
            let others = unsafe {
                libc::CPU_CLR(cpu, &mut elsewhere);
                libc::CPU_COUNT(&elsewhere)
            };
            // (Setting the set moves the thread at once when it excludes
            // the processor it runs on; setting it back does not move it.)
            if others > 0 && affinity::set(&elsewhere) {
                affinity::set(&allowed);
            }
        }
    }
}

/// The calling thread's set of allowed processors.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod affinity {
    const SIZE: usize = std::mem::size_of::<libc::cpu_set_t>();

    /// The set, if the system gives it.
    pub(crate) fn get() -> Option<libc::cpu_set_t> {
        // SAFETY: `cpu_set_t` is plain bits, for which zero is valid.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        // SAFETY: writes at most `SIZE` bytes to `set`, for this thread.
        (unsafe { libc::sched_getaffinity(0, SIZE, &mut set) } == 0).then_some(set)
    }

    /// Sets it; whether the system did.
    pub(crate) fn set(set: &libc::cpu_set_t) -> bool {
        // SAFETY: reads `SIZE` bytes of `set`, for this thread.
        unsafe { libc::sched_setaffinity(0, SIZE, set) == 0 }
    }
}

/// What the workers and the taker share.
struct State<T> {
    /// The next item a worker takes.
    next: usize,
    /// Items taken so far (every item before this one).
    taken: usize,
    /// Results made and not yet taken, by item.
    ready: BTreeMap<usize, T>,
    /// No worker takes another item: the taker is done, or a worker
    /// panicked.
    stop: bool,
    /// A worker panicked.
    panicked: bool,
}

impl<T> State<T> {
    /// Takes the next item for the caller, when there is one within the
    /// window.
    fn claim(&mut self, count: usize, window: usize) -> Option<usize> {
        (self.next < count && self.next < self.taken + window).then(|| {
            self.next += 1;
            self.next - 1
        })
    }
}

struct Shared<T> {
    state: Mutex<State<T>>,
    /// Signalled when an item is ready or a worker panicked.
    ready: Condvar,
    /// Signalled when an item is taken or the work stops.
    room: Condvar,
}

impl<T> Shared<T> {
    fn lock(&self) -> MutexGuard<'_, State<T>> {
        // The lock is never held across user code: its state stays whole.
        self.state.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn stop(&self, panicked: bool) {
        let mut state = self.lock();
        state.stop = true;
        state.panicked |= panicked;
        self.ready.notify_all();
        self.room.notify_all();
    }

    fn work(&self, count: usize, window: usize, make: &(impl Fn(usize) -> T + Sync)) {
        let _guard = PanicGuard(self);
        loop {
            let i = {
                let mut state = self.lock();
                loop {
                    if state.stop || state.next >= count {
                        return;
                    }
                    if let Some(i) = state.claim(count, window) {
                        break i;
                    }
                    state = self.room.wait(state).unwrap_or_else(|p| p.into_inner());
                }
            };
            let value = make(i);
            self.lock().ready.insert(i, value);
            self.ready.notify_all();
        }
    }

    /// Item `i`, once made; `None` when a worker panicked. While item `i`
    /// is not made yet, the caller makes the next item no worker has taken
    /// (within the window) rather than wait: `i` itself, or one after it,
    /// which it keeps for later.
    fn take(&self, i: usize, count: usize, window: usize, make: &impl Fn(usize) -> T) -> Option<T> {
        let mut state = self.lock();
        loop {
            if let Some(value) = state.ready.remove(&i) {
                state.taken = i + 1;
                self.room.notify_all();
                return Some(value);
            }
            if state.panicked {
                return None;
            }
            if let Some(j) = state.claim(count, window) {
                drop(state);
                let value = make(j);
                state = self.lock();
                if j == i {
                    state.taken = i + 1;
                    self.room.notify_all();
                    return Some(value);
                }
                state.ready.insert(j, value);
                continue;
            }
            state = self.ready.wait(state).unwrap_or_else(|p| p.into_inner());
        }
    }
}

/// Stops the work when the taker is done or unwinds, so that no worker
/// waits for room that will never come.
struct StopGuard<'a, T>(&'a Shared<T>);

impl<T> Drop for StopGuard<'_, T> {
    fn drop(&mut self) {
        self.0.stop(false);
    }
}

/// Stops the work when a worker unwinds, so that the taker does not wait
/// for an item that will never come.
struct PanicGuard<'a, T>(&'a Shared<T>);

impl<T> Drop for PanicGuard<'_, T> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.stop(true);
        }
    }
}

/// Makes `make(i)` for `i` in `0..count` on `threads` threads while `body`
/// runs on the calling thread, handing `body` a function that returns the
/// results in order of `i`: the next one, as soon as it is made (`None`
/// after the last). The calling thread is one of the `threads`: while the
/// next result is not made yet, it makes the next item no one has taken,
/// beside `threads − 1` workers (with one thread, every item is made in
/// order on the calling thread and nothing waits).
///
/// Workers take items in order and never more than `window` past the last
/// one returned, so at most `window` results are held at once, whatever
/// each costs, and no batch waits for its slowest item. Items not taken
/// when `body` returns are not made (those in hand are finished and
/// dropped). A panic in `make` on a worker is resumed once `body` returns
/// (`body` sees `None` in its place); one on the calling thread unwinds
/// through `body`, after the workers have stopped.
pub(crate) fn in_order<T: Send, R>(
    count: usize,
    threads: usize,
    window: usize,
    make: impl Fn(usize) -> T + Sync,
    body: impl FnOnce(&mut dyn FnMut() -> Option<T>) -> R,
) -> R {
    let window = window.max(1);
    let shared = Shared {
        state: Mutex::new(State {
            next: 0,
            taken: 0,
            ready: BTreeMap::new(),
            stop: false,
            panicked: false,
        }),
        ready: Condvar::new(),
        room: Condvar::new(),
    };
    std::thread::scope(|scope| {
        for _ in 1..threads.clamp(1, count.max(1)) {
            let (here, shared, make) = (Cpu::current(), &shared, &make);
            scope.spawn(move || {
                here.leave();
                shared.work(count, window, make)
            });
        }
        let _stop = StopGuard(&shared);
        let mut next = 0;
        let mut take = || {
            if next >= count {
                return None;
            }
            next += 1;
            shared.take(next - 1, count, window, &make)
        };
        body(&mut take)
    })
}

/// `make(i)` for `i` in `0..count`, each handed to `each` in order of `i`,
/// made on `threads` threads ([`in_order`]) in runs of consecutive items,
/// about [`RUNS_PER_THREAD`] runs per thread: for many small items (the
/// samplers of a file) a hand-over per item would cost as much as the item.
/// With one thread, or one run, everything is made on the calling thread.
pub(crate) fn each_in_order<T: Send>(
    count: usize,
    threads: usize,
    make: impl Fn(usize) -> T + Sync,
    mut each: impl FnMut(T),
) {
    let threads = threads.max(1);
    let run = count.div_ceil(RUNS_PER_THREAD * threads).max(1);
    let made = |r: usize| (r * run..count.min((r + 1) * run)).map(&make).collect::<Vec<T>>();
    in_order(count.div_ceil(run), threads, 2 * threads, made, |next| {
        while let Some(made) = next() {
            made.into_iter().for_each(&mut each);
        }
    });
}

/// How many runs [`each_in_order`] makes per thread: enough that a thread
/// that finishes early finds more, few enough that handing them over costs
/// little.
const RUNS_PER_THREAD: usize = 8;

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn each_in_order_hands_every_item_on_once_in_order() {
        for threads in [1, 2, 3, 7] {
            for count in [0, 1, 2, 15, 16, 17, 100, 1001] {
                let mut seen = Vec::new();
                each_in_order(count, threads, |i| 3 * i + 1, |v| seen.push(v));
                let want: Vec<usize> = (0..count).map(|i| 3 * i + 1).collect();
                assert_eq!(seen, want, "{count} items on {threads} threads");
            }
        }
    }

    /// A thread on one of two allowed processors that leaves it runs on
    /// the other, and may again run on both; with one allowed processor it
    /// stays.
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    #[test]
    fn a_thread_that_leaves_its_processor_runs_on_another_and_keeps_its_set() {
        // SAFETY (for the blocks below): the sets are plain bits; the
        // processors named are below the set's size.
        let set_of = |cpus: &[usize]| {
            let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
            cpus.iter().for_each(|&c| unsafe { libc::CPU_SET(c, &mut set) });
            set
        };
        let same = |a: &libc::cpu_set_t, b: &libc::cpu_set_t| unsafe { libc::CPU_EQUAL(a, b) };
        // On a thread of its own, whose set ends with it.
        std::thread::spawn(move || {
            let allowed = affinity::get().expect("the system gives the thread's processors");
            let cpus: Vec<usize> = (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| unsafe { libc::CPU_ISSET(c, &allowed) })
                .take(2)
                .collect();
            let one = set_of(&cpus[..1]);
            assert!(affinity::set(&one));
            assert_eq!(Cpu::current(), Cpu(Some(cpus[0])));
            Cpu::current().leave();
            assert_eq!(Cpu::current(), Cpu(Some(cpus[0])), "nowhere else to go");
            assert!(same(&affinity::get().unwrap(), &one));
            assert!(
                cpus.len() == 2 || std::env::var_os("CI").is_none(),
                "the CI machine has two processors or more"
            );
            if let [first, second] = cpus[..] {
                let two = set_of(&cpus);
                assert!(affinity::set(&two));
                let here = Cpu::current();
                assert_eq!(here, Cpu(Some(first)), "a set that holds it does not move it");
                here.leave();
                assert_eq!(Cpu::current(), Cpu(Some(second)));
                assert!(same(&affinity::get().unwrap(), &two));
            }
        })
        .join()
        .unwrap();
    }

    #[test]
    fn available_threads_are_the_pools_inside_one() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        assert_eq!(pool.install(available_threads), 3);
        assert!(available_threads() >= 1);
    }

    #[test]
    fn results_come_in_order_with_at_most_a_window_made_ahead() {
        for threads in [1, 2, 5] {
            for window in [1, 3, 16] {
                let in_hand = AtomicUsize::new(0);
                let most = AtomicUsize::new(0);
                let seen = in_order(
                    40,
                    threads,
                    window,
                    |i| {
                        let now = in_hand.fetch_add(1, Ordering::SeqCst) + 1;
                        most.fetch_max(now, Ordering::SeqCst);
                        // Uneven costs: later items often finish first.
                        std::thread::sleep(std::time::Duration::from_micros(((i * 7) % 5) as u64 * 200));
                        i * i
                    },
                    |next| {
                        let mut seen = Vec::new();
                        while let Some(v) = next() {
                            in_hand.fetch_sub(1, Ordering::SeqCst);
                            seen.push(v);
                        }
                        seen
                    },
                );
                assert_eq!(seen, (0..40).map(|i| i * i).collect::<Vec<_>>());
                // Counted here as handed on only once `next` has returned, by
                // when a worker may have begun the item a window ahead.
                let most = most.load(Ordering::SeqCst);
                assert!(most <= window + 1, "threads {threads}, window {window}: {most} in hand");
            }
        }
    }

    #[test]
    fn nothing_is_made_far_past_where_the_taker_stops() {
        let made = AtomicUsize::new(0);
        let taken = in_order(
            1000,
            2,
            4,
            |i| {
                made.fetch_add(1, Ordering::SeqCst);
                i
            },
            |next| (0..11).map(|_| next().unwrap()).collect::<Vec<_>>(),
        );
        assert_eq!(taken, (0..11).collect::<Vec<_>>());
        let made = made.load(Ordering::SeqCst);
        assert!(made <= 11 + 4, "{made} made");
    }

    #[test]
    fn a_panic_in_a_worker_reaches_the_caller() {
        let caught = std::panic::catch_unwind(|| {
            in_order(
                50,
                2,
                4,
                |i| {
                    assert!(i != 7, "item 7");
                    i
                },
                |next| {
                    let mut n = 0;
                    while next().is_some() {
                        n += 1;
                    }
                    assert!(n <= 7, "the items after the panic are not handed on");
                },
            );
        });
        assert!(caught.is_err());
    }

    #[test]
    fn with_one_thread_the_caller_makes_everything_in_order() {
        let caller = std::thread::current().id();
        let made = in_order(
            20,
            1,
            4,
            |i| (i, std::thread::current().id()),
            |next| std::iter::from_fn(next).collect::<Vec<_>>(),
        );
        assert_eq!(made.len(), 20);
        for (k, (i, thread)) in made.into_iter().enumerate() {
            assert_eq!((i, thread), (k, caller));
        }
    }

    #[test]
    fn no_items() {
        let none = in_order(0, 3, 4, |i| i, |next| next());
        assert_eq!(none, None);
    }
}
