"""Feature normalisation for the prognostics models: log of the positive features, then
standardisation, fitted on training units only and saved with the model.

The 28 envelope features span many decades (squared-envelope peaks up to 1e12), so a plain
z-score would let one unit's largest peak dominate. A feature whose training values are all
strictly positive is replaced by ``log10(max(x, floor))`` (``floor`` a tenth of its smallest
training value, so that a zero seen later, e.g. a clipped observation, maps to a finite value
below the training range instead of ``-inf``); features that can be zero or negative (the
skewness) stay linear. Every column is then centred and scaled by its training mean and
standard deviation (a constant column keeps scale 1).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["FeatureTransform"]


@dataclass(frozen=True)
class FeatureTransform:
    """Fitted per-column transform ``z = (g(x) - mean) / std``.

    Attributes
    ----------
    columns : tuple of str
        Feature names, in channel order.
    log : tuple of bool
        Whether ``g`` is ``log10(max(x, floor))`` (else the identity), per column.
    floor : tuple of float
        Lower clip of the log columns [unit of the feature] (0 for linear columns).
    mean, std : tuple of float
        Location and scale of ``g(x)`` on the training rows.
    """

    columns: tuple
    log: tuple
    floor: tuple
    mean: tuple
    std: tuple

    @classmethod
    def fit(cls, frame, columns, units=None) -> FeatureTransform:
        """Fit on the rows of ``frame`` whose ``unit`` is in ``units`` (all rows if None).

        Parameters
        ----------
        frame : pandas.DataFrame
            Per-step rows with a ``unit`` column and the feature columns.
        columns : sequence of str
            Feature columns to use.
        units : sequence, optional
            Training unit ids: the normalisation never sees validation or test units.
        """
        columns = tuple(columns)
        missing = [c for c in columns if c not in frame.columns]
        if missing:
            raise ValueError(f"columns {missing} are not in the frame")
        rows = frame if units is None else frame[frame["unit"].isin(list(units))]
        if len(rows) == 0:
            raise ValueError("no training rows: units matched nothing in the frame")
        x = rows.loc[:, list(columns)].to_numpy(dtype=np.float64)
        if not np.all(np.isfinite(x)):
            raise ValueError("feature columns contain non-finite values")
        log = np.all(x > 0, axis=0)
        floor = np.where(log, x.min(axis=0) / 10.0, 0.0)
        g = np.where(log, np.log10(np.maximum(x, np.where(log, floor, 1.0))), x)
        mean = g.mean(axis=0)
        std = g.std(axis=0)
        std = np.where(std > 0, std, 1.0)
        return cls(
            columns,
            tuple(bool(v) for v in log),
            tuple(float(v) for v in floor),
            tuple(float(v) for v in mean),
            tuple(float(v) for v in std),
        )

    def transform_array(self, x) -> np.ndarray:
        """Transform ``x`` of shape ``(..., n_columns)`` (columns in :attr:`columns` order)."""
        x = np.asarray(x, dtype=np.float64)
        if x.shape[-1] != len(self.columns):
            raise ValueError(f"x has {x.shape[-1]} channels, the transform {len(self.columns)}")
        log = np.asarray(self.log)
        floor = np.where(log, np.asarray(self.floor), 1.0)
        g = np.where(log, np.log10(np.maximum(x, floor)), x)
        return ((g - np.asarray(self.mean)) / np.asarray(self.std)).astype(np.float32)

    def transform(self, frame) -> np.ndarray:
        """The transformed feature matrix ``[rows, channels]`` of a DataFrame (float32)."""
        missing = [c for c in self.columns if c not in frame.columns]
        if missing:
            raise ValueError(f"columns {missing} are not in the frame")
        return self.transform_array(frame.loc[:, list(self.columns)].to_numpy(dtype=np.float64))

    def to_dict(self) -> dict:
        """JSON-ready dictionary (lists)."""
        return {k: list(v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d) -> FeatureTransform:
        """Inverse of :meth:`to_dict`."""
        return cls(**{k: tuple(d[k]) for k in ("columns", "log", "floor", "mean", "std")})
