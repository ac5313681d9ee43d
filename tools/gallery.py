#!/usr/bin/env python3
"""Generate, check and draw the profile gallery in profiles/*.txt.

The .txt files are the committed product; this script is how they were made, so they can be regenerated
and re-verified. Only the Python standard library is needed, except for --png (matplotlib).

    tools/gallery.py --write            regenerate every profile (or only the names given)
    tools/gallery.py --check            parse profiles/*.txt with the format rules and verify them
    tools/gallery.py --png DIR          draw each profile mirrored about the axis into DIR/<name>.png

Profile format (SPEC.md section 1-3, and the parser in src/profile.rs): one point `x y` per line
(spaces/tabs or a comma between), `#` starts a comment, blank lines are ignored, a line `closed` makes the
profile closed. Open profiles run bottom to top with the outside on the right; closed profiles and solids
(both ends on the axis) are counter-clockwise.

How the shapes are built: each profile is a chain of exact primitives (lines, circular arcs, cubic Hermite
splines, offset curves) sampled densely, then resampled so that each vertex turns by at most MAX_TURN_DEG
on curves and no segment is longer than a per-profile length. Sharp features are explicit: `crease()`
ends a smooth run, and the vertex between two runs must turn by more than the 30 degree crease angle;
every other vertex must turn by less than SMOOTH_MAX_DEG. Crease vertices and poles are annotated in the
file with trailing comments, and --check verifies that the annotations match the geometry.
"""

import argparse
import glob
import math
import os
import re
import sys
from fractions import Fraction

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROFILE_DIR = os.path.join(ROOT, "profiles")

CREASE_DEG = 30.0  # the generator's default crease angle (SPEC 3)
SMOOTH_MAX_DEG = 10.0  # a vertex on a smooth curve must turn less than this
MAX_TURN_DEG = 6.0  # resampling target per vertex on curves
MIN_POINTS, MAX_POINTS = 40, 300
DECIMALS = 7  # 0.1 micrometre in metres
GRADING = 0.4  # how fast the point spacing may grow along a curve (see resample)

# ----------------------------------------------------------------------------------------------------------
# 2D vector helpers (tuples)


def add(a, b):
    return (a[0] + b[0], a[1] + b[1])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1])


def scale(a, s):
    return (a[0] * s, a[1] * s)


def length(a):
    return math.hypot(a[0], a[1])


def dist(a, b):
    return length(sub(a, b))


def unit(a):
    n = length(a)
    if n == 0.0:
        raise ValueError("zero-length direction")
    return (a[0] / n, a[1] / n)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1]


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def left(d):
    """The direction 90 degrees counter-clockwise from d (into the solid for a path with outside right)."""
    return (-d[1], d[0])


def polar(deg):
    r = math.radians(deg)
    return (math.cos(r), math.sin(r))


def turn_deg(d0, d1):
    """Signed turn from direction d0 to d1 in degrees: positive = left (counter-clockwise)."""
    return math.degrees(math.atan2(cross(d0, d1), dot(d0, d1)))


# ----------------------------------------------------------------------------------------------------------
# Path construction


class Path:
    """A profile under construction: a list of smooth runs, each a dense polyline.

    Consecutive runs share their end point, which becomes a crease vertex. Inside a run every primitive
    must join the previous one tangent-continuously (checked), so that resampling cannot cut a corner.
    """

    G1_TOL_DEG = 1.0

    def __init__(self, start):
        self.runs = [[tuple(map(float, start))]]

    @property
    def pt(self):
        return self.runs[-1][-1]

    def end_dir(self):
        run = self.runs[-1]
        if len(run) < 2:
            run = self.runs[-2]
        return unit(sub(run[-1], run[-2]))

    def _append(self, dense):
        run = self.runs[-1]
        if dist(dense[0], run[-1]) > 1e-9:
            raise ValueError(f"piece starts at {dense[0]} but the path is at {run[-1]}")
        dense = [run[-1]] + [p for p in dense[1:]]
        clean = [dense[0]]
        for p in dense[1:]:
            if dist(p, clean[-1]) > 1e-12:
                clean.append(p)
        if len(clean) < 2:
            raise ValueError("zero-length piece")
        if len(run) >= 2:
            d_prev = unit(sub(run[-1], run[-2]))
            d_next = unit(sub(clean[1], clean[0]))
            t = abs(turn_deg(d_prev, d_next))
            if t > self.G1_TOL_DEG:
                raise ValueError(f"kink of {t:.2f} deg inside a smooth run at {run[-1]}: call crease() there")
        run.extend(clean[1:])

    def crease(self):
        """End the current smooth run: the current point becomes a crease vertex."""
        self.runs.append([self.pt])

    def line(self, b, n=200):
        """Straight segment to b, kept dense so that offsets and index searches along it work."""
        a, b = self.pt, tuple(b)
        self._append([a] + [add(a, scale(sub(b, a), i / n)) for i in range(1, n)] + [b])

    def arc(self, center, sweep_deg):
        """Circular arc about center from the current point, counter-clockwise for positive sweep."""
        p = self.pt
        r = dist(p, center)
        a0 = math.degrees(math.atan2(p[1] - center[1], p[0] - center[0]))
        n = max(8, int(math.ceil(abs(sweep_deg) / 0.1)))
        pts = [p] + [add(center, scale(polar(a0 + sweep_deg * i / n), r)) for i in range(1, n + 1)]
        self._append(pts)

    def hermite(self, p1, d0, d1, k0=1.0, k1=1.0, n=600):
        """Cubic Hermite from the current point to p1, unit tangents d0, d1 scaled by k*chord."""
        p0 = self.pt
        chord = dist(p0, p1)
        m0 = scale(unit(d0), k0 * chord)
        m1 = scale(unit(d1), k1 * chord)
        pts = []
        for i in range(n + 1):
            t = i / n
            h00 = 2 * t**3 - 3 * t**2 + 1
            h10 = t**3 - 2 * t**2 + t
            h01 = -2 * t**3 + 3 * t**2
            h11 = t**3 - t**2
            pts.append(
                (
                    h00 * p0[0] + h10 * m0[0] + h01 * p1[0] + h11 * m1[0],
                    h00 * p0[1] + h10 * m0[1] + h01 * p1[1] + h11 * m1[1],
                )
            )
        pts[-1] = tuple(p1)
        self._append(pts)

    def spline(self, pts, d0, d1):
        """G1 Hermite spline from the current point through pts; d0, d1 are the end directions.

        Interior tangents use the chord-weighted direction h-*u+ + h+*u- (exact on a circle).
        """
        ps = [self.pt] + [tuple(p) for p in pts]
        dirs = [unit(d0)]
        for i in range(1, len(ps) - 1):
            hm, hp = dist(ps[i], ps[i - 1]), dist(ps[i + 1], ps[i])
            um, up = unit(sub(ps[i], ps[i - 1])), unit(sub(ps[i + 1], ps[i]))
            dirs.append(unit(add(scale(up, hm), scale(um, hp))))
        dirs.append(unit(d1))
        for i in range(len(ps) - 1):
            self.hermite(ps[i + 1], dirs[i], dirs[i + 1])

    def curve(self, f, t0, t1, n=2000):
        """A parametric curve f(t), t from t0 to t1; f(t0) must be the current point."""
        pts = [f(t0 + (t1 - t0) * i / n) for i in range(n + 1)]
        self._append(pts)

    def dense(self, pts):
        """Append a dense polyline (e.g. an offset curve), snapping its first point to the path."""
        pts = [tuple(p) for p in pts]
        if dist(pts[0], self.pt) > 1e-7:
            raise ValueError(f"dense piece starts at {pts[0]}, path at {self.pt}")
        pts[0] = self.pt
        self._append(pts)

    def rounded(self, corners, end):
        """Polyline through corners [(point, radius), ...] to end; radius 0 = crease, else a tangent fillet."""
        for i, (c, r) in enumerate(corners):
            nxt = corners[i + 1][0] if i + 1 < len(corners) else end
            if r == 0:
                self.line(c)
                self.crease()
                continue
            u1 = unit(sub(self.pt, c))
            u2 = unit(sub(nxt, c))
            alpha = math.acos(max(-1.0, min(1.0, dot(u1, u2))))
            d = r / math.tan(alpha / 2)
            t1 = add(c, scale(u1, d))
            t2 = add(c, scale(u2, d))
            if d >= dist(self.pt, c) - 1e-12 or d > dist(nxt, c) + 1e-12:
                raise ValueError(f"fillet radius {r} too big at corner {c}")
            w = unit(add(u1, u2))
            center = add(c, scale(w, r / math.sin(alpha / 2)))
            if dist(self.pt, t1) > 1e-12:
                self.line(t1)
            sweep = math.pi - alpha
            left_turn = cross(sub(c, self.pt), sub(nxt, c)) > 0
            self.arc(center, math.degrees(sweep if left_turn else -sweep))
            self.runs[-1][-1] = t2
        if dist(self.pt, end) > 1e-12:
            self.line(end)


