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

/// [`for_each_mut`]'s `work`, and then `then` on each item on the calling thread in the
/// items' order, each as soon as it and the items before it are done. Natively, from outside
/// the pool, the calling thread (which would otherwise sleep) does `then`'s serial work while
/// the pool's threads go on with the rest, and `then` need not be `Send` (a reward's run).
/// Elsewhere (one thread, inside the pool, the browser) all the `work`, then each `then` in
/// order. `then` must not change what `work` does, so the results are the same either way.
///
/// ```
/// let mut items = [1, 2, 3, 4];
/// let mut seen = Vec::new();
/// reward_studio::util::par::for_each_mut_then(&mut items, |x| *x *= 10, |x| seen.push(*x));
/// assert_eq!(seen, [10, 20, 30, 40]);
/// ```
pub fn for_each_mut_then<T: Send>(
    items: &mut [T],
    work: impl Fn(&mut T) + Sync + Send,
    then: impl FnMut(&mut T),
) {
    #[cfg(not(target_arch = "wasm32"))]
    if items.len() > 1
        && rayon::current_num_threads() > 1
        && rayon::current_thread_index().is_none()
    {
        use rayon::prelude::*;
        let mut then = then;
        let count = items.len();
        let (finished, arrivals) = std::sync::mpsc::channel();
        rayon::in_place_scope(|scope| {
            scope.spawn(move |_| {
                items.into_par_iter().enumerate().for_each(|(k, item)| {
                    work(item);
                    // The receiver outlives the scope's work: this cannot fail.
                    let _ = finished.send((k, item));
                });
            });
            let mut done: Vec<Option<&mut T>> = (0..count).map(|_| None).collect();
            let mut next = 0;
            // Ends when the work is over (or has panicked: the scope then re-raises it).
            for (k, item) in arrivals {
                done[k] = Some(item);
                while let Some(item) = done.get_mut(next).and_then(Option::take) {
                    then(item);
                    next += 1;
                }
            }
        });
        return;
    }
    for_each_mut(items, work);
    items.iter_mut().for_each(then);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// From outside the pool (the test's thread) with the global pool's threads: `then` runs
    /// on the calling thread, once per item, in the items' order, though later items finish
    /// first (the first sleeps longest).
    #[test]
    fn then_runs_here_in_order_as_items_finish() {
        let caller = std::thread::current().id();
        let mut items: Vec<(u64, u64)> = (0..12).map(|k| (k, 0)).collect();
        let mut seen = Vec::new();
        for_each_mut_then(
            &mut items,
            |(k, square)| {
                std::thread::sleep(std::time::Duration::from_millis(12 - *k));
                *square = *k * *k;
            },
            |(k, square)| {
                assert_eq!(std::thread::current().id(), caller);
                seen.push((*k, *square));
            },
        );
        let expected: Vec<(u64, u64)> = (0..12).map(|k| (k, k * k)).collect();
        assert_eq!(seen, expected);
        assert_eq!(items, expected);
    }

    /// Inside a pool of two, and with one item, the same: everything done, `then` in order.
    #[test]
    fn then_in_order_inside_a_pool_and_for_one_item() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        for count in [1_u64, 7] {
            let seen = pool.install(|| {
                let mut items: Vec<u64> = (0..count).collect();
                let mut seen = Vec::new();
                for_each_mut_then(&mut items, |x| *x += 100, |x| seen.push(*x));
                seen
            });
            assert_eq!(seen, (100..100 + count).collect::<Vec<_>>());
        }
    }
}
