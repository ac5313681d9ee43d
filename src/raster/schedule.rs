//! The band scheduler: bands run in parallel on rayon's threads, which take them from one shared queue,
//! heaviest first ([`par_bands`]), so that the threads finish together.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

/// Runs `f(b, band)` on every band `b` of `out` (consecutive runs of `band_len` items) in parallel and sums the
/// results, the bands taken heaviest first by `cost` (a longest-processing-time-first schedule).
///
/// Why not `par_chunks_mut`: rayon splits the bands into halves run in order, one per thread, and a thread
/// that finishes its half early finds nothing left to steal while the other runs its heavier half. Here
/// every worker takes the next band from one shared queue, so the last bands to run are the lightest (the
/// empty ones above and below the object) and the threads finish within one of them. The sum does not depend
/// on the order, and each band's output depends only on the band, so the image is the same for any schedule.
pub(crate) fn par_bands<T: Send>(
    out: &mut [T],
    band_len: usize,
    cost: impl Fn(usize) -> usize,
    f: impl Fn(usize, &mut [T]) -> (u64, usize) + Sync,
) -> (u64, usize) {
    let slots: Vec<Mutex<Option<&mut [T]>>> = out
        .chunks_mut(band_len.max(1))
        .map(|band| Mutex::new(Some(band)))
        .collect();
    let mut order: Vec<(usize, usize)> = (0..slots.len()).map(|b| (cost(b), b)).collect();
    // Heaviest first; equal costs in band order (a stable sort on the cost alone).
    order.sort_by_key(|&(c, _)| std::cmp::Reverse(c));
    let next = AtomicUsize::new(0);
    let worker = |_| {
        let mut sum = (0u64, 0usize);
        loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            let Some(&(_, b)) = order.get(k) else {
                return sum;
            };
            // Each index is handed out once, so the band is still there and no other thread waits on its lock.
            let band = slots[b].lock().ok().and_then(|mut slot| slot.take());
            if let Some(band) = band {
                let (shaded, drawn) = f(b, band);
                sum = (sum.0 + shaded, sum.1 + drawn);
            }
        }
    };
    let threads = rayon::current_num_threads().min(slots.len());
    if threads <= 1 {
        return worker(0);
    }
    (0..threads)
        .into_par_iter()
        .with_max_len(1)
        .map(worker)
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The band scheduler hands every band, with its own rows, to exactly one call, sums what they return, and
    /// on one thread takes them heaviest first (equal costs in band order); a last band may be short.
    #[test]
    fn par_bands_runs_every_band_once_heaviest_first() {
        for threads in [1, 2, 3, 5] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out: Vec<u32> = (0..70).collect();
            let cost = |b: usize| (b * 37) % 5;
            let seen = Mutex::new(Vec::new());
            let sum = pool.install(|| {
                par_bands(&mut out, 8, cost, |b, band| {
                    seen.lock().unwrap().push((b, band[0], band.len()));
                    band.iter_mut().for_each(|v| *v += 1000);
                    (band.len() as u64, b)
                })
            });
            assert_eq!(sum, (70, (0..9).sum()), "{threads} threads");
            assert!(out.iter().enumerate().all(|(i, &v)| v == i as u32 + 1000));
            let mut seen = seen.into_inner().unwrap();
            if threads == 1 {
                let order: Vec<usize> = seen.iter().map(|s| s.0).collect();
                let mut expected: Vec<usize> = (0..9).collect();
                expected.sort_by_key(|&b| std::cmp::Reverse(cost(b)));
                assert_eq!(order, expected);
            }
            seen.sort();
            let bands: Vec<(usize, u32, usize)> = (0..9)
                .map(|b| (b, 8 * b as u32, if b == 8 { 6 } else { 8 }))
                .collect();
            assert_eq!(seen, bands, "{threads} threads");
        }
    }
}
