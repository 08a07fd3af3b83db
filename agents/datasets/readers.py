"""Read a run-to-failure dataset back: :func:`load_dataset` -> :class:`RunToFailureData`."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

from . import layout as L

__all__ = ["RunToFailureData", "load_dataset"]


@dataclass
class RunToFailureData:
    """A dataset in memory.

    Attributes
    ----------
    frame : pandas.DataFrame
        Every row of every unit, full length, sorted by ``unit`` then ``step``; columns
        as ``meta["schema"]`` (units in the dataset card).
    meta : dict
        ``meta.json``.
    splits : dict
        Split name (``train``, ``validation``, ``test``) -> sorted list of unit ids.
    test_rul : pandas.DataFrame
        ``test_rul.csv``: ``unit``, ``truncation_step``, ``operating_hours`` [h],
        ``rul_h`` [h] (true RUL at the truncation step), ``censored``.
    feature_columns : list of str
        The observation feature columns, in observation order.
    """

    frame: object
    meta: dict
    splits: dict
    test_rul: object
    feature_columns: list = field(default_factory=list)

    def split(self, name: str, truncated: bool = True):
        """Rows of the units of split ``name``; with ``truncated`` the test units are cut
        after their truncation step (rows ``step <= truncation_step`` kept), as C-MAPSS's
        test files are.

        Raises
        ------
        ValueError
            If ``name`` is not a split of the dataset.
        """
        from simulator._validation import check_choice

        check_choice("name", name, tuple(self.splits))
        df = self.frame[self.frame["unit"].isin(self.splits[name])]
        if truncated and name == "test" and len(self.test_rul):
            cut = dict(zip(self.test_rul["unit"], self.test_rul["truncation_step"], strict=True))
            keep = df["step"].to_numpy() <= df["unit"].map(cut).to_numpy()
            df = df[keep]
        return df.reset_index(drop=True)


def load_dataset(path) -> RunToFailureData:
    """Load the dataset in folder ``path`` (all shards into one frame).

    Raises
    ------
    FileNotFoundError
        If ``path`` holds no finished dataset (no ``meta.json``: the generation has not
        finished; rerun its command to complete it).
    """
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    root = os.fspath(path)
    mp = os.path.join(root, L.META_FILE)
    if not os.path.isfile(mp):
        raise FileNotFoundError(
            f"path={root!r} holds no {L.META_FILE}: not a finished dataset (rerun the "
            f"generating command to complete it)"
        )
    with open(mp) as fh:
        meta = json.load(fh)
    with open(os.path.join(root, L.SPLITS_FILE)) as fh:
        splits = json.load(fh)
    n = meta["counts"]["units"]
    tables = [pq.read_table(L.shard_path(root, u)) for u in range(n)]
    frame = pa.concat_tables(tables).to_pandas() if tables else pd.DataFrame()
    test_rul = pd.read_csv(
        os.path.join(root, L.TEST_RUL_FILE),
        dtype={
            "unit": "int64",
            "truncation_step": "int64",
            "operating_hours": "float64",
            "rul_h": "float64",
            "censored": "bool",
        },
    )
    return RunToFailureData(
        frame=frame,
        meta=meta,
        splits=splits,
        test_rul=test_rul,
        feature_columns=list(meta["feature_columns"]),
    )