def offset_left(pts, d):
    """Offset a dense polyline by d to the left of its direction of travel (normals by central differences)."""
    out = []
    n = len(pts)
    for i in range(n):
        a = pts[max(0, i - 1)]
        b = pts[min(n - 1, i + 1)]
        out.append(add(pts[i], scale(left(unit(sub(b, a))), d)))
    return out


def run_of(start, fn):
    """Dense polyline of one smooth run made by fn(path) starting at start."""
    p = Path(start)
    fn(p)
    if len(p.runs) != 1:
        raise ValueError("run_of expects one smooth run")
    return p.runs[0]


def first_index(pts, pred):
    for i, p in enumerate(pts):
        if pred(p):
            return i
    raise ValueError("no point satisfies the predicate")


# ----------------------------------------------------------------------------------------------------------
# Resampling and output


def resample(run, max_turn, max_len):
    """Resample a dense run so that each new segment covers at most max_turn of turning or max_len of length."""
    n = len(run)
    seg = [dist(run[i], run[i + 1]) for i in range(n - 1)]
    turns = [0.0] * n
    for i in range(1, n - 1):
        turns[i] = abs(turn_deg(sub(run[i], run[i - 1]), sub(run[i + 1], run[i])))
    cost = [seg[i] / max_len + 0.5 * (turns[i] + turns[i + 1]) / max_turn for i in range(n - 1)]
    # Grade the spacing: the target spacing h = seg/cost may grow by at most GRADING per unit length
    # along the run, so neighbouring segments differ by a factor of about 1 + GRADING at most.
    h = [seg[i] / cost[i] for i in range(n - 1)]
    for i in range(1, n - 1):
        h[i] = min(h[i], h[i - 1] + GRADING * 0.5 * (seg[i - 1] + seg[i]))
    for i in range(n - 3, -1, -1):
        h[i] = min(h[i], h[i + 1] + GRADING * 0.5 * (seg[i + 1] + seg[i]))
    cost = [seg[i] / h[i] for i in range(n - 1)]
    total = sum(cost)
    m = max(1, int(math.ceil(total - 1e-9)))
    out = [run[0]]
    acc = 0.0
    j = 0
    for k in range(1, m):
        target = total * k / m
        while acc + cost[j] < target:
            acc += cost[j]
            j += 1
        f = (target - acc) / cost[j] if cost[j] > 0 else 0.0
        a, b = run[j], run[j + 1]
        out.append((a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f))
    out.append(run[-1])
    return out


def fmt(v):
    if abs(v) < 0.5 * 10**-DECIMALS:
        return "0"
    s = f"{v:.{DECIMALS}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def vertex_turns(pts, closed):
    """Turn in degrees at each vertex (None at the ends of an open profile)."""
    n = len(pts)
    out = [None] * n
    for i in range(n):
        if not closed and (i == 0 or i == n - 1):
            continue
        a, b, c = pts[i - 1], pts[i], pts[(i + 1) % n]
        out[i] = turn_deg(sub(b, a), sub(c, b))
    return out


def pole_kind(p_axis, p_next):
    """'smooth pole' if the end segment meets the axis within the crease angle of a right angle, else 'apex'."""
    d = sub(p_next, p_axis)
    angle_from_axis = math.degrees(math.atan2(abs(d[0]), abs(d[1])))
    return ("smooth pole" if angle_from_axis >= 90.0 - CREASE_DEG else "apex"), angle_from_axis


