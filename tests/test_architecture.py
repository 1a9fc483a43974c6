"""The package's shape: one installed namespace, layers that import one way, no cycles,
modules of one job, documentation that resolves inside the repository.

The import graph is read from the source with :mod:`ast` (every ``import``, at module
level or inside a function, since a lazy import is still a dependency), so that these
checks see what the code says, not what one interpreter session happened to load.
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Repository folder -> installed package (pyproject.toml's package-dir).
LAYERS = {"core": "landsight.core", "scenes": "landsight.scenes",
          "renderers": "landsight.renderers", "hazard": "landsight.hazard",
          "fusion": "landsight.fusion", "studies": "landsight.studies",
          "landsight": "landsight"}
#: What each layer may import (besides itself): the arrows of the architecture.
ALLOWED = {
    "core": set(),
    "scenes": {"core"},
    "renderers": {"core", "scenes"},
    "hazard": {"core", "scenes"},
    "fusion": {"core", "scenes", "hazard"},
    "studies": {"core", "scenes", "renderers", "hazard", "fusion"},
    "landsight": {"core", "scenes", "renderers", "hazard", "fusion", "studies"},
}
#: Module size past which a module is doing more than one job.
MAX_MODULE_LINES = 500
#: Modules that touch files; hazard and fusion are pure array code.
FILE_IO_MODULES = {"OpenEXR", "rasterio", "imageio", "tifffile", "h5py", "shutil", "tempfile"}


def _modules() -> dict[str, Path]:
    mods = {}
    for folder, package in LAYERS.items():
        for path in (ROOT / folder).rglob("*.py"):
            rel = path.relative_to(ROOT / folder).with_suffix("")
            parts = [] if rel.parts == ("__init__",) else list(rel.parts)
            if parts and parts[-1] == "__init__":
                parts = parts[:-1]
            mods[".".join([package, *parts])] = path
    return mods


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """Fully qualified names this module imports (relative imports resolved)."""
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names)
    return found


def _graph() -> nx.DiGraph:
    g = nx.DiGraph()
    for name, path in MODULES.items():
        g.add_node(name)
        for target in _imports(name, path):
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            # importing a submodule runs its parents' __init__: not a dependency of note
            if target and target != name and not name.startswith(target + "."):
                if target != "landsight":
                    g.add_edge(name, target)
    return g


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "landsight"


def test_the_modules_are_found():
    # the checks below mean nothing on an empty graph
    assert len(MODULES) > 80
    assert {"landsight.core.errors", "landsight.hazard.thazard", "landsight.studies.cli"} \
        <= set(MODULES)


def test_no_import_cycles():
    cycles = sorted(nx.simple_cycles(_graph()), key=len)
    assert not cycles, f"{len(cycles)} import cycles, e.g. {' -> '.join(cycles[0])}"


def test_layers_import_one_way():
    bad = [f"{a} -> {b}" for a, b in _graph().edges
           if _layer(b) != _layer(a) and _layer(b) not in ALLOWED[_layer(a)]]
    assert not bad, "imports against the layering: " + "; ".join(sorted(bad)[:10])


def test_nothing_imports_the_bare_folder_names():
    bare = {"core", "scenes", "renderers", "hazard", "fusion", "studies"}
    files = [*MODULES.values(), *ROOT.glob("tests/**/*.py"), *ROOT.glob("benchmarks/*.py"),
             *ROOT.glob("docs/*.py"), *ROOT.glob("examples/*.py")]
    bad = []
    for path in files:
        for target in _imports("x", path):
            if target.split(".")[0] in bare:
                bad.append(f"{path.relative_to(ROOT)}: {target}")
    # nor runs them as modules (that would import the folder, not the installed package)
    run_bare = re.compile(r"""-m["']?,?\s*["']?(core|scenes|renderers|hazard|fusion|studies)\b""")
    for path in [*files, ROOT / "Makefile", *ROOT.glob("*.md"), *ROOT.glob("docs/*.md")]:
        bad += [f"{path.relative_to(ROOT)}: {m.group(0)}" for m in run_bare.finditer(
            path.read_text())]
    assert not bad, "the folder name instead of landsight.*: " + "; ".join(bad[:10])


def test_hazard_and_fusion_do_no_file_io():
    bad = []
    for name, path in MODULES.items():
        if _layer(name) not in ("hazard", "fusion"):
            continue
        imported = {t.split(".")[0] for t in _imports(name, path)}
        bad += [f"{name} imports {m}" for m in sorted(imported & FILE_IO_MODULES)]
        bad += [f"{name} imports {t}" for t in _imports(name, path)
                if t.startswith(("landsight.core.exr", "landsight.core.png",
                                 "landsight.core.geotiff", "landsight.core.atomic"))]
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name | ast.Attribute)
                    and getattr(node.func, "id", getattr(node.func, "attr", "")) in
                    ("open", "write_text", "write_bytes", "imwrite", "savez", "save")):
                bad.append(f"{name}:{node.lineno} calls {ast.unparse(node.func)}")
    assert not bad, "; ".join(bad[:10])


