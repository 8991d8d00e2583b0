"""What a study reads: config files parsed and validated, nothing run.

- `run_config.py`: `RunConfig`, the run config schema (`load_config`, `parse_config`)
- `workspace_config.py`: the `workspace` and `constraints` keys
- `physics_config.py`: the `physics` key and its limits
- `architecture_file.py`: `evaluate`'s 6-6 architecture, pose and workspace files
- `sweep_file.py`: `Sweep`, a sweep file's grid of run configs (`load_sweep`, `parse_sweep`)
- `yaml_file.py`: `read_yaml`, the one hardened reader of every YAML file
"""

from .run_config import RunConfig, load_config, parse_config
from .sweep_file import Sweep, load_sweep, parse_sweep
from .yaml_file import read_yaml

__all__ = ["RunConfig", "Sweep", "load_config", "load_sweep", "parse_config", "parse_sweep", "read_yaml"]