class Profile:
    """A finished gallery entry: header lines and a Path, turned into points with annotations."""

    def __init__(self, name, header, path, closed=False, max_len=None, max_turn=MAX_TURN_DEG, style="space"):
        self.name, self.header, self.path, self.closed = name, header, path, closed
        self.max_len, self.max_turn, self.style = max_len, max_turn, style

    def points(self, max_len):
        pts, creases = [], set()
        runs = [r for r in self.path.runs if len(r) >= 2]
        for run in runs:
            r = resample(run, self.max_turn, max_len)
            if pts:
                creases.add(len(pts) - 1)
                r = r[1:]
            pts.extend(r)
        if self.closed:
            if dist(pts[0], pts[-1]) > 1e-9:
                raise ValueError(f"{self.name}: closed path does not return to its start")
            pts.pop()
            if len(runs) > 1:
                creases.add(0)
        # Round to the written precision; clamp -0 and rounding noise on the axis.
        out = []
        for x, y in pts:
            if x < -1e-12:
                raise ValueError(f"{self.name}: negative radius {x}")
            out.append((float(fmt(max(x, 0.0))), float(fmt(y))))
        return out, creases

    def build(self):
        max_len = self.max_len
        while True:
            pts, creases = self.points(max_len)
            if len(pts) >= MIN_POINTS:
                break
            max_len *= 0.85
        if len(pts) > MAX_POINTS:
            raise ValueError(f"{self.name}: {len(pts)} points > {MAX_POINTS}")
        turns = vertex_turns(pts, self.closed)
        for i, t in enumerate(turns):
            if t is None:
                continue
            if i in creases and abs(t) <= CREASE_DEG:
                raise ValueError(f"{self.name}: intended crease at {pts[i]} turns only {t:.2f} deg")
            if i not in creases and abs(t) >= SMOOTH_MAX_DEG:
                raise ValueError(f"{self.name}: smooth vertex {i} at {pts[i]} turns {t:.2f} deg")
        return pts, creases, turns

    def text(self):
        pts, creases, turns = self.build()
        sep = {"space": " ", "comma": ", ", "tight": ","}[self.style]
        lines = [f"# {self.name}: {self.header[0]}"]
        lines += [f"# {h}" for h in self.header[1:]]
        xs, ys = [q[0] for q in pts], [q[1] for q in pts]
        lines.append(f"# Extent: x (radius) {fmt(min(xs))} .. {fmt(max(xs))}, y (height) {fmt(min(ys))} .. {fmt(max(ys))}.")
        lines.append(f"# {len(pts)} points, {len(creases)} crease vertices (turn > {CREASE_DEG:g} deg), " +
                     ("closed" if self.closed else "open") + ".")
        lines.append("# Generated by tools/gallery.py; edit the generator, not this file.")
        lines.append("")
        n = len(pts)
        for i, (x, y) in enumerate(pts):
            notes = []
            if i in creases:
                notes.append(f"crease, turn {turns[i]:+.1f} deg")
            if not self.closed and i in (0, n - 1) and x == 0.0:
                other = pts[1] if i == 0 else pts[n - 2]
                kind, ang = pole_kind((x, y), other)
                notes.append(f"{kind} (end segment {ang:.1f} deg from the axis)")
            if x == 0.0 and (self.closed or 0 < i < n - 1):
                notes.append("on the axis")
            line = f"{fmt(x)}{sep}{fmt(y)}"
            if notes:
                line += "  # " + "; ".join(notes)
            lines.append(line)
        if self.closed:
            lines.append("closed")
        return "\n".join(lines) + "\n", pts, creases


# ----------------------------------------------------------------------------------------------------------
# The gallery


def sphere():
    r = 0.1
    p = Path((0.0, -r))
    p.arc((0.0, 0.0), 180.0)
    return Profile("sphere", [
        "a ball of radius 0.1 m (half circle from (0,-r) to (0,r)).",
        "Solid: both ends on the axis, smooth poles at the bottom and the top; no creases.",
        "Points every 2.5 deg of latitude: the weighted/analytic tangents are exact here.",
        "Units: metres; 0.2 m across.",
    ], p, max_len=1e9, max_turn=2.5)


def torus():
    big, r = 0.08, 0.03
    p = Path((big, -r))
    p.arc((big, 0.0), 360.0)
    return Profile("torus", [
        "a ring torus, tube radius 0.03 m at distance 0.08 m from the axis.",
        "Closed profile (a circle) off the axis, counter-clockwise from the bottom; no creases, no poles.",
        "Units: metres; 0.22 m across, 0.06 m tall.",
    ], p, closed=True, max_len=1e9, max_turn=5.0)


def cylinder():
    r, h = 0.033, 0.122
    p = Path((0.0, 0.0))
    p.line((r, 0.0))
    p.crease()
    p.line((r, h))
    p.crease()
    p.line((0.0, h))
    return Profile("cylinder", [
        "a capped cylinder the size of a drinks can, radius 0.033 m, height 0.122 m.",
        "Solid: (0,0) -> (r,0) -> (r,h) -> (0,h); smooth poles at the centres of the flat caps;",
        "two 90 deg creases at the rims; evenly spaced points (about 4 mm) along caps and side.",
        "Units: metres.",
    ], p, max_len=0.0042)


def cone():
    r, h = 0.05, 0.1
    p = Path((0.0, 0.0))
    p.line((r, 0.0))
    p.crease()
    p.line((0.0, h))
    return Profile("cone", [
        "a right circular cone, base radius 0.05 m, height 0.1 m.",
        "Solid: flat base (smooth pole at its centre), one crease at the base rim,",
        "and an apex at the top (the side meets the axis at 26.6 deg): per-wedge normals there.",
        "Written with `x, y` comma separators to exercise that form of the format.",
        "Units: metres.",
    ], p, max_len=0.0037, style="comma")


def lampshade():
    p = Path((0.17, 0.0))
    p.line((0.10, 0.24))
    return Profile("lampshade", [
        "an empire lampshade: a truncated cone, 0.34 m across at the bottom, 0.20 m at the top, 0.24 m tall.",
        "Open surface with both ends off the axis (two open boundary rims, no poles, no creases),",
        "listed bottom to top so the outside is on the right. All points are collinear.",
        "Units: metres.",
    ], p, max_len=0.0063)


def egg():
    a, b, k = 0.0285, 0.022, 0.12  # half height, half width, asymmetry

    def f(t):
        return (b * math.sin(t) * (1 + k * math.cos(t)), -a * math.cos(t))

    p = Path(f(0.0))
    p.curve(f, 0.0, math.pi)
    return Profile("egg", [
        "a hen's egg, 57 mm tall and 44 mm across, blunt end down.",
        "Solid: smooth poles at both ends, no creases; curvature varies along the profile,",
        "so the spacing is non-uniform (denser where the curve bends more).",
        "Units: metres.",
    ], p, max_len=0.003, max_turn=4.0)


def ring():
    rin, a, b = 0.009, 0.0018, 0.0025
    p = Path((rin, -b))
    p.curve(lambda t: (rin + a * math.cos(t), b * math.sin(t)), -math.pi / 2, math.pi / 2)
    p.crease()
    p.line((rin, -b))
    return Profile("ring", [
        "a half-round (D-profile) wedding band: inner diameter 18 mm, 5 mm wide, 1.8 mm thick.",
        "Closed profile that touches nothing (no axis contact), counter-clockwise: half ellipse outside,",
        "flat inside; two 90 deg creases where the flat inner face meets the dome.",
        "Units: metres (a tiny object: 0.0216 m across).",
    ], p, closed=True, max_len=0.0005, max_turn=5.0, style="tight")


