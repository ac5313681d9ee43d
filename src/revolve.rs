//! Revolution: sweeping a prepared profile about +y into a [`Mesh`] (SPEC §1–4).
//!
//! Stages, each a function that [`revolve()`] calls in turn: **prepare** ([`Profile::prepare`]: merge, snap,
//! orient) → **tangents** ([`tangent::tangents`]: one tangent per point, two at creases; for a partial sweep of a
//! solid, the cut faces' triangulation too) → **columns** (one per profile vertex: a ring off the axis, wedge
//! copies or a single vertex on it; the segment count) → **budget** (the vertex and triangle counts, refused
//! before anything is allocated when they exceed the indices, the caller's limit or the memory) → **body** (the
//! columns' vertices and the strips between consecutive columns, in parallel) → **ends** (caps and cut faces) →
//! **check** (drops any triangle whose f32 corners have zero area).
//!
//! Rules, each from the SPEC:
//! - A point at angle θ is `R_y(θ)·(x, y, 0) = (x cos θ, y, −x sin θ)`; its normal is `R_y(θ)·N_z`.
//! - A full sweep's last column is a *copy* of the first (bitwise-identical position and normal); without
//!   UVs it is the first column itself, so the surface is watertight.
//! - A point on the axis never makes a ring of zero-area triangles: each strip next to it is one triangle
//!   per segment. A **smooth pole** (end segment within the crease angle of perpendicular to the axis) has
//!   the exact normal `(0, ±1, 0)`; any other point on the axis (an **apex**, or a pinch inside the
//!   profile) gets one vertex per wedge carrying its segment's normal rotated to the wedge's middle angle.
//! - Triangles wind counter-clockwise seen from outside.
//!
//! Accuracy: with `S` segments the chord error of a ring of radius r is `r·(1 − cos(π·sweep/(360°·S)))`,
//! about `r·π²/(2S²)` for a full sweep — halving it costs √2 times the segments.

use std::fmt;

use glam::DVec2;
use rayon::prelude::*;

use crate::cutface;
use crate::mesh::Mesh;
use crate::profile::{Prepared, Profile, ProfileError, signed_area};
use crate::tangent::{self, Estimator, PointTangent};
use crate::tolerance::{self, Outline, ToleranceError};

/// Settings of a revolution. Every knob that changes the output is here, with a documented default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RevolveOptions {
    /// Number of segments around the axis, `>= 3`. Default [`RevolveOptions::DEFAULT_SEGMENTS`].
    pub segments: u32,
    /// Sweep angle in degrees, `0 < sweep <= 360`. Default 360 (a full revolution).
    pub sweep_deg: f64,
    /// Start angle θ0 in degrees. Default 0.
    pub start_deg: f64,
    /// Tangent estimator. Default [`Estimator::Central`], the lecture's.
    pub estimator: Estimator,
    /// Crease angle in degrees, `[0, 180]`: a profile turn sharper than this splits the vertex; 180 never
    /// splits. Default [`RevolveOptions::DEFAULT_CREASE_DEG`].
    pub crease_deg: f64,
    /// Emit `TEXCOORD_0` (and duplicate the seam). Default true.
    pub uvs: bool,
    /// Close an open profile's off-axis ends with flat disks. Default false.
    pub caps: bool,
    /// Reverse an open, non-solid profile (turns the surface inside out). Default false.
    pub flip: bool,
    /// Points closer than this fraction of the profile's bounding-box diagonal are merged (and points
    /// that close to the axis snapped onto it); the distance never drops below eight f32 steps of the largest
    /// coordinate, which f32 output could not keep apart. Default [`RevolveOptions::DEFAULT_MERGE_TOLERANCE`].
    pub merge_tolerance: f64,
    /// Ask for accuracy instead of a segment count: when set, the segment count is the smallest whose chord
    /// error (the mesh's largest distance from the surface of revolution of the prepared profile polyline, in
    /// the profile's units; see [`crate::tolerance::chord_error`]) is at most this, and `segments` is ignored.
    /// Default `None`.
    pub tolerance: Option<f64>,
    /// Like `tolerance`, for the faceted normal error in degrees (the largest angle between a face normal and
    /// the surface's normal at its corners; [`crate::tolerance::faceted_normal_error`]). With both set, the
    /// larger of the two counts is used, so both hold. Default `None`.
    pub max_normal_error_deg: Option<f64>,
    /// Refuse, before generating it, a mesh whose buffers (positions, normals, texture coordinates and 32-bit
    /// indices, as the file formats store them) would take more bytes than this: a format's own limit, such as
    /// the GLB container's 4 GiB. Default `None`.
    pub max_buffer_bytes: Option<u64>,
}

impl RevolveOptions {
    /// Default segment count: a chord error of about 0.12% of the radius.
    pub const DEFAULT_SEGMENTS: u32 = 64;
    /// Default sweep: a full revolution.
    pub const DEFAULT_SWEEP_DEG: f64 = 360.0;
    /// Default start angle.
    pub const DEFAULT_START_DEG: f64 = 0.0;
    /// Default crease angle (SPEC §3).
    pub const DEFAULT_CREASE_DEG: f64 = 30.0;
    /// Default merge tolerance, relative to the profile's size: about the resolution of f32 for a profile
    /// near the origin.
    pub const DEFAULT_MERGE_TOLERANCE: f64 = 1e-7;
    /// The largest segment count accepted.
    pub const MAX_SEGMENTS: u32 = 10_000_000;

    /// Sets the segment count.
    pub fn with_segments(mut self, segments: u32) -> Self {
        self.segments = segments;
        self
    }
    /// Sets the sweep angle (degrees).
    pub fn with_sweep(mut self, deg: f64) -> Self {
        self.sweep_deg = deg;
        self
    }
    /// Sets the start angle (degrees).
    pub fn with_start(mut self, deg: f64) -> Self {
        self.start_deg = deg;
        self
    }
    /// Sets the tangent estimator.
    pub fn with_estimator(mut self, e: Estimator) -> Self {
        self.estimator = e;
        self
    }
    /// Sets the crease angle (degrees).
    pub fn with_crease(mut self, deg: f64) -> Self {
        self.crease_deg = deg;
        self
    }
    /// Turns UVs on or off.
    pub fn with_uvs(mut self, uvs: bool) -> Self {
        self.uvs = uvs;
        self
    }
    /// Turns end caps on or off.
    pub fn with_caps(mut self, caps: bool) -> Self {
        self.caps = caps;
        self
    }
    /// Turns flipping on or off.
    pub fn with_flip(mut self, flip: bool) -> Self {
        self.flip = flip;
        self
    }
    /// Sets the relative merge tolerance.
    pub fn with_merge_tolerance(mut self, tol: f64) -> Self {
        self.merge_tolerance = tol;
        self
    }
    /// Asks for a chord error of at most `tol` (profile units) instead of a segment count.
    pub fn with_tolerance(mut self, tol: f64) -> Self {
        self.tolerance = Some(tol);
        self
    }
    /// Asks for a faceted normal error of at most `deg` degrees instead of a segment count.
    pub fn with_max_normal_error(mut self, deg: f64) -> Self {
        self.max_normal_error_deg = Some(deg);
        self
    }

