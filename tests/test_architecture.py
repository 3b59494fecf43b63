"""The layout's rules, kept by walking the import graph of every module (docs/architecture.md).

Every ``.py`` file under ``wing_env/``, ``agents/`` and ``scripts/`` is parsed with :mod:`ast`:
nothing is imported or run. Every import statement counts, at module level or inside a function
(a lazy import is still a dependency): ``from wing_env.aero import indicial`` is an arrow to
``wing_env.aero.indicial``, a name defined in a package's ``__init__`` an arrow to the package.
Names given as strings (the registry's lazy ``module:attribute`` factories) are not imports.

Rules (one test each, docs/architecture.md lists them):

1. The library rooms (:data:`LIBRARY_ROOMS`) never import ``agents``; of ``wing_env`` only its
   command line ``wing_env/cli`` does.
2. ``wing_env/model`` never imports ``wing_env.pipeline`` or ``wing_env.envs`` (the env's
   plant lives in ``wing_env/envs/plant.py``).
3. The rooms of ``agents`` (:data:`AGENTS_RULES`): the registry imports nothing of ``agents``
   above ``base``/``seeds``; ``agents/control`` and ``agents/learned`` never import the
   evaluator, the benchmark, tuning or ablation; ``control`` never imports ``learned``; the
   low rooms (``base``, ``seeds``, ``stats``, ``executor``) import nothing of ``agents``.
4. No import circle anywhere.
5. No function over :data:`MAX_FUNCTION_LINES` lines outside :data:`PHYSICS_KERNELS` (and,
   until the library side of issue 19 has split them, :data:`NOT_YET_SPLIT`).
6. One of each: one episode loop (:func:`agents.evaluate.run_episode`), one JSON file reader
   (:func:`wing_env.report.io.read_json`), one exported-policy test
   (:func:`agents.learned.exported.is_exported_policy`), one table of per-algorithm facts
   (:data:`agents.registry.ALGO_SPECS`).
"""

from __future__ import annotations

import ast
import sys
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("wing_env", "agents", "scripts")

#: The layers, top to bottom (docs/architecture.md draws them): a module imports only modules of
#: its own layer or below. A module belongs to the layer of its longest matching prefix; the
#: packages ``wing_env`` and ``agents`` themselves match only exactly.
LAYERS = (
    ("scripts",),
    ("wing_env.cli",),
    ("agents.benchmark",),
    ("agents.ablation",),
    ("agents.tune",),
    ("agents.evaluate",),
    ("agents.control", "agents.learned"),
    ("agents.registry", "agents.envs", "agents.seeds", "agents.base", "agents.stats", "agents")
    + ("agents.executor",),
    ("wing_env.envs",),
    ("wing_env.report.reproduce", "wing_env.report.tables", "wing_env.report.envelope"),
    ("wing_env",),
    ("wing_env.pipeline",),
    ("wing_env.model",),
    ("wing_env.aero",),
    ("wing_env.structure",),
    ("wing_env.config", "wing_env.resources"),
    ("wing_env.config_core", "wing_env.threads", "wing_env.flight", "wing_env.report"),
)
_EXACT = ("wing_env", "agents")

#: The rooms of wing_env that never import agents (rule 1).
LIBRARY_ROOMS = ("structure", "aero", "model", "pipeline", "report", "envs", "flight", "config")

#: Rule 3: (importing package or module, "only" or "never", modules of agents). "only": within
#: agents it imports nothing but these; "never": it imports none of these.
AGENTS_RULES = [
    pytest.param(
        "agents.registry", "only", ("agents.base", "agents.seeds"), id="registry-is-dispatch"
    ),
    *(
        pytest.param(
            room,
            "never",
            ("agents.evaluate", "agents.benchmark", "agents.tune", "agents.ablation"),
            id=f"{room.split('.')[1]}-never-imports-the-evaluator",
        )
        for room in ("agents.control", "agents.learned")
    ),
    pytest.param("agents.control", "never", ("agents.learned",), id="control-reads-the-env"),
    *(
        pytest.param(low, "never", ("agents",), id=f"{low.split('.')[1]}-is-low")
        for low in ("agents.base", "agents.seeds", "agents.stats", "agents.executor")
    ),
]

#: Lines of a function's code (from its first statement after the docstring to its end,
#: nested functions, comments and blank lines included) above which it is split into steps.
MAX_FUNCTION_LINES = 80

