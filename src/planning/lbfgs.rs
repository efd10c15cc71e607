//! The L-BFGS two-loop recursion, shared by the graph baseline's refinement (over waypoints)
//! and the planner's polish (over genes).

/// `a . b`.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The L-BFGS two-loop recursion: `-H g` from the stored `(s, y)` pairs.
pub fn direction(g: &[f64], mem: &[(Vec<f64>, Vec<f64>)]) -> Vec<f64> {
    if g.iter().any(|v| !v.is_finite()) {
        return g
            .iter()
            .map(|&v| if v.is_finite() { -v } else { 0.0 })
            .collect();
    }
    let mut q = g.to_vec();
    let mut alphas = Vec::with_capacity(mem.len());
    for (s, y) in mem.iter().rev() {
        let rho = 1.0 / dot(y, s);
        let a = rho * dot(s, &q);
        for (qi, yi) in q.iter_mut().zip(y) {
            *qi -= a * yi;
        }
        alphas.push((rho, a));
    }
    if let Some((s, y)) = mem.last() {
        let gamma = dot(s, y) / dot(y, y);
        q.iter_mut().for_each(|v| *v *= gamma);
    }
    for ((s, y), (rho, a)) in mem.iter().zip(alphas.into_iter().rev()) {
        let b = rho * dot(y, &q);
        for (qi, si) in q.iter_mut().zip(s) {
            *qi += (a - b) * si;
        }
    }
    q.iter().map(|v| -v).collect()
}
