"""Surrogate fidelity: a response table built once by the full simulator, cached on disk.

The table spans speed x load x clearance x viscosity. At every node the full simulator
(coupled dynamics, mixed-lubrication wear, vibration synthesis) is run once; stored are

* the cycle-mean wear rate for each roughness of a small roughness axis (the wear law is
  re-evaluated on the same simulated cycle for each sigma; the asperity share of the load
  in the dynamics is taken at the table's nominal roughness), interpolated in log space;
* the minimum film thickness, its shell angle and eccentricity;
* the mean and standard deviation of every envelope feature over ``n_seeds`` vibration
  windows of the nominal structure in the nominal band (the surrogate draws the features
  as ``mean + std * N(0, 1)``, the run-to-run noise; surrogate units share the nominal
  structure, whereas the full fidelity samples one per unit);
* the mean cycle-averaged squared-envelope profile, and one cycle of bearing force and
  crank speed for the ``signal`` observation (nearest node).

Interpolation, batched over environments (the vector env calls the same compiled
function as the single env, so the two agree bit for bit): multilinear for the responses;
for the wear rate, 4-point Lagrange cubics in log speed, load, log clearance and
viscosity, linear in log roughness, on ``log(rate + RATE_EPS)`` (``envs._interp``; the
offset keeps nodes below the asperity cut-off, whose rate is exactly zero, from pulling
their neighbours down). Against the full simulator at 320 random off-node points, the
default grid's wear rate is within 5 % of it (or of the failure-rate floor, 0.9 mm^3/h,
below it) everywhere, at most 3.3 %, median ratio 0.997-1.000; multilinear in log rate was
0.94-1.11 with a 5 % low bias (``tests/envs/test_surrogate_accuracy.py``). The default
grid (9 x 7 x 17 x 4 nodes, x 9 roughness) takes about 5 minutes to build on two cores.
The cache file lives in the user cache directory (``BIGEND_CACHE_DIR`` overrides it), is
keyed by the grid, the physics settings, the base parameters, the package version and the
simulator's code (:func:`simulator.io.code_digest`), and is written atomically.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass

import numpy as np

from simulator.vibration.features import FEATURE_NAMES

__all__ = ["SurrogateGrid", "ResponseTable", "GRIDS", "cache_dir"]


@dataclass(frozen=True)
class SurrogateGrid:
    """Axes of the response table (SI units: rpm, N m, m, Pa s, m)."""

    speed_rpm: tuple = (1500.0, 1625.0, 1750.0, 1875.0, 2000.0, 2125.0, 2250.0, 2625.0, 3000.0)
    load_nm: tuple = (50.0, 60.0, 70.0, 80.0, 90.0, 100.0, 110.0)
    clearance: tuple = tuple(float(v) for v in np.geomspace(85e-6, 470e-6, 17))
    viscosity: tuple = (0.008, 0.0103, 0.0127, 0.015)
    # the roughness axis costs no simulation (the wear law is re-evaluated on each node's
    # cycle), so it is dense
    roughness: tuple = tuple(float(v) for v in np.geomspace(0.24e-6, 0.46e-6, 9))
    n_seeds: int = 6

    @property
    def shape(self):
        return (len(self.speed_rpm), len(self.load_nm), len(self.clearance), len(self.viscosity))

    def nodes(self):
        for i, s in enumerate(self.speed_rpm):
            for j, l in enumerate(self.load_nm):
                for k, c in enumerate(self.clearance):
                    for m, mu in enumerate(self.viscosity):
                        yield (i, j, k, m), (s, l, c, mu)


#: Named grids: ``default`` for use, ``coarse`` for tests and quick looks.
GRIDS = {
    "default": SurrogateGrid(),
    "coarse": SurrogateGrid(
        speed_rpm=(1500.0, 3000.0),
        load_nm=(50.0, 110.0),
        clearance=(85e-6, 170e-6, 300e-6, 470e-6),
        viscosity=(0.008, 0.015),
        roughness=(0.25e-6, 0.35e-6, 0.45e-6),
        n_seeds=4,
    ),
}


def cache_dir() -> str:
    """Folder of cached tables: ``$BIGEND_CACHE_DIR`` or the platform's user cache."""
    d = os.environ.get("BIGEND_CACHE_DIR")
    if not d:
        import platformdirs

        d = platformdirs.user_cache_dir("bigend-gym")
    os.makedirs(d, exist_ok=True)
    return d


