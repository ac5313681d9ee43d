//! User text and numbers as error messages show them: control characters escaped (a terminal never receives an
//! escape sequence or a NUL from a file), long text cut (a 50 MB token is not echoed whole), and numbers in their
//! shortest round-trip form with an exponent where that is shorter (`1e300`, not 301 digits).

/// The most characters of user text an error message repeats.
pub const MAX_ECHO_CHARS: usize = 80;

/// `s` as an error message may show it: control characters (and the byte-order mark) written as escapes such
/// as `\u{1b}`, and everything past [`MAX_ECHO_CHARS`] characters replaced by `…`.
pub fn text(s: &str) -> String {
    let mut out = String::new();
    for (n, c) in s.chars().enumerate() {
        if n == MAX_ECHO_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() || c == '\u{feff}' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// `v` in its shortest form that reads back to the same `f64`: plain decimals for magnitudes from 1e-5 up to
/// 1e16 (`0.1`, `-1`, `250000`), an exponent beyond them (`1e-7`, `1e300`); `NaN` and `inf` as Rust writes them.
pub fn number(v: f64) -> String {
    shortest(v, v.abs())
}

/// [`number`] for an `f32`: its shortest form as an `f32` (`1e-45`, not the `f64` expansion of the same bits).
pub fn number_f32(v: f32) -> String {
    shortest(v, f64::from(v.abs()))
}

/// Rust's shortest round-trip `Display` or `LowerExp` of `v`, by its magnitude `a` (NaN and infinities, and
/// zero, in plain form).
fn shortest<T: std::fmt::Display + std::fmt::LowerExp>(v: T, a: f64) -> String {
    if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}
