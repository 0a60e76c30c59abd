"""The path-following driver of the scripts' follow segments, and the courses
it follows.

The law (docs/scenarios.md, "The driver"): a single-point preview driver in
the spirit of MacAdam's optimal preview control (the paper's ref. [2]),
reduced to its steady form.  The driver looks T_p seconds ahead along the
path (distance U T_p, at least 5 m), asks for the curvature that brings the
vehicle onto that point on a circular arc (2 sin(alpha) / L_d, alpha the
angle to the point from the heading), turns it into road-wheel angle with
the vehicle's own steady-state gain (L + K_us U^2, the understeer gradient
from the vehicle file), and applies it through a first-order lag tau (the
neuromuscular and steering-system delay).  Defaults T_p = 0.5 s, tau =
0.1 s: a tight driver, within the 0.5-1.5 s preview and 0.1-0.2 s lag
MacAdam reports for drivers, chosen on the shipped lane changes (tests/
python/test_script.py): a longer preview cuts the corners (ISO 3888-2 at
60 km/h: 0.8 m peak path error at T_p = 0.5 s, 1.4 m at 0.8 s) while a
shorter one demands more lateral acceleration (peak yZMP 1.6 -> 2.2 at
0.4 s).

Courses (X forward, Y to the right, metres, from where the segment starts):
  iso3888-2  the ISO 3888-2:2011 obstacle-avoidance lane change ("moose
             test"): sections 12, 13.5, 11, 12.5, 12 m (61 m); lane widths
             1.1 W + 0.25, W + 1 and 1.3 W + 0.25 (at least 3 m) for a
             vehicle W wide; the left-hand lane offset so its right edge is
             1 m left of the entry lane's left edge; the exit lane shares the
             entry lane's right edge.
  iso3888-1  the ISO 3888-1:2018 double lane change: sections 15, 30, 25,
             25, 15 m (110 m); widths 1.1 W + 0.25, 1.2 W + 0.25, 1.3 W +
             0.25; lane 3 offset 3.5 m to the left (right edge to right edge
             of lanes 1 and 3), lane 5 back in line with lane 1.
  curve      a constant-radius arc (radius_m, arc_deg, direction).
  points     a polyline given as points_m = [[x, y], ...].
The reference line runs through each lane's centre, joined across the open
sections by half-cosines.  Lengths and widths as published in the standards'
public descriptions (ISO 3888-2:2011 Table 1, ISO 3888-1:2018 Table 1).
"""
from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import Any, Sequence

from . import lib as z

COURSES = ("iso3888-2", "iso3888-1", "curve", "points")
STEER_LIMIT = 0.6      # rad of road-wheel angle a driver can put on

Pt = tuple[float, float]   # (X, Y) in m


@dataclass
class Pose:
    """The vehicle's CG in the ground frame and its heading."""
    X: float
    Y: float
    psi: float

    def advance(self, x: Sequence[float], speed: float, dt: float) -> "Pose":
        """One sample on from the model state x (V, psi) at speed U."""
        V, psi = x[z.X_V], x[z.X_PSI]
        c, s = math.cos(psi), math.sin(psi)
        return Pose(self.X + (speed * c - V * s) * dt, self.Y + (speed * s + V * c) * dt, psi)


@dataclass
class Lane:
    """A gated section: X from x0 to x1, Y between right and left edges."""
    x0: float
    x1: float
    y_left: float      # smaller Y (Y points right)
    y_right: float


def _lane_course(sections: Sequence[float], widths: Sequence[float],
                 offsets: Sequence[float]) -> tuple[list[Pt], list[Lane]]:
    """Centre line and lanes of a lane-change course: sections (lengths of
    gated, open, gated, open, gated), widths of the three gates, and each
    gate's right edge Y."""
    xs = [0.0]
    for L in sections:
        xs.append(xs[-1] + L)
    lanes: list[Lane] = []
    for i, (w, yr) in enumerate(zip(widths, offsets)):
        lanes.append(Lane(xs[2 * i], xs[2 * i + 1], yr - w, yr))
    centres = [(ln.y_left + ln.y_right) / 2 for ln in lanes]
    pts: list[Pt] = []
    for i, ln in enumerate(lanes):
        for x in _linspace(ln.x0, ln.x1, 0.5):
            pts.append((x, centres[i]))
        if i + 1 < len(lanes):
            a, b = ln.x1, lanes[i + 1].x0
            for x in _linspace(a, b, 0.5)[1:-1]:
                w = 0.5 - 0.5 * math.cos(math.pi * (x - a) / (b - a))
                pts.append((x, centres[i] + (centres[i + 1] - centres[i]) * w))
    return _dedupe(pts), lanes


def _linspace(a: float, b: float, step: float) -> list[float]:
    n = max(1, int(math.ceil((b - a) / step)))
    return [a + (b - a) * i / n for i in range(n + 1)]