def horntorus():
    r = 0.05
    p = Path((2 * r, 0.0))
    p.arc((r, 0.0), 360.0)
    return Profile("horntorus", [
        "a horn torus: a circle of radius 0.05 m centred 0.05 m from the axis, so it touches the axis.",
        "Hard case (SPEC 9, a closed profile that touches the axis): closed, counter-clockwise from the",
        "outer equator; one interior point of the closed loop lies exactly on the axis (x = 0) at y = 0.",
        "No creases. Units: metres; 0.2 m across.",
    ], p, closed=True, max_len=1e9, max_turn=5.0)


def bowl():
    big, h, n = 0.085, 0.085, 2.6  # a superellipse |x/R|^n + |(h-y)/h|^n = 1: flat-ish bottom, round wall

    def f(t):
        return (big * math.sin(t) ** (2 / n), h * (1 - math.cos(t) ** (2 / n)))

    p = Path(f(0.0))
    p.curve(f, 0.0, math.radians(80.0), n=4000)
    return Profile("bowl", [
        "a cereal bowl as a single thin sheet: 0.168 m across, 0.063 m deep.",
        "Open surface: starts on the axis at the bottom centre (a smooth pole), goes out and up to the",
        "rim, which is an open boundary off the axis. No creases. Drawn two-sided: seen from inside too.",
        "Units: metres.",
    ], p, max_len=0.0035)


def vase():
    t = 0.005  # ceramic wall
    p = Path((0.0, 0.004))
    p.line((0.036, 0.004))
    p.crease()
    p.line((0.039, 0.0))
    p.crease()
    p.rounded([((0.049, 0.0), 0.003)], (0.049, 0.010))
    body_pts = [(0.046, 0.021), (0.056, 0.040), (0.080, 0.070), (0.095, 0.110), (0.091, 0.150),
                (0.072, 0.188), (0.048, 0.218), (0.038, 0.247), (0.040, 0.272), (0.049, 0.291), (0.058, 0.300)]
    body = run_of(p.pt, lambda q: q.spline(body_pts, (0.0, 1.0), (0.8, 0.6)))
    p.dense(body)
    # Rounded rim: half circle across the wall.
    d_end = unit(sub(body[-1], body[-2]))
    p.arc(add(body[-1], scale(left(d_end), t / 2)), 180.0)
    # Inner wall: the outer wall offset by t, from the rim down to the lower belly.
    i0 = first_index(body, lambda q: q[1] >= 0.060)
    inner = list(reversed(offset_left(body[i0:], t)))
    p.dense(inner)
    p.hermite((0.030, 0.026), p.end_dir(), (-1.0, 0.0), k0=0.6, k1=0.8)
    p.line((0.0, 0.026))
    return Profile("vase", [
        "a baluster vase, 0.30 m tall, 0.19 m across the belly, ceramic wall 5 mm, mouth open.",
        "Solid (hollow-walled): outside from the recessed base centre, over the foot ring, belly, neck",
        "and flared lip, a rounded rim, then the inside wall down to the inside bottom on the axis.",
        "Smooth poles at both axis ends; creases only at the foot ring (recess step and ring edge).",
        "Units: metres.",
    ], p, max_len=0.008)


def wineglass():
    t = 0.0012  # bowl wall at the rim
    # Inside of the bowl, from the bottom on the axis up to the rim.
    def bowl_inside(q):
        q.spline([(0.020, 0.1055), (0.034, 0.120), (0.0415, 0.143), (0.0415, 0.168), (0.0382, 0.193),
                  (0.0345, 0.218)], (1.0, 0.0), (-0.13, 1.0))

    cavity = run_of((0.0, 0.100), bowl_inside)
    outer = offset_left(cavity, -t)
    j0 = first_index(cavity, lambda q: q[1] >= 0.117)
    outer = outer[j0:]

    p = Path((0.0, 0.0035))
    # Foot: slightly domed underside, rounded edge, top rising into the stem.
    p.hermite((0.0325, 0.0), (1.0, 0.0), (1.0, 0.0), k0=1.0, k1=1.0)
    p.arc((0.0325, 0.0012), 180.0)
    stem_bot, stem_top = (0.0036, 0.016), (0.0039, 0.082)
    d_stem = unit(sub(stem_top, stem_bot))
    p.hermite(stem_bot, (-1.0, 0.0), d_stem, k0=1.1, k1=0.45)
    p.line(stem_top)
    # Stem flares into the solid base of the bowl, then the outer wall (cavity offset by t).
    p.hermite(outer[0], d_stem, unit(sub(outer[1], outer[0])), k0=0.8, k1=0.9)
    p.dense(outer)
    p.arc(scale(add(outer[-1], cavity[-1]), 0.5), 180.0)
    p.dense(list(reversed(cavity)))
    return Profile("wineglass", [
        "a Bordeaux wine glass, 0.22 m tall, bowl 87 mm across, foot 67 mm across.",
        "Solid with a real bowl wall: foot underside (smooth pole at its centre), rounded foot edge, foot",
        "top rising into the stem, stem, solid bowl base, outer wall up to a rounded rim, inner wall",
        "(1.2 mm thick) down to the inside bottom of the bowl (smooth pole). No creases: every edge is",
        "rounded, so this tests smooth normals over tiny radii (the rim radius is 0.6 mm).",
        "Units: metres.",
    ], p, max_len=0.0055)


def goblet():
    t = 0.004  # wall
    p = Path((0.0, 0.0))
    # Stepped foot, domed top running into the stem.
    p.rounded([((0.045, 0.0), 0), ((0.045, 0.006), 0), ((0.037, 0.006), 0)], (0.037, 0.006))
    p.spline([(0.0345, 0.0135), (0.025, 0.0195), (0.014, 0.0235)], (-0.15, 1.0), (-1.0, 0.3))
    p.hermite((0.008, 0.034), p.end_dir(), (0.0, 1.0), k0=0.8, k1=0.8)
    # Collar ring, knop (a ball on the stem), second collar.
    rs = 0.008
    p.rounded([((rs, 0.042), 0), ((0.014, 0.042), 0), ((0.014, 0.046), 0), ((rs, 0.046), 0)], (rs, 0.046))
    kc, kr = 0.064, 0.0145
    dy = math.sqrt(kr * kr - rs * rs)
    p.line((rs, kc - dy))
    p.crease()
    p.arc((0.0, kc), 2 * math.degrees(math.atan2(dy, rs)))
    p.crease()
    p.rounded([((rs, 0.084), 0), ((0.014, 0.084), 0), ((0.014, 0.088), 0), ((rs, 0.088), 0)], (rs, 0.088))
    # Bowl: a near-hemisphere (radius R about c) entered through a concave fillet from the stem,
    # slightly flared straight top, flat rim, inside wall concentric (R - t) down to the axis.
    c, big, a0, a1, top = (0.0, 0.150), 0.050, -72.0, -6.0, 0.180
    p.hermite(add(c, scale(polar(a0), big)), (0.0, 1.0), left(polar(a0)), k0=0.7, k1=0.7)
    p.arc(c, a1 - a0)
    d = left(polar(a1))
    run = (top - p.pt[1]) / d[1]
    p.line(add(p.pt, scale(d, run)))
    p.crease()
    inner_start = add(c, scale(polar(a1), big - t))
    p.line(add(inner_start, scale(d, run)))
    p.crease()
    p.line(inner_start)
    p.arc(c, -90.0 - a1)
    return Profile("goblet", [
        "a heavy goblet, 0.18 m tall: stepped foot, stem with two sharp collar rings and a ball knop,",
        "a deep bowl with a 4 mm wall and a flat rim.",
        "Solid; its region (the profile closed along the axis) is strongly non-convex (the bowl cavity,",
        "the knop, the collars), for the triangulation of partial-sweep cut faces. Smooth poles at the",
        "foot centre and the inside bottom; creases at the foot steps, the collar ring corners, where the",
        "knop meets the stem (concave), and the two rim edges.",
        "Units: metres.",
    ], p, max_len=0.005)


