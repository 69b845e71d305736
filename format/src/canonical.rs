//! The canonical byte form of a key: a restricted JSON that any language can reproduce.
//!
//! Rules (SPEC.md §7.2 is normative, this is its implementation):
//! - objects: keys sorted by their UTF-8 bytes, no whitespace anywhere, `{"a":1,"b":2}`;
//! - arrays: `[x,y]`, order kept;
//! - strings: `"` and `\` escaped as `\"` and `\\`, U+0000..U+001F as `\u00xx` (lowercase hex),
//!   everything else written as raw UTF-8;
//! - numbers: every number is an f64 rounded to 12 significant digits and printed as C's
//!   `printf("%.11e")` prints it (`1.00000000000e+01`, `-2.50000000000e-03`): one digit, a point,
//!   11 digits, `e`, a sign, at least two exponent digits — except that zero of either sign prints
//!   as `0.00000000000e+00`, where printf writes `-0.00000000000e+00` for −0 (so −0 and +0 give
//!   one id, as they always have). Non-finite values (which a valid key never holds) print as the
//!   strings `"NaN"`, `"Infinity"`, `"-Infinity"` so that the function is total.

use std::collections::BTreeMap;
use std::fmt::Write;

/// A canonical JSON value: numbers are f64, objects are sorted maps.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Str(String),
    Num(f64),
    Arr(Vec<Value>),
    Obj(BTreeMap<String, Value>),
}

impl Value {
    /// An object from `(key, value)` pairs.
    pub fn obj<const N: usize>(pairs: [(&str, Value); N]) -> Value {
        Value::Obj(pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
    }

    /// The canonical bytes of this value.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut s = String::new();
        self.write(&mut s);
        s.into_bytes()
    }

    fn write(&self, out: &mut String) {
        match self {
            Value::Str(s) => write_str(s, out),
            Value::Num(x) => out.push_str(&format_number(*x)),
            Value::Arr(v) => {
                out.push('[');
                for (i, x) in v.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    x.write(out);
                }
                out.push(']');
            }
            Value::Obj(m) => {
                // BTreeMap<String, _> iterates in byte order of the UTF-8 keys.
                out.push('{');
                for (i, (k, v)) in m.iter().enumerate() {
                    if i > 0 {
                        out.push(',');
                    }
                    write_str(k, out);
                    out.push(':');
                    v.write(out);
                }
                out.push('}');
            }
        }
    }
}

fn write_str(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Significant digits kept by the canonical number form.
pub const SIGNIFICANT_DIGITS: usize = 12;

/// Prints `x` rounded to 12 significant digits in C's `%.11e` form, −0 as 0; see the module docs.
///
/// ```
/// use glory_format::canonical::format_number;
/// assert_eq!(format_number(10.0), "1.00000000000e+01");
/// assert_eq!(format_number(-0.0), "0.00000000000e+00");
/// assert_eq!(format_number(0.1 + 0.2), "3.00000000000e-01");
/// assert_eq!(format_number(1.5e-300), "1.50000000000e-300");
/// ```
pub fn format_number(x: f64) -> String {
    if x.is_nan() {
        return "\"NaN\"".to_string();
    }
    if x.is_infinite() {
        return if x > 0.0 {
            "\"Infinity\""
        } else {
            "\"-Infinity\""
        }
        .to_string();
    }
    if x == 0.0 {
        return "0.00000000000e+00".to_string();
    }
    // Rust's `{:.11e}` rounds the exact binary value correctly (ties to even), as glibc's and
    // Python's `%.11e` do; only the exponent spelling differs ("e1" versus "e+01").
    let s = format!("{:.*e}", SIGNIFICANT_DIGITS - 1, x);
    let (mantissa, exp) = s
        .split_once('e')
        .expect("`{:e}` output always has an exponent");
    let exp: i32 = exp.parse().expect("`{:e}` exponent is an integer");
    let sign = if exp < 0 { '-' } else { '+' };
    format!("{mantissa}e{sign}{:02}", exp.unsigned_abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_match_c_printf() {
        // Expected strings are Python's `'%.11e' % x`.
        let cases = [
            (1.0, "1.00000000000e+00"),
            (400.0, "4.00000000000e+02"),
            (1.333, "1.33300000000e+00"),
            (-2.5e-3, "-2.50000000000e-03"),
            (1e100, "1.00000000000e+100"),
            (123456789012345.0, "1.23456789012e+14"),
            // Exact ties at the 12th digit round to even, as printf does.
            (1234567890125.0, "1.23456789012e+12"),
            (1234567890135.0, "1.23456789014e+12"),
            (9.999999999995e-7, "9.99999999999e-07"),
            (9.9999999999996e-7, "1.00000000000e-06"),
            (f64::MIN_POSITIVE / 4.0, "5.56268464627e-309"),
        ];
        for (x, want) in cases {
            assert_eq!(format_number(x), want, "{x:e}");
        }
    }

    #[test]
    fn strings_are_escaped_minimally() {
        let v = Value::Str("a\"b\\c\nd\u{1}é".into());
        assert_eq!(v.to_bytes(), "\"a\\\"b\\\\c\\u000ad\\u0001é\"".as_bytes());
    }

    #[test]
    fn objects_sort_keys() {
        let v = Value::obj([("b", Value::Num(1.0)), ("a", Value::Arr(vec![]))]);
        assert_eq!(v.to_bytes(), b"{\"a\":[],\"b\":1.00000000000e+00}");
    }
}
