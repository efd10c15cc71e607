//! Clamped uniform B-splines sampled at fixed parameters (MODEL.md §3).
//!
//! Every candidate path of a scenario is sampled at the same parameters `u_i`, so the basis
//! functions are computed once per scenario into a [`SplineTable`]; sampling a path is then
//! `k + 1` multiply-adds per point. The GPU evaluator uploads the same table.

/// The knot vector of MODEL.md §3 for `n + 1` control points and degree `k`: `k + 1` zeros,
/// `n - k` interior knots `j / (n - k + 1)`, `k + 1` ones.
pub fn clamped_uniform_knots(n: usize, k: usize) -> Vec<f64> {
    // Unreachable from input: a scenario's polygon has `m + 2 >= 3` points (`n >= 2`), and
    // its degree is validated to 1..=5 and used as `min(degree, m + 1) < n`.
    assert!(
        k >= 1 && k <= n,
        "degree {k} needs at least {} control points",
        k + 1
    );
    let interior = n - k;
    let mut t = vec![0.0; k + 1];
    t.extend((1..=interior).map(|j| j as f64 / (interior + 1) as f64));
    t.extend(std::iter::repeat_n(1.0, k + 1));
    t
}

/// The knot span `s` with `t[s] <= u < t[s + 1]` (the last non-empty span for `u = 1`).
fn find_span(t: &[f64], n: usize, k: usize, u: f64) -> usize {
    if u >= t[n + 1] {
        return n;
    }
    let mut s = k;
    while s < n && u >= t[s + 1] {
        s += 1;
    }
    s
}

/// The `k + 1` non-zero basis functions `N_{s-k..=s, k}(u)` (Cox-de Boor, "The NURBS Book"
/// A2.2), written into `out`.
fn basis(t: &[f64], s: usize, k: usize, u: f64, out: &mut [f64]) {
    let mut left = [0.0; 6];
    let mut right = [0.0; 6];
    out[0] = 1.0;
    for j in 1..=k {
        left[j] = u - t[s + 1 - j];
        right[j] = t[s + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            let tmp = out[r] / (right[r + 1] + left[j - r]);
            out[r] = saved + right[r + 1] * tmp;
            saved = left[j - r] * tmp;
        }
        out[j] = saved;
    }
}

/// The sampling parameters of MODEL.md §3: `u_0 = 0`, `u_i = i / (N + 1)`, `u_{N+1} = 1`.
pub fn sample_parameters(knots: usize) -> impl Iterator<Item = f64> {
    (0..knots + 2).map(move |i| {
        if i == knots + 1 {
            1.0
        } else {
            i as f64 / (knots + 1) as f64
        }
    })
}

/// The midpoint parameters of the segments between [`sample_parameters`]:
/// `(u_i + u_{i+1}) / 2` for the `N + 1` segments (MODEL.md §21's speed per segment).
pub fn midpoint_parameters(knots: usize) -> impl Iterator<Item = f64> {
    let u: Vec<f64> = sample_parameters(knots).collect();
    (0..knots + 1).map(move |i| 0.5 * (u[i] + u[i + 1]))
}

/// Basis weights of every sample point: point `i` is
/// `sum_{j=0..=k} weights[i][j] * P[first[i] + j]` over the control polygon `P`.
#[derive(Debug, Clone)]
pub struct SplineTable {
    /// Degree `k`.
    pub degree: usize,
    /// Number of control polygon points, `m + 2` (S and D included).
    pub polygon_len: usize,
    /// Index into the control polygon of each sample's first non-zero basis function.
    pub first: Vec<u32>,
    /// `(k + 1)` weights per sample, row-major.
    pub weights: Vec<f64>,
    /// The same weights column-major (weight `j` of every sample, then `j + 1`), for
    /// [`SplineTable::sample`]'s loops over the samples of one span.
    columns: Vec<f64>,
    /// Runs of consecutive samples with the same `first`: `(first, start, end)`.
    spans: Vec<(u32, u32, u32)>,
}

