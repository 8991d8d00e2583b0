"""What a study runs: solves mapped over workers, serially, in a process pool or on a Dask cluster.

- `backends.py`: the serial, process-pool and Dask backends behind `map_tasks`, signals, progress
- `scheduler_probe.py`: what answers at a `--scheduler` address, before Dask connects
- `multistart.py`: `run`, every (cost, start) of a run config solved and recorded
- `catalogue.py`: `run_catalogue`, one run per actuator of an `actuators` catalogue
- `sweep.py`: `run_sweep`, every grid point x cost x start of a sweep
"""

from .backends import map_tasks
from .multistart import RunOutcome, run

__all__ = ["RunOutcome", "map_tasks", "run"]