    fn validate(&self) -> Result<(), RevolveError> {
        let bad = |name: &'static str, value: String, rule: &'static str| {
            Err(RevolveError::BadOption { name, value, rule })
        };
        if !(3..=Self::MAX_SEGMENTS).contains(&self.segments) {
            return bad(
                "segments",
                self.segments.to_string(),
                "an integer from 3 to 10000000",
            );
        }
        if !(self.sweep_deg.is_finite() && self.sweep_deg > 0.0 && self.sweep_deg <= 360.0) {
            return bad(
                "sweep",
                self.sweep_deg.to_string(),
                "degrees, 0 < sweep <= 360",
            );
        }
        if !(self.start_deg.is_finite() && self.start_deg.abs() <= 1e6) {
            return bad(
                "start",
                self.start_deg.to_string(),
                "a finite angle in degrees",
            );
        }
        if !(self.crease_deg.is_finite() && (0.0..=180.0).contains(&self.crease_deg)) {
            return bad(
                "crease",
                self.crease_deg.to_string(),
                "degrees from 0 to 180",
            );
        }
        if let Some(t) = self.tolerance {
            tolerance::check_tolerance("tolerance", t)?;
        }
        if let Some(deg) = self.max_normal_error_deg {
            tolerance::check_angle("max normal error", deg)?;
        }
        if !(self.merge_tolerance.is_finite() && (0.0..=0.01).contains(&self.merge_tolerance)) {
            return bad(
                "merge tolerance",
                self.merge_tolerance.to_string(),
                "from 0 to 0.01",
            );
        }
        Ok(())
    }
}

impl Default for RevolveOptions {
    fn default() -> Self {
        RevolveOptions {
            segments: Self::DEFAULT_SEGMENTS,
            sweep_deg: Self::DEFAULT_SWEEP_DEG,
            start_deg: Self::DEFAULT_START_DEG,
            estimator: Estimator::default(),
            crease_deg: Self::DEFAULT_CREASE_DEG,
            uvs: true,
            caps: false,
            flip: false,
            merge_tolerance: Self::DEFAULT_MERGE_TOLERANCE,
            tolerance: None,
            max_normal_error_deg: None,
            max_buffer_bytes: None,
        }
    }
}

/// Why a revolution failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RevolveError {
    /// The profile is invalid.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// A tolerance is out of range or cannot be met within the mesh's limits.
    #[error(transparent)]
    Tolerance(#[from] ToleranceError),
    /// An option is out of range.
    #[error("{name} = {value} is out of range: expected {rule}")]
    BadOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: String,
        /// What is allowed.
        rule: &'static str,
    },
    /// `analytic` was asked for a profile that has only points.
    #[error(
        "{0}: the analytic estimator needs a profile with exact derivatives (a built-in shape such as @sphere); this one has only points"
    )]
    AnalyticNeedsDerivatives(String),
    /// The mesh would not fit 32-bit indices.
    #[error("{vertices} vertices would not fit 32-bit indices: use fewer segments or points")]
    TooManyVertices {
        /// How many vertices it would take.
        vertices: u64,
    },
    /// The mesh's buffers would take more memory than the machine can allocate: refused before generating it
    /// (an allocation that fails aborts the process).
    #[error(
        "{vertices} vertices and {triangles} triangles would take {gib:.1} GiB, more memory than this machine can allocate: use fewer segments or points",
        gib = *bytes as f64 / (1u64 << 30) as f64
    )]
    OutOfMemory {
        /// How many vertices it would take.
        vertices: u64,
        /// How many triangles it would take.
        triangles: u64,
        /// The bytes of its positions, normals, texture coordinates and indices.
        bytes: u64,
    },
    /// The mesh's buffers would exceed [`RevolveOptions::max_buffer_bytes`] (a file format's limit): refused
    /// before generating it.
    #[error(
        "{vertices} vertices and {triangles} triangles would take {gib:.2} GiB of buffers, more than the output format holds ({limit_gib:.2} GiB): use fewer segments or points, or write .gltf or .obj",
        gib = *bytes as f64 / (1u64 << 30) as f64,
        limit_gib = *limit as f64 / (1u64 << 30) as f64
    )]
    BeyondFormat {
        /// How many vertices it would take.
        vertices: u64,
        /// How many triangles it would take.
        triangles: u64,
        /// The bytes of its buffers.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// The mesh would need features finer than f32 can store (e.g. far too many segments for a tiny sweep).
    #[error("{source_name}: {why}: the output's f32 coordinates cannot resolve it ({advice})")]
    BelowPrecision {
        /// The profile's source.
        source_name: String,
        /// What collapsed.
        why: String,
        /// The knob that helps.
        advice: &'static str,
    },
    /// A cap of an open profile would cut through the profile itself.
    #[error(
        "{source_name}: the cap at y = {y} crosses the profile, so the capped solid would intersect itself"
    )]
    CapCrossesProfile {
        /// The profile's source.
        source_name: String,
        /// The cap's height.
        y: f64,
    },
    /// A cut face could not be triangulated (the profile intersects or touches itself).
    #[error("{source_name}: cannot triangulate the cut face: {why}")]
    CutFace {
        /// The profile's source.
        source_name: String,
        /// What went wrong.
        why: String,
    },
}

