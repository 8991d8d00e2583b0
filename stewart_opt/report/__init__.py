"""Reports: figures, the reproduction report and its workspace section, sweep figures.

Imports from every layer below (`model`, `nlp`, `study`).
"""

from .plot import draw_top_view, top_views

__all__ = ["draw_top_view", "top_views"]
