"""The package's shape: imports point down the layers of ``docs/design.md``, with no cycle; no function is over 80 lines."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "usvplan"

#: The layers, bottom first. A module may import only modules of layers below its own.
LAYERS: list[set[str]] = [
    {"usvplan", "usvplan.errors", "usvplan.units", "usvplan.geometry", "usvplan.timing", "usvplan.forked"},
    {"usvplan.params", "usvplan.crs"},
    {"usvplan.datum"},
    {"usvplan.chart", "usvplan.grid.spec", "usvplan.grid.components", "usvplan.order.tour"},
    {"usvplan.grid", "usvplan.grid.line", "usvplan.grid.dilate", "usvplan.binarize", "usvplan.order.lkh"},
    {"usvplan.grid.follow", "usvplan.sensor", "usvplan.sailed", "usvplan.order"},
    {"usvplan.grid.paths"},
    # Readers and format writers: below the world model, taking plain values.
    {"usvplan.io", "usvplan.io.vector", "usvplan.io.atomic", "usvplan.io.geojson", "usvplan.io.gpx"},
    {"usvplan.io.raster", "usvplan.io.enc", "usvplan.io.builtin", "usvplan.io.exports"},
    {"usvplan.io.charts", "usvplan.io.autopilot", "usvplan.io.rtz", "usvplan.io.kml", "usvplan.io.nmea"},
    {"usvplan.io.plan_exports"},
    {"usvplan.world"},
    {"usvplan.io.inputs", "usvplan.io.gridfile", "usvplan.coverage", "usvplan.metrics", "usvplan.sweep.base", "usvplan.avoid.base"},
    {"usvplan.sweep.frame"},
    {"usvplan.sweep.cells"},
    {"usvplan.fill", "usvplan.sweep.parallel", "usvplan.smooth", "usvplan.avoid.decision", "usvplan.avoid.forward", "usvplan.avoid.bug2",
     "usvplan.avoid.apf"},
    {"usvplan.sweep.through"},
    {"usvplan.sweep.layout", "usvplan.avoid.multimode", "usvplan.avoid.rrt"},
    {"usvplan.sweep"},
    {"usvplan.avoid"},
    {"usvplan.sim"},
    {"usvplan.mission"},
    {"usvplan.pipeline", "usvplan.report", "usvplan.scenarios"},
    {"usvplan.compare", "usvplan.fleet", "usvplan.join"},
    # Writers of typed results.
    {"usvplan.io.mapplot", "usvplan.io.report_md"},
    {"usvplan.io.compare_files"},
    {"usvplan.io.plan_files", "usvplan.io.tasks", "usvplan.io.batch"},
    {"usvplan.io.fleet_plan"},
    {"usvplan.io.fleet_files"},
    {"usvplan.io.tiles"},
    {"usvplan.cli.app", "usvplan.cli.messages", "usvplan.cli.options"},
    {"usvplan.cli.fleet"},
    {"usvplan.cli.chart", "usvplan.cli.plan"},
    {"usvplan.cli.compare", "usvplan.cli.batch"},
    {"usvplan.cli"},
    {"usvplan.__main__"},
]

MAX_FUNCTION_LINES = 80


def _modules() -> dict[str, ast.Module]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = ast.parse(path.read_text(), filename=str(path))
    return out


def _imports(name: str, tree: ast.Module, known: set[str]) -> set[str]:
    """The package's modules ``name`` imports, anywhere in it.

    ``from a import b`` counts the module ``a.b`` when ``b`` is one, and ``a``
    itself when any name imported is not a module of it.
    """
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("usvplan"):
            subs = {f"{node.module}.{a.name}" for a in node.names if f"{node.module}.{a.name}" in known}
            out |= subs
            if len(subs) < len(node.names):
                out.add(node.module)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("usvplan")}
    return out - {name}


def test_every_module_has_a_layer() -> None:
    placed = set().union(*LAYERS)
    assert sorted(set(_modules()) - placed) == []
    assert sorted(placed - set(_modules())) == []


def test_imports_point_down_the_layers() -> None:
    modules = _modules()
    rank = {m: i for i, layer in enumerate(LAYERS) for m in layer}
    upward = [
        f"{name} (layer {rank[name]}) imports {dep} (layer {rank[dep]})"
        for name, tree in modules.items()
        for dep in sorted(_imports(name, tree, set(modules)))
        if dep in rank and rank[dep] >= rank[name]
    ]
    assert upward == []


def test_the_checker_sees_an_upward_import() -> None:
    # The check itself can fail: an import from a layer above is reported.
    tree = ast.parse("from usvplan.pipeline import plan_mission\n")
    assert _imports("usvplan.world", tree, {"usvplan.pipeline"}) == {"usvplan.pipeline"}


@pytest.mark.parametrize("limit", [MAX_FUNCTION_LINES])
def test_no_function_is_longer_than_a_screen(limit: int) -> None:
    long = [
        f"{name}.{node.name}: {node.end_lineno - node.lineno + 1} lines"
        for name, tree in _modules().items()
        for node in ast.walk(tree)
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno is not None
        and node.end_lineno - node.lineno + 1 > limit
    ]
    assert long == []


#: Names whose call touches files or the terminal: only ``usvplan.io`` and ``usvplan.cli`` may call them.
IO_CALLS = {"print", "open", "input"}


def _io_calls(tree: ast.AST) -> set[str]:
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in IO_CALLS:
            found.add(node.func.id)
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "sys" \
                and node.attr in {"stdout", "stderr", "stdin"}:
            found.add(f"sys.{node.attr}")
    return found


def test_only_io_and_cli_touch_files_or_the_terminal() -> None:
    offenders = {
        name: sorted(calls)
        for name, tree in _modules().items()
        if not name.startswith(("usvplan.io", "usvplan.cli"))
        and (calls := _io_calls(tree))
    }
    assert offenders == {}


def test_the_io_checker_sees_a_print() -> None:
    assert _io_calls(ast.parse("import sys\nprint(1)\nsys.stderr.write('x')\n")) == {"print", "sys.stderr"}
