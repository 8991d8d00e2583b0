"""What a study concludes from its records: summaries, comparisons, local checks of an optimum.

- `summary.py`: per cost, the best verified optimum, its design, how many starts reach it (`summarise`)
- `compare.py`: the distinct optima each cost reaches and which they share (`compare`)
- `local_check.py`: first-order and perturbation checks of an optimum
"""

from .compare import compare, format_comparison
from .summary import format_table, summarise

__all__ = ["compare", "format_comparison", "format_table", "summarise"]
