"""The package's layout: the import graph between folders has no loop and points one way."""
import ast
from collections import defaultdict
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "lit_meshwm"
ROOT_MODULES = {"__init__.py", "__main__.py", "errors.py"}  # the front door and the errors it raises
MAX_LINES = 630  # "about 600"


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        yield path, ast.parse(path.read_text(encoding="utf-8"))


def _imports(tree: ast.AST) -> set[str]:
    """Every module a file imports, at its top or inside functions."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            if node.module == "lit_meshwm":
                out.update(f"lit_meshwm.{a.name}" for a in node.names)
    return out


def _folder(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and (PACKAGE / parts[1]).is_dir() else "<root>"


def test_folders_import_each_other_without_a_loop():
    graph = defaultdict(set)
    for path, tree in _modules():
        src = path.relative_to(PACKAGE).parts[0] if len(path.relative_to(PACKAGE).parts) > 1 else "<root>"
        for module in _imports(tree):
            if module.startswith("lit_meshwm.") and _folder(module) not in (src, "<root>"):
                graph[src].add(_folder(module))

    def reaches(a: str, b: str, seen: frozenset = frozenset()) -> bool:
        return any(n == b or (n not in seen and reaches(n, b, seen | {n})) for n in graph[a])

    loops = sorted({tuple(sorted((a, b))) for a in list(graph) for b in list(graph[a]) if reaches(b, a)})
    assert loops == [], f"import loops between folders: {loops}"


def test_the_layers_point_one_way():
    forbidden = {
        # the paper's network parts stay free of training and data code
        "nn": ("lightning", "lit_meshwm.data", "lit_meshwm.training", "lit_meshwm.watermark"),
        "models": ("lightning", "lit_meshwm.data", "lit_meshwm.training", "lit_meshwm.watermark"),
        # the pipeline never imports the training code, the datasets, the harness or the command line
        "watermark": ("lightning", "lit_meshwm.training", "lit_meshwm.data", "lit_meshwm.evaluation",
                      "lit_meshwm.cli"),
        "io": ("lightning", "lit_meshwm.watermark", "lit_meshwm.training", "lit_meshwm.cli"),
        "geometry": ("lightning", "lit_meshwm.data", "lit_meshwm.watermark", "lit_meshwm.io"),
        "evaluation": ("lit_meshwm.cli",),
        "data": ("lit_meshwm.watermark", "lit_meshwm.training", "lit_meshwm.evaluation", "lit_meshwm.cli"),
    }
    bad = []
    for path, tree in _modules():
        rel = path.relative_to(PACKAGE).parts
        for module in _imports(tree):
            for prefix in forbidden.get(rel[0], ()):
                if module == prefix or module.startswith(prefix + "."):
                    bad.append(f"{'/'.join(rel)} imports {module}")
    assert bad == []


def test_the_root_holds_the_front_door_and_folders_and_every_folder_says_what_it_holds():
    loose = sorted(p.name for p in PACKAGE.glob("*.py") if p.name not in ROOT_MODULES)
    assert loose == []
    for folder in sorted(p for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()):
        for init in [folder / "__init__.py", *folder.glob("*/__init__.py")]:
            assert ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))), f"{init} has no docstring"


def test_no_module_is_over_about_600_lines():
    long = {str(p.relative_to(PACKAGE)): n for p, _ in _modules()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert long == {}
