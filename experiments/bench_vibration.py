"""Time vibration synthesis + feature extraction per observation.

One observation: one simulated cycle of inputs -> 16-cycle accelerometer
record at 51.2 kHz (``simulator.vibration.synthesis.synthesize``) -> feature vector
(``simulator.vibration.features.envelope_features`` with a fixed band). The band is
chosen once, outside the timing, from a healthy record by the kurtogram.

Usage::

    python experiments/bench_vibration.py [--speed-rpm 3000] [--repeats 200] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from simulator.vibration.envelope import fast_kurtogram
from simulator.vibration.features import envelope_features, features_to_array
from simulator.vibration.structure import Structure
from simulator.vibration.synthesis import example_inputs, synthesize


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--speed-rpm", type=float, default=3000.0)
    ap.add_argument("--load-nm", type=float, default=80.0)
    ap.add_argument("--n-cycles", type=int, default=16)
    ap.add_argument("--fs", type=float, default=51200.0)
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--json", type=str, default=None, help="write results to this JSON file")
    a = ap.parse_args(argv)

    structure = Structure.nominal()
    rng = np.random.default_rng(0)
    healthy = example_inputs(a.speed_rpm, a.load_nm, clearance_ratio=1.0)
    base = synthesize(healthy, structure, rng, n_cycles=a.n_cycles, fs=a.fs)
    band = fast_kurtogram(base.x, a.fs, nlevel=4).best_band
    inputs = example_inputs(a.speed_rpm, a.load_nm, clearance_ratio=2.0)
    tdc = np.degrees(inputs.cylinder_tdc_rad)

    def observe():
        sig = synthesize(inputs, structure, rng, n_cycles=a.n_cycles, fs=a.fs)
        f = envelope_features(
            sig.x, sig.fs, sig.crank_angle_rad, band, tdc, 0, a.speed_rpm, a.load_nm
        )
        return sig, features_to_array(f)

    for _ in range(10):  # warm caches (FRF at the bins, window masks)
        sig, vec = observe()
    t_syn, t_feat, t_tot = [], [], []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        sig = synthesize(inputs, structure, rng, n_cycles=a.n_cycles, fs=a.fs)
        t1 = time.perf_counter()
        f = envelope_features(
            sig.x, sig.fs, sig.crank_angle_rad, band, tdc, 0, a.speed_rpm, a.load_nm
        )
        features_to_array(f)
        t2 = time.perf_counter()
        t_syn.append(t1 - t0)
        t_feat.append(t2 - t1)
        t_tot.append(t2 - t0)
    ms = lambda v: 1e3 * float(np.median(v))
    res = {
        "speed_rpm": a.speed_rpm,
        "n_cycles": a.n_cycles,
        "fs_hz": a.fs,
        "n_samples": int(sig.x.size),
        "band_hz": list(band),
        "repeats": a.repeats,
        "median_ms_synthesize": ms(t_syn),
        "median_ms_features": ms(t_feat),
        "median_ms_total": ms(t_tot),
        "p90_ms_total": 1e3 * float(np.percentile(t_tot, 90)),
        "machine": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
    }
    print(
        f"{res['n_samples']} samples, band {band[0]:.0f}-{band[1]:.0f} Hz: "
        f"synthesize {res['median_ms_synthesize']:.2f} ms + features "
        f"{res['median_ms_features']:.2f} ms = {res['median_ms_total']:.2f} ms per observation "
        f"(median of {a.repeats}; p90 {res['p90_ms_total']:.2f} ms)"
    )
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return res


if __name__ == "__main__":
    main()