/// What a revolution did, for the one-line summary.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RevolveReport {
    /// Segments around the axis: the count asked for, or the one a tolerance chose.
    pub segments: u32,
    /// Whether `segments` was chosen by a tolerance (the summary then names it).
    pub segments_chosen: bool,
    /// The profile points a tolerance chose for a built-in shape (set by the caller that sampled it).
    pub points_chosen: Option<usize>,
    /// Output vertex count.
    pub vertices: usize,
    /// Output triangle count.
    pub triangles: usize,
    /// Points merged into a neighbour.
    pub merged: usize,
    /// Points snapped onto the axis.
    pub snapped: usize,
    /// Points split into two vertices at a crease.
    pub creases: usize,
    /// Smooth poles (normal `(0, ±1, 0)`).
    pub poles: usize,
    /// Apexes and pinches on the axis (one vertex per wedge).
    pub apexes: usize,
    /// A clockwise solid was reversed.
    pub reversed: bool,
    /// `--flip` reversed an open profile.
    pub flipped: bool,
    /// `--flip` was ignored because the profile is a solid.
    pub flip_ignored: bool,
    /// A closed profile running along the axis was opened there.
    pub opened: bool,
    /// End caps added.
    pub caps: usize,
    /// Whether cut faces closed a partial sweep.
    pub cut_faces: bool,
    /// Points dropped from a solid's ends because their segments ran along the axis.
    pub trimmed: usize,
    /// Triangles of an open surface dropped because their f32 corners had zero area.
    pub degenerate_dropped: usize,
    /// Profile points dropped because the cut faces could not resolve them in f32 (an outline denser than
    /// f32 can triangulate): each lay within [`RevolveReport::simplify_distance`] of its kept neighbours' chord.
    pub simplified: usize,
    /// The distance the dropped points lay within (absolute, in the profile's units); 0 when none.
    pub simplify_distance: f64,
    /// Whether the mesh bounds a solid.
    pub closed: bool,
}

impl RevolveReport {
    /// `", 128 segments chosen"` (and the profile points, when chosen too) when a tolerance chose them, else
    /// empty: the part of a summary line that says what a tolerance picked.
    pub fn chosen_counts(&self) -> String {
        match (self.segments_chosen, self.points_chosen) {
            (true, Some(p)) => {
                format!(", {} segments and {p} profile points chosen", self.segments)
            }
            (true, None) => format!(", {} segments chosen", self.segments),
            (false, Some(p)) => format!(", {p} profile points chosen"),
            (false, None) => String::new(),
        }
    }
}

impl fmt::Display for RevolveReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} vertices, {} triangles, {}",
            self.vertices,
            self.triangles,
            if self.closed {
                "closed solid"
            } else {
                "open surface"
            }
        )?;
        let mut notes = Vec::new();
        let chosen = self.chosen_counts();
        if !chosen.is_empty() {
            notes.push(chosen.trim_start_matches(", ").to_string());
        }
        if self.merged > 0 {
            notes.push(format!("merged {} near-duplicate point(s)", self.merged));
        }
        if self.snapped > 0 {
            notes.push(format!("snapped {} point(s) onto the axis", self.snapped));
        }
        if self.creases > 0 {
            notes.push(format!("split {} crease(s)", self.creases));
        }
        if self.poles > 0 {
            notes.push(format!("{} smooth pole(s)", self.poles));
        }
        if self.apexes > 0 {
            notes.push(format!("{} apex(es)", self.apexes));
        }
        if self.reversed {
            notes.push("reversed a clockwise profile".into());
        }
        if self.flipped {
            notes.push("flipped".into());
        }
        if self.flip_ignored {
            notes.push("--flip ignored: solids are oriented automatically".into());
        }
        if self.opened {
            notes.push("opened a closed profile along the axis".into());
        }
        if self.trimmed > 0 {
            notes.push(format!(
                "trimmed {} point(s) running along the axis",
                self.trimmed
            ));
        }
        if self.caps > 0 {
            notes.push(format!("{} cap(s)", self.caps));
        }
        if self.cut_faces {
            notes.push("2 cut faces".into());
        }
        if self.simplified > 0 {
            notes.push(format!(
                "dropped {} profile point(s) within {:.2e} of their neighbours' chord (too dense for f32 cut faces)",
                self.simplified, self.simplify_distance
            ));
        }
        if self.degenerate_dropped > 0 {
            notes.push(format!(
                "dropped {} triangle(s) of zero area in f32",
                self.degenerate_dropped
            ));
        }
        for n in notes {
            write!(f, "; {n}")?;
        }
        Ok(())
    }
}

/// How a column of vertices sits around the axis.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// Off the axis: one vertex per angle θ_j.
    Ring,
    /// On the axis: one vertex per wedge, at the wedge's middle angle.
    Wedge,
    /// On the axis, one shared vertex (smooth pole without UVs).
    Single,
}

/// One profile vertex (after crease splitting) and the vertex column it becomes.
#[derive(Debug, Clone, Copy)]
struct Column {
    p: DVec2,
    n: DVec2,
    v: f64,
    kind: Kind,
    /// Whether a strip joins this column to the previous one (false for the second half of a split).
    joins: bool,
    /// Use the vertices of this earlier column instead of new ones (closing a closed profile without UVs).
    alias: Option<usize>,
}

/// Revolves `profile` with `opts` into a mesh, and reports what was merged, split or reversed.
///
/// # Examples
///
/// A cone: the profile runs from the axis out to radius 1 at height 0, then up to the apex on the axis.
///
/// ```
/// use revolve::{Profile, RevolveOptions, revolve};
///
/// let profile = Profile::parse("0 0\n1 0\n0 2\n")?;
/// let (mesh, report) = revolve(&profile, &RevolveOptions::default().with_segments(32))?;
/// assert_eq!(report.segments, 32);
/// assert!(mesh.normals.iter().all(|n| (n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1.0).abs() < 1e-6));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn revolve(
    profile: &Profile,
    opts: &RevolveOptions,
) -> Result<(Mesh, RevolveReport), RevolveError> {
    opts.validate()?;
    let source = profile.source();
    let (mut prep, capped) = prepare(profile, opts)?;
    let crease = opts.crease_deg.to_radians();
    let mut tangents = tangents(&prep, opts.estimator, crease);
    let mut report = RevolveReport {
        merged: prep.merged,
        snapped: prep.snapped,
        reversed: prep.reversed,
        flipped: prep.flipped,
        flip_ignored: prep.flip_ignored,
        opened: prep.opened,
        trimmed: prep.trimmed,
        ..RevolveReport::default()
    };
    let full = opts.sweep_deg == 360.0;
    let cut = !full && (prep.solid || capped);
    let (polygon, cut_tris) = if cut {
        cut_faces(&mut prep, &mut tangents, capped, opts, source, &mut report)?
    } else {
        (Vec::new(), Vec::new())
    };
    let columns = columns(&prep, &tangents, crease, opts.uvs, &mut report);
    report.segments = chosen_segments(&prep, capped, opts)?;
    report.segments_chosen = opts.tolerance.is_some() || opts.max_normal_error_deg.is_some();
    let sweep = Sweep::new(report.segments, opts, full);
    if capped {
        check_caps(&prep.points, source)?;
    }
    let cap_ends = cap_ends(&prep.points, capped);
    let extra = Counts {
        vertices: cap_ends.len() as u64 * (sweep.ring_len as u64 + 1) + 2 * polygon.len() as u64,
        triangles: cap_ends.len() as u64 * sweep.s as u64 + 2 * cut_tris.len() as u64,
    };
    budget(&columns, &sweep, extra, opts)?;
    let (mut mesh, body_degenerate) = body(&columns, &sweep, opts.uvs, prep.solid || capped);
    let flat_start = mesh.indices.len();
    report.caps += caps(&mut mesh, &cap_ends, &sweep, opts.uvs);
    if cut {
        cut_face_ends(&mut mesh, &polygon, &cut_tris, &sweep, opts.uvs);
        report.cut_faces = true;
    }
    report.degenerate_dropped = check_f32(&mut mesh, flat_start, body_degenerate, source)?;
    report.vertices = mesh.vertex_count();
    report.triangles = mesh.triangle_count();
    report.closed = mesh.closed;
    Ok((mesh, report))
}

