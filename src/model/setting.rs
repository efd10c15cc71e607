//! A setting out of its range: one error for the planner's settings and the baseline's, so
//! that every bad number reads the same way and the CLI treats them alike (exit code 2).

use std::fmt::Display;

/// The setting as the CLI spells it (`pop`, `spacing`), what it must be, and what it was.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key}: expected {expected}, got {got}")]
pub struct SettingError {
    pub key: &'static str,
    pub expected: &'static str,
    pub got: String,
}

/// `Ok` when `ok` holds, else the error naming `key`.
pub fn require(
    ok: bool,
    key: &'static str,
    expected: &'static str,
    got: impl Display,
) -> Result<(), SettingError> {
    if ok {
        Ok(())
    } else {
        Err(SettingError {
            key,
            expected,
            got: got.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_key_what_was_expected_and_the_value() {
        assert_eq!(require(true, "pop", "at least 2", 1), Ok(()));
        let e = require(false, "pop", "at least 2", 1).unwrap_err();
        assert_eq!(e.to_string(), "pop: expected at least 2, got 1");
        let e = require(false, "tol", "a finite number >= 0", f64::NAN).unwrap_err();
        assert_eq!(e.got, "NaN");
    }
}
