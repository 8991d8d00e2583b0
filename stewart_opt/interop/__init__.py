"""What leaves the toolbox: 3-D views (plotly), MuJoCo models (MJCF) and tables (pandas).

Imports from every layer below (`model`, `nlp`, `study`); nothing below imports it.
"""

from .mjcf import mjcf, write_mjcf
from .tables import load_results
from .view import view, write_view

__all__ = ["load_results", "mjcf", "view", "write_mjcf", "write_view"]
