"""The layout: no import cycle among the project's modules, counting imports inside functions; core
imports nothing from app."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for pkg in ("core", "app") for p in (ROOT / pkg).rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):  # every import, at any depth
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                targets = [base] + [f"{base}.{a.name}" for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in files:  # a name inside a module: the module itself
                    t = t.rpartition(".")[0]
                if t and t != mod and not mod.startswith(t + "."):  # a package's own __init__ is not an edge back
                    graph[mod].add(t)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_counting_imports_inside_functions():
    assert _cycles(_graph()) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_core_imports_nothing_from_app():
    bad = sorted((m, t) for m, ts in _graph().items() if m.startswith("core") for t in ts if t.startswith("app"))
    assert bad == []


def test_importing_core_changes_nothing_and_the_command_line_limits_blas_threads():
    """`import core` (and the whole library) leaves the process's thread settings alone; the command line,
    an entry point, sets one BLAS thread before numpy loads (core.threads)."""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env["PYTHONPATH"] = str(ROOT)
    probe = "import os, sys; {imp}; print(os.environ.get('OPENBLAS_NUM_THREADS'), 'numpy' in sys.modules)"
    lib = subprocess.run([sys.executable, "-c", probe.format(imp="import core, core.periodic.h2, core.flight.simulate")],
                         env=env, capture_output=True, text=True, timeout=120)
    assert lib.stdout.split() == ["None", "True"], lib.stdout + lib.stderr
    cli = subprocess.run([sys.executable, "-c", probe.format(imp="import app.cli")], env=env, capture_output=True,
                         text=True, timeout=120)
    assert cli.stdout.split()[0] == "1", cli.stdout + cli.stderr
    first = subprocess.run([sys.executable, "-c", "import sys; from core.threads import limit_blas_threads; "
                            "print(limit_blas_threads(), 'numpy' in sys.modules)"], env=env, capture_output=True,
                           text=True, timeout=60)
    assert first.stdout.split() == ["True", "False"], first.stdout + first.stderr


CORE_LAYERS = ("periodic", "multirate", "rotorcraft", "flight", "studies", "report")  # lowest first
#: app's floors, lowest first: each imports only the floors below it
APP_FLOORS = ("model", "guard", "view", "runtime", "session", "server", "cli")
#: core's modules outside the layer folders: infrastructure every layer uses (codegen/ is a folder of its own)
CORE_INFRASTRUCTURE = ("errors", "limits", "jit", "cache_dir", "text", "threads", "toml_input", "style", "faces",
                       "api_page")


def _folder(mod: str) -> str:
    """``core.flight.simulate`` -> ``flight``; a top-level module of core -> its own name."""
    return mod.split(".")[1] if mod.count(".") else ""


def _imports_from(lower: set[str], higher: set[str]) -> list[tuple[str, str]]:
    return sorted((m, t) for m, ts in _graph().items() if m.startswith("core.") and _folder(m) in lower
                  for t in ts if t.startswith("core.") and _folder(t) in higher)


def test_every_layer_folder_exists():
    missing = [f"core/{d}" for d in CORE_LAYERS if not (ROOT / "core" / d / "__init__.py").is_file()]
    missing += [f"app/{d}" for d in APP_FLOORS if not (ROOT / "app" / d / "__init__.py").is_file()]
    assert missing == []


def test_the_periodic_layer_imports_no_higher_layer():
    assert _imports_from({"periodic"}, set(CORE_LAYERS[1:]) | {"codegen"}) == []


def test_the_multirate_layer_imports_only_the_periodic_one():
    assert _imports_from({"multirate"}, set(CORE_LAYERS[2:]) | {"codegen"}) == []


def test_studies_and_reports_are_imported_by_nothing_below_them():
    below = {"periodic", "multirate", "rotorcraft", "flight", "codegen", *CORE_INFRASTRUCTURE}
    assert _imports_from(below, {"studies", "report"}) == []
    assert _imports_from({"studies"}, {"report"}) == []


def test_core_infrastructure_imports_no_layer():
    assert _imports_from(set(CORE_INFRASTRUCTURE), {*CORE_LAYERS, "codegen"}) == []


def test_the_rotorcraft_layer_takes_from_flight_only_the_mission():
    """The helicopter and its design family sit below the flight: design_for and DesignConfig.for_mission read a
    Mission (a description of the path, in core.flight.mission), and nothing else of the flight layer."""
    up = _imports_from({"rotorcraft"}, {"flight"})
    assert {t for _, t in up} <= {"core.flight.mission"}, up


def _app_floor(mod: str) -> str:
    return mod.split(".")[1] if mod.count(".") else ""


def test_app_floors_import_only_the_floors_below():
    """app/ one-way like core/: a module of a floor imports no module of its own floor's peers above it,
    counting imports inside functions (the folder cycles of app/ are 0)."""
    rank = {f: i for i, f in enumerate(APP_FLOORS)}
    modules = [m for m in _graph() if m.startswith("app.")]
    assert {_app_floor(m) for m in modules if m.count(".")} <= set(APP_FLOORS), "a folder of app/ outside the floors"
    up = sorted((m, t) for m in modules for t in _graph()[m] if t.startswith("app.") and m.count(".") and t.count(".")
                and rank[_app_floor(t)] > rank[_app_floor(m)])
    assert up == []


def test_the_model_floor_imports_no_viser():
    """The model floor is the GUI-free part: no viser, directly or through another module of app."""
    import subprocess
    import sys

    probe = ("import sys; import app.model.state, app.model.neighbours, app.model.weight_sliders, "
             "app.model.session_file; print('viser' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.stdout.strip() == "False", r.stdout + r.stderr


def test_no_test_file_imports_another_test_file():
    """What tests share lives in tests/support/ (helpers) and the conftest files (fixtures), never in a test
    module another one imports."""
    bad = []
    for path in (ROOT / "tests").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            bad += [(path.relative_to(ROOT).as_posix(), n) for n in names if any(p.startswith("test_") for p in n.split("."))]
    assert bad == []