def pawn():
    p = Path((0.0, 0.0))
    # Base: flat bottom, side, quarter round.
    p.line((0.0145, 0.0))
    p.crease()
    p.line((0.0145, 0.0022))
    p.arc((0.0117, 0.0022), 90.0)
    p.line((0.0109, 0.0050))
    p.crease()
    # Bead (half round).
    p.line((0.0109, 0.0056))
    p.crease()
    p.arc((0.0109, 0.0071), 180.0)
    p.line((0.0099, 0.0086))
    p.crease()
    # Body: concave taper up to the collar.
    p.spline([(0.0078, 0.0150), (0.0063, 0.0220)], (-0.30, 1.0), (-0.14, 1.0))
    p.hermite((0.0056, 0.0290), p.end_dir(), (-0.05, 1.0))
    p.crease()
    # Collar: flared underside, sharp edge, flat top.
    p.rounded([((0.0098, 0.0312), 0), ((0.0098, 0.0326), 0), ((0.0058, 0.0334), 0)], (0.0058, 0.0334))
    # Neck into the ball head.
    hc, hr, xn = 0.0415, 0.0085, 0.0053
    yb = hc - math.sqrt(hr * hr - xn * xn)
    p.line((xn, yb))
    p.crease()
    p.arc((0.0, hc), 90.0 - math.degrees(math.atan2(yb - hc, xn)))
    return Profile("pawn", [
        "a Staunton chess pawn, 50 mm tall, base 29 mm across.",
        "Solid: flat felt bottom (smooth pole), base with a quarter round, a bead, a concave body,",
        "a collar with sharp edges, a short neck and a ball head ending in a smooth pole on top.",
        "Creases: bottom rim, the steps in and out of the bead, the collar corners, neck/ball junction.",
        "Units: metres.",
    ], p, max_len=0.0015)


def bottle():
    t = 0.0035  # glass wall on body, shoulder and neck
    p = Path((0.0, 0.026))
    # Outside: punt (dome), resting ring, heel, body, shoulder, neck.
    p.spline([(0.014, 0.0215), (0.0225, 0.0095)], (1.0, 0.0), (0.45, -1.0))
    p.hermite((0.0275, 0.0), p.end_dir(), (1.0, 0.0), k0=0.7, k1=0.7)
    p.hermite((0.0375, 0.013), (1.0, 0.0), (0.0, 1.0), k0=0.9, k1=0.9)
    neck_a, neck_b = (0.0145, 0.262), (0.0137, 0.282)
    d_neck = unit(sub(neck_b, neck_a))

    def body_to_neck(q):
        q.line((0.0375, 0.190))
        q.spline([(0.0340, 0.222), (0.0230, 0.243), neck_a], (0.0, 1.0), d_neck)
        q.line(neck_b)

    wall = run_of(p.pt, body_to_neck)
    p.dense(wall)
    p.crease()
    # Lip: a band with a rounded top, then the bore.
    p.rounded([((0.0157, 0.2835), 0), ((0.0157, 0.300), 0.0015), ((0.0098, 0.300), 0.0010)], (0.0098, 0.286))
    # Inside: the bore widens into the neck (the outer wall offset by t), shoulder, body.
    j0 = first_index(wall, lambda q: q[1] >= 0.030)
    j1 = first_index(wall, lambda q: q[1] >= 0.274)
    inner = list(reversed(offset_left(wall[j0:j1], t)))
    p.hermite(inner[0], (0.0, -1.0), unit(sub(inner[1], inner[0])), k0=0.5, k1=0.5)
    p.dense(inner)
    # Inside bottom: trough around the punt, then the punt's inner dome to the axis.
    p.spline([(0.0300, 0.0085), (0.0240, 0.0140), (0.0150, 0.0280)], p.end_dir(), (-0.75, 0.66))
    p.hermite((0.0, 0.0325), p.end_dir(), (-1.0, 0.0), k0=0.9, k1=0.9)
    return Profile("bottle", [
        "a 0.75 l Bordeaux wine bottle, 0.30 m tall, 75 mm across, hollow-walled (3.5 mm glass).",
        "Solid: starts on the axis at the top of the punt (smooth pole), outside down to the resting ring,",
        "heel, straight body, shoulder, neck, a lip band with a rounded top, then the bore and the inside",
        "wall back down to the inside of the punt on the axis (smooth pole). Thin walls, long narrow",
        "cut-face region. Creases: neck/lip step (concave) and the lip band's lower edge.",
        "Units: metres.",
    ], p, max_len=0.008)


