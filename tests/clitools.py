"""Helpers the command-line tests share: run ``hsa`` in this process or as a real one, and snapshot a folder
so that a test can assert a refused command wrote nothing."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_main(args, capsys) -> tuple[int, str, str]:
    """``hsa ARGS`` in this process: (exit code, stdout, stderr); argparse's own exits count as codes."""
    from analysis.cli import main
    try:
        code = main([str(a) for a in args])
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


def run_cli(args, **kw) -> tuple[int, str, str]:
    """``hsa ARGS`` as a real process (a fresh interpreter, this checkout first on the path)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), HSA_MAX_MEMORY_GB="8")
    r = subprocess.run([sys.executable, "-m", "analysis.cli", *args], capture_output=True, text=True, env=env, **kw)
    return r.returncode, r.stdout, r.stderr


def snapshot(root) -> dict | None:
    """Every path under ``root`` with its bytes (None for a folder); None when ``root`` does not exist."""
    root = Path(root)
    if not root.exists():
        return None
    return {str(p.relative_to(root)): (None if p.is_dir() else p.read_bytes()) for p in sorted(root.rglob("*"))}
