"""Which package may import which, read off the source with ``ast`` (no imports are executed): the run-time packages
never reach the offline authoring tools, data flows motion -> envs -> algos only, the config sits below them all,
scripts never lean on tests, and scripts/ holds only shims over the programs of mimic.commands, which nothing imports
by path."""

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


# ------------------------------------------------------------------------------------------------ scripts/
# A program is a module of mimic.commands; scripts/<name>.py only runs its main, so no logic can hide there and
# nothing needs scripts/ on sys.path.
SCRIPTS = sorted((PROJECT_ROOT / "scripts").glob("*.py"))
COMMANDS = PACKAGE_ROOT / "commands"


def docstring(path: Path) -> str | None:
    return ast.get_docstring(ast.parse(path.read_text()), clean=False)


def shim_problems(path: Path) -> list[str]:
    """What keeps ``path`` (scripts/<name>.py) from being a shim over mimic.commands.<name>: after its docstring,
    its body must be ``from mimic.commands.<name> import main`` and ``if __name__ == "__main__": raise
    SystemExit(main())``, nothing else."""
    body = ast.parse(path.read_text()).body
    if not (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)):
        return ["it does not start with a docstring (its usage)"]
    expected = [f"from mimic.commands.{path.stem} import main",
                "if __name__ == '__main__':\n    raise SystemExit(main())"]
    found = [ast.unparse(node) for node in body[1:]]
    return [] if found == expected else [f"expected {expected}, found {found}"]


def test_the_shim_check_refuses_logic(tmp_path):
    shim = tmp_path / "tool.py"
    guard = 'if __name__ == "__main__":\n    raise SystemExit(main())\n'
    shim.write_text(f'"""Doc."""\n\nfrom mimic.commands.tool import main\n\n{guard}')
    assert shim_problems(shim) == []
    for source in ("from mimic.commands.tool import main\n" + guard,  # no docstring
                   '"""Doc."""\nimport sys\nfrom mimic.commands.tool import main\n' + guard,
                   '"""Doc."""\nfrom mimic.commands.tool import main\nX = 1\n' + guard,
                   '"""Doc."""\nfrom mimic.commands.other import main\n' + guard,
                   '"""Doc."""\nfrom mimic.commands.tool import main\nif __name__ == "__main__":\n    main()\n'):
        shim.write_text(source)
        assert shim_problems(shim), source


@pytest.mark.parametrize("script", SCRIPTS, ids=[path.name for path in SCRIPTS])
def test_scripts_are_shims_over_their_command(script):
    assert shim_problems(script) == []
    command = COMMANDS / script.name
    functions = {node.name for node in ast.parse(command.read_text()).body if isinstance(node, ast.FunctionDef)}
    assert "main" in functions, f"{command} has no main()"
    # The script's docstring is the usage a reader of scripts/ sees; the command's is what --help prints.
    assert docstring(script) == docstring(command)


def test_nothing_imports_scripts_or_loads_files_as_modules():
    files = sources(PROJECT_ROOT / "scripts") + sources(PACKAGE_ROOT) + sources(PROJECT_ROOT / "tests")
    script_names = {path.stem for path in SCRIPTS}
    loaders = {"importlib.util.spec_from_file_location", "spec_from_file_location", "runpy.run_path",
               "sys.path.insert", "sys.path.append"}
    hits = {}
    for path in files:
        bad = sorted(m for m in imported_modules(path) if m.split(".")[0] in script_names | {"scripts"})
        calls = {ast.unparse(node.func) for node in ast.walk(ast.parse(path.read_text()))
                 if isinstance(node, ast.Call)}
        bad += sorted(calls & loaders)
        if bad:
            hits[str(path.relative_to(PROJECT_ROOT))] = bad
    assert hits == {}


def test_installed_commands_name_a_main():
    tomllib = pytest.importorskip("tomllib")
    scripts = tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    for name, target in scripts.items():
        module, _, function = target.partition(":")
        assert name.startswith("mimic-") and module.startswith("mimic.commands.") and function == "main", name
        path = PROJECT_ROOT / (module.replace(".", "/") + ".py")
        assert path.is_file(), target
        assert "main" in {n.name for n in ast.parse(path.read_text()).body if isinstance(n, ast.FunctionDef)}, target
