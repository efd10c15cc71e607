//! Dates as ocean-model files and scenario files write them (MODEL.md §15): ISO 8601 for
//! `mission.start_time`, CF's `UNIT since DATE` for a time axis. Times are kept as seconds
//! since 1970-01-01T00:00:00 UTC on the proleptic Gregorian calendar, which is what CF's
//! `standard`/`gregorian` calendar is for every date after 1582 (ocean forecasts all are).
//!
//! Written here rather than taken from a date crate because the forms are CF's, not
//! RFC 3339's (`1950-1-1 0:0:0`, a space before the time, ` UTC` suffixes), and the rules
//! are a few lines: which suffixes mean UTC, which units and calendars are allowed.

/// An instant: seconds since 1970-01-01T00:00:00 UTC.
pub type Epoch = f64;

/// Days from 1970-01-01 to the proleptic Gregorian date `y-m-d` (Howard Hinnant's
/// `days_from_civil`).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

fn days_in_month(y: i64, m: i64) -> i64 {
    match m {
        4 | 6 | 9 | 11 => 30,
        2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        2 => 28,
        _ => 31,
    }
}

/// The civil date and time of an instant, `YYYY-MM-DDThh:mm:ssZ` (seconds rounded down):
/// for reports and `grid-info`.
pub fn format(t: Epoch) -> String {
    let secs = t.floor() as i64;
    let days = secs.div_euclid(86_400);
    let sod = secs.rem_euclid(86_400);
    // civil_from_days, the inverse of days_from_civil.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        sod / 3600,
        sod / 60 % 60,
        sod % 60
    )
}

/// A trailing UTC offset of a time of day (`+01:00`, `-0530`, `+1`, as ISO 8601 and UDUNITS
/// write it): the time without it, and the offset in seconds (east of UTC positive).
fn split_offset(time: &str) -> Result<(&str, f64), ()> {
    let Some(at) = time.rfind(['+', '-']) else {
        return Ok((time, 0.0));
    };
    let (clock, zone) = (time[..at].trim_end(), &time[at + 1..]);
    let sign = if time[at..].starts_with('-') {
        -1.0
    } else {
        1.0
    };
    let (h, m) = match zone.split_once(':') {
        Some((h, m)) => (h, m),
        None if zone.len() == 4 => zone.split_at(2),
        None => (zone, "0"),
    };
    let num = |p: &str| -> Result<f64, ()> {
        if p.is_empty() || p.len() > 2 || !p.bytes().all(|b| b.is_ascii_digit()) {
            return Err(());
        }
        p.parse::<f64>().map_err(|_| ())
    };
    let (h, m) = (num(h)?, num(m)?);
    if h > 14.0 || m > 59.0 {
        return Err(());
    }
    Ok((clock, sign * (h * 3600.0 + m * 60.0)))
}

/// Parses a date with an optional time of day and an optional zone: `2026-12-13`,
/// `2026-12-13T06:00:00Z`, `1950-01-01 00:00:00`, `2000-1-1 0:0:0.0 UTC`, `...+00:00`. A UTC
/// offset (`...T06:00:00+02:00`, MODEL.md §17) is applied: the instant is the same in UTC.
pub fn parse_date(text: &str) -> Result<Epoch, String> {
    let s = text.trim();
    let bad = || format!("`{text}` is not a date `YYYY-MM-DD[Thh:mm[:ss]][Z|+hh:mm]`");
    // Strip a UTC marker, then split date from time at 'T' or a space.
    let mut body = s;
    for suffix in [" UTC", "UTC", "Z", "z", "+00:00", "+0000", " +00:00", "+00"] {
        if let Some(b) = body.strip_suffix(suffix) {
            body = b.trim_end();
            break;
        }
    }
    let (date, time) = match body.find(['T', ' ']) {
        Some(i) => (&body[..i], body[i + 1..].trim()),
        None => (body, ""),
    };
    // A date may start with '-' only for negative years, which no forecast has.
    let parts: Vec<&str> = date.split('-').collect();
    if parts.len() != 3 {
        return Err(bad());
    }
    let num = |p: &str| -> Result<i64, String> {
        if p.is_empty() || p.len() > 4 || !p.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad());
        }
        p.parse::<i64>().map_err(|_| bad())
    };
    let (y, mo, d) = (num(parts[0])?, num(parts[1])?, num(parts[2])?);
    if !(1..=12).contains(&mo) || d < 1 || d > days_in_month(y, mo) {
        return Err(bad());
    }
    let mut seconds = 0.0;
    let (time, offset) = split_offset(time).map_err(|_| {
        format!("`{text}` has a time-zone offset that is not `+hh:mm` (or `-hh:mm`)")
    })?;
    if !time.is_empty() {
        let hms: Vec<&str> = time.split(':').collect();
        if hms.len() < 2 || hms.len() > 3 {
            return Err(bad());
        }
        let (h, mi) = (num(hms[0])?, num(hms[1])?);
        let sec = match hms.get(2) {
            Some(sx) => {
                let (int, frac) = sx.split_once('.').unwrap_or((sx, ""));
                if !frac.bytes().all(|b| b.is_ascii_digit()) {
                    return Err(bad());
                }
                num(int)? as f64 + format!("0.{frac}0").parse::<f64>().map_err(|_| bad())?
            }
            None => 0.0,
        };
        if h > 23 || mi > 59 || sec >= 60.0 {
            return Err(bad());
        }
        seconds = (h * 3600 + mi * 60) as f64 + sec;
    }
    Ok(days_from_civil(y, mo, d) as f64 * 86_400.0 + seconds - offset)
}

