"""Bearing-only journal orbit under a user-supplied periodic load diagram.

This is what a bearing engineer runs on a load diagram from elsewhere: given a bearing
(diameter, length, radial clearance, viscosity), constant journal and sleeve speeds, and
the load on the journal over one period (360 or 720 deg of crank angle), find the
periodic quasi-static orbit by Booker's mobility method (massless journal,
``F_film(e, e_dot) = -F_load``), integrated with RK4 in crank angle until the orbit
repeats.

Load-diagram CSV: a header row with columns ``crank_deg``, ``Fx_N``, ``Fy_N`` (also
accepted: ``angle_deg``/``theta_deg``, ``Fx``/``fx``, ``Fy``/``fy``), the load applied
TO THE JOURNAL by the rest of the machine in a fixed frame, angles strictly increasing,
covering one period (the first angle at most the period's first sample, the last below
first + period). UTF-8 (with or without the byte-order mark Excel writes) and UTF-16
with a byte-order mark are read; comma, semicolon or tab separated. Anything else is
refused with the file named.

An orbit that has not repeated within ``max_periods`` is returned with
``OrbitResult.closed`` False and an :class:`OrbitNotClosedWarning`.
"""

from __future__ import annotations

import csv
import io
import math
import time
import warnings
from dataclasses import dataclass

import numpy as np

from simulator._validation import ValidationError, check_choice, check_int, check_range
from simulator.bearing.films import MODEL_IDS
from simulator.bearing.mobility import mobility_orbit

__all__ = [
    "LoadDiagram",
    "OrbitResult",
    "OrbitNotClosedWarning",
    "read_load_csv",
    "solve_orbit",
]


_ANGLE = ("crank_deg", "angle_deg", "theta_deg", "crank_angle_deg")


_FX = ("Fx_N", "fx_N", "Fx", "fx")


_FY = ("Fy_N", "fy_N", "Fy", "fy")


@dataclass(frozen=True)
class LoadDiagram:
    """A periodic load on the journal.

    Attributes
    ----------
    crank_deg : ndarray
        Strictly increasing crank angles [deg].
    fx, fy : ndarray
        Load components on the journal [N].
    period_deg : float
        Period of the diagram, 360 or 720 [deg].
    """

    crank_deg: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    period_deg: float = 720.0

    def __post_init__(self):
        pd_ = check_range("period_deg", self.period_deg, 360.0, 720.0, unit="deg")
        check_choice("period_deg", pd_, {360.0, 720.0})
        a = np.asarray(self.crank_deg, dtype=float)
        fx = np.asarray(self.fx, dtype=float)
        fy = np.asarray(self.fy, dtype=float)
        if a.ndim != 1 or a.size < 4 or fx.shape != a.shape or fy.shape != a.shape:
            raise ValueError(
                f"load diagram needs at least 4 rows of equal length, got {a.size} angles, "
                f"{fx.size} Fx, {fy.size} Fy"
            )
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(fx)) and np.all(np.isfinite(fy))):
            raise ValueError("load diagram contains non-finite values")
        d = np.diff(a)
        if np.any(d <= 0):
            i = int(np.argmax(d <= 0))
            raise ValueError(
                f"crank_deg must be strictly increasing; row {i + 2} ({a[i + 1]} deg) follows "
                f"{a[i]} deg"
            )
        if a[-1] - a[0] >= self.period_deg:
            raise ValueError(
                f"crank_deg spans {a[-1] - a[0]} deg, must be less than period_deg="
                f"{self.period_deg} (one period, the last sample before the first repeats)"
            )
        if a[-1] - a[0] < 0.5 * self.period_deg:
            raise ValueError(
                f"crank_deg spans only {a[-1] - a[0]} deg; it must cover one period of "
                f"{self.period_deg} deg"
            )
        object.__setattr__(self, "crank_deg", a)
        object.__setattr__(self, "fx", fx)
        object.__setattr__(self, "fy", fy)

    def resample(self, n: int):
        """Periodic linear interpolation onto ``n`` uniform points from the first angle."""
        a = self.crank_deg
        grid = a[0] + np.arange(n) * self.period_deg / n
        ap = np.concatenate((a, [a[0] + self.period_deg]))
        fx = np.interp(grid, ap, np.concatenate((self.fx, self.fx[:1])))
        fy = np.interp(grid, ap, np.concatenate((self.fy, self.fy[:1])))
        return grid, fx, fy


