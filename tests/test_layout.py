"""The tests mirror the package: each folder of tests/ is a package of app/ and holds that package's tests;
only the repository's own checks (docs, site, import graph, this file) sit at the top."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
NOT_TESTS = {"data", "_failures", "__pycache__"}
TOP_LEVEL = {"test_docs.py", "test_docs_site.py", "test_import_graph.py", "test_layout.py"}


def test_every_test_folder_is_a_package_of_app():
    folders = {p.name for p in TESTS.iterdir() if p.is_dir() and p.name not in NOT_TESTS and not p.name.startswith(".")}
    packages = {p.parent.name for p in (ROOT / "app").glob("*/__init__.py")}
    assert folders <= packages, folders - packages


def test_only_the_repository_checks_sit_at_the_top():
    assert {p.name for p in TESTS.glob("test_*.py")} == TOP_LEVEL


def test_test_file_names_are_unique():
    """pytest imports test files by their names (no __init__.py), so two of one name would clash."""
    names = [p.name for p in TESTS.rglob("test_*.py")]
    assert len(names) == len(set(names))