def _code_digest() -> str:
    """SHA-256 over the simulator package's sources and this module (cached)."""
    from simulator.io import code_digest

    return code_digest(__file__)


def _node_job(args):
    """Full-simulator response at one node (runs in a worker process)."""
    (speed, load, clearance, viscosity), grid_rough, n_seeds, physics_d, node_seed = args
    from simulator.bearing.wear import mixed_wear_rate
    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint, default_preset
    from simulator.vibration.monitoring import observe
    from simulator.vibration.structure import Structure

    from .backend import se_profile

    # only the vibration window's settings matter here (v0's and v1's physics both have them)
    n_cycles, fs = int(physics_d["n_cycles"]), float(physics_d["fs"])
    base = default_preset()
    rough_nom = grid_rough[len(grid_rough) // 2]
    params = base.with_(
        bearing__clearance=clearance,
        bearing__viscosity=viscosity,
        surface__roughness=rough_nom,
        solver__rtol=1e-5,
    )
    res = simulate(OperatingPoint(speed, load), params)
    rates = []
    for sig in grid_rough:
        r2 = params.with_(surface__roughness=sig)
        rates.append(mixed_wear_rate(_with_params(res, r2)))
    band = nominal_band()
    feats = np.empty((n_seeds, len(FEATURE_NAMES)))
    profs = []
    st = Structure.nominal()
    for s in range(n_seeds):
        rng = np.random.default_rng([node_seed, s])
        f, prof = observe(res, st, rng, band=band, n_cycles=n_cycles, fs=fs, return_profile=True)
        feats[s] = [f[k] for k in FEATURE_NAMES]
        profs.append(se_profile(prof))
    i = int(np.argmin(res.hmin))
    return {
        "log_rate": np.log(np.maximum(np.array(rates), 1e-40)),
        "hmin": min(float(res.hmin.min()), res.h_min_fine),
        "hmin_shell_deg": float(res.hmin_shell_deg[i]),
        "eccentricity": float(res.eccentricity[i]),
        "feat_mean": feats.mean(axis=0),
        "feat_std": feats.std(axis=0),
        "se_profile": np.mean(profs, axis=0),
        "fx": res.fx.astype(np.float32),
        "fy": res.fy.astype(np.float32),
        "crank_speed": res.crank_speed.astype(np.float32),
        "time_s": res.time_s,
        "brake_torque": float(res.mean_brake_torque),
        "mean_speed_rpm": float(res.mean_speed_rpm),
    }


def _with_params(res, params):
    from dataclasses import replace

    return replace(res, params=params)


_BAND_CACHE = {}


def nominal_band():
    """Demodulation band of the nominal structure, fixed from a healthy baseline."""
    if "band" not in _BAND_CACHE:
        from simulator.vibration.monitoring import NOMINAL_BAND_HZ

        _BAND_CACHE["band"] = tuple(float(v) for v in NOMINAL_BAND_HZ)
    return _BAND_CACHE["band"]


class ResponseTable:
    """Interpolated full-simulator responses (see the module docstring)."""

    def __init__(self, grid: SurrogateGrid, data: dict, key: str):
        self.grid = grid
        self.key = key
        self.axes = [
            np.asarray(grid.speed_rpm),
            np.asarray(grid.load_nm),
            np.log(np.asarray(grid.clearance)),
            np.asarray(grid.viscosity),
        ]
        self.rough_axis = np.log(np.asarray(grid.roughness))
        self.d = data

    # --- building and caching -------------------------------------------------------
    @staticmethod
    def cache_key(grid: SurrogateGrid, physics) -> str:
        from simulator import __version__
        from simulator.params import default_preset

        blob = json.dumps(
            {
                "grid": asdict(grid),
                "physics": asdict(physics),
                "version": __version__,
                "base": default_preset().to_dict(),
                "features": list(FEATURE_NAMES),
                "code": _code_digest(),
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    @classmethod
    def load_or_build(
        cls, grid: SurrogateGrid, physics, *, workers=None, progress=True, path=None
    ) -> ResponseTable:
        """Load the cached table for (grid, physics), building it first if missing."""
        key = cls.cache_key(grid, physics)
        path = path or os.path.join(cache_dir(), f"surrogate-{key}.npz")
        if os.path.exists(path):
            with np.load(path) as z:
                data = {k: z[k] for k in z.files}
            return cls(grid, data, key)
        data = cls._build(grid, physics, workers=workers, progress=progress)
        tmp = f"{path}.tmp{os.getpid()}.npz"
        np.savez_compressed(tmp, **data)
        os.replace(tmp, path)
        return cls(grid, data, key)

    @staticmethod
    def _build(grid: SurrogateGrid, physics, workers=None, progress=True) -> dict:
        nodes = list(grid.nodes())
        pd = asdict(physics)
        jobs = [
            (val, grid.roughness, grid.n_seeds, pd, 1000 + n) for n, (_, val) in enumerate(nodes)
        ]
        workers = workers or os.cpu_count() or 1
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(
                total=len(jobs), desc="building surrogate table", unit="node", dynamic_ncols=True
            )
        outs = [None] * len(jobs)
        if workers == 1:
            for n, j in enumerate(jobs):
                outs[n] = _node_job(j)
                if bar:
                    bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=workers) as ex:
                for n, o in enumerate(ex.map(_node_job, jobs, chunksize=2)):
                    outs[n] = o
                    if bar:
                        bar.update(1)
        if bar:
            bar.close()
        shp = grid.shape
        data = {}
        for key in outs[0]:
            arr = np.asarray([o[key] for o in outs])
            data[key] = arr.reshape(shp + arr.shape[1:])
        return data

    # --- v1 degradation ---------------------------------------------------------------
    def life_table(self):
        """(lt, axes, rough_axis) for :func:`envs.degradation.life_profile`: the soft log
        wear rates on the roughness axis and h_min [m] at every node (cached)."""
        if not hasattr(self, "_life"):
            from ._interp import soft_log_rate

            lt = np.concatenate(
                [soft_log_rate(self.d["log_rate"]), self.d["hmin"][..., None]], axis=-1
            )
            ax = tuple(np.ascontiguousarray(a, dtype=np.float64) for a in self.axes)
            self._life = (
                np.ascontiguousarray(lt, dtype=np.float64),
                ax,
                np.ascontiguousarray(self.rough_axis, dtype=np.float64),
            )
        return self._life

    def check_unit(self, unit):
        """Refuse a unit outside the table's box (the table would clamp it silently)."""
        g = self.grid
        rel = 1e-9
        for name, v, lo, hi, scale, u in (
            ("clearance_um", unit.clearance0, g.clearance[0], g.clearance[-1], 1e6, "um"),
            ("viscosity_pas", unit.viscosity, g.viscosity[0], g.viscosity[-1], 1.0, "Pa s"),
            ("roughness_um", unit.roughness, g.roughness[0], g.roughness[-1], 1e6, "um"),
        ):
            if not (lo * (1 - rel) <= v <= hi * (1 + rel)):
                raise ValueError(
                    f"{name}={v * scale:.6g} is outside the surrogate table's range "
                    f"[{lo * scale:.6g}, {hi * scale:.6g}] {u}"
                )

    # --- interpolation --------------------------------------------------------------
    def _pack(self):
        """Pack the interpolated quantities into one (n0, n1, n2, n3, K) array."""
        d = self.d
        nf = d["feat_mean"].shape[-1]
        npf = d["se_profile"].shape[-1]
        nr = d["log_rate"].shape[-1]
        from ._interp import soft_log_rate

        cols = [
            soft_log_rate(d["log_rate"]),
            d["hmin"][..., None],
            d["hmin_shell_deg"][..., None],
            d["eccentricity"][..., None],
            d["feat_mean"],
            d["feat_std"],
            d["se_profile"],
        ]
        self._packed = np.ascontiguousarray(np.concatenate(cols, axis=-1), dtype=np.float64)
        self._n_rough = nr
        o = 0
        self._slices = {}
        for name, w in (
            ("hmin", 1),
            ("hmin_shell_deg", 1),
            ("eccentricity", 1),
            ("feat_mean", nf),
            ("feat_std", nf),
            ("se_profile", npf),
        ):
            self._slices[name] = slice(o, o + w)
            o += w
        self._n_out = o
        self._ax = [np.ascontiguousarray(a, dtype=np.float64) for a in self.axes]
        self._rax = np.ascontiguousarray(self.rough_axis, dtype=np.float64)

    def query_packed(self, q):
        """Kernel call on query rows q (N, 5) = speed, load, log c, viscosity, log sigma."""
        from ._interp import interp_table

        if not hasattr(self, "_packed"):
            self._pack()
        n = q.shape[0]
        out = np.empty((n, self._n_out))
        rate = np.empty(n)
        interp_table(self._packed, *self._ax, self._rax, q, self._n_rough, out, rate)
        return out, rate

    def query(self, speed, load, clearance, viscosity, roughness):
        """Interpolated responses for arrays of environments (shape (N,) each).

        Returns
        -------
        dict
            ``wear_rate`` [m^3/s] (K = 7e-3; multiply by the unit's multiplier), ``hmin``
            [m], ``hmin_shell_deg``, ``eccentricity``, ``feat_mean``, ``feat_std`` (N, F),
            ``se_profile`` (N, P).
        """
        q = np.stack(
            [
                np.asarray(speed, float),
                np.asarray(load, float),
                np.log(np.asarray(clearance, float)),
                np.asarray(viscosity, float),
                np.log(np.asarray(roughness, float)),
            ],
            axis=-1,
        ).reshape(-1, 5)
        out, rate = self.query_packed(np.ascontiguousarray(q))
        res = {"wear_rate": rate}
        for name, sl in self._slices.items():
            v = out[:, sl]
            res[name] = v[:, 0] if sl.stop - sl.start == 1 else v
        return res

    def nearest_cycle(self, speed, load, clearance, viscosity):
        """A CycleResult-like record of the nearest node's simulated cycle (``signal``).

        It carries what :func:`simulator.vibration.monitoring.vibration_inputs` reads: the bearing
        force, crank speed and time over the cycle, the calibrated pressure and params.
        """
        from types import SimpleNamespace

        from simulator.engine.combustion import calibrate_pressure
        from simulator.params import OperatingPoint, default_preset

        q = [speed, load, math.log(clearance), viscosity]
        ii = tuple(int(np.argmin(np.abs(ax - x))) for ax, x in zip(self.axes, q, strict=True))
        op = OperatingPoint(self.grid.speed_rpm[ii[0]], self.grid.load_nm[ii[1]])
        p = default_preset(
            bearing__clearance=self.grid.clearance[ii[2]],
            bearing__viscosity=self.grid.viscosity[ii[3]],
        )
        fx = np.asarray(self.d["fx"][ii], float)
        n = fx.size - 1
        return SimpleNamespace(
            crank_deg=np.arange(n + 1) * (720.0 / n),
            time_s=np.asarray(self.d["time_s"][ii]),
            fx=fx,
            fy=np.asarray(self.d["fy"][ii], float),
            crank_speed=np.asarray(self.d["crank_speed"][ii], float),
            op=op,
            params=p,
            pressure=calibrate_pressure(op, p.engine, p.combustion, p.friction),
        )
