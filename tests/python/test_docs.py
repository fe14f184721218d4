"""docs/python.md's main example runs as documented."""
from docs_examples import run_example


def test_the_main_example_runs(tmp_path):
    out = run_example("main", tmp_path)
    assert out.startswith("8000 values")
    assert "segments" in out and "'lcc'" in out
    assert (tmp_path / "bunny-stages.om").exists()
