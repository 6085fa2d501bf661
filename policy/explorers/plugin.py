"""Plugin explorers: a user's own policy named ``package.module:attr`` or ``path/file.py:attr``.

``attr`` is a class or factory, called with no arguments, that returns an object with
``reset(rng)`` and ``act(view) -> int`` (docs/PLUGINS.md). Loading runs the user's code by
design; checkpoints stay weights-only. Load failures raise ``PluginLoadError`` (one line, the
caller names the option or field); a failure while the plugin acts raises ``PluginRunError``.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import operator
import sys
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from trailblaze.policy.explorers.base import AgentView, Explorer
from trailblaze.policy.mapping.actions import N_ACTIONS

FORMS = "'package.module:attr' or 'path/to/file.py:attr'"
"""The two plugin forms, as error messages name them."""


class PluginLoadError(ValueError):
    """A plugin spec that cannot be loaded; ``str(err)`` is one line naming the spec."""


class PluginRunError(RuntimeError):
    """A plugin that raised or returned something that is not a move; ``str(err)`` is one line
    naming the spec, ``detail`` the plugin's traceback (kept when pickled to a parent)."""

    def __init__(self, message: str, detail: str = "") -> None:
        super().__init__(message)
        self.detail = detail


def is_plugin_spec(name: str) -> bool:
    """True for ``X:attr`` with a non-empty X and ``attr`` a Python identifier."""
    target, sep, attr = str(name).rpartition(":")
    return bool(sep and target.strip()) and attr.isidentifier()


def _split(spec: str) -> tuple[str, str, bool]:
    """(module or file, attr, is a file) of a plugin spec."""
    target, _, attr = spec.rpartition(":")
    is_file = target.endswith(".py") or "/" in target or "\\" in target
    return target, attr, is_file


def resolve_spec(spec: str, base: Path | None = None) -> str:
    """The spec with a relative file path made absolute: against ``base`` (a scenario file's
    folder) when that file exists there, else against the current folder. Modules are kept."""
    target, attr, is_file = _split(spec)
    if not is_file:
        return spec
    p = Path(target).expanduser()
    if not p.is_absolute():
        p = base / p if base is not None and (base / p).is_file() else Path.cwd() / p
    return f"{p.resolve()}:{attr}"


def _first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__


def _import_module(spec: str, module: str) -> Any:
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as err:
        if err.name and (module == err.name or module.startswith(err.name + ".")):
            raise PluginLoadError(
                f"plugin {spec!r}: no module named {err.name!r} (install it, or put its folder "
                f"on PYTHONPATH; or name a file: {FORMS})") from None
        raise PluginLoadError(f"plugin {spec!r}: importing {module!r} failed: "
                              f"{_first_line(err)}") from None
    except Exception as err:
        raise PluginLoadError(f"plugin {spec!r}: importing {module!r} raised "
                              f"{_first_line(err)}") from None


def _load_file(spec: str, path: Path) -> Any:
    if not path.is_file():
        raise PluginLoadError(f"plugin {spec!r}: no such file {str(path)!r}")
    # One module per file and content (the same file loads once per process; an edited one
    # loads anew), under a name no user module can clash with.
    name = "trailblaze_plugin_" + hashlib.sha1(str(path).encode() + b"\0" + path.read_bytes()
                                               ).hexdigest()[:12]
    if name in sys.modules:
        return sys.modules[name]
    mod_spec = importlib.util.spec_from_file_location(name, path)
    if mod_spec is None or mod_spec.loader is None:
        raise PluginLoadError(f"plugin {spec!r}: {str(path)!r} is not a Python file (*.py)")
    module = importlib.util.module_from_spec(mod_spec)
    sys.modules[name] = module  # before exec: dataclasses and pickling look it up
    try:
        mod_spec.loader.exec_module(module)
    except Exception as err:
        del sys.modules[name]
        raise PluginLoadError(f"plugin {spec!r}: running {path.name} raised "
                              f"{_first_line(err)}") from None
    return module


def load_plugin(spec: str) -> PluginExplorer:
    """The plugin of ``spec`` (a relative file path is taken from the current folder; see
    ``resolve_spec``), checked and wrapped; raises ``PluginLoadError``."""
    if not is_plugin_spec(spec):
        raise PluginLoadError(f"{spec!r} is not a plugin spec; expected {FORMS}")
    target, attr, is_file = _split(spec)
    module = _load_file(spec, Path(target).expanduser().resolve()) if is_file else (
        _import_module(spec, target))
    if not hasattr(module, attr):
        where = Path(target).name if is_file else target
        raise PluginLoadError(f"plugin {spec!r}: {where!r} has no attribute {attr!r}")
    obj = getattr(module, attr)
    if not callable(obj):
        raise PluginLoadError(f"plugin {spec!r}: {attr!r} is not callable (of type "
                              f"{type(obj).__name__}); name a class or a factory, called with "
                              "no arguments")
    try:
        impl = obj()
    except Exception as err:
        raise PluginLoadError(f"plugin {spec!r}: calling {attr}() raised "
                              f"{_first_line(err)}") from None
    missing = [m for m in ("reset", "act") if not callable(getattr(impl, m, None))]
    if missing:
        raise PluginLoadError(
            f"plugin {spec!r}: {attr}() returned a {type(impl).__name__} without "
            f"{' and '.join(f'a callable {m}' for m in missing)}; an explorer needs "
            "reset(rng) and act(view) -> int")
    return PluginExplorer(spec, impl)


def check_move(value: Any, spec: str, step: int) -> int:
    """``value`` as a move index: an integer (int or numpy integer, not bool) in 0..8."""
    ok = not isinstance(value, bool | np.bool_)
    if ok:
        try:
            a = operator.index(value)
        except TypeError:
            ok = False
        else:
            ok = 0 <= a < N_ACTIONS
    if not ok:
        shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
        raise PluginRunError(f"explorer {spec!r}: act returned {shown} ({type(value).__name__})"
                             f" at decision {step}, not a move index (an int in 0..8; "
                             "docs/PLUGINS.md)")
    return a


class PluginExplorer(Explorer):
    """A user's explorer behind the harness's interface: ``name`` is the spec; every move is
    checked (``check_move``) and every exception of the plugin becomes ``PluginRunError``."""

    def __init__(self, spec: str, impl: Any) -> None:
        self.name = spec
        self.impl = impl

    def reset(self, rng: np.random.Generator) -> None:
        try:
            self.impl.reset(rng)
        except Exception as err:
            raise PluginRunError(f"explorer {self.name!r}: reset raised {_first_line(err)}",
                                 traceback.format_exc()) from err

    def act(self, view: AgentView) -> int:
        try:
            value = self.impl.act(view)
        except Exception as err:
            raise PluginRunError(f"explorer {self.name!r}: act raised {_first_line(err)} at "
                                 f"decision {view.step}", traceback.format_exc()) from err
        return check_move(value, self.name, view.step)
