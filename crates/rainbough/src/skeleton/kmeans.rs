//! Seeded K-means (Lloyd's iterations from a k-means++ start).

use glam::DVec3;
use rand::RngExt;
use rand_pcg::Pcg64;

/// Cluster centres and the cluster of every point.
#[derive(Clone, Debug)]
pub struct Clusters {
    /// Centres.
    pub centres: Vec<DVec3>,
    /// Cluster index of each point.
    pub labels: Vec<usize>,
}

/// Clusters `points` into `k` groups; deterministic for a given generator
/// state. Empty clusters are dropped.
#[must_use]
pub fn kmeans(points: &[DVec3], k: usize, iterations: usize, rng: &mut Pcg64) -> Clusters {
    let k = k.clamp(1, points.len().max(1));
    // k-means++: each next centre with probability proportional to the
    // squared distance to the nearest chosen one.
    let mut centres = vec![points[rng.random_range(0..points.len())]];
    let mut d2: Vec<f64> = points
        .iter()
        .map(|p| p.distance_squared(centres[0]))
        .collect();
    while centres.len() < k {
        let total: f64 = d2.iter().sum();
        if total <= 0.0 {
            break;
        }
        let mut pick = rng.random::<f64>() * total;
        let mut chosen = points.len() - 1;
        for (i, w) in d2.iter().enumerate() {
            if pick < *w {
                chosen = i;
                break;
            }
            pick -= w;
        }
        let c = points[chosen];
        centres.push(c);
        for (i, p) in points.iter().enumerate() {
            d2[i] = d2[i].min(p.distance_squared(c));
        }
    }
    let mut labels = vec![0usize; points.len()];
    for _ in 0..iterations {
        let mut changed = false;
        for (i, p) in points.iter().enumerate() {
            let mut best = (f64::INFINITY, 0);
            for (j, c) in centres.iter().enumerate() {
                let d = p.distance_squared(*c);
                if d < best.0 {
                    best = (d, j);
                }
            }
            if labels[i] != best.1 {
                labels[i] = best.1;
                changed = true;
            }
        }
        let mut sum = vec![DVec3::ZERO; centres.len()];
        let mut count = vec![0usize; centres.len()];
        for (i, p) in points.iter().enumerate() {
            sum[labels[i]] += *p;
            count[labels[i]] += 1;
        }
        for j in 0..centres.len() {
            if count[j] > 0 {
                centres[j] = sum[j] / count[j] as f64;
            }
        }
        if !changed {
            break;
        }
    }
    // Drop empty clusters and renumber.
    let mut count = vec![0usize; centres.len()];
    for &l in &labels {
        count[l] += 1;
    }
    let mut remap = vec![usize::MAX; centres.len()];
    let mut kept = Vec::new();
    for (j, c) in centres.iter().enumerate() {
        if count[j] > 0 {
            remap[j] = kept.len();
            kept.push(*c);
        }
    }
    for l in &mut labels {
        *l = remap[*l];
    }
    Clusters {
        centres: kept,
        labels,
    }
}
