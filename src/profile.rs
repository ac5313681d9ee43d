//! Profile curves: the 2D polylines that get revolved, their text format, validation, and preparation
//! (merging near-duplicates, snapping to the axis, orienting solids).
//!
//! A profile is a polyline `C[0..n]` in the xy-plane with `x >= 0`: x is the radius, y the height. The
//! outside of the surface is to the **right of the direction of travel** (x right, y up): open profiles
//! are listed bottom to top, closed ones counter-clockwise.
//!
//! # Text format
//!
//! ```text
//! # a comment; blank lines are ignored
//! closed        # optional, alone on a line: the last point joins the first
//! 0.0 0.0       # one point per line: x y (spaces, tabs, or one comma between them)
//! 1.0, 0.5      # trailing comments are fine
//! ```
//!
//! [`parse`] is a pure function from text to [`Profile`] or a [`ProfileError`] that names the line and
//! the offending text; [`load`] adds the file name.
//!
//! # Analytic profiles
//!
//! [`Shape`] builds profiles of known curves (sphere, ellipsoid, torus, cylinder, cone) that carry their
//! exact derivative at every point, for the `analytic` tangent estimator and as closed-form references.

use std::f64::consts::{PI, TAU};
use std::path::Path;

use glam::DVec2;

use crate::echo;
use crate::location::Location;

/// Why a profile could not be read or used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read.
    #[error("{path}: cannot read: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A line that is neither a point, `closed`, a comment nor blank.
    #[error(
        "{at}: expected `x y` (two numbers) or `closed`, found `{}`",
        crate::echo::text(text)
    )]
    BadLine {
        /// Where.
        at: Location,
        /// The line as written.
        text: String,
    },
    /// A token that is not a number.
    #[error("{at}: `{}` is not a number", crate::echo::text(text))]
    NotANumber {
        /// Where.
        at: Location,
        /// The token.
        text: String,
    },
    /// NaN or infinity.
    #[error("{at}: {} is not a finite number", crate::echo::text(text))]
    NotFinite {
        /// Where.
        at: Location,
        /// The token.
        text: String,
    },
    /// A negative radius: the profile would cross the axis of revolution.
    #[error(
        "{at}: x = {} is negative: the profile crosses the axis (x is the radius and must be >= 0)",
        crate::echo::number(*x)
    )]
    NegativeRadius {
        /// Where.
        at: Location,
        /// The offending x.
        x: f64,
    },
    /// `closed` given twice.
    #[error("{at}: `closed` given twice")]
    DuplicateClosed {
        /// Where.
        at: Location,
    },
    /// Not enough distinct points to make a curve.
    #[error(
        "{source_name}: a{closed} profile needs at least {need} distinct points, found {found}"
    )]
    TooFewPoints {
        /// File name or `<input>`.
        source_name: String,
        /// " closed" or "n open".
        closed: &'static str,
        /// How many are needed.
        need: usize,
        /// How many distinct points there are (after merging near-duplicates).
        found: usize,
    },
    /// Too few points are left once those closer than the merge distance are merged.
    #[error(
        "{source_name}: only {found} of its {points} points lie farther apart than {} (the merge distance: the output's f32 coordinates cannot tell closer points apart), and a{closed} profile needs {need}: scale the profile up or move it nearer the origin",
        crate::echo::number(*distance)
    )]
    MergedAway {
        /// File name or `<input>`.
        source_name: String,
        /// " closed" or "n open".
        closed: &'static str,
        /// How many are needed.
        need: usize,
        /// How many are left.
        found: usize,
        /// How many there were.
        points: usize,
        /// The merge distance.
        distance: f64,
    },
    /// A coordinate beyond what the output's `f32` can hold.
    #[error(
        "{at}: {} is beyond the range of the output's f32 coordinates (at most {:e} in magnitude)",
        crate::echo::text(text),
        f32::MAX
    )]
    BeyondF32 {
        /// Where.
        at: Location,
        /// The token.
        text: String,
    },
    /// A first line that names columns instead of giving a point.
    #[error(
        "{at}: `{}` looks like a column header, not a point: start it with # to make it a comment",
        crate::echo::text(text)
    )]
    Header {
        /// Where.
        at: Location,
        /// The line.
        text: String,
    },
    /// Numbers written with decimal commas.
    #[error(
        "{at}: `{}` uses decimal commas; write the point as `{}` (a decimal point, the two numbers separated by a space)",
        crate::echo::text(text), crate::echo::text(&text.replace(',', "."))
    )]
    DecimalComma {
        /// Where.
        at: Location,
        /// The line.
        text: String,
    },
    /// A closed profile runs along the axis more than once, so it is not one solid.
    #[error(
        "{source_name}: the closed profile runs along the axis in {count} places; it can touch or run along it once at most"
    )]
    AlongAxisTwice {
        /// File name or `<input>`.
        source_name: String,
        /// How many axis edges.
        count: usize,
    },
    /// A solid (closed, or both ends on the axis) that encloses no area: it sweeps no volume.
    #[error(
        "{source_name}: the profile encloses no area (its points are collinear, retrace themselves, or lie on the axis), so it sweeps no solid"
    )]
    NoArea {
        /// File name or `<input>`.
        source_name: String,
    },
    /// Invalid preparation settings.
    #[error("merge tolerance {0} must be a finite number in [0, 0.01]")]
    BadTolerance(f64),
}

