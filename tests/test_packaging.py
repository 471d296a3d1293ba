"""Packaging: one import package ``gyrofem`` whose subpackages are the repository's folders.

The distribution must install nothing but ``gyrofem`` into site-packages: PyPI holds unrelated
distributions named ``fem``, ``meshes`` and ``validation``, and a package of ours with one of those
names would overwrite theirs (and be deleted by their uninstall). The installation beside PyPI's
packages themselves is exercised by ``tests/scripts/coexist_with_pypi_names.sh`` (needs PyPI).
"""
import ast
import importlib.metadata as md
import subprocess
import sys
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MAPPED = {"gyrofem": "gyrofem", "fem": "gyrofem.fem", "meshes": "gyrofem.meshes",
          "validation": "gyrofem.validation", "cases": "gyrofem.cases"}
TOP_NAMES = ("fem", "meshes", "validation")


def _pyproject():
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


def test_every_source_package_is_installed_under_gyrofem():
    """Each folder of fem/, meshes/, validation/ holding an __init__.py is a listed subpackage
    (a folder left out would be missing from a wheel while working in an editable install)."""
    tool = _pyproject()["tool"]["setuptools"]
    listed = set(tool["packages"])
    for folder, dotted in MAPPED.items():
        assert tool["package-dir"][dotted] == folder
        for init in sorted((REPO / folder).rglob("__init__.py")):
            rel = init.parent.relative_to(REPO / folder).parts
            name = ".".join((dotted,) + rel)
            assert name in listed, f"{init.parent.relative_to(REPO)} is not listed as {name} in pyproject.toml"
    assert all(p == "gyrofem" or p.startswith("gyrofem.") for p in listed)


def test_installed_distribution_has_one_top_level_package():
    top = md.distribution("gyrofem").read_text("top_level.txt").split()
    assert top == ["gyrofem"]


def _imports(path):
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module == "gyrofem":                  # from gyrofem import meshes
                for alias in node.names:
                    yield node.lineno, f"gyrofem.{alias.name}"
            else:
                yield node.lineno, node.module
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name


def test_no_source_imports_the_bare_folder_names():
    """Inside the repository every import is ``gyrofem.``-qualified (a bare ``import fem`` works
    from the repository root only, and would load a second copy of the module)."""
    offenders = []
    for folder in ("fem", "meshes", "validation", "tests", "bench", "gyrofem"):
        for path in sorted((REPO / folder).rglob("*.py")):
            for line, module in _imports(path):
                if module.split(".")[0] in TOP_NAMES:
                    offenders.append(f"{path.relative_to(REPO)}:{line}: {module}")
    assert not offenders, "\n".join(offenders)


def test_whole_package_imports_from_elsewhere_without_bare_names(tmp_path):
    """Every module imports from a folder outside the repository, and none of them pulls in a
    top-level ``fem``/``meshes``/``validation`` module."""
    code = (
        "import importlib, pkgutil, sys, gyrofem\n"
        "import gyrofem.fem, gyrofem.meshes, gyrofem.validation\n"
        "names = []\n"
        "for pkg in (gyrofem.fem, gyrofem.meshes, gyrofem.validation):\n"
        "    for m in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + '.'):\n"
        "        importlib.import_module(m.name); names.append(m.name)\n"
        "bare = sorted(k for k in sys.modules if k.split('.')[0] in ('fem', 'meshes', 'validation'))\n"
        "assert not bare, bare\n"
        "print(len(names))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout.split()[-1]) > 40


#: The layers, bottom up: a package may import only packages of lower layers (and itself).
LAYERS = (("gyrofem.version",), ("gyrofem.fem",), ("gyrofem.meshes",), ("gyrofem.api",),
          ("gyrofem.validation", "gyrofem.run", "gyrofem.studies"), ("gyrofem.cli",), ("gyrofem.__main__",))


def _package_of(module: str) -> str:
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else module


def test_import_graph_is_layered_without_cycles():
    """fem (elements, assembly, solvers, reduction, control) imports nothing above it; meshes
    imports only fem's case/errors; the API sits on both; validation, the main job and the studies
    on the API; the command line on top. Function-level imports count too."""
    level = {pkg: k for k, group in enumerate(LAYERS) for pkg in group}
    bad = []
    for folder, dotted in (("gyrofem", "gyrofem"), ("fem", "gyrofem.fem"), ("meshes", "gyrofem.meshes"),
                           ("validation", "gyrofem.validation")):
        for path in sorted((REPO / folder).rglob("*.py")):
            rel = path.relative_to(REPO / folder).with_suffix("").parts
            mod = ".".join((dotted,) + tuple(p for p in rel if p != "__init__"))
            src = _package_of(mod) if mod != "gyrofem" else "gyrofem"
            if src == "gyrofem":
                continue                                  # the package's __init__ re-exports the API lazily
            for line, target in _imports(path):
                if not target.startswith("gyrofem"):
                    continue
                dst = _package_of(target)
                if dst in ("gyrofem", "gyrofem.__version__") or dst == src:
                    continue
                if level.get(dst, 99) >= level.get(src, -1) and dst != src:
                    bad.append(f"{path.relative_to(REPO)}:{line}: {src} imports {target}")
    assert not bad, "\n".join(bad)
