"""Run-to-failure datasets of the bearing-wear env, generated in parallel on Dask.

``bigend dataset`` (:func:`agents.datasets.cli.add_dataset_parser`,
:func:`agents.datasets.cli.cmd_dataset`) and :func:`generate_dataset` write the layout of
:mod:`agents.datasets.layout`; :func:`load_dataset` reads it back. ``docs/datasets.md``
has the layout, the dataset card and how to run on a Dask cluster. Dask, pyarrow and
h5py are imported only when a function needs them.
"""

from .generate import DEFAULT_ENV_ID, DatasetRequestError, generate_dataset
from .readers import RunToFailureData, load_dataset

__all__ = [
    "DEFAULT_ENV_ID",
    "DatasetRequestError",
    "generate_dataset",
    "RunToFailureData",
    "load_dataset",
]
