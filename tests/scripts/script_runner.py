"""Runs one of the repository's scripts/ as a subprocess, for the script tests beside this file:
the source tree is the first argument of the test (SOURCE_DIR), as CMake passes it."""
import subprocess
import sys
from pathlib import Path

SRC = Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()


def run_script(name, *args):
    """`python3 scripts/NAME ARGS...`: its CompletedProcess, stdout and stderr as text."""
    return subprocess.run([sys.executable, str(SRC / "scripts" / name), *map(str, args)], capture_output=True,
                          text=True)
