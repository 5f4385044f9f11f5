"""photohair.batch: the same build, report or fit over many projects, one table of results (issue 15).

* :mod:`~photohair.batch.inputs`      files, folders and globs -> named project files
* :mod:`~photohair.batch.tasks`       one project's task record and the work a worker does for it
* :mod:`~photohair.batch.worker`      warm workers: imports, kernels, head, GL context, once each
* :mod:`~photohair.batch.local`       the local pool of warm worker processes (the default)
* :mod:`~photohair.batch.distributed` the same tasks on a ``dask.distributed`` cluster
* :mod:`~photohair.batch.progress`    done / failed / skipped / remaining with an ETA
* :mod:`~photohair.batch.table`       ``batch.csv``, ``batch.json`` and the sortable HTML index
* :mod:`~photohair.batch.runner`      ``run(inputs, out, kind, workers, scheduler)``

``photohair batch build|report|fit INPUTS... -o OUT`` (:mod:`photohair.batch.cli`) is a thin
layer over :func:`run`.  This package imports nothing heavy until a batch runs, so a worker
process can set its thread budget before numpy and numba load.
"""

from photohair.batch.runner import exit_code, fit_available, run
from photohair.batch.tasks import KINDS, BatchTask

__all__ = ["run", "exit_code", "fit_available", "KINDS", "BatchTask"]