#: The functions allowed to be longer for good: physics kernels that follow a paper's
#: equations term by term, where one function per equation block reads against the paper
#: better than pieces. Qualified name -> the reason.
PHYSICS_KERNELS = {
    "wing_env.model.statespace.continuous_plant": (
        "Qin & Librescu Eqs. (27)-(28) block by block (docs/physics.md): structural modes, "
        "lag states per distinct pole, gust and blast inputs, named outputs"
    ),
    "wing_env.structure.beam.beam_model": (
        "the Extended Galerkin stiffness and mass matrices of Eqs. (19)-(26), one integral per "
        "coupling term, and the eigenproblem"
    ),
}

#: Functions of the library still over the bound when this rule came in: the library side of
#: issue 19 splits them into named steps (or argues them into PHYSICS_KERNELS) and drops each
#: entry as it lands (all split now). agents/ has none.
NOT_YET_SPLIT: dict[str, str] = {}

#: The learning algorithms' names (rule 6: compared against only in the registry).
ALGORITHM_NAMES = ("ppo", "sac", "td3", "ppo+lqg")

#: Rule 6, the JSON reader: the modules allowed to parse file contents with json, and why.
JSON_PARSERS = {
    "wing_env.report.io": "the one home of the safe readers (read_json, the output manifest)",
    "agents.learned.sb3_files": (
        "the 'data' member of a model.zip, parsed inside the checked, size-bounded zip reader "
        "(SB3's own format; read_json reads files)"
    ),
}


# --------------------------------------------------------------------------------------------
# The import graph
# --------------------------------------------------------------------------------------------


