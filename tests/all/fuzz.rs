//! Mutation fuzzing of the two file parsers a user feeds: the bundled scenarios' TOML with
//! random edits (values swapped for hostile ones, lines dropped or repeated, bytes cut), and
//! the NetCDF fixtures with random bytes overwritten or the file cut short. Every mutant is
//! parsed; one that parses is evaluated on the straight path. Nothing may panic.
//!
//! Cases per property: proptest's default (256), or `PROPTEST_CASES=N` for a longer run.

use crate::testkit;

use std::path::{Path, PathBuf};

use proptest::prelude::*;

use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::model::field::reader;
use asdplan::{Evaluation, Evaluator, Scenario};
use testkit::straight_control_points;

const SCENARIOS: [&str; 8] = [
    "scenarios/paper-open.toml",
    "scenarios/paper-fixed.toml",
    "scenarios/paper-propagated.toml",
    "scenarios/paper-moving.toml",
    "scenarios/double-gyre.toml",
    "scenarios/ship-forecast.toml",
    "tests/data/grids/cmems.toml",
    "tests/data/grids/projected.toml",
];

const GRIDS: [&str; 3] = [
    "tests/data/grids/cmems.nc",
    "tests/data/grids/hycom.nc",
    "tests/data/grids/projected.nc",
];

/// Tokens an edit puts in place of a value or between lines.
const TOKENS: [&str; 24] = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "0.0",
    "1e308",
    "-1e-308",
    "9223372036854775807",
    "\"\"",
    "[]",
    "[1.0]",
    "[nan, 1.0]",
    "[1e300, -1e300]",
    "{}",
    "true",
    "\"x.nc\"",
    "[[obstacles]]",
    "[[current.vortices]]",
    "[current.grid]",
    "knots = 1",
    "control_points = 1",
    "degree = 5",
    "theta_deg = [0.0, 0.0]",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One edit of a scenario's text.
#[derive(Debug, Clone)]
enum Edit {
    /// The value after the `n`-th `=` becomes a token.
    Value(usize, usize),
    /// Line `n` is dropped.
    Drop(usize),
    /// Line `n` is written twice.
    Repeat(usize),
    /// A token is inserted as a line before line `n`.
    Insert(usize, usize),
    /// The text is cut at a fraction (per mille) of its length.
    Cut(u16),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (0usize..64, 0..TOKENS.len()).prop_map(|(n, t)| Edit::Value(n, t)),
        1 => (0usize..64).prop_map(Edit::Drop),
        1 => (0usize..64).prop_map(Edit::Repeat),
        1 => (0usize..64, 0..TOKENS.len()).prop_map(|(n, t)| Edit::Insert(n, t)),
        1 => (0u16..1000).prop_map(Edit::Cut),
    ]
}

fn apply(text: &str, e: &Edit) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let n = lines.len().max(1);
    match *e {
        Edit::Value(k, t) => {
            let with_value: Vec<usize> = (0..lines.len())
                .filter(|&i| lines[i].contains('='))
                .collect();
            if let Some(&i) = with_value.get(k % with_value.len().max(1)) {
                let key = lines[i].split('=').next().unwrap_or("").to_string();
                lines[i] = format!("{key}= {}", TOKENS[t]);
            }
        }
        Edit::Drop(k) if !lines.is_empty() => {
            lines.remove(k % n);
        }
        Edit::Repeat(k) if !lines.is_empty() => {
            let l = lines[k % n].clone();
            lines.insert(k % n, l);
        }
        Edit::Insert(k, t) => lines.insert(k % (lines.len() + 1), TOKENS[t].to_string()),
        Edit::Cut(f) => {
            let joined = lines.join("\n");
            let mut at = joined.len() * f as usize / 1000;
            while !joined.is_char_boundary(at) {
                at -= 1;
            }
            return joined[..at].to_string();
        }
        _ => {}
    }
    lines.join("\n")
}

/// Evaluates the straight path of a scenario that parsed (the path every run starts from):
/// the evaluator takes it, and its verdict is whole (a feasible path has a finite time and
/// cost, an infeasible one an infinite cost; no NaN anywhere).
fn evaluate_straight(s: &Scenario) -> Result<(), TestCaseError> {
    let mut ev = CpuEvaluator::new(s);
    let mut out = [Evaluation::UNEVALUATED];
    let r = ev.evaluate(&straight_control_points(s), &mut out);
    prop_assert!(
        r.is_ok(),
        "a parsed scenario's straight path is refused: {r:?}"
    );
    let e = out[0];
    prop_assert!(!e.cost_s.is_nan(), "{e:?}");
    prop_assert!(e.travel_time_s.is_none_or(|t| t >= 0.0), "{e:?}");
    if e.feasible() {
        prop_assert!(
            e.cost_s.is_finite() && e.travel_time_s == Some(e.cost_s),
            "{e:?}"
        );
    } else {
        prop_assert!(e.cost_s.is_infinite(), "{e:?}");
    }
    Ok(())
}

/// A parser's refusal: a message that names the file it read, as every input error must.
fn refused_by_name(message: &str, file: &Path) -> Result<(), TestCaseError> {
    let name = file.file_name().unwrap().to_string_lossy();
    prop_assert!(
        message.contains(name.as_ref()),
        "the error does not name {name}: {message}"
    );
    Ok(())
}

