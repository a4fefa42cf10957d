//! Work over a slice on every core natively (rayon's pool), in order on the one thread of the
//! browser. Each item's work must be its own and any reduction run afterwards in the items'
//! order, so that what comes out does not depend on the thread count (`PpoTrainer` shares its
//! episodes and its minibatches' blocks out this way).
//!
//! ```
//! let mut squares = [1.0, 2.0, 3.0];
//! reward_studio::util::par::for_each_mut(&mut squares, |x| *x *= *x);
//! assert_eq!(squares, [1.0, 4.0, 9.0]);
//! ```

/// `work` on every item, on as many threads as there are.
pub fn for_each_mut<T: Send>(items: &mut [T], work: impl Fn(&mut T) + Sync + Send) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        use rayon::prelude::*;
        if items.len() > 1 && rayon::current_num_threads() > 1 {
            items.par_iter_mut().for_each(work);
            return;
        }
    }
    items.iter_mut().for_each(work);
}

/// `work` on a thread of the pool natively, the caller waiting for it: [`for_each_mut`] within
/// it shares its items among the pool's threads with no wait for the caller between them (from
/// outside the pool, each call hands its items over and sleeps until they are done, which for
/// work of tens of microseconds costs as much as the work). In the browser, `work` itself.
pub fn in_pool<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    #[cfg(not(target_arch = "wasm32"))]
    if rayon::current_num_threads() > 1 && rayon::current_thread_index().is_none() {
        return rayon::scope(|_| work());
    }
    work()
}

/// `a` and `b`, natively on two threads when the pool has them (from inside the pool: see
/// [`in_pool`]); in the browser one after the other. Each must own what it changes, so the
/// results do not depend on which ran where.
pub fn join<A: Send, B: Send>(
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    #[cfg(not(target_arch = "wasm32"))]
    if rayon::current_num_threads() > 1 {
        return rayon::join(a, b);
    }
    (a(), b())
}

/// How many items [`for_each_mut`] works on at once.
pub fn threads() -> usize {
    #[cfg(not(target_arch = "wasm32"))]
    {
        rayon::current_num_threads()
    }
    #[cfg(target_arch = "wasm32")]
    {
        1
    }
}
