//! A calendar day as people type it: ISO `YYYY-MM-DD` (`2026-12-23`) or day first with
//! dots, `DD.MM.YYYY` (`23.12.2026`, also `D.M.YYYY`: `5.1.2026`). One reader for every
//! field that takes a bare day (a session's `date`, the day of a recording's
//! `recorded_at`); a day is stored and answered as `YYYY-MM-DD` ([`iso`]).

use std::fmt;

/// The typed forms of a day, with an example each, as every refusal names them.
pub const DAY_FORMS: &str = "YYYY-MM-DD (e.g. 2026-12-23) or DD.MM.YYYY (e.g. 23.12.2026)";

/// Which of the two forms a day was typed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DayForm {
    /// `2026-12-23`: two-digit month and day.
    Iso,
    /// `23.12.2026` or `5.1.2026`: day first, one or two digits for day and month.
    Dotted,
}

/// Why a text is not a day.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BadDay {
    /// The text has neither form (`yesterday`, `2026-12-2323.12.2026`).
    Unreadable(String),
    /// The shape is right but the calendar has no such day; `why` in words.
    NotInCalendar { text: String, why: String },
}

impl fmt::Display for BadDay {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BadDay::Unreadable(text) => write!(
                f,
                "{} is not a day in a form this field understands: write it as {DAY_FORMS}",
                quote(text)
            ),
            BadDay::NotInCalendar { text, why } => write!(
                f,
                "{} is not a date in the calendar: {why}; write it as {DAY_FORMS}",
                quote(text)
            ),
        }
    }
}

impl std::error::Error for BadDay {}

/// The text quoted for a message, cut to 40 characters.
fn quote(text: &str) -> String {
    let cut: String = text.chars().take(40).collect();
    if cut.len() < text.len() {
        format!("\"{cut}…\"")
    } else {
        format!("\"{cut}\"")
    }
}

/// The day `text` names, surrounding spaces ignored, in either form of [`DAY_FORMS`].
pub fn parse_day(text: &str) -> Result<time::Date, BadDay> {
    let text = text.trim();
    let (year, month, day, _) =
        day_parts(text).ok_or_else(|| BadDay::Unreadable(text.to_string()))?;
    calendar_day(year, month, day).map_err(|why| BadDay::NotInCalendar {
        text: text.to_string(),
        why,
    })
}

/// `(year, month, day, form)` of a text in either form, not checked against the calendar;
/// `None` when the text has neither shape. The text is taken as it is (not trimmed).
pub fn day_parts(text: &str) -> Option<(i32, u8, u8, DayForm)> {
    let parts = |sep: char| -> Option<[&str; 3]> {
        let mut it = text.split(sep);
        let out = [it.next()?, it.next()?, it.next()?];
        it.next().is_none().then_some(out)
    };
    let (y, m, d, form) = if let Some([y, m, d]) = parts('-') {
        (
            digits(y, 4..=4)?,
            digits(m, 2..=2)?,
            digits(d, 2..=2)?,
            DayForm::Iso,
        )
    } else if let Some([d, m, y]) = parts('.') {
        (
            digits(y, 4..=4)?,
            digits(m, 1..=2)?,
            digits(d, 1..=2)?,
            DayForm::Dotted,
        )
    } else {
        return None;
    };
    // Month and day have at most two digits, so they fit in a u8.
    Some((i32::from(y), m as u8, d as u8, form))
}

/// A group of `len` ASCII digits, as a number.
pub fn digits(s: &str, len: std::ops::RangeInclusive<usize>) -> Option<u16> {
    if len.contains(&s.len()) && s.bytes().all(|b| b.is_ascii_digit()) {
        s.parse().ok()
    } else {
        None
    }
}

/// The day, or why the calendar has none such (in words: "there is no month 13 (months
/// are 1 to 12)", "February 2026 has no day 31 (it has 28 days)").
pub fn calendar_day(year: i32, month: u8, day: u8) -> Result<time::Date, String> {
    let month_of_year = time::Month::try_from(month)
        .map_err(|_| format!("there is no month {month} (months are 1 to 12)"))?;
    let days = month_of_year.length(year);
    if day == 0 || day > days {
        return Err(format!(
            "{month_of_year} {year} has no day {day} (it has {days} days)"
        ));
    }
    time::Date::from_calendar_date(year, month_of_year, day).map_err(|e| e.to_string())
}

/// The day as stored and answered: `2026-12-23`.
pub fn iso(date: time::Date) -> String {
    format!(
        "{:04}-{:02}-{:02}",
        date.year(),
        u8::from(date.month()),
        date.day()
    )
}