def _dedupe(pts: Sequence[Pt]) -> list[Pt]:
    out: list[Pt] = []
    for p in pts:
        if not out or math.hypot(p[0] - out[-1][0], p[1] - out[-1][1]) > 1e-9:
            out.append(p)
    return out


def iso3888_2(width: float) -> tuple[list[Pt], list[Lane]]:
    w1, w3 = 1.1 * width + 0.25, width + 1.0
    w5 = max(3.0, 1.3 * width + 0.25)
    # Y right: lane 1 right edge at +w1/2 (centred on 0); lane 3 right edge
    # 1 m left of lane 1's left edge; lane 5 right edge = lane 1's
    r1 = w1 / 2
    r3 = -w1 / 2 - 1.0
    return _lane_course((12.0, 13.5, 11.0, 12.5, 12.0), (w1, w3, w5), (r1, r3, r1))


def iso3888_1(width: float) -> tuple[list[Pt], list[Lane]]:
    w1, w3, w5 = 1.1 * width + 0.25, 1.2 * width + 0.25, 1.3 * width + 0.25
    r1 = w1 / 2
    return _lane_course((15.0, 30.0, 25.0, 25.0, 15.0), (w1, w3, w5), (r1, r1 - 3.5, r1))


def arc(radius: float, arc_deg: float, side: float) -> list[Pt]:
    n = max(8, int(radius * math.radians(arc_deg) / 0.5))
    pts: list[Pt] = []
    for i in range(n + 1):
        a = math.radians(arc_deg) * i / n
        pts.append((radius * math.sin(a), side * radius * (1 - math.cos(a))))
    return pts


@dataclass
class Path:
    """A polyline with arc length, for nearest points and look-ahead."""
    pts: list[Pt]
    s: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.s = [0.0]
        for a, b in zip(self.pts, self.pts[1:]):
            self.s.append(self.s[-1] + math.hypot(b[0] - a[0], b[1] - a[1]))

    def length(self) -> float:
        return self.s[-1]

    def project(self, X: float, Y: float, hint: int = 0) -> tuple[float, float, int]:
        """(arc length, signed lateral error (+ right of the path), segment)
        of the nearest point, searched forward from hint (the driver only
        moves on), extended straight beyond both ends."""
        best = (float("inf"), 0.0, 0.0, hint)
        n = len(self.pts) - 1
        lo = max(0, hint - 2)
        for i in range(lo, n):
            (x0, y0), (x1, y1) = self.pts[i], self.pts[i + 1]
            dx, dy = x1 - x0, y1 - y0
            L2 = dx * dx + dy * dy
            u = ((X - x0) * dx + (Y - y0) * dy) / L2
            if i > 0:
                u = max(0.0, u)
            if i < n - 1:
                u = min(1.0, u)
            px, py = x0 + u * dx, y0 + u * dy
            d = math.hypot(X - px, Y - py)
            if d < best[0]:
                L = math.sqrt(L2)
                lat = (-(X - x0) * dy + (Y - y0) * dx) / L   # + = right of travel
                best = (d, self.s[i] + u * L, lat, i)
            elif d > best[0] + 50.0:
                break
        return best[1], best[2], best[3]

    def point_at(self, s: float) -> tuple[float, float]:
        if s <= 0:
            (x0, y0), (x1, y1) = self.pts[0], self.pts[1]
            L = self.s[1]
            return x0 + (x1 - x0) * s / L, y0 + (y1 - y0) * s / L
        if s >= self.s[-1]:
            (x0, y0), (x1, y1) = self.pts[-2], self.pts[-1]
            L = self.s[-1] - self.s[-2]
            e = s - self.s[-1]
            return x1 + (x1 - x0) * e / L, y1 + (y1 - y0) * e / L
        i = bisect_right(self.s, s) - 1
        (x0, y0), (x1, y1) = self.pts[i], self.pts[i + 1]
        u = (s - self.s[i]) / (self.s[i + 1] - self.s[i])
        return x0 + u * (x1 - x0), y0 + u * (y1 - y0)


def understeer_gradient(v: z.Vehicle) -> float:
    """K_us = m/L (b/C_f' - a/C_r'), rad per m/s^2 (C' = -C > 0)."""
    L = v.a + v.b
    return float(v.m / L * (v.b / -v.c_f - v.a / -v.c_r))


@dataclass
class Follow:
    """A follow segment: the course (in the segment's start frame) and the
    driver's parameters."""
    course: str
    pts: list[Pt]
    lanes: list[Lane]
    width: float
    preview: float
    lag: float
    lead: float
    wheelbase: float = 0.0
    k_us: float = 0.0
    dt: float = 0.01

    def bind(self, script: Any, seg: Any) -> None:
        self.dt = script.dt

    def course_time(self, speed_hint: float | None = None) -> float | None:
        return None

    def driver(self, steer0: float) -> "Driver":
        return Driver(self, steer0)