/// A profile curve: points, whether it is closed, and (for analytic profiles) exact derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    points: Vec<DVec2>,
    closed: bool,
    /// Exact one-sided derivatives `[incoming, outgoing]` per point (equal where the curve is smooth).
    derivatives: Option<Vec<[DVec2; 2]>>,
    source: String,
}

impl Profile {
    /// Parses the profile text format (see the module docs); errors name `<input>` and the line.
    ///
    /// # Examples
    ///
    /// ```
    /// use revolve::Profile;
    ///
    /// let profile = Profile::parse("# radius height\n0 0\n1 0\n1 1\n")?;
    /// assert_eq!(profile.points().len(), 3);
    /// let error = Profile::parse("0 0\n1 zero\n").unwrap_err();
    /// assert!(error.to_string().starts_with("<input>:2:"), "{error}"); // the line it is on
    /// # Ok::<(), revolve::ProfileError>(())
    /// ```
    pub fn parse(text: &str) -> Result<Profile, ProfileError> {
        parse(text)
    }

    /// Parses profile text, naming `source` (a file name, say) in errors.
    pub fn parse_named(text: &str, source: &str) -> Result<Profile, ProfileError> {
        parse_named(text, source)
    }

    /// Reads and parses a profile file (at most [`limits::MAX_PROFILE_BYTES`](crate::limits::MAX_PROFILE_BYTES));
    /// errors name the file and line.
    pub fn load(path: &Path) -> Result<Profile, ProfileError> {
        load(path)
    }

    /// A profile from points (validated: finite, `x >= 0`, enough distinct points). `-0.0` becomes `0.0`.
    pub fn new(points: Vec<DVec2>, closed: bool) -> Result<Profile, ProfileError> {
        Self::build(points, closed, None, "<profile>".into(), None)
    }

    /// A profile whose points carry exact derivatives `[incoming, outgoing]` (equal at smooth points): the
    /// input of the `analytic` tangent estimator. Derivatives need not be unit length.
    pub fn with_derivatives(
        points: Vec<DVec2>,
        derivatives: Vec<[DVec2; 2]>,
        closed: bool,
    ) -> Result<Profile, ProfileError> {
        assert_eq!(
            points.len(),
            derivatives.len(),
            "one derivative pair per point"
        );
        Self::build(points, closed, Some(derivatives), "<profile>".into(), None)
    }

    /// A profile sampled from a parametric curve `c(t)` with derivative `dc(t)` at the parameters `ts`.
    pub fn parametric(
        c: impl Fn(f64) -> DVec2,
        dc: impl Fn(f64) -> DVec2,
        ts: &[f64],
        closed: bool,
    ) -> Result<Profile, ProfileError> {
        let points = ts.iter().map(|&t| c(t)).collect();
        let derivatives = ts.iter().map(|&t| [dc(t), dc(t)]).collect();
        Self::with_derivatives(points, derivatives, closed)
    }

    fn build(
        mut points: Vec<DVec2>,
        closed: bool,
        derivatives: Option<Vec<[DVec2; 2]>>,
        source: String,
        lines: Option<&[usize]>,
    ) -> Result<Profile, ProfileError> {
        let at = |i: usize| Location::line(source.clone(), lines.map_or(i + 1, |l| l[i]));
        for (i, p) in points.iter_mut().enumerate() {
            for c in [p.x, p.y] {
                if !c.is_finite() {
                    return Err(ProfileError::NotFinite {
                        at: at(i),
                        text: c.to_string(),
                    });
                }
            }
            if p.x < 0.0 {
                return Err(ProfileError::NegativeRadius { at: at(i), x: p.x });
            }
            // Normalise -0.0 so that positions on the axis are bitwise equal.
            p.x += 0.0;
            p.y += 0.0;
        }
        if let Some(d) = &derivatives
            && let Some(i) = d.iter().position(|[a, b]| !a.is_finite() || !b.is_finite())
        {
            return Err(ProfileError::NotFinite {
                at: at(i),
                text: format!("derivative {:?}", d[i]),
            });
        }
        let mut distinct = 0;
        for (i, p) in points.iter().enumerate() {
            if i == 0 || *p != points[i - 1] {
                distinct += 1;
            }
        }
        if closed && distinct > 1 && points.first() == points.last() {
            distinct -= 1;
        }
        let need = if closed { 3 } else { 2 };
        if distinct < need {
            return Err(ProfileError::TooFewPoints {
                source_name: source,
                closed: if closed { " closed" } else { "n open" },
                need,
                found: distinct,
            });
        }
        Ok(Profile {
            points,
            closed,
            derivatives,
            source,
        })
    }

