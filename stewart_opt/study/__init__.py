"""Studies: config schema, multistart runs and their records, comparison of optima.

Imports from `stewart_opt.model` and `stewart_opt.nlp`.
"""

from .config.run_config import RunConfig, load_config, parse_config
from .errors import ConfigError
from .multistart import run

__all__ = ["ConfigError", "RunConfig", "load_config", "parse_config", "run"]