impl SplineTable {
    /// Table for a polygon of `polygon_len` points, degree `k`, sampled at `params`.
    pub fn new(polygon_len: usize, k: usize, params: impl Iterator<Item = f64>) -> SplineTable {
        let n = polygon_len - 1;
        let t = clamped_uniform_knots(n, k);
        let mut first = Vec::new();
        let mut weights = Vec::new();
        let mut w = [0.0; 6];
        for u in params {
            let s = find_span(&t, n, k, u);
            basis(&t, s, k, u, &mut w[..=k]);
            first.push((s - k) as u32);
            weights.extend_from_slice(&w[..=k]);
        }
        let samples = first.len();
        let columns = (0..=k)
            .flat_map(|j| (0..samples).map(move |i| (i, j)))
            .map(|(i, j)| weights[i * (k + 1) + j])
            .collect();
        let mut spans: Vec<(u32, u32, u32)> = Vec::new();
        for (i, &f) in first.iter().enumerate() {
            match spans.last_mut() {
                Some(last) if last.0 == f => last.2 = i as u32 + 1,
                _ => spans.push((f, i as u32, i as u32 + 1)),
            }
        }
        SplineTable {
            degree: k,
            polygon_len,
            first,
            weights,
            columns,
            spans,
        }
    }

    /// The table for a scenario's path family (MODEL.md §3).
    pub fn for_path(spec: &crate::model::scenario::PathSpec) -> SplineTable {
        SplineTable::new(
            spec.control_points + 2,
            spec.effective_degree(),
            sample_parameters(spec.knots),
        )
    }

    pub fn samples(&self) -> usize {
        self.first.len()
    }

    /// Samples the curve of the polygon `(px, py)` into `(xs, ys)`.
    pub fn sample(&self, px: &[f64], py: &[f64], xs: &mut [f64], ys: &mut [f64]) {
        // The evaluators size the polygon from this table's scenario: a mismatch is a bug
        // in this crate, never input.
        assert!(px.len() == self.polygon_len && py.len() == self.polygon_len);
        assert!(xs.len() == self.samples() && ys.len() == self.samples());
        #[cfg(target_arch = "x86_64")]
        if crate::simd::has_avx2() {
            // SAFETY: the processor has AVX2, as just checked.
            unsafe { self.sums_avx2(px, py, xs, ys) };
        } else {
            self.sums(px, py, xs, ys);
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.sums(px, py, xs, ys);
        // Exact endpoints whatever the rounding of the weights: the path starts at S and
        // ends at D.
        let last = self.polygon_len - 1;
        if let (Some(x), Some(y)) = (xs.first_mut(), ys.first_mut()) {
            *x = px[0];
            *y = py[0];
        }
        if let (Some(x), Some(y)) = (xs.last_mut(), ys.last_mut()) {
            *x = px[last];
            *y = py[last];
        }
    }

    /// [`SplineTable::sample`]'s sums compiled for AVX2 (the same operations; [`crate::simd`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn sums_avx2(&self, px: &[f64], py: &[f64], xs: &mut [f64], ys: &mut [f64]) {
        self.sums(px, py, xs, ys);
    }

    /// The sums `sum_j w_j P[first + j]`, `j` in order from 0, span by span: within a span
    /// the polygon points are the same, so the loop over its samples vectorises.
    #[inline(always)]
    fn sums(&self, px: &[f64], py: &[f64], xs: &mut [f64], ys: &mut [f64]) {
        match self.degree + 1 {
            1 => self.span_sums::<1>(px, py, xs, ys),
            2 => self.span_sums::<2>(px, py, xs, ys),
            3 => self.span_sums::<3>(px, py, xs, ys),
            4 => self.span_sums::<4>(px, py, xs, ys),
            5 => self.span_sums::<5>(px, py, xs, ys),
            _ => self.span_sums::<6>(px, py, xs, ys),
        }
    }