/// Stage *prepare*: merges, snaps and orients the profile, checks the estimator has what it needs, and orients an
/// open profile that caps will close like a solid. Returns the prepared profile and whether it gets caps.
fn prepare(profile: &Profile, opts: &RevolveOptions) -> Result<(Prepared, bool), RevolveError> {
    let mut prep = profile.prepare(opts.merge_tolerance, opts.flip)?;
    if opts.estimator == Estimator::Analytic && prep.derivatives.is_none() {
        return Err(RevolveError::AnalyticNeedsDerivatives(
            profile.source().to_string(),
        ));
    }
    let capped = opts.caps && !prep.closed && !prep.solid;
    if capped && signed_area(&capped_polygon(&prep.points)) < 0.0 {
        // With caps an open profile becomes a solid: orient it like one.
        reverse_open(&mut prep);
        prep.reversed = true;
    }
    Ok((prep, capped))
}

/// Stage *tangents*: one tangent per prepared point (two at a crease sharper than `crease` radians).
fn tangents(prep: &Prepared, estimator: Estimator, crease: f64) -> Vec<PointTangent> {
    tangent::tangents(
        &prep.points,
        prep.closed,
        prep.derivatives.as_deref(),
        estimator,
        crease,
    )
}

/// The angles of a sweep: `s` segments from the start angle, the cos/sin of every column angle (`cs`) and of
/// every wedge's middle angle (`mid`), and how many vertices a ring has.
struct Sweep {
    /// Segments around the axis.
    s: usize,
    /// Whether the last angle is the first's vertex too (a full sweep without UVs: no seam copy).
    wrap: bool,
    /// Vertices in a ring: `s`, or `s + 1` with a seam copy or an open sweep.
    ring_len: usize,
    /// cos/sin at every column angle; a full sweep's last angle is the first's, bit for bit.
    cs: Vec<(f64, f64)>,
    /// cos/sin at every wedge's middle angle.
    mid: Vec<(f64, f64)>,
}

impl Sweep {
    fn new(segments: u32, opts: &RevolveOptions, full: bool) -> Sweep {
        let s = segments as usize;
        let wrap = full && !opts.uvs;
        let theta0 = opts.start_deg.to_radians();
        let step = opts.sweep_deg.to_radians() / s as f64;
        let mut cs: Vec<(f64, f64)> = (0..=s)
            .map(|j| {
                let t = theta0 + j as f64 * step;
                (t.cos(), t.sin())
            })
            .collect();
        if full {
            cs[s] = cs[0];
        }
        let mid: Vec<(f64, f64)> = (0..s)
            .map(|j| {
                let t = theta0 + (j as f64 + 0.5) * step;
                (t.cos(), t.sin())
            })
            .collect();
        let ring_len = if wrap { s } else { s + 1 };
        Sweep {
            s,
            wrap,
            ring_len,
            cs,
            mid,
        }
    }

    /// The vertices column `c` becomes.
    fn column_len(&self, c: &Column) -> usize {
        match c.kind {
            Kind::Ring => self.ring_len,
            Kind::Wedge => self.s,
            Kind::Single => 1,
        }
    }
}

/// Vertex and triangle counts.
#[derive(Debug, Clone, Copy)]
struct Counts {
    vertices: u64,
    triangles: u64,
}

/// The caps' rims: each end of a capped profile that lies off the axis, with its normal's sign (−1 at the
/// start, +1 at the end).
fn cap_ends(points: &[DVec2], capped: bool) -> Vec<(DVec2, f64)> {
    if !capped {
        return Vec::new();
    }
    let (first, last) = (points[0], points[points.len() - 1]);
    [(first, -1.0), (last, 1.0)]
        .into_iter()
        .filter(|(p, _)| p.x > 0.0)
        .collect()
}

/// Stage *budget*: counts the mesh's vertices and triangles (the body's from the columns, plus `extra` for the
/// ends) and refuses, before anything is allocated, a mesh beyond u32 indices, beyond the caller's
/// `max_buffer_bytes` or beyond the memory this machine can give ([`crate::limits::check_memory`]).
fn budget(
    columns: &[Column],
    sweep: &Sweep,
    extra: Counts,
    opts: &RevolveOptions,
) -> Result<(), RevolveError> {
    let s = sweep.s as u64;
    let mut nv: u64 = extra.vertices;
    let mut nt: u64 = extra.triangles;
    let mut prev: Option<Kind> = None;
    for c in columns {
        if c.alias.is_none() {
            nv += sweep.column_len(c) as u64;
        }
        if let (true, Some(pk)) = (c.joins, prev) {
            nt += match (pk, c.kind) {
                (Kind::Ring, Kind::Ring) => 2 * s,
                (Kind::Ring, _) | (_, Kind::Ring) => s,
                _ => 0,
            };
        }
        prev = Some(c.kind);
    }
    if nv > u32::MAX as u64 || 3 * nt > isize::MAX as u64 / 4 {
        return Err(RevolveError::TooManyVertices { vertices: nv });
    }
    // Check the memory first: a failed allocation would abort the process, and a process past its cgroup's
    // limit is killed. More than `limits::memory_limit` (memory and swap, what is available, the cgroup, the
    // address-space limit) is refused outright; otherwise the buffers' total is reserved once and freed
    // untouched, which asks for the same address space in one piece (a map and an unmap, no page touched).
    let bytes = nv * (12 + 12 + if opts.uvs { 8 } else { 0 }) + nt * 12;
    if let Some(limit) = opts.max_buffer_bytes
        && bytes > limit
    {
        return Err(RevolveError::BeyondFormat {
            vertices: nv,
            triangles: nt,
            bytes,
            limit,
        });
    }
    if crate::limits::check_memory(bytes).is_err() {
        return Err(RevolveError::OutOfMemory {
            vertices: nv,
            triangles: nt,
            bytes,
        });
    }
    Ok(())
}