    /// The points as given.
    pub fn points(&self) -> &[DVec2] {
        &self.points
    }

    /// Whether the last point joins the first.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Exact derivatives `[incoming, outgoing]` per point, for analytic profiles.
    pub fn derivatives(&self) -> Option<&[[DVec2; 2]]> {
        self.derivatives.as_deref()
    }

    /// Where the profile came from (a file name, `<input>` or `<profile>`), for messages.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Sets the source name used in messages.
    pub fn with_source(mut self, source: impl Into<String>) -> Profile {
        self.source = source.into();
        self
    }

    /// The length of the diagonal of the points' bounding box: the profile's "size" that relative
    /// tolerances refer to.
    pub fn size(&self) -> f64 {
        bbox_diagonal(&self.points)
    }

    /// Prepares the profile for tangents and revolution (SPEC §2–3): points within `tolerance · size` of
    /// the axis are snapped onto it, consecutive points closer than `tolerance · size` are merged (the
    /// point on the axis is kept), a closed profile that runs along the axis is opened there into a solid,
    /// and a solid (both ends on the axis, or closed) listed clockwise is reversed. `flip` reverses any
    /// other open profile. The result says what was done.
    pub fn prepare(&self, tolerance: f64, flip: bool) -> Result<Prepared, ProfileError> {
        if !(tolerance.is_finite() && (0.0..=0.01).contains(&tolerance)) {
            return Err(ProfileError::BadTolerance(tolerance));
        }
        let size = self.size();
        let eps = merge_distance(&self.points, tolerance);
        let mut pts: Vec<DVec2> = self.points.clone();
        let mut der: Option<Vec<[DVec2; 2]>> = self.derivatives.clone();
        let mut snapped = 0;
        for p in &mut pts {
            if p.x != 0.0 && p.x <= eps {
                p.x = 0.0;
                snapped += 1;
            }
        }
        // Merge runs of consecutive near-duplicates (distance <= eps, or exactly equal when eps = 0).
        let mut out_p: Vec<DVec2> = Vec::with_capacity(pts.len());
        let mut out_d: Vec<[DVec2; 2]> = Vec::new();
        let mut merged = 0;
        for (i, &p) in pts.iter().enumerate() {
            if let Some(last) = out_p.last_mut()
                && (p - *last).length() <= eps
            {
                merged += 1;
                // Keep a point on the axis (a pole) rather than its off-axis neighbour.
                if p.x == 0.0 && last.x != 0.0 {
                    *last = p;
                }
                if let (Some(d), Some(od)) = (&der, out_d.last_mut()) {
                    od[1] = d[i][1];
                }
                continue;
            }
            out_p.push(p);
            if let Some(d) = &der {
                out_d.push(d[i]);
            }
        }
        if self.closed && out_p.len() > 1 {
            let (first, last) = (out_p[0], *out_p.last().unwrap());
            if (first - last).length() <= eps {
                merged += 1;
                out_p.pop();
                if first.x != 0.0 && last.x == 0.0 {
                    out_p[0] = last;
                }
                if der.is_some() {
                    let l = out_d.pop().unwrap();
                    out_d[0][0] = l[0];
                }
            }
        }
        pts = out_p;
        if der.is_some() {
            der = Some(out_d);
        }
        let mut closed = self.closed;
        let need = if closed { 3 } else { 2 };
        if pts.len() < need {
            return Err(ProfileError::MergedAway {
                source_name: self.source.clone(),
                closed: if closed { " closed" } else { "n open" },
                need,
                found: pts.len(),
                points: self.points.len(),
                distance: eps,
            });
        }
        // A closed profile with an edge along the axis is a solid: open it at that edge.
        let mut opened = false;
        if closed {
            let n = pts.len();
            let axis_edges: Vec<usize> = (0..n)
                .filter(|&i| pts[i].x == 0.0 && pts[(i + 1) % n].x == 0.0)
                .collect();
            if axis_edges.len() > 1 {
                return Err(ProfileError::AlongAxisTwice {
                    source_name: self.source.clone(),
                    count: axis_edges.len(),
                });
            }
            if let Some(&i) = axis_edges.first() {
                pts.rotate_left((i + 1) % n);
                if let Some(d) = &mut der {
                    d.rotate_left((i + 1) % n);
                }
                closed = false;
                opened = true;
            }
        }
        // A solid's end segments that run along the axis sweep nothing, and would fold its region back
        // onto the closing edge: drop their outer points.
        let mut trimmed = 0;
        if !closed && pts[0].x == 0.0 && pts[pts.len() - 1].x == 0.0 {
            while pts.len() > 2 && pts[0].x == 0.0 && pts[1].x == 0.0 {
                pts.remove(0);
                if let Some(d) = &mut der {
                    d.remove(0);
                }
                trimmed += 1;
            }
            while pts.len() > 2 && pts[pts.len() - 1].x == 0.0 && pts[pts.len() - 2].x == 0.0 {
                pts.pop();
                if let Some(d) = &mut der {
                    d.pop();
                }
                trimmed += 1;
            }
        }
        let solid = closed || (pts[0].x == 0.0 && pts[pts.len() - 1].x == 0.0);
        // A solid must enclose some area; `eps · size` is the area of a sliver one merge distance wide.
        if solid && signed_area(&pts).abs() <= eps * size {
            return Err(ProfileError::NoArea {
                source_name: self.source.clone(),
            });
        }
        let mut reversed = false;
        let mut flipped = false;
        if solid {
            if signed_area(&pts) < 0.0 {
                reversed = true;
            }
        } else if flip {
            flipped = true;
        }
        if reversed || flipped {
            pts.reverse();
            if closed {
                // Keep the same first point for a closed profile.
                pts.rotate_right(1);
            }
            if let Some(d) = &mut der {
                d.reverse();
                if closed {
                    d.rotate_right(1);
                }
                for pair in d.iter_mut() {
                    *pair = [-pair[1], -pair[0]];
                }
            }
        }
        Ok(Prepared {
            points: pts,
            derivatives: der,
            closed,
            solid,
            merged,
            snapped,
            reversed,
            flipped,
            opened,
            trimmed,
            flip_ignored: flip && solid,
            size,
            merge_distance: eps,
        })
    }
}

