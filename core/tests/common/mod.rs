//! Helpers shared by core's integration tests.

/// Composite Simpson weight of node `k` of `n` (even) panels: 1, 4, 2, …, 4, 1
/// (times `h/3`).
pub fn simpson_weight(k: usize, n: usize) -> f64 {
    if k == 0 || k == n {
        1.0
    } else if k % 2 == 1 {
        4.0
    } else {
        2.0
    }
}