/// Stage *body*: every column's vertices and every strip's triangles, generated in parallel. Returns the mesh
/// (`closed` as given) and whether any strip has a triangle of zero area in f32.
fn body(columns: &[Column], sweep: &Sweep, with_uvs: bool, closed: bool) -> (Mesh, bool) {
    let Sweep {
        s,
        wrap,
        ring_len,
        ref cs,
        ref mid,
    } = *sweep;
    // The body (every column and strip) is generated in parallel into zero-initialised buffers, one
    // disjoint slice per column or strip. Zeroed allocations come from the OS untouched, so each page is
    // written once, by the thread that fills it; caps and cut faces are appended afterwards.
    let mut base = vec![0u32; columns.len()];
    let mut body_nv = 0usize;
    for (k, c) in columns.iter().enumerate() {
        base[k] = match c.alias {
            Some(a) => base[a],
            None => {
                let b = body_nv as u32;
                body_nv += sweep.column_len(c);
                b
            }
        };
    }
    let mut positions = vec![[0f32; 3]; body_nv];
    let mut normals = vec![[0f32; 3]; body_nv];
    let mut uvs = vec![[0f32; 2]; if with_uvs { body_nv } else { 0 }];
    {
        let mut jobs = Vec::with_capacity(columns.len());
        let (mut p, mut n, mut t) = (&mut positions[..], &mut normals[..], &mut uvs[..]);
        for c in columns.iter().filter(|c| c.alias.is_none()) {
            let len = sweep.column_len(c);
            let (p0, p1) = std::mem::take(&mut p).split_at_mut(len);
            let (n0, n1) = std::mem::take(&mut n).split_at_mut(len);
            let (t0, t1) = std::mem::take(&mut t).split_at_mut(if with_uvs { len } else { 0 });
            (p, n, t) = (p1, n1, t1);
            jobs.push((c, p0, n0, t0));
        }
        let inv_s = 1.0 / s as f64;
        jobs.into_par_iter().for_each(|(c, p, n, t)| {
            let v = c.v as f32;
            let (angles, offset) = match c.kind {
                Kind::Ring => (&cs[..ring_len], 0.0),
                Kind::Wedge => (&mid[..], 0.5),
                Kind::Single => (&cs[..1], 0.0),
            };
            for (j, &(co, si)) in angles.iter().enumerate() {
                p[j] = rot(c.p, co, si);
                n[j] = rot_n(c.n, co, si);
            }
            if c.kind == Kind::Single {
                t.iter_mut().for_each(|uv| *uv = [0.5, v]);
            } else {
                for (j, uv) in t.iter_mut().enumerate() {
                    *uv = [((j as f64 + offset) * inv_s) as f32, v];
                }
            }
        });
    }
    // Index of column k's vertex at angle index j (ring) or wedge j (axis).
    let at = |k: usize, j: usize| -> u32 {
        match columns[k].kind {
            Kind::Ring => base[k] + if wrap { (j % s) as u32 } else { j as u32 },
            Kind::Wedge => base[k] + j as u32,
            Kind::Single => base[k],
        }
    };
    let strip_len = |k: usize| -> usize {
        if k == 0 || !columns[k].joins {
            return 0;
        }
        match (columns[k - 1].kind, columns[k].kind) {
            (Kind::Ring, Kind::Ring) => 6 * s,
            (Kind::Ring, _) | (_, Kind::Ring) => 3 * s,
            _ => 0, // both on the axis: the segment runs along it and sweeps no area
        }
    };
    let body_ni: usize = (0..columns.len()).map(strip_len).sum();
    let mut indices = vec![0u32; body_ni];
    let body_degenerate;
    {
        let mut jobs = Vec::with_capacity(columns.len());
        let mut rest = &mut indices[..];
        for k in 0..columns.len() {
            let len = strip_len(k);
            if len > 0 {
                let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
                rest = tail;
                jobs.push((k, head));
            }
        }
        // Each strip is checked for zero-area f32 triangles as soon as it is written (its corners' positions
        // are all in place by now), so [`check_f32`] need not read the whole index buffer again. (`map` and
        // `reduce`, not `any`, which could stop before every strip is written.)
        body_degenerate = jobs
            .into_par_iter()
            .map(|(b, out)| {
                let a = b - 1;
                match (columns[a].kind, columns[b].kind) {
                    (Kind::Ring, Kind::Ring) => {
                        for (j, q) in out.chunks_exact_mut(6).enumerate() {
                            let (a0, a1, b0, b1) = (at(a, j), at(a, j + 1), at(b, j), at(b, j + 1));
                            q.copy_from_slice(&[a0, a1, b1, a0, b1, b0]);
                        }
                    }
                    (_, Kind::Ring) => {
                        for (j, q) in out.chunks_exact_mut(3).enumerate() {
                            q.copy_from_slice(&[at(a, j), at(b, j + 1), at(b, j)]);
                        }
                    }
                    _ => {
                        for (j, q) in out.chunks_exact_mut(3).enumerate() {
                            q.copy_from_slice(&[at(a, j), at(a, j + 1), at(b, j)]);
                        }
                    }
                }
                out.chunks_exact(3).any(|t| degenerate(&positions, t))
            })
            .reduce(|| false, |x, y| x || y);
    }
    let mesh = Mesh {
        positions,
        normals,
        uvs,
        indices,
        closed,
    };
    (mesh, body_degenerate)
}

/// Stage *ends*, caps: a fan from the centre on the axis at each of `cap_ends`, flat normal −y at the start,
/// +y at the end. Returns the caps added.
fn caps(mesh: &mut Mesh, cap_ends: &[(DVec2, f64)], sweep: &Sweep, with_uvs: bool) -> usize {
    let (s, wrap) = (sweep.s, sweep.wrap);
    for &(p, ny) in cap_ends {
        let centre = mesh.positions.len() as u32;
        let n = DVec2::new(0.0, ny);
        mesh.positions.push(rot(DVec2::new(0.0, p.y), 1.0, 0.0));
        mesh.normals.push(rot_n(n, 1.0, 0.0));
        if with_uvs {
            mesh.uvs.push([0.5, 0.5]);
        }
        let ring = mesh.positions.len() as u32;
        for &(co, si) in &sweep.cs[..sweep.ring_len] {
            mesh.positions.push(rot(p, co, si));
            mesh.normals.push(rot_n(n, co, si));
            if with_uvs {
                mesh.uvs
                    .push([(0.5 + 0.5 * co) as f32, (0.5 - 0.5 * si) as f32]);
            }
        }
        let r = |j: usize| ring + if wrap { (j % s) as u32 } else { j as u32 };
        for j in 0..s {
            if ny > 0.0 {
                mesh.indices.extend_from_slice(&[centre, r(j), r(j + 1)]);
            } else {
                mesh.indices.extend_from_slice(&[centre, r(j + 1), r(j)]);
            }
        }
    }
    cap_ends.len()
}