/// A profile ready for tangents: cleaned, oriented, with a record of what was changed.
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    /// The points, no two consecutive ones closer than the merge tolerance.
    pub points: Vec<DVec2>,
    /// Exact derivatives `[incoming, outgoing]` per point, for analytic profiles.
    pub derivatives: Option<Vec<[DVec2; 2]>>,
    /// Whether the last point joins the first.
    pub closed: bool,
    /// Whether the profile bounds a solid (closed, or both ends on the axis).
    pub solid: bool,
    /// How many points were merged into a neighbour.
    pub merged: usize,
    /// How many points were snapped onto the axis.
    pub snapped: usize,
    /// Whether a clockwise solid was reversed.
    pub reversed: bool,
    /// Whether `flip` reversed an open profile.
    pub flipped: bool,
    /// Whether a closed profile running along the axis was opened there.
    pub opened: bool,
    /// Points dropped from a solid's ends because their segments ran along the axis.
    pub trimmed: usize,
    /// Whether `flip` was asked for a solid (solids are oriented automatically, so it was ignored).
    pub flip_ignored: bool,
    /// The absolute distance below which points were merged or snapped: the larger of the tolerance × the
    /// profile's size and eight f32 steps of its largest coordinate.
    pub merge_distance: f64,
    /// The profile's size (bounding-box diagonal) that the tolerance was relative to.
    pub size: f64,
}

/// How many f32 steps of the largest coordinate two points must be apart to survive merging. Output is
/// stored in f32, whose resolution is relative to the coordinates, not to the profile's size: a profile of
/// size 1 at y = 100 cannot keep points 1e-7 apart. Eight steps keep every stored segment's direction
/// accurate to about 1/8 rad even in the worst rounding.
pub const F32_MERGE_STEPS: f64 = 8.0;

/// The absolute merge distance for `points` with a relative `tolerance`: the larger of
/// `tolerance · size` (size = bounding-box diagonal) and [`F32_MERGE_STEPS`] f32 steps of the largest
/// coordinate magnitude.
pub fn merge_distance(points: &[DVec2], tolerance: f64) -> f64 {
    let max_abs = points
        .iter()
        .fold(0.0f64, |m, p| m.max(p.x.abs()).max(p.y.abs()));
    (tolerance * bbox_diagonal(points)).max(F32_MERGE_STEPS * f64::from(f32::EPSILON) * max_abs)
}

/// The signed area of the polygon through `pts` (closed implicitly), positive when
/// counter-clockwise. Computed relative to the first point to limit cancellation.
pub fn signed_area(pts: &[DVec2]) -> f64 {
    let o = pts[0];
    let mut a = 0.0;
    for i in 1..pts.len().saturating_sub(1) {
        a += (pts[i] - o).perp_dot(pts[i + 1] - o);
    }
    0.5 * a
}

