"""The project's own tools (tools/)."""

import subprocess
import sys
from pathlib import Path

TOOLS = Path(__file__).resolve().parents[1] / "tools"


def test_every_mutant_applies_to_the_source_exactly_once():
    """tools/mutants.py refuses to run at all when one mutant's text no longer occurs in
    src/ exactly once (an edit moved it): this keeps the table runnable."""
    out = subprocess.run([sys.executable, str(TOOLS / "mutants.py"), "--check"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "mutants apply" in out.stdout