/// A CF time axis's `units` and `calendar`: the seconds per unit and the reference instant,
/// `None` for plain seconds with no date (an unnamed epoch).
pub fn parse_units(units: &str, calendar: Option<&str>) -> Result<(f64, Option<Epoch>), String> {
    if let Some(c) = calendar {
        let c = c.trim().to_ascii_lowercase();
        if !matches!(c.as_str(), "standard" | "gregorian" | "proleptic_gregorian") {
            return Err(format!(
                "calendar `{c}` is not supported (expected standard, gregorian or \
                 proleptic_gregorian)"
            ));
        }
    }
    let lower = units.trim();
    // Plain seconds with no date, as CROCO writes: an unnamed epoch (MODEL.md §17).
    if matches!(lower, "second" | "seconds" | "s") {
        return Ok((1.0, None));
    }
    let Some((unit, date)) = lower.split_once(" since ") else {
        return Err(format!(
            "units `{units}` are not `UNIT since DATE` (or plain `second`)"
        ));
    };
    let scale = match unit.trim().to_ascii_lowercase().as_str() {
        "seconds" | "second" | "secs" | "sec" | "s" => 1.0,
        "minutes" | "minute" | "mins" | "min" => 60.0,
        "hours" | "hour" | "hrs" | "hr" | "h" => 3600.0,
        "days" | "day" | "d" => 86_400.0,
        other => {
            return Err(format!(
                "time unit `{other}` is not seconds, minutes, hours or days"
            ));
        }
    };
    Ok((scale, Some(parse_date(date)?)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_instants() {
        assert_eq!(parse_date("1970-01-01").unwrap(), 0.0);
        // 2000-01-01 is 10957 days after 1970-01-01.
        assert_eq!(
            parse_date("2000-01-01T00:00:00Z").unwrap(),
            10_957.0 * 86_400.0
        );
        assert_eq!(
            parse_date("2000-1-1 0:0:0 UTC").unwrap(),
            10_957.0 * 86_400.0
        );
        // 1950-01-01 is 7305 days before 1970-01-01.
        assert_eq!(
            parse_date("1950-01-01 00:00:00").unwrap(),
            -7305.0 * 86_400.0
        );
        assert_eq!(
            parse_date("2026-12-13T06:30:15.5Z").unwrap(),
            (days_from_civil(2026, 12, 13) * 86_400) as f64 + 6.0 * 3600.0 + 30.0 * 60.0 + 15.5
        );
        assert_eq!(parse_date("2024-02-29").unwrap(), 19_782.0 * 86_400.0);
        assert_eq!(
            format(parse_date("2026-12-13T06:00:00Z").unwrap()),
            "2026-12-13T06:00:00Z"
        );
        assert_eq!(format(-7305.0 * 86_400.0), "1950-01-01T00:00:00Z");
        // An offset from UTC names the same instant in UTC: 06:00 at +02:00 is 04:00Z.
        let at = |t: &str| format(parse_date(t).unwrap());
        assert_eq!(at("2026-12-13T06:00:00+02:00"), "2026-12-13T04:00:00Z");
        assert_eq!(at("2026-12-13 06:00:00 -0530"), "2026-12-13T11:30:00Z");
        assert_eq!(at("1970-01-01 00:00:00 +00:00"), "1970-01-01T00:00:00Z");
        assert_eq!(at("2026-12-13T00:30+1"), "2026-12-12T23:30:00Z");
    }

    #[test]
    fn bad_dates_are_refused() {
        for bad in [
            "",
            "2026-13-01",
            "2026-02-29",
            "2026-12-13T25:00",
            "2026-12-13T06:00:00+2:0000",
            "2026-12-13T06:00:00+15:00",
            "yesterday",
            "2026/12/13",
            "2026-12-13T06",
        ] {
            assert!(parse_date(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn cf_units() {
        assert_eq!(
            parse_units("hours since 1950-01-01 00:00:00", None).unwrap(),
            (3600.0, Some(-7305.0 * 86_400.0))
        );
        assert_eq!(
            parse_units("days since 2000-01-01T00:00:00Z", Some("gregorian")).unwrap(),
            (86_400.0, Some(10_957.0 * 86_400.0))
        );
        // UDUNITS and CF allow an offset on the reference date (MODEL.md §17).
        assert_eq!(
            parse_units("seconds since 1970-01-01 00:00:00 +01:00", None).unwrap(),
            (1.0, Some(-3600.0))
        );
        // Plain seconds, no date: an axis of its own (CROCO).
        assert_eq!(parse_units("second", None).unwrap(), (1.0, None));
        assert!(parse_units("hours since 1950-01-01", Some("noleap")).is_err());
        assert!(parse_units("fortnights since 1950-01-01", None).is_err());
        assert!(parse_units("hours", None).is_err());
    }
}