/// Stage *ends*, cut faces of a partial sweep: the start face looks toward decreasing θ, the end face toward
/// increasing θ; both are the same planar triangulation (`polygon`, `cut_tris`), wound oppositely.
fn cut_face_ends(
    mesh: &mut Mesh,
    polygon: &[DVec2],
    cut_tris: &[[usize; 3]],
    sweep: &Sweep,
    with_uvs: bool,
) {
    let (lo, hi) = cutface::bounds2(polygon);
    let ext = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE));
    for (face, &(co, si)) in [sweep.cs[0], sweep.cs[sweep.s]].iter().enumerate() {
        let first = mesh.positions.len() as u32;
        // Outward normal: −dp/dθ direction at the start, +dp/dθ at the end.
        let n = if face == 0 {
            [si, 0.0, co]
        } else {
            [-si, 0.0, -co]
        };
        for q in polygon {
            mesh.positions.push(rot(*q, co, si));
            mesh.normals.push(n.map(|c| (c + 0.0) as f32));
            if with_uvs {
                let t = (*q - lo) / ext;
                mesh.uvs.push([t.x as f32, (1.0 - t.y) as f32]);
            }
        }
        for &[i0, i1, i2] in cut_tris {
            let [i0, i1, i2] = [i0, i1, i2].map(|i| first + i as u32);
            if face == 0 {
                mesh.indices.extend_from_slice(&[i0, i1, i2]);
            } else {
                mesh.indices.extend_from_slice(&[i0, i2, i1]);
            }
        }
    }
}

/// `R_y(θ)·(x, y, 0)` as f32, with `-0.0` normalised to `0.0` so positions on the axis weld bitwise.
#[inline]
fn rot(p: DVec2, co: f64, si: f64) -> [f32; 3] {
    [
        (p.x * co) as f32 + 0.0,
        p.y as f32 + 0.0,
        (-p.x * si) as f32 + 0.0,
    ]
}

/// `R_y(θ)·(nx, ny, 0)` as f32 (length is preserved by the rotation).
#[inline]
fn rot_n(n: DVec2, co: f64, si: f64) -> [f32; 3] {
    [
        (n.x * co) as f32 + 0.0,
        n.y as f32 + 0.0,
        (-n.x * si) as f32 + 0.0,
    ]
}

/// Stage *columns*: the profile vertices, one column per smooth point, two per crease, poles and apexes on the
/// axis.
fn columns(
    prep: &Prepared,
    tangents: &[PointTangent],
    crease: f64,
    uvs: bool,
    report: &mut RevolveReport,
) -> Vec<Column> {
    let pts = &prep.points;
    let n = pts.len();
    // Arc length parameter v in [0, 1].
    let mut arc = vec![0.0; n];
    for i in 1..n {
        arc[i] = arc[i - 1] + (pts[i] - pts[i - 1]).length();
    }
    let total = arc[n - 1]
        + if prep.closed {
            (pts[0] - pts[n - 1]).length()
        } else {
            0.0
        };
    let v_of = |i: usize| if total > 0.0 { arc[i] / total } else { 0.0 };
    let chord = |from: usize, to: usize| (pts[to] - pts[from]).normalize();
    let ring = |p: DVec2, t: DVec2, v: f64, joins: bool| Column {
        p,
        n: tangent::normal_of(t),
        v,
        kind: Kind::Ring,
        joins,
        alias: None,
    };
    let wedge = |p: DVec2, nrm: DVec2, v: f64, joins: bool| Column {
        p,
        n: nrm,
        v,
        kind: Kind::Wedge,
        joins,
        alias: None,
    };

    let mut cols: Vec<Column> = Vec::with_capacity(n + 8);
    // For a closed profile, the column that the closing strip arrives at (point 0's incoming side).
    let mut closing: Option<Column> = None;
    for i in 0..n {
        let p = pts[i];
        let v = v_of(i);
        let first_of_closed = prep.closed && i == 0;
        let end = !prep.closed && (i == 0 || i == n - 1);
        if p.x == 0.0 && end {
            let t = match tangents[i] {
                PointTangent::Smooth(t) => t,
                PointTangent::Crease { outgoing, incoming } => {
                    if i == 0 {
                        outgoing
                    } else {
                        incoming
                    }
                }
            };
            // The end segment's angle with the horizontal (a right angle to the axis).
            let seg = if i == 0 {
                chord(0, 1)
            } else {
                chord(n - 1, n - 2)
            };
            let from_horizontal = seg.y.abs().atan2(seg.x.abs());
            let nrm = tangent::normal_of(t);
            if !tangent::sharper_than(from_horizontal, crease) {
                let sign = if nrm.y != 0.0 {
                    nrm.y.signum()
                } else if i == 0 {
                    -1.0
                } else {
                    1.0
                };
                let kind = if uvs { Kind::Wedge } else { Kind::Single };
                cols.push(Column {
                    p,
                    n: DVec2::new(0.0, sign),
                    v,
                    kind,
                    joins: i > 0,
                    alias: None,
                });
                report.poles += 1;
            } else {
                cols.push(wedge(p, nrm, v, i > 0));
                report.apexes += 1;
            }
            continue;
        }
        if p.x == 0.0 {
            // A point on the axis inside the profile: a pinch. Each side keeps its own segment's normal.
            let prev = (i + n - 1) % n;
            let next = (i + 1) % n;
            let (tin, tout) = match tangents[i] {
                PointTangent::Crease { incoming, outgoing } => (incoming, outgoing),
                PointTangent::Smooth(_) => (chord(prev, i), chord(i, next)),
            };
            let cin = wedge(p, tangent::normal_of(tin), v, i > 0);
            let cout = wedge(p, tangent::normal_of(tout), v, false);
            if first_of_closed {
                closing = Some(cin);
                if !uvs {
                    cols.push(cin);
                }
            } else {
                cols.push(cin);
            }
            cols.push(cout);
            report.apexes += 1;
            continue;
        }
        match tangents[i] {
            PointTangent::Smooth(t) => {
                let c = ring(p, t, v, i > 0);
                if first_of_closed {
                    closing = Some(c);
                }
                cols.push(c);
            }
            PointTangent::Crease { incoming, outgoing } => {
                let cin = ring(p, incoming, v, i > 0);
                if first_of_closed {
                    closing = Some(cin);
                    if !uvs {
                        cols.push(cin);
                    }
                } else {
                    cols.push(cin);
                }
                cols.push(ring(p, outgoing, v, false));
                report.creases += 1;
            }
        }
    }
    if let Some(mut c) = closing {
        c.joins = true;
        c.v = 1.0;
        if !uvs {
            c.alias = Some(0);
        }
        cols.push(c);
    }
    cols
}