def bell():
    # Proportions of a tower bell with mouth diameter D = 0.33 m: sound bow about D/13 thick near the
    # lip, waist about D/35, crown about half the mouth.
    p = Path((0.0, 0.242))
    # Inside: crown, waist, flaring sound bow down to the lip's inner edge.
    p.spline([(0.040, 0.2395), (0.065, 0.232), (0.080, 0.216), (0.087, 0.190), (0.093, 0.150), (0.100, 0.110),
              (0.108, 0.070), (0.118, 0.040), (0.128, 0.020), (0.140, 0.004)], (1.0, 0.0), (0.6, -0.8))
    p.crease()
    # Lip: underside out to a rounded outer edge.
    corner, up = (0.165, 0.0), (0.1615, 0.014)
    p.rounded([(corner, 0.005)], up)
    # Outside: flared sound bow, waist, shoulder, crown, canon with a rounded top.
    p.spline([(0.156, 0.030), (0.145, 0.045), (0.133, 0.060), (0.121, 0.080), (0.110, 0.110), (0.102, 0.150),
              (0.096, 0.190), (0.092, 0.220), (0.087, 0.242), (0.075, 0.256), (0.055, 0.262)],
             unit(sub(up, corner)), (-1.0, 0.0))
    p.line((0.028, 0.262))
    p.crease()
    p.line((0.028, 0.282))
    p.arc((0.020, 0.282), 90.0)
    p.line((0.0, 0.290))
    return Profile("bell", [
        "a bronze church bell, 0.29 m tall, 0.33 m across the mouth.",
        "Solid, thick-walled: starts on the axis under the crown inside (smooth pole), inside wall down",
        "to the lip, flat lip underside with a rounded outer edge, outside up over the flared sound bow,",
        "waist and shoulder, flat crown, and a cylindrical canon with a domed top (smooth pole).",
        "Creases: the lip's inner edge and the crown/canon corner (concave).",
        "Units: metres.",
    ], p, max_len=0.009)


def candlestick():
    p = Path((0.0, 0.0))
    p.rounded([((0.058, 0.0), 0), ((0.058, 0.008), 0.004)], (0.040, 0.013))
    p.crease()
    p.spline([(0.034, 0.021), (0.022, 0.028), (0.0135, 0.035)], (-0.35, 1.0), (0.0, 1.0))
    rs = 0.0115
    p.hermite((rs, 0.045), p.end_dir(), (0.0, 1.0), k0=0.6, k1=0.6)
    kc, kr = 0.066, 0.019
    dy = math.sqrt(kr * kr - rs * rs)
    p.line((rs, kc - dy))
    p.crease()
    p.arc((0.0, kc), 2 * math.degrees(math.atan2(dy, rs)))
    p.crease()
    p.line((0.0090, 0.150))
    p.crease()
    # Drip pan: sloping underside, sharp lip, dish down to the socket.
    p.rounded([((0.040, 0.158), 0), ((0.040, 0.164), 0), ((0.016, 0.159), 0)], (0.016, 0.159))
    # Candle socket: outer wall, flat rim, inner wall, flat floor.
    p.rounded([((0.016, 0.195), 0), ((0.0115, 0.195), 0), ((0.0115, 0.173), 0)], (0.0, 0.173))
    return Profile("candlestick", [
        "a brass candlestick, 0.195 m tall, base 0.116 m across, for a 23 mm candle.",
        "Solid: flat base (smooth pole), rounded base edge, ogee foot, ball knop, tapering stem,",
        "drip pan with a sharp lip, and a candle socket: the profile goes up the socket's outside,",
        "over its flat rim and down inside to the socket floor, ending on the axis (smooth pole).",
        "Many creases, convex and concave; non-convex cut face.",
        "Units: metres.",
    ], p, max_len=0.006)


def mushroom():
    p = Path((0.0, 0.0))
    p.line((0.011, 0.0))
    p.crease()
    p.spline([(0.0135, 0.008), (0.0113, 0.021), (0.0096, 0.035)], (0.3, 1.0), (-0.02, 1.0))
    p.hermite((0.0092, 0.046), p.end_dir(), (-0.02, 1.0))
    p.crease()
    # Gills (cap underside) out to the rim, rim curl, domed cap top.
    p.spline([(0.024, 0.0445), (0.035, 0.0405)], (1.0, -0.05), (1.0, -0.5))
    p.hermite((0.0435, 0.046), p.end_dir(), (0.0, 1.0), k0=0.8, k1=0.8)
    ca, cb, cy = 0.0435, 0.029, 0.046  # cap top: a quarter ellipse
    p.curve(lambda t: (ca * math.cos(t), cy + cb * math.sin(t)), 0.0, math.pi / 2)
    return Profile("mushroom", [
        "a field mushroom, 75 mm tall, cap 87 mm across, stem with a bulbous base.",
        "Solid: flat stem bottom (smooth pole), bulb, stem, a concave crease where the stem meets the",
        "gills, the cap underside out to a curled rim, and the domed cap top (smooth pole).",
        "Units: metres.",
    ], p, max_len=0.004)


def spinningtop():
    p = Path((0.0, 0.0))
    # Tip cone at 50 deg from the axis, fillet into the side, sharp rim.
    c1 = (0.030, 0.030 * math.tan(math.radians(40.0)))
    p.rounded([(c1, 0.008), ((0.030, 0.032), 0), ((0.004, 0.0366), 0.003)], (0.004, 0.051))
    p.arc((0.0, 0.051), 90.0)
    return Profile("spinningtop", [
        "a wooden spinning top, 55 mm tall, 60 mm across.",
        "Solid: a pointed tip at the bottom (an apex: the cone meets the axis at 50 deg), a rounded",
        "flank, a sharp rim (crease), a sloping top with a concave fillet into the handle, and a",
        "hemispherical handle end (smooth pole).",
        "Units: metres.",
    ], p, max_len=0.0025)


GALLERY = [sphere, torus, cylinder, cone, lampshade, egg, ring, horntorus, bowl, vase, wineglass, goblet, pawn,
           bottle, bell, candlestick, mushroom, spinningtop]


def write(names):
    os.makedirs(PROFILE_DIR, exist_ok=True)
    for make in GALLERY:
        prof = make()
        if names and prof.name not in names:
            continue
        text, pts, creases = prof.text()
        with open(os.path.join(PROFILE_DIR, prof.name + ".txt"), "w") as f:
            f.write(text)
        print(f"wrote profiles/{prof.name}.txt: {len(pts)} points, {len(creases)} creases")


# ----------------------------------------------------------------------------------------------------------
# Checking: independent of the generator, from the text files only.


class ParseError(Exception):
    pass


def parse(path):
    """Parse a profile file by the format rules. Returns (points as (float, float), exact Fractions, closed,
    per-point trailing comments, header comment lines)."""
    pts, exact, notes, header = [], [], [], []
    closed = False
    with open(path) as f:
        for lineno, raw in enumerate(f, 1):
            body, _, comment = raw.partition("#")
            body = body.strip()
            if not body:
                if comment and not pts:
                    header.append(comment.strip())
                continue
            if body == "closed":
                if closed:
                    raise ParseError(f"{path}:{lineno}: second 'closed'")
                closed = True
                continue
            fields = [s for s in re.split(r"[,\s]+", body) if s]
            if len(fields) != 2 or body.count(",") > 1:
                raise ParseError(f"{path}:{lineno}: expected 'x y', got {body!r}")
            try:
                fx, fy = Fraction(fields[0]), Fraction(fields[1])
            except ValueError as e:
                raise ParseError(f"{path}:{lineno}: {e}")
            exact.append((fx, fy))
            pts.append((float(fx), float(fy)))
            notes.append(comment.strip())
    return pts, exact, closed, notes, header


