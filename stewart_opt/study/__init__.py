"""Studies: what is read (config files), what runs (multistarts, sweeps), what is kept (records) and
concluded (summaries, comparisons).

- `errors.py`: `ConfigError`, the one-line input error every sub-package raises
- `config/`: run configs, sweep files, architecture and workspace files parsed and validated
- `execution/`: the backends (serial, process pool, Dask), multistart runs, catalogues, sweeps
- `records/`: runs.jsonl, results.json, solves.jsonl and the sweep tables; resume and certification
- `analysis/`: summaries, comparisons of optima, local checks

Imports from `stewart_opt.model`, `stewart_opt.certify` and `stewart_opt.nlp`.
"""

from .config.run_config import RunConfig, load_config, parse_config
from .errors import ConfigError
from .execution.multistart import run

__all__ = ["ConfigError", "RunConfig", "load_config", "parse_config", "run"]
