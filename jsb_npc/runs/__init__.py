"""Runs after the loop: the result type, its metrics, the run folder (write and read back), export.

The names are imported on first use, so that `jsb_npc.runs.output` (what a command checks before it runs) loads
without pandas."""

from ..lazy_names import lazy_names

#: where each name lives
_WHERE = {"RunResult": "result", "RunFolderError": "output", "load_run": "reading", "save_run": "folder",
          "run_directory_name": "output", "run_metrics": "metrics"}


__getattr__, __dir__ = lazy_names(__name__, _WHERE)
del lazy_names  # dir() shows the public names and the package's own modules

__all__ = ["RunResult", "RunFolderError", "load_run", "save_run", "run_directory_name", "run_metrics"]