@cache
def modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module under PACKAGES."""
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


@cache
def tree(name: str) -> ast.Module:
    return ast.parse(modules()[name].read_text(encoding="utf-8"), filename=str(modules()[name]))


def _resolve(name: str) -> str | None:
    """The module of ours that ``name`` (a module or a name in one) lives in, or None."""
    mods = modules()
    while name and name not in mods:
        name = name.rpartition(".")[0]
    return name or None


def _imported(name: str, node: ast.Import | ast.ImportFrom) -> set[str]:
    mods = modules()
    found = set()
    if isinstance(node, ast.Import):
        for alias in node.names:
            found.add(_resolve(alias.name))
    else:
        if node.level:  # relative: from the package of this module
            is_package = mods[name].name == "__init__.py"
            base = name.split(".") if is_package else name.split(".")[:-1]
            base = base[: len(base) - (node.level - 1)]
            source = ".".join(base + ([node.module] if node.module else []))
        else:
            source = node.module or ""
        for alias in node.names:
            full = f"{source}.{alias.name}"
            found.add(full if full in mods else _resolve(source))
    found.discard(None)
    found.discard(name)
    return found


@cache
def imports() -> dict[str, frozenset[str]]:
    """Module -> the modules of ours it imports (anywhere in the file)."""
    graph = {}
    for name in modules():
        targets: set[str] = set()
        for node in ast.walk(tree(name)):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                targets |= _imported(name, node)
        graph[name] = frozenset(targets)
    return graph


def _in(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def _arrows(source: str, target: str) -> list[str]:
    """``a -> b`` for every import of a module in ``target`` by one in ``source``."""
    return sorted(
        f"{m} -> {t}"
        for m, targets in imports().items()
        if _in(m, source)
        for t in targets
        if _in(t, target)
    )


def _cycles(graph: dict[str, frozenset[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(graph)))
    try:
        for v in sorted(graph):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return found


def _functions(name: str):
    """(qualified name, node) of every function of a module, methods and nested ones too."""

    def walk(node: ast.AST, prefix: str):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                yield f"{prefix}{child.name}", child
                yield from walk(child, f"{prefix}{child.name}.")
            elif isinstance(child, ast.ClassDef):
                yield from walk(child, f"{prefix}{child.name}.")

    yield from walk(tree(name), f"{name}.")


def _owner(name: str, node: ast.AST) -> str:
    """The qualified name of the innermost function holding ``node`` (else the module)."""
    best, size = name, None
    for qual, fn in _functions(name):
        if fn.lineno <= node.lineno <= fn.end_lineno:
            n = fn.end_lineno - fn.lineno
            if size is None or n < size:
                best, size = qual, n
    return best


def _calls(attribute: str):
    """(module, call node) of every call ``<something>.<attribute>(...)`` in our code."""
    for name in modules():
        for node in ast.walk(tree(name)):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == attribute
            ):
                yield name, node


# --------------------------------------------------------------------------------------------
# The walker itself
# --------------------------------------------------------------------------------------------


def test_the_walker_sees_the_modules_and_their_imports():
    mods = modules()
    assert len(mods) > 60
    for name in ("wing_env", "wing_env.pipeline", "wing_env.cli.app", "agents.registry"):
        assert name in mods
    graph = imports()
    assert "wing_env.aero.strip" in graph["wing_env.pipeline"]  # module level
    assert "agents.learned.exported" in graph["agents.learned.load"]
    assert "agents.learned.policy" in graph["agents.learned.load"]  # lazy, inside a function
    assert any(_in(t, "agents") for t in graph["wing_env.cli.agent_commands"])  # lazy
    assert "scripts" in {m.split(".")[0] for m in mods}


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": frozenset({"b"}), "b": frozenset({"c"}), "c": frozenset({"a"}), "d": frozenset()}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert _cycles({"a": frozenset({"b"}), "b": frozenset()}) == []


def test_the_length_counter_skips_the_docstring():
    lengths = {q: fn for q, fn in _functions("agents.registry")}
    fn = lengths["agents.registry.get"]
    assert _length(fn) == fn.end_lineno - fn.body[1].lineno + 1 < fn.end_lineno - fn.lineno


# --------------------------------------------------------------------------------------------
# Rules 1-4: the layers, the rooms of agents, no circles
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("room", LIBRARY_ROOMS)
def test_the_library_never_imports_agents(room):
    assert _arrows(f"wing_env.{room}", "agents") == []


def test_only_the_command_line_of_wing_env_imports_agents():
    """Every room of wing_env but cli, the ones not named in LIBRARY_ROOMS too."""
    rooms = {m.split(".")[1] for m in modules() if m.startswith("wing_env.")} - {"cli"}
    assert set(LIBRARY_ROOMS) <= rooms
    assert [a for r in sorted(rooms) for a in _arrows(f"wing_env.{r}", "agents")] == []
    assert [t for t in imports()["wing_env"] if _in(t, "agents")] == []


def test_model_never_imports_pipeline_or_envs():
    assert _arrows("wing_env.model", "wing_env.pipeline") == []
    assert _arrows("wing_env.model", "wing_env.envs") == []


@pytest.mark.parametrize(("source", "kind", "targets"), AGENTS_RULES)
def test_the_rooms_of_agents(source, kind, targets):
    importers = [m for m in modules() if _in(m, source)]
    assert importers, f"no module {source} (adjust AGENTS_RULES to the agents/ layout)"
    bad = []
    for m in importers:
        for t in sorted(imports()[m]):
            if not _in(t, "agents") or _in(t, source):
                continue
            listed = any(_in(t, x) for x in targets)
            if listed != (kind == "only"):
                bad.append(f"{m} -> {t}")
    assert bad == []


def layer(module: str) -> int | None:
    """The index in LAYERS of a module's layer (its longest matching prefix), or None."""
    best, depth = None, -1
    for i, prefixes in enumerate(LAYERS):
        for p in prefixes:
            hit = module == p if p in _EXACT else _in(module, p)
            if hit and p.count(".") > depth:
                best, depth = i, p.count(".")
    return best


def test_every_module_has_a_layer():
    assert [m for m in modules() if layer(m) is None] == []
    assert layer("wing_env.report.envelope") < layer("wing_env.pipeline") < layer("wing_env.flight")
    assert layer("wing_env") != layer("wing_env.config_core")


def test_imports_point_down_the_layers():
    up = [
        f"{m} -> {t}"
        for m, targets in sorted(imports().items())
        for t in sorted(targets)
        if layer(t) < layer(m)
    ]
    assert up == [], "an import up the layers of docs/architecture.md"


def test_no_import_circle():
    assert _cycles(imports()) == []


# --------------------------------------------------------------------------------------------
# Rule 5: no long functions
# --------------------------------------------------------------------------------------------