#: Calls that check a number; none in studies/cli/: an option's value is validated by the
#: model whose field it fills (studies/cli/sections.py: fill), with the model's range.
NUMBER_CHECKS = {"require_range", "Bounds", "check", "check_integer", "integer"}
#: A range written as an interval: ``[0, 1]``, ``(0, 90]``, ``[-180, 180]``.
INTERVAL = re.compile(r"[\[(]-?(?:inf|\d[\d.e+-]*), -?(?:inf|\d[\d.e+-]*)[\])]")


def _cli_modules():
    return {n: p for n, p in MODULES.items() if n.startswith("landsight.studies.cli")}


def _is_option_value(node: ast.AST) -> bool:
    """``args.x`` or ``getattr(args, ...)``: a value the user typed."""
    if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
        return node.value.id == "args"
    return (isinstance(node, ast.Call) and getattr(node.func, "id", "") == "getattr"
            and bool(node.args) and getattr(node.args[0], "id", "") == "args")


def test_the_cli_checks_no_numbers():
    """No range check in studies/cli/: no require_range, Bounds, .check, integer(), and
    no comparison of an option's value with a number."""
    assert len(_cli_modules()) > 10
    bad = []
    for name, path in _cli_modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call):
                called = getattr(node.func, "id", getattr(node.func, "attr", ""))
                if called in NUMBER_CHECKS:
                    bad.append(f"{name}:{node.lineno} {ast.unparse(node)[:60]}")
            elif isinstance(node, ast.Compare):
                sides = [node.left, *node.comparators]
                numbers = [s for s in sides if isinstance(s, ast.Constant)
                           and isinstance(s.value, int | float)
                           and not isinstance(s.value, bool)]
                if numbers and any(_is_option_value(s) for s in sides):
                    bad.append(f"{name}:{node.lineno} {ast.unparse(node)[:60]}")
    assert not bad, "numbers checked in the CLI (fill a model instead): " + "; ".join(bad)


def test_the_cli_writes_no_range_of_its_own():
    """No interval is written in a CLI module's text (help, messages): each comes from the
    model or Bounds that declares it (studies/cli/fields.py), so a range is said once."""
    bad = []
    for name, path in _cli_modules().items():
        tree = ast.parse(path.read_text())
        docstrings = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Expr)
                      and isinstance(n.value, ast.Constant)}
        for node in ast.walk(tree):
            if (isinstance(node, ast.Constant) and isinstance(node.value, str)
                    and id(node) not in docstrings and INTERVAL.search(node.value)):
                bad.append(f"{name}:{node.lineno} {node.value[:60]!r}")
    assert not bad, "ranges written in the CLI (take them from the model): " + "; ".join(bad)