/// Reverses an open prepared profile in place (derivatives swap sides and change sign).
fn reverse_open(prep: &mut Prepared) {
    prep.points.reverse();
    if let Some(d) = &mut prep.derivatives {
        d.reverse();
        for pair in d.iter_mut() {
            *pair = [-pair[1], -pair[0]];
        }
    }
}

/// Stage *columns*, the segment count: `opts.segments`, or the smallest that meets the options' tolerances, measured against
/// the surface of revolution of the prepared points (with the caps' radii, when capped).
fn chosen_segments(
    prep: &Prepared,
    capped: bool,
    opts: &RevolveOptions,
) -> Result<u32, RevolveError> {
    if opts.tolerance.is_none() && opts.max_normal_error_deg.is_none() {
        return Ok(opts.segments);
    }
    let points = if capped {
        capped_polygon(&prep.points)
    } else {
        prep.points.clone()
    };
    let outline = Outline {
        points: &points,
        closed: prep.closed,
    };
    let max = u64::from(RevolveOptions::MAX_SEGMENTS);
    let mut s = 3;
    if let Some(t) = opts.tolerance {
        s = s.max(tolerance::segments_for_tolerance(
            outline,
            opts.sweep_deg,
            t,
            max,
        )?);
    }
    if let Some(deg) = opts.max_normal_error_deg {
        s = s.max(tolerance::segments_for_normal_error(
            outline,
            opts.sweep_deg,
            deg,
            max,
        )?);
    }
    Ok(s)
}

/// Outlines up to this many points are first triangulated as they are; denser ones are simplified first
/// (a dense outline's triangulation never survives f32, and spade's time grows faster than n log n on the
/// near-cocircular points of a finely sampled round profile: 0.7 s at 10⁵ points, 24 s at 10⁶).
const DENSE_CUT_POINTS: usize = 20_000;
/// The first simplification distance, in f32 steps of the outline's largest coordinate: an ear of the
/// simplified outline then sags by tens of steps, well above [`cutface`]'s sliver floor of 16.
const SIMPLIFY_STEPS: f64 = 64.0;
/// Each further try multiplies the distance by 4; after this many the cut face is refused.
const SIMPLIFY_TRIES: i32 = 4;

/// Stage *tangents*, for a partial sweep of a solid: the cut faces' outline and triangles. A triangulation whose stored f32 corners would turn a triangle
/// over is retried on the profile simplified by [`cutface::simplify`] (64, 256, 1024, then 4096 f32 steps);
/// the simplified points replace `prep`'s and `tangents`' (the tangents were estimated on every point, so the
/// kept points keep their accurate normals), and the body follows, keeping the join vertex for vertex.
fn cut_faces(
    prep: &mut Prepared,
    tangents: &mut Vec<PointTangent>,
    capped: bool,
    opts: &RevolveOptions,
    source: &str,
    report: &mut RevolveReport,
) -> Result<(Vec<DVec2>, Vec<[usize; 3]>), RevolveError> {
    let outline = |pts: &[DVec2]| {
        if capped {
            capped_polygon(pts)
        } else {
            pts.to_vec()
        }
    };
    let cut_err = |why: String| RevolveError::CutFace {
        source_name: source.to_string(),
        why,
    };
    let theta0 = opts.start_deg.to_radians();
    let faces = [theta0, theta0 + opts.sweep_deg.to_radians()].map(|t| (t.cos(), t.sin()));
    let polygon = outline(&prep.points);
    if polygon.len() <= DENSE_CUT_POINTS {
        let tris = cutface::triangulate(&polygon).map_err(cut_err)?;
        if cut_faces_resolve(&polygon, &tris, faces) {
            return Ok((polygon, tris));
        }
    }
    let n = prep.points.len();
    let max_abs = polygon
        .iter()
        .fold(0.0f64, |m, p| m.max(p.x.abs()).max(p.y.abs()));
    // Creases and points on the axis stay (they are corners of the outline, and a pole's or apex's column
    // depends on its neighbours); a closed profile's chain runs from point 0 round to point 0 again.
    let mut chain = prep.points.clone();
    let mut fixed: Vec<bool> = (0..n)
        .map(|i| prep.points[i].x == 0.0 || matches!(tangents[i], PointTangent::Crease { .. }))
        .collect();
    if prep.closed {
        chain.push(prep.points[0]);
        fixed.push(true);
    }
    for k in 0..SIMPLIFY_TRIES {
        let d = SIMPLIFY_STEPS * 4f64.powi(k) * f64::from(f32::EPSILON) * max_abs;
        let mut keep = cutface::simplify(&chain, &fixed, d);
        keep.truncate(n);
        let kept: Vec<DVec2> = (0..n)
            .filter(|&i| keep[i])
            .map(|i| prep.points[i])
            .collect();
        let poly = outline(&kept);
        let tris = cutface::triangulate(&poly).map_err(cut_err)?;
        if cut_faces_resolve(&poly, &tris, faces) {
            let mut i = 0;
            tangents.retain(|_| {
                i += 1;
                keep[i - 1]
            });
            if let Some(der) = &mut prep.derivatives {
                let mut i = 0;
                der.retain(|_| {
                    i += 1;
                    keep[i - 1]
                });
            }
            report.simplified = n - kept.len();
            report.simplify_distance = d;
            prep.points = kept;
            return Ok((poly, tris));
        }
    }
    Err(RevolveError::BelowPrecision {
        source_name: source.to_string(),
        why: "a cut-face triangle is too thin".to_string(),
        advice: "the flat face's outline has points too close together for its size: use fewer profile \
                 points (--points for a @shape), a full sweep, or no --caps",
    })
}