def _length(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    body = fn.body
    first = body[0]
    is_doc = isinstance(first, ast.Expr) and isinstance(getattr(first, "value", None), ast.Constant)
    if is_doc and isinstance(first.value.value, str) and len(body) > 1:
        first = body[1]
    return fn.end_lineno - first.lineno + 1


@cache
def _long_functions() -> dict[str, int]:
    return {
        qual: _length(fn)
        for name in modules()
        for qual, fn in _functions(name)
        if _length(fn) > MAX_FUNCTION_LINES
    }


@pytest.mark.parametrize("package", PACKAGES)
def test_no_function_over_the_limit(package):
    allowed = PHYSICS_KERNELS.keys() | NOT_YET_SPLIT.keys()
    long = {q: n for q, n in _long_functions().items() if _in(q, package) and q not in allowed}
    assert long == {}, f"split into named steps (at most {MAX_FUNCTION_LINES} lines): {long}"


def test_the_allow_lists_are_current():
    """Every entry exists and still needs its exception: drop it once the function is split."""
    stale = sorted((PHYSICS_KERNELS.keys() | NOT_YET_SPLIT.keys()) - _long_functions().keys())
    assert stale == [], f"now at most {MAX_FUNCTION_LINES} lines, drop from the allow-list"
    assert not PHYSICS_KERNELS.keys() & NOT_YET_SPLIT.keys()
    assert all(reason for reason in {**PHYSICS_KERNELS, **NOT_YET_SPLIT}.values())
    assert not [q for q in NOT_YET_SPLIT if _in(q, "agents")], "agents/ has no exceptions"


# --------------------------------------------------------------------------------------------
# Rule 6: one of each
# --------------------------------------------------------------------------------------------


def test_one_episode_loop():
    """A function that both steps an env and asks a controller to act: only run_episode."""
    steps = {_owner(name, node) for name, node in _calls("step")}
    acts = {_owner(name, node) for name, node in _calls("act")}
    assert steps & acts == {"agents.evaluate.run_episode"}


def _reads_a_file(node: ast.AST) -> bool:
    """An expression that reads file contents (``.read_text()``, ``.read()``, ``open(...)``)."""
    for sub in ast.walk(node):
        if isinstance(sub, ast.Call):
            f = sub.func
            if isinstance(f, ast.Attribute) and f.attr in ("read_text", "read_bytes", "read"):
                return True
            if isinstance(f, ast.Name) and f.id == "open":
                return True
    return False


def test_one_json_reader():
    """json.load and json.loads of file contents: only in the modules of JSON_PARSERS."""
    parsers = set()
    for attr in ("load", "loads"):
        for name, node in _calls(attr):
            f = node.func
            if not (isinstance(f.value, ast.Name) and f.value.id == "json"):
                continue
            if attr == "load" or any(_reads_a_file(a) for a in node.args):
                parsers.add(name)
    # a subset: the safe readers parse bytes they read once (read_input_bytes), not a read call
    assert parsers <= set(JSON_PARSERS), "read JSON files with wing_env.report.io.read_json"


def test_one_exported_policy_test():
    """Only agents.learned.exported asks whether a folder holds ``policy.json``."""
    asks = set()
    for name in modules():
        for node in ast.walk(tree(name)):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            probe = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if probe not in ("exists", "lexists", "is_file", "isfile"):
                continue
            if any(
                isinstance(c, ast.Constant) and c.value == "policy.json" for c in ast.walk(node)
            ):
                asks.add(_owner(name, node))
    assert asks == {"agents.learned.exported.is_exported_policy"}


def test_per_algorithm_facts_are_in_the_registry():
    """No module but the registry branches on an algorithm's name (``algo == "td3"``)."""
    branches = set()
    for name in modules():
        for node in ast.walk(tree(name)):
            if isinstance(node, ast.Compare) and any(
                isinstance(c, ast.Constant) and c.value in ALGORITHM_NAMES
                for c in [node.left, *node.comparators]
            ):
                branches.add(_owner(name, node))
    assert {b for b in branches if not _in(b, "agents.registry")} == set()


# --------------------------------------------------------------------------------------------
# Names imported from the project exist (a moved name breaks a script or a lazy import)
# --------------------------------------------------------------------------------------------


def test_every_name_imported_from_the_project_exists():
    """``from <our module> import name`` names a module or an attribute that is there.

    Scripts and function-level imports run only when called; a name moved by a refactor would
    otherwise surface in a slow test or at a user's command line.
    """
    import importlib

    missing = []
    for name in modules():
        for node in ast.walk(tree(name)):
            if not isinstance(node, ast.ImportFrom) or node.level or not node.module:
                continue
            if node.module.split(".")[0] not in ("wing_env", "agents"):
                continue
            target = importlib.import_module(node.module)
            for alias in node.names:
                if alias.name == "*" or hasattr(target, alias.name):
                    continue
                try:
                    importlib.import_module(f"{node.module}.{alias.name}")
                except ModuleNotFoundError:
                    missing.append(f"{name}:{node.lineno}: {node.module}.{alias.name}")
    assert not missing, missing