class OrbitNotClosedWarning(RuntimeWarning):
    """The orbit did not repeat within ``max_periods`` to the closure tolerance."""


def _decode_csv(path, raw: bytes) -> str:
    """Text of a CSV file: UTF-8 (BOM or not) or UTF-16 with a BOM; errors name the file."""
    if raw.startswith(b"\xef\xbb\xbf"):
        enc = "utf-8-sig"
    elif raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        enc = "utf-16"
    else:
        if b"\x00" in raw:
            raise ValidationError(
                f"load CSV {path}: contains NUL bytes, so it is binary or UTF-16 without a "
                "byte-order mark; save it as UTF-8 CSV"
            )
        enc = "utf-8"
    try:
        return raw.decode(enc)
    except UnicodeDecodeError as exc:
        raise ValidationError(
            f"load CSV {path}: not {enc.upper()} text (byte {exc.start}: "
            f"{raw[exc.start : exc.start + 1]!r}); save it as UTF-8 CSV"
        ) from None


def read_load_csv(path, period_deg: float = 720.0) -> LoadDiagram:
    """Read a load diagram CSV (see module docstring); errors name the file and the
    missing column.

    Parameters
    ----------
    path : path-like
        The CSV file.
    period_deg : float
        Period of the diagram, 360 or 720 [deg].
    """
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except IsADirectoryError:
        raise ValidationError(f"load CSV {path}: is a folder, not a file") from None
    except PermissionError:
        raise ValidationError(f"load CSV {path}: not readable (permission denied)") from None
    text = _decode_csv(path, raw)
    first = text.splitlines()[0] if text.strip() else ""
    delim = max((",", ";", "\t"), key=first.count) if first else ","
    rows = list(csv.reader(io.StringIO(text, newline=""), delimiter=delim))
    if not rows:
        raise ValueError(f"load CSV {path} is empty")
    header = [h.strip() for h in rows[0]]

    def col(names):
        for nm in names:
            if nm in header:
                return header.index(nm)
        raise ValueError(
            f"load CSV {path} has no column {names[0]!r} (accepted: {', '.join(names)}); "
            f"found columns {header}"
        )

    ia, ix, iy = col(_ANGLE), col(_FX), col(_FY)
    data = []
    for k, r in enumerate(rows[1:], start=2):
        if not r or all(not x.strip() for x in r):
            continue
        try:
            data.append((float(r[ia]), float(r[ix]), float(r[iy])))
        except (ValueError, IndexError):
            raise ValueError(f"load CSV {path} row {k}: cannot read numbers from {r}") from None
    arr = np.array(data, dtype=float).reshape(-1, 3)
    try:
        return LoadDiagram(arr[:, 0], arr[:, 1], arr[:, 2], period_deg)
    except ValueError as exc:
        raise ValidationError(f"load CSV {path}: {exc}") from None


@dataclass(frozen=True)
class OrbitResult:
    """Periodic journal orbit over one load period.

    Attributes
    ----------
    crank_deg : ndarray
        Crank angle [deg].
    ex, ey : ndarray
        Journal centre relative to the sleeve centre [m].
    eccentricity, hmin : ndarray
        e/c [-] and c - e [m].
    fx, fy : ndarray
        Load on the journal [N].
    """

    crank_deg: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    eccentricity: np.ndarray
    hmin: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    periods: int
    closure: float
    wall_s: float
    tol: float = 1e-6

    @property
    def closed(self) -> bool:
        """Whether successive periods agreed to ``tol`` (relative to c) [-]."""
        return bool(self.closure < self.tol)

    def summary(self) -> dict:
        i = int(np.argmin(self.hmin))
        return {
            "hmin_um": float(self.hmin[i] * 1e6),
            "hmin_crank_deg": float(self.crank_deg[i]),
            "max_eccentricity": float(self.eccentricity.max()),
            "mean_eccentricity": float(self.eccentricity.mean()),
            "load_max_N": float(np.hypot(self.fx, self.fy).max()),
            "periods": self.periods,
            "orbit_closure": self.closure,
            "orbit_closed": self.closed,
            "wall_s": self.wall_s,
        }


