"""Export a run's history with its units and metadata: CSV, Parquet, MATLAB .mat or JSON; wide or long."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..atomic import write_bytes_atomic, write_text_atomic
from ..errors import UserError
from ..json_io import dumps_json
from .output import EXPORT_FORMATS, EXPORT_LAYOUTS, RUN_FILES, RUN_FOLDER_MARKS
from .result import RunResult

__all__ = ["ExportError", "export_run", "read_export", "long_layout", "require_format"]

_SUFFIX = {"csv": ".csv", "parquet": ".parquet", "mat": ".mat", "json": ".json"}


class ExportError(UserError):
    """An export that cannot be written (bad format, missing optional package)."""


def long_layout(run: RunResult) -> pd.DataFrame:
    """Tidy form: one row per (time, signal) with columns t_s, signal, value, unit."""
    units = run.units()
    frame = run.to_pandas().melt(id_vars=["t_s"], var_name="signal", value_name="value")
    frame["unit"] = frame["signal"].map(units)
    return frame


def _metadata(run: RunResult, layout: str) -> dict[str, Any]:
    return {"format": "jsb-npc export 1", "layout": layout, "run": run.label, "units": run.units(),
            "scenario": dict(run.scenario), "metrics": run.metrics, "meta": dict(run.meta)}


def _pyarrow():
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise ExportError("format parquet needs pyarrow: pip install 'jsb-npc[parquet]' (or pip install pyarrow)") from None
    return pyarrow


def require_format(fmt: str) -> None:
    """ExportError unless `fmt` is a format and what it needs is installed (check before a long run)."""
    if fmt not in EXPORT_FORMATS:
        raise ExportError(f"--format {fmt!r}: allowed {', '.join(EXPORT_FORMATS)}")
    if fmt == "parquet":
        _pyarrow()


def export_run(run: RunResult, fmt: str, out: str | Path | None = None, layout: str = "wide") -> Path:
    """Write `run` as `fmt` to `out` (default: RUN_DIR/export.<ext>, or RUN_DIR/export-long.<ext>)."""
    require_format(fmt)
    if layout not in EXPORT_LAYOUTS:
        raise ExportError(f"--layout {layout!r}: allowed {', '.join(EXPORT_LAYOUTS)}")
    stem = "export" if layout == "wide" else "export-long"
    if out is None and run.source is None:
        raise ExportError("export: give an output file for a run that was not read from a run folder")
    path = Path(out) if out else run.source / f"{stem}{_SUFFIX[fmt]}"
    run_folder = all((path.parent / f).is_file() for f in RUN_FOLDER_MARKS)  # a run's, not a user's own folder
    if path.name in RUN_FILES and run_folder:
        whose = "the run's" if run.source is not None and path.parent.resolve() == run.source.resolve() else "a run's"
        raise ExportError(f"--out {str(path)[:200]!r} is {whose} own {path.name}; choose another file")
    if path.suffix != _SUFFIX[fmt]:
        raise ExportError(f"--out {str(path)!r}: a {fmt} export must end in {_SUFFIX[fmt]}")
    frame = run.to_pandas() if layout == "wide" else long_layout(run)
    meta = _metadata(run, layout)
    if fmt == "csv":
        header = "".join(f"# {line}\n" for line in ("jsb-npc export: lines starting with # are metadata (JSON)",
                                                     dumps_json(meta)))
        write_text_atomic(path, header + frame.to_csv(index=False))
    elif fmt == "parquet":
        pa = _pyarrow()
        table = pa.Table.from_pandas(frame, preserve_index=False)
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"jsb_npc": dumps_json(meta).encode()})
        buffer = io.BytesIO()
        pa.parquet.write_table(table, buffer)
        write_bytes_atomic(path, buffer.getvalue())
    elif fmt == "mat":
        from scipy.io import savemat

        variables: dict[str, Any] = {"metadata_json": dumps_json(meta)}
        if layout == "wide":
            variables.update({c: frame[c].to_numpy() for c in frame.columns})
            variables["columns"] = np.array(list(frame.columns), dtype=object)
        else:  # signal and unit as integer codes into name tables (string cell arrays are slow to write)
            signals, signal_code = np.unique(frame["signal"].to_numpy(dtype=str), return_inverse=True)
            units, unit_code = np.unique(frame["unit"].to_numpy(dtype=str), return_inverse=True)
            variables.update({"t_s": frame["t_s"].to_numpy(), "value": frame["value"].to_numpy(),
                              "signal_code": signal_code.astype(np.int32) + 1, "unit_code": unit_code.astype(np.int32) + 1,
                              "signal_names": np.array(signals, dtype=object), "unit_names": np.array(units, dtype=object)})
        buffer = io.BytesIO()
        savemat(buffer, variables, do_compression=True, oned_as="column")
        write_bytes_atomic(path, buffer.getvalue())
    else:
        data = {c: frame[c].tolist() for c in frame.columns}
        write_text_atomic(path, dumps_json({"metadata": meta, "columns": list(frame.columns), "data": data}) + "\n")
    return path


def read_export(path: str | Path) -> tuple[pd.DataFrame, dict]:
    """Read back any export of this module: (frame, metadata)."""
    path = Path(path)
    suffix = path.suffix
    if suffix == ".csv":
        lines = path.read_text(encoding="utf-8", errors="surrogateescape").splitlines()
        meta = json.loads(lines[1][2:])
        return pd.read_csv(path, comment="#"), meta
    if suffix == ".parquet":
        pa = _pyarrow()
        table = pa.parquet.read_table(path)
        return table.to_pandas(), json.loads(table.schema.metadata[b"jsb_npc"])
    if suffix == ".mat":
        from scipy.io import loadmat

        raw = loadmat(path, squeeze_me=True)
        meta = json.loads(str(raw["metadata_json"]))
        if meta["layout"] == "wide":
            return pd.DataFrame({c: np.atleast_1d(raw[c]).astype(float) for c in raw["columns"]}), meta
        signals = np.asarray(raw["signal_names"], dtype=str)
        units = np.asarray(raw["unit_names"], dtype=str)
        return pd.DataFrame({"t_s": raw["t_s"], "signal": signals[np.asarray(raw["signal_code"]) - 1],
                             "value": raw["value"], "unit": units[np.asarray(raw["unit_code"]) - 1]}), meta
    if suffix == ".json":
        doc = json.loads(path.read_text(encoding="utf-8", errors="surrogateescape"))
        return pd.DataFrame({c: doc["data"][c] for c in doc["columns"]}), doc["metadata"]
    raise ExportError(f"{str(path)!r}: unknown export suffix {suffix!r}")
