"""The viewer package's shape (viewer/__init__.py): a small public face, one-way layers.

Read from the source, not imported: every import of every module, wherever in
the module it sits.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

VIEWER = Path(__file__).resolve().parents[2] / "viewer"

LAYERS = {
    "geometry": set(),
    "plots": {"geometry"},
    "text": set(),
    "session": set(),
    "panels": {"geometry", "plots", "text", "session"},
    "views": {"geometry", "plots", "text", "session", "panels"},
    "sortie": {"geometry", "plots", "text", "session", "panels", "views"},
    "site": {"geometry", "plots", "text", "session", "panels", "views"},
}
"""What each sub-package may import of the others: pure geometry and words at the
bottom, the GUI folders above them, the scene views, then the sortie's folder, tab and
scene and the real site's (DEM and obstacles) folder and scene on top; viewer.app
composes all."""


def _modules() -> dict[str, Path]:
    """Every module of the viewer by dotted name."""
    names = {}
    for path in sorted(VIEWER.rglob("*.py")):
        parts = path.relative_to(VIEWER.parent).with_suffix("").parts
        names[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return names


def _imports(path: Path) -> set[str]:
    """The modules ``path`` imports, absolute, at any depth of its body."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return found


def _room(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in LAYERS) else None


def test_every_sub_package_imports_only_the_layers_below_it():
    modules = _modules()
    for name, path in modules.items():
        room = _room(name)
        if room is None:
            continue
        for target in _imports(path):
            if target.startswith("viewer.") and target in modules:
                other = _room(target)
                assert other is not None, f"{name} imports {target}, above every sub-package"
                assert other == room or other in LAYERS[room], f"{name} imports {target}"


def test_no_module_imports_the_service_or_the_planner():
    for name, path in _modules().items():
        for target in _imports(path):
            assert target.split(".")[0] not in ("server", "planner"), f"{name} imports {target}"


def test_the_modules_import_no_loop():
    modules = _modules()
    graph = {
        name: {t for t in _imports(path) if t in modules and t != name and t != "viewer"}
        for name, path in modules.items()
    }
    done: set[str] = set()

    def visit(name: str, path: tuple[str, ...]) -> None:
        assert name not in path, "import loop: " + " -> ".join((*path, name))
        if name not in done:
            for target in graph[name]:
                visit(target, (*path, name))
            done.add(name)

    for name in graph:
        visit(name, ())


@pytest.mark.parametrize("room", sorted(LAYERS))
def test_each_sub_package_is_small_and_says_what_it_holds(room):
    init = VIEWER / room / "__init__.py"
    doc = ast.get_docstring(ast.parse(init.read_text()))
    assert doc and "\n" not in doc, f"viewer/{room}/__init__.py: a one-line docstring"
    assert len(list((VIEWER / room).glob("[!_]*.py"))) <= 12


def test_no_function_is_longer_than_80_lines():
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                assert lines <= 80, f"{name}.{node.name} has {lines} lines"


def test_importing_viewer_loads_none_of_its_parts_until_run_or_the_app_is_used():
    code = (
        "import sys, viewer\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('viewer', 'viser')))\n"
        "from viewer import ViewerApp, run\n"
        "import viewer.app\n"
        "print(run is viewer.app.run and ViewerApp is viewer.app.ViewerApp, viewer.__all__)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == ["['viewer']", "True ['ViewerApp', 'run']"]


def test_anything_else_is_not_an_attribute_of_viewer():
    import viewer

    with pytest.raises(AttributeError, match="no attribute 'controls'"):
        viewer.controls  # noqa: B018