def solve_orbit(
    load: LoadDiagram,
    *,
    journal_rpm: float,
    sleeve_rpm: float,
    diameter: float,
    length: float,
    clearance: float,
    viscosity: float,
    force_model: str = "short",
    crank_rpm: float | None = None,
    points: int = 1440,
    max_periods: int = 40,
    tol: float = 1e-6,
) -> OrbitResult:
    """Periodic mobility orbit of a bearing under a load diagram.

    Parameters
    ----------
    load : LoadDiagram
        Load on the journal over one period.
    journal_rpm, sleeve_rpm : float
        Absolute angular speeds of journal and sleeve, counter-clockwise positive [rpm].
    diameter, length, clearance : float
        Bearing diameter D, length L and radial clearance c [m].
    viscosity : float
        Oil viscosity [Pa s].
    force_model : str
        ``"short"``, ``"long"`` or ``"finite"``.
    crank_rpm : float, optional
        Rate at which the load diagram's crank angle advances [rpm]; defaults to
        ``|journal_rpm|``.
    points : int
        Samples per period.
    max_periods : int
        Periods integrated at most before giving up on closure.
    tol : float
        Orbit closure tolerance relative to c.
    """
    t0 = time.perf_counter()
    check_choice("force_model", force_model, set(MODEL_IDS))
    check_range("journal_rpm", journal_rpm, -20000, 20000, unit="rpm")
    check_range("sleeve_rpm", sleeve_rpm, -20000, 20000, unit="rpm")
    check_range("diameter", diameter, 1e-3, 2.0, unit="m")
    check_range("length", length, 1e-4, 2.0, unit="m")
    check_range("clearance", clearance, 1e-7, 0.05 * diameter, lo_open=True, unit="m")
    check_range("viscosity", viscosity, 1e-5, 10.0, unit="Pa s")
    n = check_int("points", points, 16, 1_000_000)
    max_periods = check_int("max_periods", max_periods, 2, 10_000)
    check_range("tol", tol, 0.0, 1.0, lo_open=True)
    if crank_rpm is None:
        if journal_rpm == 0:
            raise ValidationError(
                "journal_rpm=0 gives no default crank_rpm (the rate of the load diagram's "
                "crank angle, |journal_rpm| by default): give crank_rpm in (0, 20000] rpm"
            )
        crank = abs(journal_rpm)
    else:
        crank = check_range("crank_rpm", crank_rpm, 0.0, 20000, lo_open=True, unit="rpm")
    grid, fxs, fys = load.resample(n)
    R = diameter / 2.0
    wbar = 0.5 * (journal_rpm + sleeve_rpm) * math.pi / 30.0
    dth = math.radians(load.period_deg / n)  # table interval [rad of crank]
    dtdth = dth / (crank * math.pi / 30.0)  # seconds per table interval
    mid = MODEL_IDS[force_model]
    wb = np.full(n, wbar)
    dtdk = np.full(n, dtdth)
    no_asperity = np.zeros(1)
    # the film must push the journal with minus the applied load
    fx_film = -np.ascontiguousarray(fxs)
    fy_film = -np.ascontiguousarray(fys)
    ex = ey = 0.0
    prev = None
    periods = 0
    closure = math.inf
    for periods in range(2, max_periods + 1, 2):  # noqa: B007 - reported after the loop
        E = mobility_orbit(
            fx_film,
            fy_film,
            wb,
            dtdk,
            mid,
            R,
            length,
            clearance,
            viscosity,
            2,
            ex,
            ey,
            2,
            no_asperity,
        )
        out = E[:n, :2]
        ex, ey = E[n, 0], E[n, 1]
        if prev is not None:
            closure = float(np.abs(out - prev).max() / clearance)
            if closure < tol:
                break
        prev = out.copy()
    e = np.hypot(out[:, 0], out[:, 1])
    if not closure < tol:
        warnings.warn(
            f"orbit did not close within {periods} periods: successive periods differ by "
            f"{closure:.3g} of the clearance (tolerance {tol:g}); the result is not periodic",
            OrbitNotClosedWarning,
            stacklevel=2,
        )
    return OrbitResult(
        crank_deg=grid,
        ex=out[:, 0],
        ey=out[:, 1],
        eccentricity=e / clearance,
        hmin=clearance - e,
        fx=fxs,
        fy=fys,
        periods=periods,
        closure=closure,
        wall_s=time.perf_counter() - t0,
        tol=float(tol),
    )