    #[inline(always)]
    fn span_sums<const W: usize>(&self, px: &[f64], py: &[f64], xs: &mut [f64], ys: &mut [f64]) {
        let n = self.samples();
        let col: [&[f64]; W] = std::array::from_fn(|j| &self.columns[j * n..(j + 1) * n]);
        for &(f, a, b) in &self.spans {
            let (f, a, b) = (f as usize, a as usize, b as usize);
            let p: [f64; W] = std::array::from_fn(|j| px[f + j]);
            let q: [f64; W] = std::array::from_fn(|j| py[f + j]);
            let (x, y) = (&mut xs[a..b], &mut ys[a..b]);
            let w: [&[f64]; W] = std::array::from_fn(|j| &col[j][a..b]);
            for i in 0..b - a {
                let (mut sx, mut sy) = (0.0, 0.0);
                for j in 0..W {
                    sx += w[j][i] * p[j];
                    sy += w[j][i] * q[j];
                }
                x[i] = sx;
                y[i] = sy;
            }
        }
    }

    /// The spline of the polygon `p` at this table's parameters, into `out`, with no endpoint
    /// made exact (a table at parameters other than the path's ends: the segments'
    /// midpoints, [`midpoint_parameters`]).
    pub fn values(&self, p: &[f64], out: &mut [f64]) {
        let w = self.degree + 1;
        assert!(p.len() == self.polygon_len);
        for (i, o) in out.iter_mut().enumerate() {
            let f = self.first[i] as usize;
            let row = &self.weights[i * w..i * w + w];
            *o = (0..w).map(|j| row[j] * p[f + j]).sum();
        }
    }

