"""Study figures by name (the ``plot:`` key of a sweep file), drawn from case records.

Each figure has a plot function (case records in case order, failed ones included -> a
matplotlib Figure) and a summary function (-> the figure's numbers as a dict). After a sweep,
:func:`save_figure` writes ``<name>.png`` and ``<name>_summary.json`` into the sweep directory.
Modules load lazily (matplotlib).
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any, Sequence

#: name -> (module, plot function, summary function, PNG file name)
FIGURES: dict[str, tuple[str, str, str, str]] = {
    "fig8": ("ljump.studies.takeoff", "plot_fig8", "fig8_summary", "fig8_takeoff_angle.png"),
    "fig9": ("ljump.studies.takeoff", "plot_fig9", "fig9_summary",
             "fig9_takeoff_velocity.png"),
    "speed": ("ljump.studies.speed", "plot_speed_study", "speed_summary", "speed_study.png"),
}


def save_figure(name: str, records: Sequence[dict[str, Any]], out_dir: Path) -> Path:
    """Draw figure ``name`` from ``records``; write the PNG and its summary JSON atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ljump.io import atomic_path, write_json

    module_name, plot, summary, filename = FIGURES[name]
    module = importlib.import_module(module_name)
    fig = getattr(module, plot)(records)
    path = Path(out_dir) / filename
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=130, format="png")
    plt.close(fig)
    write_json(path.with_name(path.stem + "_summary.json"), getattr(module, summary)(records))
    return path