def test_modules_hold_one_job():
    long = {name: n for name, path in MODULES.items()
            if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def test_docs_references_resolve_inside_the_repository():
    """Every ``docs/...`` file a docstring names exists; nothing points outside the repo."""
    outside = re.compile(r"\.\./shared|METHOD\.md|MITSUBA-NOTES\.md|SOURCES\.md")
    named = re.compile(r"docs/[\w./-]+\.(?:md|png|py)")
    bad = []
    for name, path in MODULES.items():
        text = path.read_text()
        bad += [f"{name}: {m.group(0)}" for m in outside.finditer(text)]
        bad += [f"{name}: {ref}" for ref in named.findall(text) if not (ROOT / ref).is_file()]
    assert not bad, "; ".join(bad[:10])


def test_the_facade_names_what_it_exports():
    import landsight

    assert sorted(landsight.__all__) == sorted(landsight._FACADE)
    for name in landsight.__all__:
        assert callable(getattr(landsight, name)), name
    with pytest.raises(AttributeError):
        landsight.not_a_name  # noqa: B018


def test_the_wheel_installs_only_landsight(tmp_path):
    """``pip install .`` puts one top-level package on the path, with its data files."""
    src = tmp_path / "src"
    src.mkdir()
    for item in ("pyproject.toml", "README.md", *LAYERS):
        path = ROOT / item
        if path.is_dir():
            shutil.copytree(path, src / item, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(path, src / item)
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps",
                           "--no-build-isolation", "-q", "-w", str(tmp_path / "dist")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    (wheel,) = (tmp_path / "dist").glob("landsight-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert tops == {"landsight"}
    for data in ("landsight/hazard/rules/table1.toml", "landsight/fusion/rules/camera.toml",
                 "landsight/hazard/landers/apollo-lm.toml",
                 "landsight/studies/configs/demo.toml"):
        assert data in names, data
    # every module of the tree is in the wheel (a package missing from pyproject.toml's
    # list would install a landsight that fails at import)
    expected = {str(Path("landsight", *m.split(".")[1:])) for m in MODULES}
    shipped = {n.removesuffix(".py").removesuffix("/__init__") for n in names
               if n.endswith(".py")}
    assert expected <= shipped, sorted(expected - shipped)[:5]


#: The modules that run a sample: they loop over sensor objects
#: (:mod:`landsight.studies.sensors`) and name none of them.
PIPELINE_MODULES = ("experiment.step", "experiment.pipeline", "experiment.descent",
                    "experiment.runner", "experiment.windowing", "experiment.targets",
                    "experiment.world", "cli.sample")
SENSOR_WORDS = ("camera", "lidar", "radar")


def _sensor_names_in_code(path: Path) -> list[tuple[int, str]]:
    """String constants (docstrings aside) and attributes that name a built-in sensor."""
    tree = ast.parse(path.read_text())
    docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                  if isinstance(n, (ast.Module, ast.FunctionDef, ast.ClassDef))
                  and n.body and isinstance(n.body[0], ast.Expr)
                  and isinstance(n.body[0].value, ast.Constant)}
    hits = []
    for n in ast.walk(tree):
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docstrings:
            hits += [(n.lineno, n.value) for w in SENSOR_WORDS if w in n.value]
        elif isinstance(n, ast.Attribute) and n.attr in SENSOR_WORDS:
            hits.append((n.lineno, f".{n.attr}"))
    return hits


def test_the_pipeline_names_no_sensor():
    assert len(PIPELINE_MODULES) == len({f"landsight.studies.{m}" for m in PIPELINE_MODULES}
                                        & set(MODULES))
    found = {m: _sensor_names_in_code(MODULES[f"landsight.studies.{m}"])
             for m in PIPELINE_MODULES}
    assert not any(found.values()), {m: h for m, h in found.items() if h}


def test_the_sensor_name_check_sees_branches(tmp_path):
    # the check above would pass on an empty scan: it finds a branch where there is one
    f = tmp_path / "branchy.py"
    f.write_text('"""Mentions the camera in a docstring only."""\n'
                 'def f(name, config):\n    if name == "lidar":\n'
                 '        return config.sensors.radar\n')
    assert _sensor_names_in_code(f) == [(3, "lidar"), (4, ".radar")]


#: The parts of studies/ (issue 25 point 6), each importing only the parts before it.
STUDY_PARTS = ("config", "products", "sensors", "experiment", "report", "calibration", "cli")
#: What each part may import of the others.
PART_ALLOWED = {"config": set(), "products": {"config"}, "sensors": {"config", "products"},
                "experiment": {"config", "products", "sensors"},
                "report": {"config", "products", "sensors", "experiment"},
                "calibration": {"config", "products", "sensors", "experiment"},
                "cli": set(STUDY_PARTS) - {"cli"}}


def test_studies_shows_its_parts():
    """studies/ holds its parts as sub-packages (and the shipped study configs), no flat
    modules beside them."""
    top = ROOT / "studies"
    modules = sorted(p.name for p in top.glob("*.py"))
    assert modules == ["__init__.py", "__main__.py"], modules
    packages = sorted(p.name for p in top.iterdir() if (p / "__init__.py").is_file())
    assert packages == sorted(STUDY_PARTS), packages


def _part(module: str) -> str | None:
    """The part of studies/ a module is in (None: outside studies/, or its ``__main__``)."""
    parts = module.split(".")
    return parts[2] if len(parts) > 2 and parts[1] == "studies" and parts[2] in PART_ALLOWED \
        else None


def _wrong_part_arrows(edges) -> list[str]:
    return sorted(f"{a} -> {b}" for a, b in edges
                  if _part(a) and _part(b) and _part(a) != _part(b)
                  and _part(b) not in PART_ALLOWED[_part(a)])


def test_the_parts_of_studies_import_one_way():
    edges = list(_graph().edges)
    assert any(_part(a) == "experiment" and _part(b) == "sensors" for a, b in edges)
    wrong = _wrong_part_arrows(edges)
    assert not wrong, wrong


def test_the_part_check_sees_a_wrong_arrow():
    # the check above would pass on a graph without edges: it finds a wrong one
    edges = [("landsight.studies.config.study", "landsight.studies.experiment.sweep"),
             ("landsight.studies.experiment.step", "landsight.studies.sensors.base")]
    assert _wrong_part_arrows(edges) == ["landsight.studies.config.study -> "
                                         "landsight.studies.experiment.sweep"]


@pytest.mark.parametrize("part", [p for p in STUDY_PARTS if p != "cli"])
def test_every_part_names_its_public_api(part):
    """A part's ``__init__`` documents it and names what it exports (``__all__``); each
    name is defined in the part (no re-export of another layer's object), and loading the
    part loads none of its modules until a name is used (scikit-image's lazy loading)."""
    import importlib

    code = (f"import sys, landsight.studies.{part} as p; "
            f"print(sorted(m for m in sys.modules if m.startswith(p.__name__ + '.')))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.strip()
    assert loaded == "[]", loaded
    pkg = importlib.import_module(f"landsight.studies.{part}")
    assert pkg.__doc__ and len(pkg.__all__) >= 2
    for name in pkg.__all__:
        value = getattr(pkg, name)
        home = getattr(value, "__module__", None)
        if home is not None and not isinstance(value, (str, tuple, list, dict)):
            assert home.startswith(f"landsight.studies.{part}."), (name, home)