    /// Samples one coordinate of the polygon (a 3-D path's depth, MODEL.md §19) into `out`,
    /// with the same weights and the same exact endpoints as [`SplineTable::sample`].
    pub fn sample_axis(&self, p: &[f64], out: &mut [f64]) {
        let w = self.degree + 1;
        assert!(p.len() == self.polygon_len);
        for (i, o) in out.iter_mut().enumerate() {
            let f = self.first[i] as usize;
            let row = &self.weights[i * w..i * w + w];
            let mut acc = 0.0;
            for j in 0..w {
                acc += row[j] * p[f + j];
            }
            *o = acc;
        }
        if let Some(o) = out.first_mut() {
            *o = p[0];
        }
        if let Some(o) = out.last_mut() {
            *o = p[self.polygon_len - 1];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knot_vector_matches_model() {
        // m = 2 -> n = 3, k = 2: [0,0,0, 1/2, 1,1,1].
        assert_eq!(
            clamped_uniform_knots(3, 2),
            vec![0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0]
        );
        // k = n: Bezier, no interior knots.
        assert_eq!(
            clamped_uniform_knots(3, 3),
            vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]
        );
    }

    #[test]
    fn partition_of_unity_and_non_negativity() {
        for k in 1..=5 {
            let table = SplineTable::new(14, k, sample_parameters(997));
            for i in 0..table.samples() {
                let row = &table.weights[i * (k + 1)..(i + 1) * (k + 1)];
                let sum: f64 = row.iter().sum();
                assert!((sum - 1.0).abs() < 1e-14, "k {k} sample {i}: {sum}");
                assert!(row.iter().all(|&w| w >= -1e-15));
            }
        }
    }

    /// The span-by-span sums (vectorised, on AVX2 where there is one) give the row-major
    /// sums of `sample_axis` to the bit, for every degree.
    #[test]
    fn span_sums_are_the_row_sums() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 100.0
        };
        for k in 1..=5 {
            for (len, knots) in [(14, 997), (k + 1, 40), (30, 1152)] {
                let table = SplineTable::new(len, k, sample_parameters(knots));
                let px: Vec<f64> = (0..len).map(|_| rnd()).collect();
                let py: Vec<f64> = (0..len).map(|_| rnd()).collect();
                let n = table.samples();
                let (mut xs, mut ys) = (vec![0.0; n], vec![0.0; n]);
                table.sample(&px, &py, &mut xs, &mut ys);
                let (mut rx, mut ry) = (vec![0.0; n], vec![0.0; n]);
                table.sample_axis(&px, &mut rx);
                table.sample_axis(&py, &mut ry);
                assert_eq!((xs, ys), (rx, ry), "k {k}, polygon {len}, knots {knots}");
            }
        }
    }

    #[test]
    fn endpoints_are_start_and_goal() {
        let px = [1.0, 7.0, 3.0, 9.0, 60.0];
        let py = [1.0, 2.0, 40.0, 30.0, 80.0];
        let table = SplineTable::new(5, 3, sample_parameters(50));
        let (mut xs, mut ys) = (vec![0.0; 52], vec![0.0; 52]);
        table.sample(&px, &py, &mut xs, &mut ys);
        assert_eq!((xs[0], ys[0]), (1.0, 1.0));
        assert_eq!((xs[51], ys[51]), (60.0, 80.0));
        // And the weights themselves say so, before the exact endpoint assignment.
        assert_eq!(table.first[0], 0);
        assert!((table.weights[0] - 1.0).abs() < 1e-15);
        assert_eq!(table.first[51] as usize + 3, 4);
        assert!((table.weights[51 * 4 + 3] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn degree_one_is_the_control_polygon() {
        // Polygon of 5 points, k = 1: knots [0,0,1/4,1/2,3/4,1,1]; P_j sits at u = j/4.
        // N = 7 samples at i/8 hit every vertex and every edge midpoint.
        let px = [0.0, 4.0, 4.0, 10.0, 10.0];
        let py = [0.0, 0.0, 6.0, 6.0, 2.0];
        let table = SplineTable::new(5, 1, sample_parameters(7));
        let (mut xs, mut ys) = (vec![0.0; 9], vec![0.0; 9]);
        table.sample(&px, &py, &mut xs, &mut ys);
        for j in 0..5 {
            assert!((xs[2 * j] - px[j]).abs() < 1e-14 && (ys[2 * j] - py[j]).abs() < 1e-14);
        }
        for j in 0..4 {
            let mx = 0.5 * (px[j] + px[j + 1]);
            let my = 0.5 * (py[j] + py[j + 1]);
            assert!((xs[2 * j + 1] - mx).abs() < 1e-14 && (ys[2 * j + 1] - my).abs() < 1e-14);
        }
    }

    #[test]
    fn one_value_against_hand_computed_de_boor() {
        // Polygon P0..P3 = (0,0), (2,4), (6,4), (8,0); k = 2, knots [0,0,0,1/2,1,1,1].
        // At u = 1/4 (span 2): N_{0,2} = (1 - 2u)^2 = 1/4,
        // N_{1,2} = 2u(1 - 2u) + (1 - u) 2u ... by de Boor:
        //   level 1: a = (u - t1)/(t3 - t1) = 0.25/0.5 = 0.5 -> Q1 = 0.5 P0 + 0.5 P1 = (1, 2)
        //            a = (u - t2)/(t4 - t2) = 0.25/1.0 = 0.25 -> Q2 = 0.75 P1 + 0.25 P2 = (3, 4)
        //   level 2: a = (u - t2)/(t3 - t2) = 0.25/0.5 = 0.5 -> C = 0.5 Q1 + 0.5 Q2 = (2, 3).
        let px = [0.0, 2.0, 6.0, 8.0];
        let py = [0.0, 4.0, 4.0, 0.0];
        let table = SplineTable::new(4, 2, [0.25].into_iter());
        let (mut xs, mut ys) = ([0.0], [0.0]);
        // One sample is both first and last, so check the weights, not `sample`.
        let f = table.first[0] as usize;
        for j in 0..3 {
            xs[0] += table.weights[j] * px[f + j];
            ys[0] += table.weights[j] * py[f + j];
        }
        assert!(
            (xs[0] - 2.0).abs() < 1e-14 && (ys[0] - 3.0).abs() < 1e-14,
            "{xs:?} {ys:?}"
        );
        assert_eq!(
            table.weights,
            vec![0.25, 0.625, 0.125],
            "N_0 = 1/4, N_1 = 5/8, N_2 = 1/8"
        );
    }
}
