"""The README's ten-line example runs and prints what it promises."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_starts_with_the_two_commands():
    text = README.read_text(encoding="utf-8")
    block = re.search(r"```sh\n(.*?)```", text, re.S).group(1)
    assert [line.split()[:2] for line in block.strip().splitlines()] == [
        ["make", "demo"],
        ["make", "test"],
    ]


def test_ten_line_example_runs(tmp_path):
    text = README.read_text(encoding="utf-8")
    code = re.search(r"## Ten lines\s+```python\n(.*?)```", text, re.S).group(1)
    assert len(code.strip().splitlines()) <= 11
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    m = re.fullmatch(r"True (\d+\.\d+) s rms (\S+) rad\n", proc.stdout)
    assert m, proc.stdout
    assert float(m[1]) > 0 and float(m[2]) < 1e-3
