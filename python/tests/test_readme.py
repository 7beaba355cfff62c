"""The Python examples of the READMEs run as written.

The main README's notebook example (section "Python: `import graspopt`") and the usage block
of ``python/README.md`` are taken from the files and run in a fresh interpreter from the
repository root, as a user would paste them, with matplotlib drawing off-screen (``Agg``).
The outputs their comments promise are checked.
"""

import os
import re
import subprocess
import sys

import pytest

from conftest import REPO


def python_blocks(text: str) -> list:
    return re.findall(r"```python\n(.*?)```", text, re.S)


def run(code: str) -> str:
    env = dict(os.environ, MPLBACKEND="Agg")
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_the_notebook_example_of_the_readme_runs():
    pytest.importorskip("polars")
    pytest.importorskip("matplotlib")
    readme = (REPO / "README.md").read_text()
    start = readme.index("## Python: `import graspopt`")
    section = readme[start : readme.index("\n## ", start + 1)]
    blocks = python_blocks(section)
    assert len(blocks) == 1, "the Python section has one example"
    example = blocks[0]
    assert "plt.subplots()" in example and "s.best()" in example and "s.analyze(" in example
    # `print(s.size, s.variables)                # 722 ['mode', 'theta']`: what it prints.
    shown = re.search(r"^print\(s\.size, s\.variables\)\s+# (.*)$", example, re.M)
    assert shown, "the example shows the grid's size and variables"
    lines = run(example).splitlines()
    assert lines[0] == shown.group(1)
    # The last line: the point, the eigenvalues and the exact route's agreement of the best one.
    point, rest = lines[-1].split("} ", 1)
    assert point.startswith("{'mode': ") and "'theta': " in point
    eigenvalues, verify = rest.rsplit(" ", 1)
    assert eigenvalues.startswith("[") and eigenvalues.endswith("]")
    assert float(verify) < 1e-9


def test_the_usage_block_of_the_package_readme_runs():
    pytest.importorskip("polars")
    pytest.importorskip("pandas")
    readme = (REPO / "python" / "README.md").read_text()
    blocks = python_blocks(readme)
    assert blocks, "python/README.md shows how the package is used"
    usage = blocks[0]
    # The comment after `s.name, s.size, s.variables` gives their values.
    shown = re.search(r"^s\.name, s\.size, s\.variables\s+# (.*)$", usage, re.M)
    assert shown, "the usage block shows the scenario's name, size and variables"
    code = usage + "\nprint(repr((s.name, s.size, s.variables))[1:-1])\n"
    assert run(code).splitlines()[-1] == shown.group(1)
