"""A module of the tree as it was at a git revision, imported beside today's: a baseline."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
from pathlib import Path
from types import ModuleType


def load_revision(rev: str, path: str) -> ModuleType:
    """The module at ``path`` (relative to the repository) as it was at ``rev``."""
    source = subprocess.run(
        ["git", "show", f"{rev}:{path}"], capture_output=True, text=True, check=True
    ).stdout
    name = Path(path).stem + "_baseline"
    copy = Path(tempfile.mkdtemp()) / f"{name}.py"
    copy.write_text(source)
    spec = importlib.util.spec_from_file_location(name, copy)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # a dataclass of the module looks its module up there
    spec.loader.exec_module(module)
    return module
