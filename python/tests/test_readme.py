"""The README's Python section: its install command is the one CI runs, its example runs."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_readme_example_runs(capsys):
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python", 1)[1].split("\n## ", 1)[0]
    assert "pip install ./python" in section
    code = re.search(r"```python\n(.*?)```", section, re.S)
    assert code is not None
    lines = code.group(1).strip().splitlines()
    assert len(lines) == 5
    exec(compile(code.group(1), "README.md", "exec"), {})
    printed = capsys.readouterr().out.split("\n")
    v_x, v_y = (float(v) for v in printed[0].split())
    # Table 3 on the shape engine moves (C5): a few mm/s.
    assert 0.5 < (v_x**2 + v_y**2) ** 0.5 < 20
