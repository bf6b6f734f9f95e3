"""Package-level contract: docstrings, the CLI's report."""

import inspect
import subprocess
import sys

import suspctl


def test_every_public_function_is_documented():
    for name in suspctl.__all__:
        obj = getattr(suspctl, name)
        doc = inspect.getdoc(obj) or ""
        assert len(doc) > 20, f"{name} has no docstring"
        if callable(obj) and not isinstance(obj, type):
            assert "Parameters" in doc and "Returns" in doc, f"{name} docstring lacks numpydoc sections"


def test_docstring_examples_run():
    import doctest

    for name in ("c2d", "dlqr", "lyap", "dlyap", "place", "damper_coefficient", "simulate"):
        obj = getattr(suspctl, name)
        parser = doctest.DocTestParser()
        test = parser.get_doctest(inspect.getdoc(obj), {"suspctl": suspctl}, name, None, 0)
        result = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE).run(test)
        assert result.failed == 0, name


def test_reproduce_writes_plots_and_table(tmp_path):
    out = tmp_path / "report"
    subprocess.run([sys.executable, "-m", "suspctl.cli", "reproduce", "--out", str(out)], check=True)
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert len(pngs) == 2 * 5 + 2 * 3, pngs  # time plots per model and law, partitions
    for p in out.glob("*.png"):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = (out / "summary.md").read_text()
    assert table.count("\n| order") == 20  # 2 models x 5 laws x 2 modes
    assert "UNSTABLE" in table and "Order 4: designs" in table
    assert "semiactive" in table and "clipped LQR" in table


def test_stubs_cover_the_native_module():
    # Every public name of the native module appears in the hand-kept stub.
    from pathlib import Path

    from suspctl import _suspctl

    stub = (Path(suspctl.__file__).parent / "_suspctl.pyi").read_text()
    for name in dir(_suspctl):
        if not name.startswith("_"):
            assert f"def {name}(" in stub or f"class {name}" in stub, name
    assert (Path(suspctl.__file__).parent / "py.typed").exists()
