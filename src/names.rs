//! Values chosen by name from a fixed set (a tangent estimator, a shading mode, a view, a PNG compression), and
//! the one error a name that is none of them gives.

/// A name that is none of a fixed set's: what was being named, the name given, and the names allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{}`: expected {expected}", crate::echo::text(name))]
pub struct UnknownName {
    /// What the name was for (`estimator`, `shading mode`, `view`, `PNG compression`).
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The names allowed, as a sentence lists them (`front, side, top or iso`).
    pub expected: &'static str,
}

/// The member of `all` whose `name` is `s` (trimmed, in any case), or the [`UnknownName`] saying `what` it
/// names and the names `expected`.
pub(crate) fn find<T: Copy>(
    all: &[T],
    name: impl Fn(T) -> &'static str,
    s: &str,
    what: &'static str,
    expected: &'static str,
) -> Result<T, UnknownName> {
    all.iter()
        .copied()
        .find(|&v| name(v).eq_ignore_ascii_case(s.trim()))
        .ok_or_else(|| UnknownName {
            what,
            name: s.to_string(),
            expected,
        })
}
