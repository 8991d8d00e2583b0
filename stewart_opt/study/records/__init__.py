"""What a study keeps: the records of runs and sweeps, read back checked, resumed, certified.

- `run_records.py`: a run's runs.jsonl and results.json, its folder's lock, old results moved aside
- `results_file.py`: results.json and runs.jsonl read back, checked (`read_records`, `best_record`)
- `resume_check.py`: what `run --resume` keeps of runs.jsonl
- `sweep_log.py`: a sweep's solves.jsonl and what `sweep --resume` keeps of it
- `sweep_tables.py`: a sweep's solves.parquet and points.parquet, and their front
- `certification.py`: the `certify` key's records, proven bounds of a run's optima
"""

from .results_file import best_record, read_records
from .run_records import RESULTS_FILE, RUNS_FILE, best_records

__all__ = ["RESULTS_FILE", "RUNS_FILE", "best_record", "best_records", "read_records"]