def orient(a, b, c):
    v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    return (v > 0) - (v < 0)


def on_segment(a, b, c):
    """c collinear with a-b: is it within the segment's bounding box?"""
    return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])


def segments_intersect(p1, p2, p3, p4):
    d1, d2 = orient(p3, p4, p1), orient(p3, p4, p2)
    d3, d4 = orient(p1, p2, p3), orient(p1, p2, p4)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return True
    return ((d1 == 0 and on_segment(p3, p4, p1)) or (d2 == 0 and on_segment(p3, p4, p2)) or
            (d3 == 0 and on_segment(p1, p2, p3)) or (d4 == 0 and on_segment(p1, p2, p4)))


def self_intersections(exact, wrap):
    """Pairs of segments that touch or cross, other than neighbours meeting at their shared vertex.

    wrap: the polygon is closed (closed profile, or a solid closed along the axis)."""
    n = len(exact)
    segs = [(i, (i + 1) % n) for i in range(n if wrap else n - 1)]
    fl = [(float(a[0]), float(a[1])) for a in exact]
    boxes = []
    for a, b in segs:
        boxes.append((min(fl[a][0], fl[b][0]), max(fl[a][0], fl[b][0]), min(fl[a][1], fl[b][1]),
                      max(fl[a][1], fl[b][1])))
    bad = []
    m = len(segs)
    for i in range(m):
        for j in range(i + 1, m):
            (a, b), (c, d) = segs[i], segs[j]
            adjacent = b == c or d == a
            if adjacent:
                # Shared vertex is fine; folding back along the same line (a 180 deg cusp) is not.
                if b == c:
                    p, q, r = exact[a], exact[b], exact[d]
                else:
                    p, q, r = exact[c], exact[d], exact[b]
                if orient(p, q, r) == 0 and ((q[0] - p[0]) * (r[0] - q[0]) + (q[1] - p[1]) * (r[1] - q[1])) < 0:
                    bad.append((segs[i], segs[j]))
                continue
            bi, bj = boxes[i], boxes[j]
            if bi[1] < bj[0] or bj[1] < bi[0] or bi[3] < bj[2] or bj[3] < bi[2]:
                continue
            if segments_intersect(exact[a], exact[b], exact[c], exact[d]):
                bad.append((segs[i], segs[j]))
    return bad


def check_file(path):
    """Check one profile; returns (errors, report lines)."""
    name = os.path.splitext(os.path.basename(path))[0]
    errors, report = [], []
    try:
        pts, exact, closed, notes, header = parse(path)
    except ParseError as e:
        return [str(e)], []
    n = len(pts)
    if n < 3:
        return [f"only {n} points"], []
    if not header or not header[0].lower().startswith(name.lower()):
        errors.append("first comment line should name the object")
    if not any("metres" in h.lower() for h in header):
        errors.append("header does not state the units")
    if not MIN_POINTS <= n <= MAX_POINTS:
        errors.append(f"{n} points, outside {MIN_POINTS}..{MAX_POINTS}")
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    size = max(max(xs) - min(xs), max(ys) - min(ys))
    tol = 1e-6 * size
    # x >= 0
    neg = [i for i, (x, _) in enumerate(pts) if x < 0]
    if neg:
        errors.append(f"negative x at points {neg[:5]}")
    # spacing
    m = n if closed else n - 1
    gaps = [dist(pts[i], pts[(i + 1) % n]) for i in range(m)]
    close = [i for i, g in enumerate(gaps) if g <= tol]
    if close:
        errors.append(f"consecutive points closer than 1e-6 of the size at {close[:5]}")
    # Largest ratio of neighbouring segment lengths at a smooth vertex (creases may jump freely).
    ratio = 1.0
    # kind
    solid = not closed and pts[0][0] == 0.0 and pts[-1][0] == 0.0
    kind = "closed" if closed else ("solid" if solid else "open")
    # axis contact in the middle
    inner_axis = [i for i in range(n) if pts[i][0] == 0.0 and (closed or 0 < i < n - 1)]
    # self-intersection (solids include the closing segment along the axis)
    bad = self_intersections(exact, wrap=closed or solid)
    if bad:
        errors.append(f"{len(bad)} self-intersections, first: segments {bad[0]}")
    # orientation
    area = 0.5 * sum(cross(pts[i], pts[(i + 1) % n]) for i in range(n))
    if (closed or solid) and area <= 0:
        errors.append(f"signed area {area:.3g} <= 0: not counter-clockwise")
    if kind == "open" and pts[-1][1] <= pts[0][1]:
        errors.append("open profile not listed bottom to top")
    if solid and pts[0][1] > pts[-1][1]:
        errors.append("solid does not start at the bottom axis point")
    # turns
    turns = vertex_turns(pts, closed)
    sharp = [i for i, t in enumerate(turns) if t is not None and abs(t) > CREASE_DEG]
    annotated = {i for i, s in enumerate(notes) if "crease" in s}
    if set(sharp) != annotated:
        errors.append(f"turns > {CREASE_DEG:g} deg at {sorted(sharp)} but crease comments at {sorted(annotated)}")
    smooth = [abs(t) for i, t in enumerate(turns) if t is not None and i not in sharp]
    for i, t in enumerate(turns):
        if t is not None and i not in sharp and min(gaps[i - 1], gaps[i % m]) > 0:
            ratio = max(ratio, gaps[i - 1] / gaps[i % m], gaps[i % m] / gaps[i - 1])
    max_smooth = max(smooth) if smooth else 0.0
    grey = [i for i, t in enumerate(turns) if t is not None and SMOOTH_MAX_DEG <= abs(t) <= CREASE_DEG]
    if grey:
        errors.append(f"turns between {SMOOTH_MAX_DEG:g} and {CREASE_DEG:g} deg (neither smooth nor a crease) "
                      f"at {grey}")
    # poles
    poles = []
    if not closed:
        for i, j in ((0, 1), (n - 1, n - 2)):
            if pts[i][0] == 0.0:
                kind_p, ang = pole_kind(pts[i], pts[j])
                if kind_p not in notes[i]:
                    errors.append(f"point {i} is a {kind_p} but is not annotated so")
                poles.append(f"{'start' if i == 0 else 'end'} {kind_p} ({ang:.1f} deg from axis)")
    if inner_axis:
        report.append(f"    note: touches the axis at interior point(s) {inner_axis}")
    report.insert(0, f"{name:12s} {kind:6s} {n:3d} pts  size {size:.4g} m  area {area:+.3e}  "
                     f"creases {len(sharp)}  max smooth turn {max_smooth:.1f} deg  spacing ratio {ratio:.1f}")
    if poles:
        report.append("    poles: " + "; ".join(poles))
    if sharp:
        report.append("    creases: " + ", ".join(f"#{i} ({pts[i][0]:g},{pts[i][1]:g}) {turns[i]:+.0f}"
                                                 for i in sharp))
    report.append(f"    self-intersections: {len(bad)}")
    return errors, report


