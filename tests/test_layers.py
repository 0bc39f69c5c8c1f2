"""The house's shape, read from the code's own imports (every ``import`` statement, at module level or inside a
function; not those under ``if TYPE_CHECKING:``, which only annotations see): the library never imports a command, no command imports another (``experiments/cli.py`` and
``experiments/options.py`` are the commands' shared parsing support, not commands), no two library modules
import each other round a cycle, and no library module is longer than 400 lines.

    python -m pytest tests/test_layers.py      # the import graph is ``import_graph()`` below
    python tests/test_layers.py [ROOT]          # the same measures of any checkout, as a markdown summary
                                                # (docs/design/layout.md: before and after the restructuring)
"""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SUPPORT = {"experiments.cli", "experiments.options", "experiments.stopping", "experiments.progress_bar"}   # the commands' shared parts
MAX_LINES = 400


def _modules(root: Path = ROOT) -> dict[str, Path]:
    out = {}
    for base in ("lppa_jax", "experiments"):
        for path in (root / base).rglob("*.py"):
            if "__pycache__" in path.parts:
                continue
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _runtime_nodes(tree):
    """Every node, leaving out ``if TYPE_CHECKING:`` blocks (annotations only: never imported at run time)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            test = getattr(child, "test", None) if isinstance(child, ast.If) else None
            if test is not None and "TYPE_CHECKING" in ast.unparse(test):
                todo.extend(child.orelse)
                continue
            todo.append(child)


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """module → the project modules it imports (``from a import b`` is an arrow to ``a.b`` when that is a
    module, else to ``a``)."""
    modules = _modules(root)
    graph = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        arrows = set()
        for node in _runtime_nodes(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                arrows |= {a.name for a in node.names if a.name in modules}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                    base = ".".join(up + ([base] if base else []))
                for alias in node.names:
                    full = f"{base}.{alias.name}"
                    arrows |= {full} if full in modules else {base} if base in modules else set()
        arrows.discard(name)
        graph[name] = arrows
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_library_never_imports_a_command():
    graph = import_graph()
    up = [(a, b) for a, arrows in graph.items() if a.startswith("lppa_jax") for b in arrows
          if b.startswith("experiments")]
    assert up == []


def test_no_command_imports_another_command():
    graph = import_graph()
    across = [(a, b) for a, arrows in graph.items() if a.startswith("experiments.") for b in arrows
              if b.startswith("experiments.") and b not in SUPPORT]
    assert across == []
    assert not any(b.startswith("experiments.") and b not in SUPPORT for s in SUPPORT for b in graph[s])


def test_no_import_cycle_in_the_library():
    graph = import_graph()
    library = {a: {b for b in arrows if b.startswith("lppa_jax")} for a, arrows in graph.items()
               if a.startswith("lppa_jax")}
    assert _cycles(library) == []


def test_no_library_module_over_400_lines():
    long = {name: n for name, path in _modules().items() if name.startswith("lppa_jax")
            and (n := len(path.read_text().splitlines())) > MAX_LINES}
    assert long == {}


def test_the_graph_reader_sees_what_it_should():
    """The instrument itself: it finds known arrows (so an empty list above means something)."""
    graph = import_graph()
    assert "experiments.options" in graph["experiments.sweep"]
    assert "lppa_jax.driver.build" in graph["experiments.sweep"]
    assert "lppa_jax.driver.config" in graph["lppa_jax.driver.codec"]
    assert "lppa_jax.learner.models" in graph["lppa_jax.learner.state"]
    assert "lppa_jax.learner.state" not in graph["lppa_jax.learner.models"]    # it reads a state's attributes only
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [["a", "b"]]


def test_the_world_and_the_worlds_never_import_the_driver():
    """The worlds sit below the driver (its protocols are in ``lppa_jax.protocols``): nothing under
    ``lppa_jax.worlds`` (the robot, the toy and the control worlds) imports ``lppa_jax.driver``."""
    graph = import_graph()
    worlds = [a for a in graph if a.startswith("lppa_jax.worlds")]
    assert len(worlds) > 5
    assert [(a, b) for a in worlds for b in graph[a] if b.startswith("lppa_jax.driver")] == []


def _layer(module: str, path: Path, root: Path) -> str:
    """A module's layer: ``experiments``, a subpackage of the library, or its top-level modules."""
    parts = path.relative_to(root).parts
    if parts[0] == "experiments":
        return "experiments"
    return f"lppa_jax.{parts[1]}" if len(parts) > 2 else "lppa_jax (top)"


