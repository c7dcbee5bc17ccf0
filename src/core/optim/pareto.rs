//! Non-dominated sorting of two maximised objectives in O(N log N).

/// Indices of the points not dominated by any other (both coordinates maximised), in order of
/// decreasing first coordinate. A point is dominated when another is at least as good in both
/// and strictly better in one; exact duplicates of a non-dominated point are all kept.
pub fn non_dominated(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    order.sort_by(|&a, &b| {
        points[b]
            .0
            .total_cmp(&points[a].0)
            .then(points[b].1.total_cmp(&points[a].1))
    });
    let mut out: Vec<usize> = Vec::new();
    let mut best: Option<(f64, f64)> = None;
    for i in order {
        let p = points[i];
        match best {
            None => {
                out.push(i);
                best = Some(p);
            }
            Some(b) if p.1 > b.1 => {
                out.push(i);
                best = Some(p);
            }
            Some(b) if p == b => out.push(i),
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn dominates(q: (f64, f64), p: (f64, f64)) -> bool {
        q.0 >= p.0 && q.1 >= p.1 && (q.0 > p.0 || q.1 > p.1)
    }

    proptest! {
        #[test]
        fn front_members_are_undominated_and_every_other_point_is_dominated(
            pts in proptest::collection::vec((0u8..20, 0u8..20), 0..60)
        ) {
            // Small integer grids force ties, the hard case for the sweep.
            let pts: Vec<(f64, f64)> = pts.into_iter().map(|(a, b)| (a as f64, b as f64)).collect();
            let front = non_dominated(&pts);
            for (i, &p) in pts.iter().enumerate() {
                let dominated = pts.iter().any(|&q| dominates(q, p));
                prop_assert_eq!(front.contains(&i), !dominated, "point {:?}", p);
            }
        }
    }
}
