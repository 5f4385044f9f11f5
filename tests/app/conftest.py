"""Fixtures of the app tests: a controller with fast stand-ins for the hair library.

The stand-ins have the call signatures of ``photohair.style`` (``solve_example(head, scalp,
points_uv)``, ``build_hairstyle(project, *, head=None, progress=None)``) and of
``photohair.head`` (``scalp_from_hairline(head, points)``), so the controller's logic (which
result goes where, what is stale) is tested without waiting for solves.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np
import pytest

from photohair.app.controller import Controller
from photohair.app.state import AppState
from photohair.errors import StrokeError
from photohair.io import Project
from photohair.strand import StrandParams

HAIRLINE = np.array([[0.085, 0.02], [0.04, 0.09], [-0.03, 0.115], [-0.09, 0.06], [-0.10, -0.01]])


def with_hairline(c):
    """The controller after drawing HAIRLINE in hairline mode (checked)."""
    c.set_mode("hairline")
    assert c.add_stroke(HAIRLINE) is not None
    return c


def strand_stroke(root_uv=(-0.02, 0.11), length_m=0.2, n=40, wiggle_m=0.0):
    """A stroke falling from ``root_uv`` (side-view metres), optionally wavy."""
    v = np.linspace(0.0, length_m, n)
    u = root_uv[0] - 0.3 * v + wiggle_m * np.sin(v / length_m * 6 * np.pi)
    return np.stack([u, root_uv[1] - v], axis=1)


@dataclass
class FakeHead:
    landmarks: dict = field(default_factory=lambda: {
        "nose_tip": (0.10361, -0.02837), "chin": (0.07899, -0.09921),
        "forehead": (0.08889, 0.03675), "top": (0.00516, 0.12987)})

    @property
    def mesh(self):
        class _M:
            vertices = np.array([[0, -0.13, -0.1], [0, 0.13, 0.1]])
        return _M()


@dataclass
class FakeExample:
    params: StrandParams
    report: dict
    points_m: np.ndarray


@dataclass
class FakeHairstyle:
    guides_m: np.ndarray
    strands_m: np.ndarray
    strand_widths_m: float
    colour: tuple
    examples: tuple
    scalp: object
    timings: dict


class Stand_ins:
    """Counting stand-ins; ``gate`` (a threading.Event) can hold solves back to test staleness."""

    def __init__(self):
        self.example_calls = 0
        self.build_calls = 0
        self.scalp_calls = 0
        self.check_calls = 0
        self.gate: threading.Event | None = None
        self.build_gate: threading.Event | None = None

    def scalp(self, head, points):
        self.scalp_calls += 1
        return ("scalp", np.asarray(points).copy())

    def solve_example(self, head, scalp, points_uv):
        if self.gate is not None:
            self.gate.wait(10)
        self.example_calls += 1
        p = np.asarray(points_uv, dtype=np.float64)
        if len(p) < 3:
            raise StrokeError("stroke too short: fewer than 3 points")
        length = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        pts = np.stack([np.full(len(p), -0.05), p[:, 1], p[:, 0]], axis=1)
        return FakeExample(StrandParams(length_m=length), {"fit_method": "none"}, pts)

    def check_stroke(self, head, scalp, stroke):
        """The library's check of a parting or direction stroke, on a head 0.25 m across:
        points farther than 0.12 m from the centre are off the head."""
        self.check_calls += 1
        far = np.linalg.norm(stroke.points, axis=1) > 0.12
        if far.any():
            raise StrokeError(f"{stroke.kind} stroke leaves the head at (u, v) = "
                              f"{tuple(np.round(stroke.points[np.argmax(far)], 3))}")

    def build_hairstyle(self, project, *, head=None, progress=None):
        if self.build_gate is not None:
            self.build_gate.wait(10)
        self.build_calls += 1
        exs = [self.solve_example(head, None, s.points) for s in project.strand_strokes]
        for i, _ in enumerate(exs):
            if progress:
                progress("guides", (i + 1) / len(exs))
        n = 16
        guides = np.stack([np.linspace(e.points_m[0], e.points_m[-1], n) for e in exs])
        strands = np.repeat(guides, 5, axis=0) + 0.001
        return FakeHairstyle(guides, strands, 6e-5, (0.3, 0.2, 0.1), tuple(exs), None, {})


@pytest.fixture
def fakes():
    return Stand_ins()


@pytest.fixture
def config(tmp_path):
    d = tmp_path / "config"
    d.mkdir()
    return d


class FakeClock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


@pytest.fixture
def clock():
    return FakeClock()


@pytest.fixture
def make_controller(fakes, config, clock):
    made = []

    def make(project=None, *, synchronous=True, **kw):
        state = AppState(project=project or Project("/nonexistent/head.obj"))
        c = Controller(state, solve_example=fakes.solve_example,
                       build_hairstyle=fakes.build_hairstyle, scalp_from_hairline=fakes.scalp,
                       load_head=lambda p: FakeHead(), config_folder=config, clock=clock,
                       synchronous=synchronous, check_stroke=fakes.check_stroke, **kw)
        made.append(c)
        return c

    yield make
    for c in made:
        c.shutdown()