def follow_from_table(t: Any, vehicle: z.Vehicle) -> Follow:
    """[segment.follow] of a script (a script.Table)."""
    course = t.text("course", COURSES, required=True)
    width = t.qty("vehicle_width", ("m",), default=vehicle.t_r + 0.3, positive=True)
    if not 1.0 <= width <= 3.0:
        t.fail("vehicle_width_m", f"{width:g} m outside 1..3 m")
    preview = t.qty("preview", ("s",), default=0.5, positive=True)
    lag = t.qty("lag", ("s",), default=0.1, positive=True)
    lead = t.qty("lead", ("m",), default=10.0, nonneg=True)
    lanes: list[Lane] = []
    if course == "iso3888-2":
        pts, lanes = iso3888_2(width)
    elif course == "iso3888-1":
        pts, lanes = iso3888_1(width)
    elif course == "curve":
        radius = t.qty("radius", ("m",), required=True, positive=True)
        side = 1.0 if t.text("direction", ("left", "right"), required=True) == "right" else -1.0
        arc_deg = t.qty("arc", ("deg",), default=90.0, positive=True)
        if radius < 5.0:
            t.fail("radius_m", f"{radius:g} m: tighter than 5 m")
        pts = arc(radius, math.degrees(arc_deg), side)
    else:
        raw = t.raw("points_m")
        if raw is None:
            t.fail("points_m", "missing: [[x, y], ...] in metres")
        if not isinstance(raw, list) or len(raw) < 2 or not all(
                isinstance(p, list) and len(p) == 2 and
                all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c)
                    for c in p) for p in raw):
            t.fail("points_m", "must be at least 2 pairs [x, y] of finite numbers")
        pts = _dedupe([(float(p[0]), float(p[1])) for p in raw])
        if len(pts) < 2:
            t.fail("points_m", "needs 2 distinct points")
        if "points" in t.data:
            t.used.add("points")
            t.fail("points", "a number needs its unit in the key: points_m")
    t.done()
    # a straight run-in of lead metres before the course
    shifted = [(x + lead, y) for x, y in pts]
    if lead > 0:
        shifted = [(0.0, pts[0][1])] + shifted
    lanes = [Lane(ln.x0 + lead, ln.x1 + lead, ln.y_left, ln.y_right) for ln in lanes]
    f = Follow(course, shifted, lanes, width, preview, lag, lead)
    f.wheelbase = vehicle.a + vehicle.b
    f.k_us = understeer_gradient(vehicle)
    return f


class Driver:
    """The preview driver of one follow segment, anchored to the pose of its
    first command (the course is laid out from there)."""

    def __init__(self, f: Follow, steer0: float):
        self.f = f
        self.delta = steer0
        self.path: Path | None = None
        self.hint = 0
        self.origin: Pose | None = None
        self.alpha = 1.0 - math.exp(-f.dt / f.lag)

    def _anchor(self, pose: Pose) -> None:
        c, s = math.cos(pose.psi), math.sin(pose.psi)
        pts = [(pose.X + x * c - y * s, pose.Y + x * s + y * c) for x, y in self.f.pts]
        self.path = Path(pts)
        self.origin = pose

    def command(self, t: float, speed: float, pose: Pose | None) -> float:
        if pose is None:
            pose = Pose(0.0, 0.0, 0.0)
        if self.path is None:
            self._anchor(pose)
        assert self.path is not None   # anchored above
        s_now, _, self.hint = self.path.project(pose.X, pose.Y, self.hint)
        Ld = max(5.0, speed * self.f.preview)
        Xt, Yt = self.path.point_at(s_now + Ld)
        dx, dy = Xt - pose.X, Yt - pose.Y
        c, s = math.cos(pose.psi), math.sin(pose.psi)
        ex, ey = dx * c + dy * s, -dx * s + dy * c
        a = math.atan2(ey, ex)
        kappa = 2.0 * math.sin(a) / Ld
        cmd = kappa * (self.f.wheelbase + self.f.k_us * speed * speed)
        cmd = max(-STEER_LIMIT, min(STEER_LIMIT, cmd))
        self.delta += (cmd - self.delta) * self.alpha
        return self.delta

    def hands_on(self, applied: float) -> None:
        """The wheel the driver holds is where the correction put it: the
        driver's own lag starts from there when the correction hands back."""
        self.delta = applied

    def path_error(self, pose: Pose) -> float:
        """Signed distance of the CG from the reference line, + right."""
        if self.path is None:
            return float("nan")
        _, lat, _ = self.path.project(pose.X, pose.Y, self.hint)
        return lat
