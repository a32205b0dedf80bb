//! The batch runner: N runs in parallel on all cores, their results reduced
//! one by one as they finish.
//!
//! Every campaign runs on it: the paper's five cases (`ema reproduce`),
//! and the larger batches to come. The runs go to rayon's pool (one worker
//! per core); the caller's thread reduces each result as it arrives, so the
//! reducer needs no locking and may write files, fold statistics or keep
//! what it needs. Results arrive in the order the runs finish, which
//! varies: a reducer that must not depend on it stores by index (as
//! [`run_batch_collect`] does) or folds with an order-free operation. The
//! first error stops the batch: no run starts after it, and runs under way
//! finish (their results are dropped).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use rayon::prelude::*;

/// Why a batch stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BatchError<E, F> {
    /// A run failed: its index, and why.
    Run(usize, E),
    /// The reducer refused a result: the run's index, and why.
    Reduce(usize, F),
}

/// Runs `run` on every item, in parallel, and gives each result to `reduce`
/// on the calling thread as it finishes (with the item's index).
///
/// `run` is given the item's index, the item and a progress callback for
/// the fraction of that run done (0..=1); `progress` receives those with
/// the index, from the worker threads.
pub fn run_batch<S, T, E, F, R, D>(
    items: &[S],
    run: R,
    mut reduce: D,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<(), BatchError<E, F>>
where
    S: Sync,
    T: Send,
    E: Send + From<ema_sim::SimError>,
    R: Fn(usize, &S, &mut dyn FnMut(f64)) -> Result<T, E> + Sync,
    D: FnMut(usize, T) -> Result<(), F>,
{
    let stop = AtomicBool::new(false);
    // An interrupt request (ema_sim::interrupt) starts no more runs; those
    // under way stop with their error.
    let epoch = ema_sim::interrupt::epoch();
    let (tx, rx) = mpsc::channel::<(usize, Result<T, E>)>();
    std::thread::scope(|scope| {
        let stop = &stop;
        let run = &run;
        scope.spawn(move || {
            items
                .par_iter()
                .enumerate()
                .for_each_with(tx, |tx, (i, item)| {
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    let result = if ema_sim::interrupt::since(epoch) {
                        Err(E::from(ema_sim::SimError::Interrupted))
                    } else {
                        let mut tick = |f: f64| progress(i, f);
                        run(i, item, &mut tick)
                    };
                    // The receiver is gone only after an error: nothing
                    // more is wanted.
                    let _ = tx.send((i, result));
                });
        });
        // Every sender is dropped when the workers are done: the loop ends.
        for (i, result) in rx {
            let outcome = match result {
                Ok(value) => reduce(i, value).map_err(|e| BatchError::Reduce(i, e)),
                Err(e) => Err(BatchError::Run(i, e)),
            };
            if let Err(e) = outcome {
                stop.store(true, Ordering::Relaxed);
                return Err(e);
            }
        }
        Ok(())
    })
}

/// [`run_batch`], keeping every result in the items' order (`keep` may
/// write or check each as it arrives).
pub fn run_batch_collect<S, T, E, F, R, K>(
    items: &[S],
    run: R,
    mut keep: K,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Vec<T>, BatchError<E, F>>
where
    S: Sync,
    T: Send,
    E: Send + From<ema_sim::SimError>,
    R: Fn(usize, &S, &mut dyn FnMut(f64)) -> Result<T, E> + Sync,
    K: FnMut(usize, &T) -> Result<(), F>,
{
    let mut slots: Vec<Option<T>> = (0..items.len()).map(|_| None).collect();
    run_batch(
        items,
        run,
        |i, value| {
            keep(i, &value)?;
            slots[i] = Some(value);
            Ok(())
        },
        progress,
    )?;
    Ok(slots.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// A run's error in these tests (a batch's runs must be able to say
    /// they were interrupted).
    #[derive(Debug, PartialEq)]
    enum RunError {
        Diverged,
        Sim,
    }

    impl From<ema_sim::SimError> for RunError {
        fn from(_: ema_sim::SimError) -> Self {
            RunError::Sim
        }
    }

    #[test]
    fn every_item_is_run_once_and_collected_in_order() {
        let items: Vec<u64> = (0..64).collect();
        let seen = Mutex::new(Vec::new());
        let mut reduced = Vec::new();
        let out = run_batch_collect(
            &items,
            |i, &x, tick| {
                tick(0.5);
                Ok::<_, RunError>((i, x * x))
            },
            |i, v: &(usize, u64)| {
                reduced.push(i);
                assert_eq!(v.0, i);
                Ok::<_, ()>(())
            },
            &|i, f| seen.lock().unwrap().push((i, f)),
        )
        .unwrap();
        assert_eq!(
            out,
            items
                .iter()
                .map(|&x| (x as usize, x * x))
                .collect::<Vec<_>>()
        );
        reduced.sort_unstable();
        assert_eq!(reduced, (0..64).collect::<Vec<_>>());
        assert_eq!(seen.lock().unwrap().len(), 64);
    }

    #[test]
    fn the_first_error_stops_the_batch_and_names_its_run() {
        let items: Vec<u32> = (0..1000).collect();
        let started = std::sync::atomic::AtomicUsize::new(0);
        let err = run_batch(
            &items,
            |_, &x, _| {
                started.fetch_add(1, Ordering::Relaxed);
                // Each run takes a millisecond: the whole batch would take
                // half a second on two cores, the error is seen in a few.
                std::thread::sleep(std::time::Duration::from_millis(1));
                if x == 3 {
                    Err(RunError::Diverged)
                } else {
                    Ok(x)
                }
            },
            |_, _| Ok::<_, ()>(()),
            &|_, _| {},
        )
        .unwrap_err();
        assert_eq!(err, BatchError::Run(3, RunError::Diverged));
        assert_ne!(RunError::Diverged, RunError::Sim);
        // Runs stop being started once the error is seen (a few may have
        // been under way).
        assert!(started.load(Ordering::Relaxed) < 500);
        let err = run_batch(
            &items[..10],
            |_, &x, _| Ok::<_, RunError>(x),
            |i, x| if x == 7 { Err(i) } else { Ok(()) },
            &|_, _| {},
        )
        .unwrap_err();
        assert_eq!(err, BatchError::Reduce(7, 7));
    }
}