def check(names):
    files = sorted(glob.glob(os.path.join(PROFILE_DIR, "*.txt")))
    if names:
        files = [f for f in files if os.path.splitext(os.path.basename(f))[0] in names]
    failed = 0
    for f in files:
        errors, report = check_file(f)
        for line in report:
            print(line)
        for e in errors:
            print(f"    ERROR: {e}")
        failed += bool(errors)
    print(f"{len(files)} files checked, {failed} with errors")
    return failed == 0


def selftest():
    """Feed the checker deliberately broken profiles and require it to flag each one."""
    import tempfile

    def lines(pts, closed=False, notes=None):
        notes = notes or {}
        out = ["# bad: a deliberately broken profile", "# Units: metres."]
        for i, (x, y) in enumerate(pts):
            out.append(f"{fmt(x)} {fmt(y)}" + (f"  # {notes[i]}" if i in notes else ""))
        if closed:
            out.append("closed")
        return "\n".join(out) + "\n"

    def cyl(n=15):  # a capped cylinder with creases annotated, n points per side
        pts = [(0.05 * i / n, 0.0) for i in range(n)] + [(0.05, 0.1 * i / n) for i in range(n)]
        pts += [(0.05 * (n - i) / n, 0.1) for i in range(n + 1)]
        return pts, {n: "crease", 2 * n: "crease", 0: "smooth pole", 3 * n: "smooth pole"}

    circle = [(0.1 + 0.05 * math.cos(2 * math.pi * i / 48), 0.05 * math.sin(2 * math.pi * i / 48)) for i in range(48)]
    pts, notes = cyl()
    cases = {
        "good": (lines(pts, notes=notes), None),
        "clockwise": (lines(list(reversed(pts)), notes={len(pts) - 1 - k: v for k, v in notes.items()}),
                      "counter-clockwise"),
        "duplicate": (lines(pts[:5] + [pts[4]] + pts[5:], notes={k + (k > 4): v for k, v in notes.items()}),
                      "closer than"),
        "negative": (lines([(-0.001, 0.0)] + pts[1:], notes=notes), "negative x"),
        "unannotated": (lines(pts, notes={0: "smooth pole", 45: "smooth pole"}), "crease comments"),
        "grey_turn": (lines([(0.0, 0.0)] + [(0.01 * i, 0.0) for i in range(1, 20)] +
                            [(0.19 + 0.01 * i * math.cos(0.35), 0.01 * i * math.sin(0.35)) for i in range(1, 30)]),
                      "neither smooth nor a crease"),
        "figure_eight": (lines([(0.1 + 0.05 * math.sin(2 * t), 0.05 * math.sin(t)) for t in
                                (2 * math.pi * i / 60 for i in range(60))], closed=True), "self-intersection"),
        "clockwise_closed": (lines(list(reversed(circle)), closed=True), "counter-clockwise"),
        "touches_axis": (lines(pts[:40] + [(0.0, 0.08)] + pts[41:], notes=notes), "self-intersection"),
        "cusp": (lines([(0.1, 0.001 * i) for i in range(30)] + [(0.1, 0.029 - 0.001 * i) for i in range(1, 15)]),
                 "self-intersection"),
    }
    ok = True
    with tempfile.TemporaryDirectory() as d:
        for name, (text, expect) in cases.items():
            path = os.path.join(d, "bad.txt")
            with open(path, "w") as f:
                f.write(text)
            errors, _ = check_file(path)
            if expect is None:
                passed = not errors
            else:
                passed = any(expect in e for e in errors)
            ok &= passed
            print(f"selftest {name:16s} {'ok' if passed else 'FAILED'}: {errors if errors else 'no errors'}")
    return ok


# ----------------------------------------------------------------------------------------------------------
# Drawing


def draw(outdir, names):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(outdir, exist_ok=True)
    for f in sorted(glob.glob(os.path.join(PROFILE_DIR, "*.txt"))):
        name = os.path.splitext(os.path.basename(f))[0]
        if names and name not in names:
            continue
        pts, _, closed, notes, _ = parse(f)
        n = len(pts)
        solid = not closed and pts[0][0] == 0.0 and pts[-1][0] == 0.0
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
        if closed or solid:
            ax.fill(xs, ys, color="#c8d8f0")
            ax.fill([-x for x in xs], ys, color="#e4e4e4")
        loop = closed
        px, py = (xs + [xs[0]], ys + [ys[0]]) if loop else (xs, ys)
        ax.plot([-x for x in px], py, color="#888888", lw=1)
        ax.plot(px, py, color="#1f4fa0", lw=1.2, marker=".", ms=3)
        ax.plot(xs[0], ys[0], "g>", ms=7)
        cr = [i for i, s in enumerate(notes) if "crease" in s]
        ax.plot([xs[i] for i in cr], [ys[i] for i in cr], "o", mfc="none", mec="red", ms=8)
        for i, s in enumerate(notes):
            if "apex" in s:
                ax.plot(xs[i], ys[i], "^", color="orange", ms=9)
            if "smooth pole" in s:
                ax.plot(xs[i], ys[i], "s", mfc="none", mec="green", ms=9)
        ax.axvline(0.0, color="k", ls="--", lw=0.6)
        ax.set_aspect("equal")
        kind = "closed" if closed else ("solid" if solid else "open")
        ax.set_title(f"{name}: {kind}, {n} points, {len(cr)} creases")
        ax.grid(True, lw=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(outdir, name + ".png"))
        plt.close(fig)
        print(f"drew {outdir}/{name}.png")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="regenerate profiles/*.txt")
    ap.add_argument("--check", action="store_true", help="verify profiles/*.txt")
    ap.add_argument("--selftest", action="store_true", help="check that --check flags broken profiles")
    ap.add_argument("--png", metavar="DIR", help="draw profiles into DIR/<name>.png (needs matplotlib)")
    ap.add_argument("names", nargs="*", help="only these profiles (default: all)")
    args = ap.parse_args()
    if not (args.write or args.check or args.png or args.selftest):
        ap.error("give --write, --check, --selftest and/or --png DIR")
    if args.write:
        write(args.names)
    ok = True
    if args.selftest:
        ok &= selftest()
    if args.check:
        ok &= check(args.names)
    if args.png:
        draw(args.png, args.names)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
