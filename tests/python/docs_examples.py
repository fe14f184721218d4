"""The examples of docs/python.md, each the ```python block after an `<!-- example: NAME -->` line,
run as scripts in a scratch folder that sees the repository's data/."""
import os
import re
import subprocess
import pathlib
import sys

import meshsal
from conftest import SOURCE


def example(name):
    text = (SOURCE / "docs" / "python.md").read_text()
    m = re.search(r"<!-- example: " + re.escape(name) + r" -->\n```python\n(.*?)```", text, re.S)
    assert m, f"docs/python.md has no example '{name}'"
    return m.group(1)


def run_example(name, folder):
    (folder / "data").symlink_to(SOURCE / "data")
    script = folder / f"example_{name}.py"
    script.write_text(example(name))
    env = dict(os.environ)
    env.pop("DISPLAY", None)  # headless: no window
    env.pop("WAYLAND_DISPLAY", None)
    package = str(pathlib.Path(meshsal.__file__).resolve().parents[1])  # the meshsal under test
    env["PYTHONPATH"] = os.pathsep.join([package, env.get("PYTHONPATH", "")])
    r = subprocess.run([sys.executable, str(script)], cwd=folder, env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout
