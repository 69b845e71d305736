//! Numbers in messages, printed short.
//!
//! Rust's `{}` never uses an exponent, so `1e308` prints as 309 digits and `f64::MIN_POSITIVE` as
//! more than 300; an error message or an `allowed` range must stay readable. [`short`] prints the
//! shortest form that reads back as the same number, with an exponent below 1e-4 and from 1e16 on
//! (the thresholds of Rust's `{:?}` and of Python's `repr`); [`short_numbers`] does the same to the
//! long numbers in a message written elsewhere (optics, the file format, serde).

/// `x` in its shortest round-trip form: `0.5`, `2000`, `1e308`, `1e-12`, `-0`, `NaN`, `inf`.
pub fn short(x: f64) -> String {
    // `{:?}` is the shortest round-trip form and switches to an exponent outside [1e-4, 1e16);
    // it only adds a `.0` to whole numbers, which a message does not need.
    let s = format!("{x:?}");
    match s.strip_suffix(".0") {
        Some(whole) => whole.to_owned(),
        None => s,
    }
}

/// An estimate (seconds, bytes) in a message: rounded to three significant digits, then
/// [`short`], so that `4140931697.7057605` reads `4140000000` and `766.2345` reads `766`. An
/// estimate's later digits are noise; a limit or a value the caller sent is printed by [`short`].
pub fn estimate(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return short(x);
    }
    short(format!("{x:.2e}").parse::<f64>().unwrap_or(x))
}

/// Longest run of digits (and one decimal point) that [`short_numbers`] leaves as it is: no
/// shortest round-trip form in plain notation is longer unless its magnitude is extreme.
const LONGEST_PLAIN: usize = 24;

/// `text` with every float longer than 24 characters in plain notation rewritten by [`short`].
/// A run of digits next to a letter or `_` (part of an id or a name), or with more significant
/// digits than a float prints, is left alone.
pub fn short_numbers(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let mut copied = 0;
    while i < b.len() {
        if !b[i].is_ascii_digit() || (i > 0 && is_word(b[i - 1])) {
            i += 1;
            continue;
        }
        let start = i;
        let mut dot = false;
        while i < b.len() && (b[i].is_ascii_digit() || (b[i] == b'.' && !dot)) {
            dot |= b[i] == b'.';
            i += 1;
        }
        // A sentence's full stop is not part of the number.
        let end = if b[i - 1] == b'.' { i - 1 } else { i };
        let run = &text[start..end];
        if run.len() > LONGEST_PLAIN
            && !b.get(i).is_some_and(|&c| is_word(c))
            && is_float_output(run)
            && let Ok(v) = run.parse::<f64>()
        {
            out.push_str(&text[copied..start]);
            out.push_str(&short(v));
            copied = end;
        }
    }
    out.push_str(&text[copied..]);
    out
}

/// Whether `run` looks like a float printed in plain notation: at most 17 significant digits
/// (an f64's shortest form has no more), the rest zeros. Long runs of other digits (part of an
/// id, say) do not.
fn is_float_output(run: &str) -> bool {
    let digits: String = run.chars().filter(|c| *c != '.').collect();
    digits.trim_matches('0').len() <= 17
}

fn is_word(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_keep_three_significant_digits() {
        assert_eq!(estimate(4140931697.7057605), "4140000000");
        assert_eq!(estimate(766.2345), "766");
        assert_eq!(estimate(0.012345), "0.0123");
        assert_eq!(estimate(2.5e20), "2.5e20");
        assert_eq!(estimate(0.0), "0");
        assert_eq!(estimate(f64::INFINITY), "inf");
    }

    #[test]
    fn short_forms() {
        for (x, s) in [
            (0.5, "0.5"),
            (2000.0, "2000"),
            (1e308, "1e308"),
            (1e-12, "1e-12"),
            (1.5e-5, "1.5e-5"),
            (0.0001, "0.0001"),
            (1e15, "1000000000000000"),
            (1e16, "1e16"),
            (-3.25, "-3.25"),
            (-0.0, "-0"),
            (0.1 + 0.2, "0.30000000000000004"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
            (f64::MAX, "1.7976931348623157e308"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(short(x), s);
            if x.is_finite() {
                assert_eq!(s.parse::<f64>().unwrap(), x, "{s} reads back");
            }
        }
    }

    #[test]
    fn long_numbers_in_a_message_are_shortened() {
        let m = format!(
            "x = {} is outside the allowed range [{}, {}]",
            -1e300,
            f64::MIN_POSITIVE,
            f64::MAX
        );
        assert!(m.len() > 600);
        assert_eq!(
            short_numbers(&m),
            "x = -1e300 is outside the allowed range [2.2250738585072014e-308, 1.7976931348623157e308]"
        );
        let m = format!(
            "invalid type: floating point `{}.0`, expected a string",
            1e308
        );
        assert_eq!(
            short_numbers(&m),
            "invalid type: floating point `1e308`, expected a string"
        );
        assert_eq!(short_numbers(&format!("got {}.", 1e100)), "got 1e100.");
        // Short numbers, ids and names stay as they are.
        for m in [
            "550 is out of range (100 to 100000 nm)",
            "0.30000000000000004 is out of range",
            "table 0123456789012345678901234567890123456789012345678901234567890123",
            "x_12345678901234567890123456789 and 12345678901234567890123456789a",
            "",
            "a.b. 1.2.3",
        ] {
            assert_eq!(short_numbers(m), m);
        }
    }
}