/// Whether every cut-face triangle keeps its orientation once its corners are rotated to the two faces'
/// angles and stored as f32 (the same test [`check_f32`] makes on the finished mesh).
fn cut_faces_resolve(poly: &[DVec2], tris: &[[usize; 3]], faces: [(f64, f64); 2]) -> bool {
    faces.iter().enumerate().all(|(face, &(co, si))| {
        let pos: Vec<[f32; 3]> = poly.iter().map(|q| rot(*q, co, si)).collect();
        // The start face looks toward decreasing θ, the end face toward increasing θ (wound oppositely).
        let (n, flip) = if face == 0 {
            ([si, 0.0, co], false)
        } else {
            ([-si, 0.0, -co], true)
        };
        tris.par_iter().all(|t| {
            let idx = if flip { [t[0], t[2], t[1]] } else { *t }.map(|i| i as u32);
            let f = face_cross(&pos, &idx);
            f[0] * n[0] + f[1] * n[1] + f[2] * n[2] > 0.0
        })
    })
}

/// The region a capped open profile bounds: the profile plus the cap centres on the axis.
fn capped_polygon(pts: &[DVec2]) -> Vec<DVec2> {
    let mut poly = Vec::with_capacity(pts.len() + 2);
    if pts[0].x > 0.0 {
        poly.push(DVec2::new(0.0, pts[0].y));
    }
    poly.extend_from_slice(pts);
    let last = pts[pts.len() - 1];
    if last.x > 0.0 {
        poly.push(DVec2::new(0.0, last.y));
    }
    poly
}

/// Stage *check*, the last, on the stored f32 corners: no triangle may have zero area, and every cap or cut-face
/// triangle (from `flat_start` on) must face the way its flat normal points. Zero-area triangles (possible
/// only when neighbouring ring vertices round to the same f32, e.g. 10⁵ segments over a tiny sweep) are
/// dropped from an open surface, with the count returned; in a solid they would leave a hole, so they are
/// an error, as is a flipped flat face.
///
/// The body's triangles (before `flat_start`) were tested as they were generated: `body_degenerate` says
/// whether any of them is degenerate; only the flat faces' are tested here, unless something must be dropped.
fn check_f32(
    mesh: &mut Mesh,
    flat_start: usize,
    body_degenerate: bool,
    source: &str,
) -> Result<usize, RevolveError> {
    let pos = &mesh.positions;
    let degenerate = |tri: &[u32]| degenerate(pos, tri);
    let below = |why: &str, advice: &'static str| RevolveError::BelowPrecision {
        source_name: source.to_string(),
        why: why.to_string(),
        advice,
    };
    for t in mesh.indices[flat_start..].chunks_exact(3) {
        let f = face_cross(pos, t);
        let n = mesh.normals[t[0] as usize].map(f64::from);
        if f[0] * n[0] + f[1] * n[1] + f[2] * n[2] <= 0.0 {
            return Err(below(
                "a cap or cut-face triangle is too thin",
                "the flat face's outline has points too close together for its size: use fewer profile \
                 points (--points for a @shape), a full sweep, or no --caps",
            ));
        }
    }
    // Almost always there is nothing to drop: compact only if needed.
    if !body_degenerate
        && !mesh.indices[flat_start..]
            .par_chunks_exact(3)
            .any(degenerate)
    {
        return Ok(0);
    }
    if mesh.closed {
        return Err(below(
            "neighbouring vertices coincide",
            "use fewer segments or profile points, or move the profile nearer the origin",
        ));
    }
    let before = mesh.indices.len() / 3;
    let mut w = 0;
    for t in 0..before {
        let tri = [
            mesh.indices[3 * t],
            mesh.indices[3 * t + 1],
            mesh.indices[3 * t + 2],
        ];
        if degenerate(&tri) {
            continue;
        }
        mesh.indices[3 * w..3 * w + 3].copy_from_slice(&tri);
        w += 1;
    }
    mesh.indices.truncate(3 * w);
    Ok(before - w)
}

/// Whether the triangle `tri` has two equal f32 corners or zero area in f64 arithmetic on them.
#[inline]
fn degenerate(pos: &[[f32; 3]], tri: &[u32]) -> bool {
    let [a, b, c] = [0, 1, 2].map(|k| pos[tri[k] as usize]);
    a == b || b == c || a == c || zero_area(a, b, c)
}

/// Cross product of a triangle's edges from its f32 corners, in f64.
fn face_cross(pos: &[[f32; 3]], t: &[u32]) -> [f64; 3] {
    let [a, b, c] = [0, 1, 2].map(|k| pos[t[k] as usize].map(f64::from));
    let (u, v) = (
        [0, 1, 2].map(|k| b[k] - a[k]),
        [0, 1, 2].map(|k| c[k] - a[k]),
    );
    [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ]
}

/// Refuses caps that would cut through the profile: each cap's radius segment, from the axis to the end
/// point, may meet the profile only at that end point.
fn check_caps(pts: &[DVec2], source: &str) -> Result<(), RevolveError> {
    let n = pts.len();
    for (end, next) in [(0, 1), (n - 1, n - 2)] {
        let p = pts[end];
        if p.x == 0.0 {
            continue;
        }
        let c = DVec2::new(0.0, p.y);
        for k in 0..n - 1 {
            let (a, b) = (pts[k], pts[k + 1]);
            let adjacent = (k == end || k + 1 == end) && (k == next || k + 1 == next);
            let hit = if adjacent {
                // The end segment itself may only leave the cap, not lie back along it.
                let d = pts[next] - p;
                d.y == 0.0 && d.x < 0.0
            } else {
                segments_meet(c, p, a, b)
            };
            if hit {
                return Err(RevolveError::CapCrossesProfile {
                    source_name: source.to_string(),
                    y: p.y,
                });
            }
        }
    }
    Ok(())
}

/// Whether closed segments `ab` and `cd` share any point (orientation tests in f64).
fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let orient = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let on = |p: DVec2, q: DVec2, r: DVec2| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    (o1 == 0.0 && on(a, b, c))
        || (o2 == 0.0 && on(a, b, d))
        || (o3 == 0.0 && on(c, d, a))
        || (o4 == 0.0 && on(c, d, b))
}

fn zero_area(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> bool {
    let d = |p: [f32; 3], q: [f32; 3]| [0, 1, 2].map(|k| f64::from(q[k]) - f64::from(p[k]));
    let (u, v) = (d(a, b), d(a, c));
    u[1] * v[2] - u[2] * v[1] == 0.0
        && u[2] * v[0] - u[0] * v[2] == 0.0
        && u[0] * v[1] - u[1] * v[0] == 0.0
}