fn bbox_diagonal(pts: &[DVec2]) -> f64 {
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in pts {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (hi - lo).length()
}

/// Parses the profile text format (see the module docs). Errors name `<input>` and the line.
pub fn parse(text: &str) -> Result<Profile, ProfileError> {
    parse_named(text, "<input>")
}

/// Parses profile text, naming `source` in errors.
pub fn parse_named(text: &str, source: &str) -> Result<Profile, ProfileError> {
    let mut points = Vec::new();
    let mut lines = Vec::new();
    let mut closed_at: Option<usize> = None;
    // A byte-order mark (as some editors on Windows write) is not part of the first line.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let at = || Location::line(source, line);
        let body = raw.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        if body.eq_ignore_ascii_case("closed") {
            if closed_at.is_some() {
                return Err(ProfileError::DuplicateClosed { at: at() });
            }
            closed_at = Some(line);
            continue;
        }
        if is_decimal_comma_pair(body) {
            return Err(ProfileError::DecimalComma {
                at: at(),
                text: body.to_string(),
            });
        }
        let tokens: Vec<&str> = if body.contains(',') {
            let parts: Vec<&str> = body.split(',').map(str::trim).collect();
            if parts.len() != 2
                || parts
                    .iter()
                    .any(|t| t.is_empty() || t.contains(char::is_whitespace))
            {
                return Err(ProfileError::BadLine {
                    at: at(),
                    text: raw.trim().to_string(),
                });
            }
            parts
        } else {
            body.split_whitespace().collect()
        };
        if tokens.len() != 2 {
            return Err(ProfileError::BadLine {
                at: at(),
                text: raw.trim().to_string(),
            });
        }
        if points.is_empty() && tokens.iter().all(|t| looks_like_a_name(t)) {
            return Err(ProfileError::Header {
                at: at(),
                text: body.to_string(),
            });
        }
        let mut xy = [0.0; 2];
        for (k, tok) in tokens.iter().enumerate() {
            let v: f64 = tok.parse().map_err(|_| ProfileError::NotANumber {
                at: at(),
                text: tok.to_string(),
            })?;
            if !v.is_finite() {
                return Err(ProfileError::NotFinite {
                    at: at(),
                    text: tok.to_string(),
                });
            }
            if v.abs() > f64::from(f32::MAX) {
                return Err(ProfileError::BeyondF32 {
                    at: at(),
                    text: tok.to_string(),
                });
            }
            xy[k] = v;
        }
        points.push(DVec2::new(xy[0], xy[1]));
        lines.push(line);
    }
    Profile::build(
        points,
        closed_at.is_some(),
        None,
        source.to_string(),
        Some(&lines),
    )
}

/// Whether a line is two numbers written with decimal commas (`0,1 0,25`): two whitespace-separated tokens,
/// each digits, one comma, digits.
fn is_decimal_comma_pair(body: &str) -> bool {
    let tokens: Vec<&str> = body.split_whitespace().collect();
    tokens.len() == 2
        && tokens.iter().all(|t| {
            let t = t.strip_prefix('-').unwrap_or(t);
            t.split_once(',').is_some_and(|(a, b)| {
                !a.is_empty()
                    && !b.is_empty()
                    && a.bytes().all(|c| c.is_ascii_digit())
                    && b.bytes().all(|c| c.is_ascii_digit())
            })
        })
}

/// Whether a token reads as a column name (`x`, `radius`, `height_mm`): a letter first, then letters, digits,
/// `_` or brackets, and not a number Rust would parse (`inf`, `NaN`).
fn looks_like_a_name(t: &str) -> bool {
    t.parse::<f64>().is_err()
        && t.chars().next().is_some_and(char::is_alphabetic)
        && t.chars()
            .all(|c| c.is_alphanumeric() || matches!(c, '_' | '(' | ')' | '[' | ']'))
}

/// Reads and parses a profile file; errors name the file and line.
pub fn load(path: &Path) -> Result<Profile, ProfileError> {
    let name = path.display().to_string();
    let text = crate::limits::read_text(path, crate::limits::MAX_PROFILE_BYTES).map_err(|e| {
        ProfileError::Io {
            path: name.clone(),
            message: e.to_string(),
        }
    })?;
    parse_named(&text, &name)
}

