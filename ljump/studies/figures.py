"""Study figures by name (the ``plot:`` key of a sweep file), drawn from case records.

Each figure function takes the sweep's case records (in case order, failed ones included) and
an output directory, writes one PNG and returns its path. Modules load lazily (matplotlib).
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any, Sequence

#: name -> (module, function, file name)
FIGURES: dict[str, tuple[str, str, str]] = {
    "fig8": ("ljump.studies.takeoff", "plot_fig8", "fig8_takeoff_angle.png"),
    "fig9": ("ljump.studies.takeoff", "plot_fig9", "fig9_takeoff_velocity.png"),
    "speed": ("ljump.studies.speed", "plot_speed_study", "speed_study.png"),
}


def save_figure(name: str, records: Sequence[dict[str, Any]], out_dir: Path) -> Path:
    """Draw figure ``name`` from ``records`` and save it (atomically) in ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ljump.io import atomic_path

    module, func, filename = FIGURES[name]
    fig = getattr(importlib.import_module(module), func)(records)
    path = Path(out_dir) / filename
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=130, format="png")
    plt.close(fig)
    return path
