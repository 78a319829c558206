"""Batches of independent model runs, in this process or on a Dask cluster.

    from mmir_sim.batch import open_batch
    with open_batch(workers=2) as batch:
        speeds = batch.map(run_one, specs)

The same code runs serially (one worker, or a library call without a batch),
on a local cluster of worker processes, or on an existing Dask cluster.
"""

from .engine import (
    Batch,
    DaskBatch,
    SerialBatch,
    chunk_size,
    default_workers,
    local_cluster,
    open_batch,
)

__all__ = [
    'Batch',
    'DaskBatch',
    'SerialBatch',
    'chunk_size',
    'default_workers',
    'local_cluster',
    'open_batch',
]
