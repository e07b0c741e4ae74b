"""A bad Dask configuration as one line (a UserError) instead of Dask's traceback.

Dask reads its configuration (YAML files in its search path, DASK_CONFIG's folder or file among them, and the
DASK_* environment variables) when it is first imported, and a value of it only when the part that uses it starts:
a malformed file fails the import, a timeout of `garbage` fails the cluster's start (KeyError: Invalid time unit),
an unknown start method fails each nanny (RuntimeError: LocalNanny failed to start). `dask_config_errors` turns
either into a line that names the file, or the settings the user's configuration changes from Dask's defaults (the
environment variable or file that sets each), and the cause.
"""

from __future__ import annotations

import os
import re
from contextlib import contextmanager
from typing import Iterator

from ..errors import UserError

__all__ = ["DaskConfigError", "dask_config_errors", "user_settings", "check_start_method", "check_durations"]

#: settings named in a message at the most (the rest are counted)
_NAMED = 3
_MALFORMED = re.compile(r"A dask config file at '(?P<path>.*)' is malformed", re.S)


class DaskConfigError(UserError):
    """Dask's configuration (a file, a DASK_ environment variable) keeps Dask from starting."""


def _flat(tree: dict, prefix: str = "") -> Iterator[tuple[str, object]]:
    for key, value in tree.items():
        if isinstance(value, dict) and value:
            yield from _flat(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def _norm(key: str) -> str:
    return key.lower().replace("_", "-")


def _defaults() -> dict[str, object]:
    """Dask's own defaults, by normalised key."""
    import dask.config

    return {_norm(k): v for k, v in _flat(dask.config.merge(*dask.config.defaults))}


def user_settings() -> list[tuple[str, object, str]]:
    """(key, value, where) of each setting of Dask's configuration that differs from Dask's defaults; `where` the
    environment variable (NAME=value) or the file that sets it, or "set in this process"."""
    import dask.config

    defaults = _defaults()
    env = {_norm(name[5:].replace("__", ".")): name for name in os.environ if name.startswith("DASK_")}
    files: dict[str, str] = {}
    for path, tree in dask.config.collect_yaml(dask.config.paths, return_paths=True):
        files.update({_norm(k): str(path) for k, _ in _flat(tree)})  # the last file read wins, as in Dask
    out = []
    for key, value in _flat(dask.config.config):
        norm = _norm(key)
        if norm in defaults and defaults[norm] == value:
            continue
        where = (f"{env[norm]}={os.environ[env[norm]]!r}" if norm in env
                 else f"{key} = {value!r} in {files[norm]}" if norm in files else f"{key} = {value!r} set in this process")
        out.append((key, value, where))
    return out


def _cause(exc: BaseException) -> str:
    """The first exception of the chain that says more than "X failed to start", as `Type: message` (160 chars)."""
    seen, chain = set(), []
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        chain.append(exc)
        exc = exc.__cause__ or exc.__context__
    telling = [e for e in chain if not re.fullmatch(r".*failed to start\.?|Status\.\w+", str(e).strip(" '\""))]
    first = (telling or chain)[0]
    text = " ".join(str(first).strip("'\"").split())
    return f"{type(first).__name__}: {text}"[:160] if text else type(first).__name__


def _malformed_file(exc: ValueError) -> DaskConfigError | None:
    """The one line of a Dask configuration file that Dask could not read (None: another ValueError)."""
    match = _MALFORMED.match(str(exc))
    if match is None:
        return None
    path = match.group("path")
    why = "malformed: " + " ".join(str(exc).split("malformed", 1)[1].strip(" ,-").split())
    try:
        import yaml

        with open(path, encoding="utf-8", errors="replace") as handle:
            yaml.safe_load(handle)
    except yaml.MarkedYAMLError as bad:
        mark = bad.problem_mark
        why = f"not valid YAML: {bad.problem or bad.context} (line {mark.line + 1}, column {mark.column + 1})"
    except Exception as bad:  # noqa: BLE001 - anything else that stops yaml: its own words
        why = f"not readable as YAML ({type(bad).__name__})"
    via = os.environ.get("DASK_CONFIG")
    inside = via and os.path.abspath(path) in (os.path.abspath(via),
                                                os.path.join(os.path.abspath(via), os.path.basename(path)))
    via = f" (DASK_CONFIG={via[:200]})" if inside else ""
    return DaskConfigError(f"Dask's configuration: the file {path[:200]}{via} is {why[:200]}; fix it or move it "
                           "out of Dask's configuration folders")


@contextmanager
def dask_config_errors(what: str) -> Iterator[None]:
    """Run the body (an import of Dask, a cluster's or a client's start); an exception from it is a DaskConfigError
    naming the file Dask cannot read, or the user's settings that differ from Dask's defaults (those whose value
    the error quotes, if any) and the cause. With none (Dask's own defaults), the exception is raised as it was."""
    try:
        yield
    except UserError:
        raise
    except Exception as exc:
        if isinstance(exc, ValueError) and (malformed := _malformed_file(exc)) is not None:
            raise malformed from None
        try:
            settings = user_settings()
        except Exception:  # noqa: BLE001 - the configuration cannot even be read back: the original error
            raise exc from None
        if not settings:
            raise
        cause = _cause(exc)
        quoted = [s for s in settings if str(s[1]) and str(s[1]) in cause]
        named = quoted or settings
        listed = "; ".join(where for _, _, where in named[:_NAMED])
        more = f" and {len(named) - _NAMED} more" if len(named) > _NAMED else ""
        raise DaskConfigError(f"Dask's configuration: {what} failed to start ({cause}) under the setting"
                              f"{'s' if len(named) > 1 else ''} {listed[:400]}{more}; fix or unset "
                              f"{'it' if len(named) == 1 else 'them'}") from None


def check_start_method(key: str, method: object) -> None:
    """DaskConfigError unless `method` (Dask's setting `key`) is a start method of this platform."""
    import multiprocessing

    allowed = multiprocessing.get_all_start_methods()
    if method not in allowed:
        where = next((w for k, _, w in user_settings() if _norm(k) == _norm(key)), f"{key} = {method!r}")
        raise DaskConfigError(f"Dask's configuration: {where[:200]}: {key} is how a nanny starts its worker "
                              f"process; allowed here: {', '.join(allowed)}")


def _duration(text: object) -> bool:
    from dask.utils import parse_timedelta

    try:
        parse_timedelta(text)
    except (ValueError, KeyError, TypeError, AttributeError):
        return False
    return True


def check_durations() -> None:
    """DaskConfigError for a setting the user changed whose default is a duration ('30s') and whose value is not
    one: the cluster's start met it only after waiting out its connect timeout (11 s measured), then failed."""
    defaults = _defaults()
    for key, value, where in user_settings():
        default = defaults.get(_norm(key))
        if isinstance(default, str) and _duration(default) and not _duration(value):
            raise DaskConfigError(f"Dask's configuration: {where[:200]}: {key} is a duration, such as "
                                  f"{default!r} (its default); fix or unset it")
