//! A study over an ensemble's members (MODEL.md §20, `montecarlo --over-members`): every
//! run's best path flown in each member in turn ([`super::RunRecord::members_s`]), and per
//! optimizer, scheme and member how those flights went: `members.csv` and the summary's
//! lines.

use std::collections::BTreeMap;

use serde::Serialize;

use super::RunRecord;

/// One optimizer and scheme's runs flown in one member.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MemberRow {
    pub algorithm: String,
    pub scheme: String,
    pub member: usize,
    pub runs: usize,
    /// Runs whose best path arrives in this member.
    pub arrived: usize,
    /// Over the runs that arrive: the mean, the median (the lower middle of an even count)
    /// and the latest arrival, s.
    pub mean_s: Option<f64>,
    pub median_s: Option<f64>,
    pub worst_s: Option<f64>,
}

/// The rows of `records` that were flown in members, each run once (the first record of a
/// seed, as the summary counts it), by optimizer, scheme and member.
pub fn member_rows(records: &[RunRecord]) -> Vec<MemberRow> {
    let mut seen = std::collections::HashSet::new();
    let mut groups: BTreeMap<(String, String), Vec<&Vec<Option<f64>>>> = BTreeMap::new();
    for r in records {
        if let Some(m) = &r.members_s
            && seen.insert(r.key())
        {
            let key = (r.algorithm.clone(), r.scheme.clone());
            groups.entry(key).or_default().push(m);
        }
    }
    let mut rows = Vec::new();
    for ((algorithm, scheme), runs) in groups {
        let members = runs.iter().map(|m| m.len()).max().unwrap_or(0);
        for member in 0..members {
            let mut t: Vec<f64> = runs
                .iter()
                .filter_map(|m| m.get(member).copied().flatten())
                .collect();
            t.sort_by(f64::total_cmp);
            let n = t.len();
            rows.push(MemberRow {
                algorithm: algorithm.clone(),
                scheme: scheme.clone(),
                member,
                runs: runs.len(),
                arrived: n,
                mean_s: (n > 0).then(|| t.iter().sum::<f64>() / n as f64),
                median_s: t.get(n.saturating_sub(1) / 2).copied(),
                worst_s: t.last().copied(),
            });
        }
    }
    rows
}

/// `members.csv`.
pub fn members_csv(rows: &[MemberRow]) -> String {
    let f = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x:.3}"));
    let mut s = "algorithm,scheme,member,runs,arrived,mean_s,median_s,worst_s\n".to_string();
    for r in rows {
        s += &format!(
            "{},{},{},{},{},{},{},{}\n",
            r.algorithm,
            r.scheme,
            r.member,
            r.runs,
            r.arrived,
            f(r.mean_s),
            f(r.median_s),
            f(r.worst_s)
        );
    }
    s
}

/// The summary's lines: per optimizer and scheme, each member's median arrival.
pub fn members_text(rows: &[MemberRow]) -> String {
    let mut s = String::new();
    let mut last: Option<(&str, &str)> = None;
    for r in rows {
        if last != Some((&r.algorithm, &r.scheme)) {
            s += &format!(
                "{}-{} flown in each member (median arrival of the runs' best paths; arrived/runs):\n",
                r.algorithm.to_uppercase(),
                r.scheme.to_uppercase()
            );
            last = Some((&r.algorithm, &r.scheme));
        }
        s += &format!(
            "  member {}: {} ({}/{})\n",
            r.member,
            r.median_s.map_or("-".into(), |t| format!("{t:.1} s")),
            r.arrived,
            r.runs
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::montecarlo::tests::rec;

    #[test]
    fn each_member_gets_its_runs_arrivals() {
        let with = |seed: u64, m: Vec<Option<f64>>| RunRecord {
            members_s: Some(m),
            ..rec("qpso", "open", seed, Some(1.0), 1, 1.0)
        };
        let rs = vec![
            with(0, vec![Some(10.0), Some(30.0)]),
            with(1, vec![Some(14.0), None]),
            with(2, vec![Some(12.0), Some(20.0)]),
            with(2, vec![Some(99.0), Some(99.0)]), // a duplicate: ignored
            rec("ga", "asd", 0, Some(1.0), 1, 1.0), // not flown in members
        ];
        let rows = member_rows(&rs);
        assert_eq!(rows.len(), 2);
        let (a, b) = (&rows[0], &rows[1]);
        assert_eq!((a.member, a.runs, a.arrived), (0, 3, 3));
        assert_eq!(
            (a.mean_s, a.median_s, a.worst_s),
            (Some(12.0), Some(12.0), Some(14.0))
        );
        // Member 1: 20 and 30 arrive (the lower middle of two is 20), run 1 fails.
        assert_eq!((b.member, b.arrived), (1, 2));
        assert_eq!(
            (b.mean_s, b.median_s, b.worst_s),
            (Some(25.0), Some(20.0), Some(30.0))
        );
        assert!(members_csv(&rows).contains("qpso,open,1,3,2,25.000,20.000,30.000"));
        assert!(members_text(&rows).contains("member 1: 20.0 s (2/3)"));
    }
}
