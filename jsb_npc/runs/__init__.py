"""Runs after the loop: the result type, its metrics, the run folder (write and read back), export."""

from .folder import RunFolderError, run_directory_name, save_run
from .reading import load_run
from .metrics import run_metrics
from .result import RunResult

__all__ = ["RunResult", "RunFolderError", "load_run", "save_run", "run_directory_name", "run_metrics"]