/// Why a `@shape` specification ([`Shape::parse`]) was refused. Messages quote the specification as given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// Not a shape's name.
    #[error(transparent)]
    Unknown(crate::names::UnknownName),
    /// A parameter without `=`.
    #[error("`{}` in `{}`: expected key=value", echo::text(item), echo::text(spec))]
    NotKeyValue {
        /// The parameter.
        item: String,
        /// The whole specification.
        spec: String,
    },
    /// A value that does not parse as a number.
    #[error("`{}` in `{}` is not a number", echo::text(value), echo::text(spec))]
    NotANumber {
        /// The value.
        value: String,
        /// The whole specification.
        spec: String,
    },
    /// A value that is zero, negative or not finite.
    #[error(
        "`{}` in `{}`: must be a positive number",
        echo::text(item),
        echo::text(spec)
    )]
    NotPositive {
        /// The parameter.
        item: String,
        /// The whole specification.
        spec: String,
    },
    /// A value outside [`Shape::MIN_SIZE`] ..= [`Shape::MAX_SIZE`].
    #[error(
        "`{}` in `{}`: a shape's sizes must be from {:e} to {:e}",
        echo::text(item),
        echo::text(spec),
        Shape::MIN_SIZE,
        Shape::MAX_SIZE
    )]
    SizeOutOfRange {
        /// The parameter.
        item: String,
        /// The whole specification.
        spec: String,
    },
    /// A parameter given twice.
    #[error("`{}` is given twice in `{}`", echo::text(key), echo::text(spec))]
    Repeated {
        /// The parameter's key.
        key: String,
        /// The whole specification.
        spec: String,
    },
    /// A key the shape does not take.
    #[error("`{}` is not a parameter of {shape}", echo::text(key))]
    NotAParameter {
        /// The key.
        key: String,
        /// The shape's name.
        shape: String,
    },
    /// A torus whose tube radius `r` is not below its major radius `R`.
    #[error("torus needs r < R (got R={}, r={})", echo::number(*major), echo::number(*minor))]
    TorusTubeTooThick {
        /// The major radius `R`.
        major: f64,
        /// The tube radius `r`.
        minor: f64,
    },
    /// A point count outside [`Shape::MIN_POINTS`] ..= [`Shape::MAX_POINTS`] ([`Shape::check_points`]).
    #[error("points {0} is out of range: expected {min} to {max}", min = Shape::MIN_POINTS, max = Shape::MAX_POINTS)]
    Points(usize),
    /// Sizes further apart than [`Shape::MAX_RATIO`].
    #[error(
        "`{}`: its largest size is more than {:e} times its smallest, finer than the output's f32 coordinates \
         can draw",
        echo::text(.0),
        Shape::MAX_RATIO
    )]
    RatioTooLarge(String),
}

/// Analytic profile shapes that carry their exact derivative (SPEC §3, `analytic` estimator).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Half circle of `radius` from the south pole `(0, −r)` to the north pole `(0, r)`.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Half ellipse `(a cos t, b sin t)`, t from −π/2 to π/2.
    Ellipsoid {
        /// Equatorial radius (x).
        a: f64,
        /// Polar half-height (y).
        b: f64,
    },
    /// Closed circle of radius `minor` centred at `(major, 0)`, counter-clockwise.
    Torus {
        /// Distance of the tube centre from the axis.
        major: f64,
        /// Tube radius (< major).
        minor: f64,
    },
    /// Capped cylinder: `(0,0) → (r,0) → (r,h) → (0,h)`, sharp rims.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Height.
        height: f64,
    },
    /// Cone with a flat base: `(0,0) → (r,0) → (0,h)`, an apex at the top.
    Cone {
        /// Base radius.
        radius: f64,
        /// Height.
        height: f64,
    },
}

impl Shape {
    /// Parses `sphere`, `ellipsoid`, `torus`, `cylinder`, `cone`, optionally with parameters:
    /// `sphere:r=1`, `ellipsoid:a=1,b=0.5`, `torus:R=1,r=0.25`, `cylinder:r=0.5,h=1`, `cone:r=0.5,h=1`.
    pub fn parse(spec: &str) -> Result<Shape, ShapeError> {
        let (name, params) = spec.split_once(':').unwrap_or((spec, ""));
        let mut get = std::collections::HashMap::new();
        let spec_owned = || spec.to_string();
        for kv in params.split(',').filter(|s| !s.is_empty()) {
            let (k, v) = kv.split_once('=').ok_or_else(|| ShapeError::NotKeyValue {
                item: kv.to_string(),
                spec: spec_owned(),
            })?;
            let v: f64 = v.trim().parse().map_err(|_| ShapeError::NotANumber {
                value: v.to_string(),
                spec: spec_owned(),
            })?;
            if !(v.is_finite() && v > 0.0) {
                return Err(ShapeError::NotPositive {
                    item: kv.to_string(),
                    spec: spec_owned(),
                });
            }
            if !(Self::MIN_SIZE..=Self::MAX_SIZE).contains(&v) {
                return Err(ShapeError::SizeOutOfRange {
                    item: kv.to_string(),
                    spec: spec_owned(),
                });
            }
            if get.insert(k.trim().to_string(), v).is_some() {
                return Err(ShapeError::Repeated {
                    key: k.trim().to_string(),
                    spec: spec_owned(),
                });
            }
        }
        let mut take = |k: &str, default: f64| get.remove(k).unwrap_or(default);
        let shape = match name {
            "sphere" => Shape::Sphere {
                radius: take("r", 1.0),
            },
            "ellipsoid" => Shape::Ellipsoid {
                a: take("a", 1.0),
                b: take("b", 0.6),
            },
            "torus" => Shape::Torus {
                major: take("R", 1.0),
                minor: take("r", 0.3),
            },
            "cylinder" => Shape::Cylinder {
                radius: take("r", 0.5),
                height: take("h", 1.0),
            },
            "cone" => Shape::Cone {
                radius: take("r", 0.5),
                height: take("h", 1.0),
            },
            _ => {
                return Err(ShapeError::Unknown(crate::names::UnknownName {
                    what: "shape",
                    name: name.to_string(),
                    expected: "sphere, ellipsoid, torus, cylinder or cone",
                }));
            }
        };
        if let Some(k) = get.keys().next() {
            return Err(ShapeError::NotAParameter {
                key: k.clone(),
                shape: name.to_string(),
            });
        }
        if let Shape::Torus { major, minor } = shape
            && minor >= major
        {
            return Err(ShapeError::TorusTubeTooThick { major, minor });
        }
        let sizes = shape.sizes();
        let (lo, hi) = sizes.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
        if hi > Self::MAX_RATIO * lo {
            return Err(ShapeError::RatioTooLarge(spec_owned()));
        }
        Ok(shape)
    }