proptest! {
    #[test]
    fn mutated_scenarios_parse_or_fail_cleanly(
        which in 0..SCENARIOS.len(),
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let path = root().join(SCENARIOS[which]);
        let text = std::fs::read_to_string(&path).unwrap();
        let mutant = edits.iter().fold(text, |t, e| apply(&t, e));
        // Parsed beside the original, so a relative grid file still resolves.
        match Scenario::from_toml(&mutant, &path) {
            Ok(s) => evaluate_straight(&s)?,
            Err(e) => refused_by_name(&e.to_string(), &path)?,
        }
    }

    #[test]
    fn mutated_netcdf_files_read_or_fail_cleanly(
        which in 0..GRIDS.len(),
        flips in proptest::collection::vec((0.0f64..1.0, any::<u8>()), 0..12),
        cut in proptest::option::of(0.0f64..1.0),
    ) {
        let original = root().join(GRIDS[which]);
        let mut bytes = std::fs::read(&original).unwrap();
        for (at, b) in &flips {
            let i = ((*at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            bytes[i] = *b;
        }
        if let Some(c) = cut {
            bytes.truncate((c * bytes.len() as f64) as usize);
        }
        let dir = tempdir();
        let nc = dir.join(original.file_name().unwrap());
        std::fs::write(&nc, &bytes).unwrap();
        // The library's refusal names what it could not read (the CLI adds the file, and
        // a scenario's error names it: below).
        if let Err(e) = reader::inspect(&nc, 0) {
            prop_assert!(!e.key.is_empty() && !e.message.is_empty(), "{e:?}");
        }
        let toml = std::fs::read_to_string(original.with_extension("toml")).unwrap();
        let read = Scenario::from_toml(&toml, &dir.join("mutant.toml"));
        std::fs::remove_dir_all(&dir).unwrap();
        match read {
            Ok(s) => evaluate_straight(&s)?,
            // The scenario text is fine: what the mutated file makes of it is refused,
            // naming the grid file (unreadable) or the scenario's key (S on what became
            // land), each under the scenario's own name.
            Err(e) => refused_by_name(&e.to_string(), &dir.join("mutant.toml"))?,
        }
    }
}

/// A fresh folder under the target directory (the test's own, removed after each case).
fn tempdir() -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "fuzz-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The mutations reach the code: an untouched file parses and a hostile value is refused
/// by name (so the properties above do not only ever see TOML syntax errors).
#[test]
fn the_mutations_reach_validation() {
    let path = root().join("scenarios/paper-fixed.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(Scenario::from_toml(&text, &path).is_ok());
    let speed = text
        .lines()
        .filter(|l| l.contains('='))
        .position(|l| l.starts_with("speed_mps"))
        .unwrap();
    let mutant = apply(&text, &Edit::Value(speed, 0));
    let err = Scenario::from_toml(&mutant, &path).unwrap_err().to_string();
    assert!(err.contains("vehicle.speed_mps"), "{err}");
    // A NetCDF file cut in half is refused, naming the key.
    let dir = tempdir();
    let bytes = std::fs::read(root().join(GRIDS[0])).unwrap();
    std::fs::write(dir.join("cmems.nc"), &bytes[..bytes.len() / 2]).unwrap();
    let toml = std::fs::read_to_string(root().join("tests/data/grids/cmems.toml")).unwrap();
    let err = Scenario::from_toml(&toml, &dir.join("mutant.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("current.grid.file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The properties above check both sides only if both occur: a fixed set of mutants of
/// each kind must hold parsers that accept and parsers that refuse (with no mutant parsing,
/// `mutated_scenarios_parse_or_fail_cleanly` would test the refusals alone).
#[test]
fn the_mutants_both_parse_and_fail() {
    let path = root().join(SCENARIOS[1]);
    let text = std::fs::read_to_string(&path).unwrap();
    let (mut parsed, mut refused) = (0, 0);
    for k in 0..TOKENS.len() {
        // Each token in place of each of the first few values, one edit a mutant.
        for line in 0..6 {
            let mutant = apply(&text, &Edit::Value(line, k));
            match Scenario::from_toml(&mutant, &path) {
                Ok(_) => parsed += 1,
                Err(_) => refused += 1,
            }
        }
    }
    assert!(
        parsed > 0 && refused > 0,
        "parsed {parsed}, refused {refused}"
    );
}

/// A scenario whose grid file is cut short names that file, not only the scenario (it said
/// "mutant.toml: variable `vo`: cannot be read", leaving the user to guess which file).
#[test]
fn a_truncated_grid_file_is_named_in_the_scenarios_error() {
    let original = root().join(GRIDS[0]);
    let bytes = std::fs::read(&original).unwrap();
    let dir = tempdir();
    let nc = dir.join(original.file_name().unwrap());
    std::fs::write(&nc, &bytes[..bytes.len() * 8 / 10]).unwrap();
    let toml = std::fs::read_to_string(original.with_extension("toml")).unwrap();
    let e = Scenario::from_toml(&toml, &dir.join("cut.toml"))
        .unwrap_err()
        .to_string();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        e.contains("cut.toml") && e.contains(&format!("reading {}", nc.display())),
        "{e}"
    );
}