/// The day in the dotted form: `23.12.2026`.
pub fn dotted(date: time::Date) -> String {
    format!(
        "{:02}.{:02}.{:04}",
        date.day(),
        u8::from(date.month()),
        date.year()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn day(y: i32, m: u8, d: u8) -> time::Date {
        calendar_day(y, m, d).expect("a day")
    }

    #[test]
    fn both_forms_and_the_short_dotted_one_read_the_same_day() {
        for text in ["2026-12-23", "23.12.2026", " 23.12.2026 ", "\t2026-12-23\n"] {
            assert_eq!(parse_day(text), Ok(day(2026, 12, 23)), "{text:?}");
        }
        assert_eq!(parse_day("5.1.2026"), Ok(day(2026, 1, 5)));
        assert_eq!(parse_day("05.01.2026"), Ok(day(2026, 1, 5)));
        assert_eq!(parse_day("29.2.2028"), Ok(day(2028, 2, 29)));
    }

    #[test]
    fn other_shapes_are_unreadable_and_the_message_names_both_forms() {
        for text in [
            "",
            "2026-12-2323.12.2026",
            "yesterday",
            "2026-1-5",
            "23/12/2026",
            "2026/12/23",
            "23.12.26",
            "123.12.2026",
            "23.12.2026.",
            "+2026-12-23",
            "2026-12-23T09:30",
            "23 .12.2026",
            "２０２６-12-23",
        ] {
            let e = parse_day(text).expect_err(text);
            assert!(matches!(e, BadDay::Unreadable(_)), "{text:?}: {e:?}");
            let m = e.to_string();
            assert!(
                m.contains("YYYY-MM-DD") && m.contains("DD.MM.YYYY"),
                "{text:?}: {m}"
            );
            assert!(m.contains("2026-12-23") && m.contains("23.12.2026"), "{m}");
        }
        let m = parse_day("2026-12-2323.12.2026")
            .expect_err("glued")
            .to_string();
        assert!(
            m.starts_with("\"2026-12-2323.12.2026\" is not a day"),
            "{m}"
        );
    }

    #[test]
    fn impossible_days_are_refused_saying_why() {
        for (text, why) in [
            ("31.02.2026", "February 2026 has no day 31 (it has 28 days)"),
            ("29.02.2026", "February 2026 has no day 29 (it has 28 days)"),
            ("2026-13-01", "there is no month 13 (months are 1 to 12)"),
            ("0.1.2026", "January 2026 has no day 0"),
            ("2026-00-10", "there is no month 0"),
            ("31.04.2026", "April 2026 has no day 31 (it has 30 days)"),
        ] {
            let e = parse_day(text).expect_err(text);
            assert!(matches!(e, BadDay::NotInCalendar { .. }), "{text}: {e:?}");
            let m = e.to_string();
            assert!(m.contains(why) && m.contains(DAY_FORMS), "{text}: {m}");
        }
    }

    #[test]
    fn a_long_text_is_quoted_cut() {
        let m = parse_day(&"9".repeat(200)).expect_err("long").to_string();
        assert!(m.len() < 200, "{m}");
        assert!(m.contains('…'), "{m}");
    }

    #[test]
    fn the_written_forms() {
        assert_eq!(iso(day(2026, 1, 5)), "2026-01-05");
        assert_eq!(dotted(day(2026, 1, 5)), "05.01.2026");
        assert_eq!(iso(day(987, 3, 4)), "0987-03-04");
    }

    /// Any real day with a four-digit year.
    fn any_day() -> impl Strategy<Value = time::Date> {
        let first = time::Date::from_calendar_date(1, time::Month::January, 1)
            .expect("first")
            .to_julian_day();
        let last = time::Date::from_calendar_date(9999, time::Month::December, 31)
            .expect("last")
            .to_julian_day();
        (first..=last).prop_map(|j| time::Date::from_julian_day(j).expect("in range"))
    }

    proptest! {
        #[test]
        fn every_day_round_trips_through_both_forms(d in any_day()) {
            prop_assert_eq!(parse_day(&iso(d)), Ok(d));
            prop_assert_eq!(parse_day(&dotted(d)), Ok(d));
            let short = format!("{}.{}.{:04}", d.day(), u8::from(d.month()), d.year());
            prop_assert_eq!(parse_day(&short), Ok(d));
        }

        #[test]
        fn a_day_past_the_end_of_its_month_is_refused(
            y in 1i32..=9999,
            m in 1u8..=12,
            extra in 1u8..=5,
        ) {
            let month = time::Month::try_from(m).expect("month");
            let d = month.length(y) + extra;
            let e = parse_day(&format!("{d:02}.{m:02}.{y:04}"));
            prop_assert!(matches!(e, Err(BadDay::NotInCalendar { .. })), "{:?}", e);
            let e = parse_day(&format!("{y:04}-{m:02}-{d:02}"));
            prop_assert!(matches!(e, Err(BadDay::NotInCalendar { .. })), "{:?}", e);
        }

        #[test]
        fn a_month_past_twelve_is_refused(y in 1i32..=9999, m in 13u8..=99, d in 1u8..=28) {
            let e = parse_day(&format!("{y:04}-{m:02}-{d:02}"));
            prop_assert!(matches!(e, Err(BadDay::NotInCalendar { .. })), "{:?}", e);
            let e = parse_day(&format!("{d}.{m}.{y:04}"));
            prop_assert!(matches!(e, Err(BadDay::NotInCalendar { .. })), "{:?}", e);
        }

        #[test]
        fn any_text_reads_without_panicking(s in "\\PC{0,30}") {
            let _ = parse_day(&s);
        }
    }
}