    /// The smallest size (radius, height) a shape may have: far above `f32`'s smallest normal number, so that
    /// every stored coordinate and every normal's arithmetic stays normal.
    pub const MIN_SIZE: f64 = 1e-15;
    /// The largest size a shape may have: far below `f32::MAX`, so that squared lengths stay finite.
    pub const MAX_SIZE: f64 = 1e15;
    /// The largest ratio of a shape's sizes: `f32` tells apart about one part in 1.7·10⁷, and a profile keeps
    /// only points at least eight of its steps apart, so a feature smaller than 10⁻⁵ of the shape
    /// would merge away.
    pub const MAX_RATIO: f64 = 1e5;

    /// The fewest points a shape is sampled with.
    pub const MIN_POINTS: usize = 3;
    /// The most points a shape is sampled with (and the most a tolerance may choose): 2²⁴.
    pub const MAX_POINTS: usize = 1 << 24;

    /// Checks a point count asked of a shape: [`Shape::MIN_POINTS`] ..= [`Shape::MAX_POINTS`] ([`Shape::profile`]
    /// raises fewer to 3 and takes any more, slowly).
    pub fn check_points(n: usize) -> Result<usize, ShapeError> {
        if (Self::MIN_POINTS..=Self::MAX_POINTS).contains(&n) {
            Ok(n)
        } else {
            Err(ShapeError::Points(n))
        }
    }

    /// The shape's sizes (radii, heights, semi-axes).
    fn sizes(&self) -> Vec<f64> {
        match *self {
            Shape::Sphere { radius } => vec![radius],
            Shape::Ellipsoid { a, b } => vec![a, b],
            Shape::Torus { major, minor } => vec![major, minor],
            Shape::Cylinder { radius, height } | Shape::Cone { radius, height } => {
                vec![radius, height]
            }
        }
    }

    /// Whether the shape's profile is a polyline (cylinder, cone), exact at any number of points.
    pub fn is_polyline(&self) -> bool {
        matches!(self, Shape::Cylinder { .. } | Shape::Cone { .. })
    }

    /// The exact curve's point at normalised parameter `s` in [0, 1], as [`Shape::profile`] samples it: angle
    /// for the round shapes (from the south pole for a sphere or ellipsoid, from the outer equator
    /// counter-clockwise for a torus), arc length for the polylines.
    pub fn point_at(&self, s: f64) -> DVec2 {
        match *self {
            Shape::Sphere { radius } => Self::round_point(s, radius, radius),
            Shape::Ellipsoid { a, b } => Self::round_point(s, a, b),
            Shape::Torus { major, minor } => {
                let t = TAU * s;
                DVec2::new(major + minor * t.cos(), minor * t.sin())
            }
            Shape::Cylinder { radius, height } => Self::polyline_point(
                s,
                &[
                    DVec2::ZERO,
                    DVec2::new(radius, 0.0),
                    DVec2::new(radius, height),
                    DVec2::new(0.0, height),
                ],
            ),
            Shape::Cone { radius, height } => Self::polyline_point(
                s,
                &[
                    DVec2::ZERO,
                    DVec2::new(radius, 0.0),
                    DVec2::new(0.0, height),
                ],
            ),
        }
    }

    fn round_point(s: f64, a: f64, b: f64) -> DVec2 {
        let t = -0.5 * PI + PI * s;
        DVec2::new((a * t.cos()).max(0.0), b * t.sin())
    }

    fn polyline_point(s: f64, corners: &[DVec2]) -> DVec2 {
        let lens: Vec<f64> = corners.windows(2).map(|w| (w[1] - w[0]).length()).collect();
        let mut along = s.clamp(0.0, 1.0) * lens.iter().sum::<f64>();
        for (w, &l) in corners.windows(2).zip(&lens) {
            if along <= l {
                return w[0].lerp(w[1], if l > 0.0 { along / l } else { 0.0 });
            }
            along -= l;
        }
        corners[corners.len() - 1]
    }

