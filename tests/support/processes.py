"""Run Python code in a fresh interpreter (for import-laziness checks)."""

from __future__ import annotations

import subprocess
import sys


def assert_prints_ok(code: str, timeout: float = 60.0) -> None:
    """Run ``code`` with ``python -c``; it must exit 0 and print exactly ``ok``."""
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "ok"
