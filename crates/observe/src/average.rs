//! Block averages of correlated time series.

use serde::{Deserialize, Serialize};

/// A mean with its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Mean over all samples used.
    pub mean: f64,
    /// Standard error of the mean from block averages.
    pub err: f64,
    /// Samples used.
    pub samples: usize,
    /// Blocks used.
    pub blocks: usize,
}

/// Mean and standard error of a correlated series from `blocks` contiguous
/// blocks of equal length (the remainder at the start is dropped): the
/// standard error is `std(block means) / sqrt(blocks)`. Valid when a block is
/// longer than the correlation time; use few, long blocks. Returns `None`
/// when there are fewer than two samples per block or fewer than two blocks.
///
/// ```
/// let x: Vec<f64> = (0..100).map(|k| if k % 2 == 0 { 1.0 } else { 3.0 }).collect();
/// let e = rheodisk_observe::block_average(&x, 10).unwrap();
/// assert_eq!(e.mean, 2.0);
/// assert_eq!(e.err, 0.0); // every block of 10 has mean 2
/// ```
pub fn block_average(values: &[f64], blocks: usize) -> Option<Estimate> {
    if blocks < 2 || values.len() < 2 * blocks {
        return None;
    }
    let len = values.len() / blocks;
    let used = &values[values.len() - len * blocks..];
    let means: Vec<f64> = used
        .chunks_exact(len)
        .map(|c| c.iter().sum::<f64>() / len as f64)
        .collect();
    let mean = means.iter().sum::<f64>() / blocks as f64;
    let var = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (blocks - 1) as f64;
    Some(Estimate {
        mean,
        err: (var / blocks as f64).sqrt(),
        samples: used.len(),
        blocks,
    })
}