    /// The exact profile sampled with `n` points (at least 3; 4 for a torus), uniformly in the curve's
    /// natural parameter (angle for round shapes, arc length for the polyline shapes).
    ///
    /// # Panics
    ///
    /// If the shape's sizes are outside what [`Shape::parse`] accepts (a non-finite, zero or negative size, or
    /// sizes so far apart that the sampled points coincide); every shape `parse` returns samples without panic.
    pub fn profile(&self, n: usize) -> Profile {
        let n = n.max(Self::MIN_POINTS);
        // A closed curve's last sample would repeat its first.
        let last = if matches!(self, Shape::Torus { .. }) {
            n
        } else {
            n - 1
        };
        let ts: Vec<f64> = (0..n).map(|k| k as f64 / last as f64).collect();
        self.profile_at(&ts)
    }

    /// The exact profile sampled at normalised parameters `s` in [0, 1] (increasing; for the torus 1 is
    /// excluded as it equals 0). Lets tests sample non-uniformly.
    pub fn profile_at(&self, s: &[f64]) -> Profile {
        let mut pts = Vec::with_capacity(s.len());
        let mut der = Vec::with_capacity(s.len());
        let closed = matches!(self, Shape::Torus { .. });
        match *self {
            Shape::Sphere { radius } => {
                Self::round(s, radius, radius, &mut pts, &mut der);
            }
            Shape::Ellipsoid { a, b } => Self::round(s, a, b, &mut pts, &mut der),
            Shape::Torus { major, minor } => {
                for &u in s {
                    let t = TAU * u;
                    pts.push(DVec2::new(major + minor * t.cos(), minor * t.sin()));
                    let d = DVec2::new(-minor * t.sin(), minor * t.cos());
                    der.push([d, d]);
                }
            }
            Shape::Cylinder { radius, height } => {
                let corners = [
                    DVec2::ZERO,
                    DVec2::new(radius, 0.0),
                    DVec2::new(radius, height),
                    DVec2::new(0.0, height),
                ];
                Self::polyline(s, &corners, &mut pts, &mut der);
            }
            Shape::Cone { radius, height } => {
                let corners = [
                    DVec2::ZERO,
                    DVec2::new(radius, 0.0),
                    DVec2::new(0.0, height),
                ];
                Self::polyline(s, &corners, &mut pts, &mut der);
            }
        }
        let name = format!("{self:?}");
        Profile::with_derivatives(pts, der, closed)
            .expect("analytic shapes are valid by construction")
            .with_source(name)
    }

    fn round(s: &[f64], a: f64, b: f64, pts: &mut Vec<DVec2>, der: &mut Vec<[DVec2; 2]>) {
        let last = s.len() - 1;
        for (k, &u) in s.iter().enumerate() {
            let t = -0.5 * PI + PI * u;
            // The poles lie exactly on the axis: cos(±π/2) is not exactly 0 in floating point.
            let x = if k == 0 || k == last {
                0.0
            } else {
                a * t.cos()
            };
            pts.push(DVec2::new(x, b * t.sin()));
            let d = DVec2::new(-a * t.sin(), b * t.cos());
            der.push([d, d]);
        }
    }

    fn polyline(s: &[f64], corners: &[DVec2], pts: &mut Vec<DVec2>, der: &mut Vec<[DVec2; 2]>) {
        let lens: Vec<f64> = corners.windows(2).map(|w| (w[1] - w[0]).length()).collect();
        let total: f64 = lens.iter().sum();
        let mut starts = vec![0.0];
        for l in &lens {
            starts.push(starts.last().unwrap() + l / total);
        }
        // Always include the corners themselves so the sharp rims are exact.
        let mut params: Vec<f64> = s.to_vec();
        params.extend_from_slice(&starts);
        params.sort_by(f64::total_cmp);
        params.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        for u in params {
            let seg = starts
                .windows(2)
                .position(|w| u <= w[1] + 1e-15)
                .unwrap_or(lens.len() - 1);
            let f = ((u - starts[seg]) / (starts[seg + 1] - starts[seg])).clamp(0.0, 1.0);
            let p = if f == 1.0 {
                corners[seg + 1]
            } else {
                corners[seg].lerp(corners[seg + 1], f)
            };
            let dir_out = |k: usize| (corners[k + 1] - corners[k]).normalize();
            let is_corner = starts.iter().position(|&c| (c - u).abs() < 1e-12);
            let pair = match is_corner {
                Some(0) => [dir_out(0), dir_out(0)],
                Some(k) if k == lens.len() => [dir_out(k - 1), dir_out(k - 1)],
                Some(k) => [dir_out(k - 1), dir_out(k)],
                None => [dir_out(seg), dir_out(seg)],
            };
            pts.push(p);
            der.push(pair);
        }
    }
}