def summary(root: Path = ROOT) -> str:
    """The measures of this file's tests, for the checkout at ``root``, as markdown."""
    graph, modules = import_graph(root), _modules(root)
    library = {a: {b for b in arrows if b.startswith("lppa_jax")} for a, arrows in graph.items() if a.startswith("lppa_jax")}
    up = sorted((a, b) for a, arrows in graph.items() if a.startswith("lppa_jax") for b in arrows if b.startswith("experiments"))
    across = sorted((a, b) for a, arrows in graph.items() if a.startswith("experiments.") for b in arrows
                    if b.startswith("experiments.") and b not in SUPPORT and a not in SUPPORT)
    world_up = sorted((a, b) for a, arrows in graph.items()
                      if a.startswith("lppa_jax.worlds")
                      for b in arrows if b.startswith("lppa_jax.driver") or b == "lppa_jax.experiment")
    long = sorted(((n, name) for name, path in modules.items() if name.startswith("lppa_jax")
                   and (n := len(path.read_text().splitlines())) > MAX_LINES), reverse=True)
    fmt = lambda pairs: ", ".join(f"`{a}` → `{b}`" for a, b in pairs) or "none"
    layer = {m: _layer(m, path, root) for m, path in modules.items()}
    layers = sorted(set(layer.values()))
    edges = {(x, y): 0 for x in layers for y in layers}
    for a, arrows in graph.items():
        for b in arrows:
            if layer[a] != layer[b]:
                edges[(layer[a], layer[b])] += 1
    lines = [f"- modules: {sum(m.startswith('lppa_jax') for m in modules)} in `lppa_jax/`, "
             f"{sum(m.startswith('experiments') for m in modules)} in `experiments/`",
             f"- library → command imports: {fmt(up)}",
             f"- command → command imports: {fmt(across)}",
             f"- worlds → driver imports: {fmt(world_up)}",
             f"- import cycles in the library: {', '.join(' ↔ '.join(f'`{m}`' for m in c) for c in _cycles(library)) or 'none'}",
             f"- library modules over {MAX_LINES} lines: {', '.join(f'`{m}` ({n})' for n, m in long) or 'none'}",
             "", "Imports between layers (row imports column; number of module pairs):", "",
             "| | " + " | ".join(f"`{y}`" for y in layers) + " |", "| --- |" + " --- |" * len(layers)]
    lines += ["| `" + x + "` | " + " | ".join(str(edges[(x, y)] or "") for y in layers) + " |" for x in layers]
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    print(summary(Path(sys.argv[1]).resolve() if len(sys.argv) > 1 else ROOT))



CORE = ("lppa_jax.task", "lppa_jax.regions", "lppa_jax.splitting", "lppa_jax.progress", "lppa_jax.effects",
        "lppa_jax.forward_model", "lppa_jax.bootstrap", "lppa_jax.evaluation", "lppa_jax.strategy", "lppa_jax.learner",
        "lppa_jax.peers")


def test_the_learner_core_knows_no_robot_and_no_strategy_table():
    """The generic core (the learner package, the peers, the task, regions, splits, LP, models, bootstrap,
    evaluation) imports nothing of the robot (``lppa_jax.worlds.robot``) and never reads the name → strategy table
    (``lppa_jax.registry``, above it)."""
    graph = import_graph()
    core = [a for a in graph if a in CORE or any(a.startswith(c + ".") for c in CORE)]
    assert len(core) > 15
    bad = [(a, b) for a in core for b in graph[a] if b.startswith("lppa_jax.worlds.robot") or b == "lppa_jax.registry"]
    assert bad == []
