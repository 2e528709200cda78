//! Stability over initialisations: the segmentation coefficient of variation (3.14) and a
//! runner of N seeds in parallel.

use rayon::prelude::*;

use crate::engine::{CvtOutput, Observer, run};
use crate::error::CvtError;
use crate::neighbourhood::Neighbourhood;
use crate::params::{CvtParams, Init};
use crate::points::Points;

/// SCV (3.14) in percent: the population standard deviation of the minimised energies over
/// their mean, × 100. NaN for no energies.
pub fn scv(energies: &[f64]) -> f64 {
    let n = energies.len() as f64;
    let mean = energies.iter().sum::<f64>() / n;
    let var = energies.iter().map(|e| (e - mean) * (e - mean)).sum::<f64>() / n;
    var.sqrt() / mean * 100.0
}

/// Runs `p` once per seed (the seed replaces the one of a random or k-means++ `init`; given
/// generators make every run the same), in parallel, results in seed order.
pub fn run_seeds(
    points: &Points,
    nbhd: &Neighbourhood,
    p: &CvtParams,
    seeds: &[u64],
    observer: &dyn Observer,
) -> Result<Vec<CvtOutput>, CvtError> {
    seeds
        .par_iter()
        .map(|&seed| {
            let mut q = p.clone();
            q.init = match &p.init {
                Init::Random { .. } => Init::Random { seed },
                Init::KMeansPlusPlus { .. } => Init::KMeansPlusPlus { seed },
                given => given.clone(),
            };
            run(points, nbhd, &q, observer)
        })
        .collect()
}
