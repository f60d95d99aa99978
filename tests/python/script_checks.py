"""Shared by the closed-form checks of the Python scripts (check_script_measures.py,
check_script_figures.py): the check counter, loading a script that has no .py suffix as a
module, and the closing line the Catch2 cases in tests/test_cli.cpp read."""
import importlib.machinery
import importlib.util
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts", "lib"))

failures = []
passed = 0


def check(ok, what):
    """Counts a check; a failed one prints a line naming it."""
    global passed
    if ok:
        passed += 1
    else:
        failures.append(what)
        print("FAILED: " + what)


def load(name):
    """scripts/NAME as a module (its main() is not run)."""
    path = os.path.join(ROOT, "scripts", name)
    loader = importlib.machinery.SourceFileLoader(name, path)
    spec = importlib.util.spec_from_loader(name, loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def finish():
    """Prints "checks passed: N" and exits 1 after any failed check."""
    print(f"checks passed: {passed}")
    sys.exit(1 if failures else 0)
