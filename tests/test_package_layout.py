"""Which package may import which, read off the source with ``ast`` (no imports are executed): the run-time packages
never reach the offline authoring tools, data flows motion -> envs -> algos only, the config sits below them all, and
scripts never lean on tests."""

import ast
from pathlib import Path

import pytest

from mimic import PACKAGE_ROOT, PROJECT_ROOT

RUNTIME_PACKAGES = ("motion", "envs", "algos")


def imported_modules(path: Path, root: Path = PROJECT_ROOT) -> set[str]:
    """Absolute names of every module ``path`` (a file under ``root``) imports, at any depth (imports inside
    functions included); ``from a import b`` counts as ``a`` and ``a.b``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = path.relative_to(root).with_suffix("").parts[:-1]
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(package[: len(package) - node.level + 1]) if node.level else ""
            module = ".".join(p for p in (base, node.module or "") if p)
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return names


def sources(folder: Path) -> list[Path]:
    return sorted(folder.rglob("*.py"))


def offending_imports(files: list[Path], forbidden: tuple[str, ...], root: Path = PROJECT_ROOT) -> dict[str, list[str]]:
    """File (relative to ``root``) -> the modules it imports from the ``forbidden`` packages, for files that do."""
    hits = {}
    for path in files:
        bad = sorted(m for m in imported_modules(path, root) if any(m == f or m.startswith(f + ".") for f in forbidden))
        if bad:
            hits[str(path.relative_to(root))] = bad
    return hits


def test_import_scan_sees_every_form_of_import(tmp_path):
    source = tmp_path / "mimic" / "envs" / "mod.py"
    source.parent.mkdir(parents=True)
    source.write_text("import mimic.authoring.keyframes\n"
                      "def f():\n    from mimic.authoring import retarget\n"
                      "from ..authoring import mjcf_builder\n"
                      "from . import rewards\n")
    hits = offending_imports([source], ("mimic.authoring",), root=tmp_path)
    assert set(hits) == {"mimic/envs/mod.py"}
    assert {"mimic.authoring.keyframes", "mimic.authoring.retarget", "mimic.authoring.mjcf_builder"} <= set(
        hits["mimic/envs/mod.py"])
    assert "mimic.envs.rewards" in imported_modules(source, tmp_path)


@pytest.mark.parametrize("package", RUNTIME_PACKAGES)
def test_runtime_packages_do_not_import_the_authoring_tools(package):
    assert (PACKAGE_ROOT / "authoring").is_dir()
    assert offending_imports(sources(PACKAGE_ROOT / package), ("mimic.authoring",)) == {}


def test_data_flows_from_motion_to_envs_to_algos():
    assert offending_imports(sources(PACKAGE_ROOT / "motion"), ("mimic.envs", "mimic.algos")) == {}
    assert offending_imports(sources(PACKAGE_ROOT / "envs"), ("mimic.algos",)) == {}


def test_the_config_sits_below_every_runtime_package():
    assert offending_imports(sources(PACKAGE_ROOT / "config"), tuple(f"mimic.{p}" for p in RUNTIME_PACKAGES)) == {}


def test_only_the_config_store_registers_with_hydra():
    """Importing the schema, its checks or the resume rules must not fill Hydra's ConfigStore: only store.py's
    explicit register_configs() does."""
    others = [path for path in sources(PACKAGE_ROOT / "config") if path.name != "store.py"]
    assert offending_imports(others, ("hydra.core.config_store",)) == {}


def test_scripts_and_the_library_do_not_import_tests():
    files = sources(PROJECT_ROOT / "scripts") + sources(PACKAGE_ROOT)
    assert offending_imports(files, ("tests",)) == {}
