"""``scripts/install.sh``: the torch it would install and from where (``--dry-run`` changes nothing)."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _install(*args: str, **env: str) -> subprocess.CompletedProcess:
    import os

    return subprocess.run(["bash", "scripts/install.sh", *args], cwd=ROOT, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PY": sys.executable, "VENV": str(ROOT / ".no-such-venv"), **env})


def test_a_named_index_is_used_for_the_pinned_torch():
    pin = next(line for line in (ROOT / "constraints.txt").read_text().splitlines() if line.startswith("torch"))
    proc = _install("--dry-run", "--torch-index", "https://mirror.example/whl/cpu")
    assert proc.returncode == 0, proc.stderr
    assert f"torch: {pin} from https://mirror.example/whl/cpu" in proc.stdout
    proc = _install("--dry-run", TORCH_INDEX="https://other.example/cpu")  # the environment variable
    assert "from https://other.example/cpu" in proc.stdout
    assert not (ROOT / ".no-such-venv").exists()  # a dry run creates nothing


def test_keep_and_bad_arguments():
    proc = _install("--dry-run", TORCH_INDEX="keep")
    assert proc.returncode == 0 and "kept as installed" in proc.stdout
    proc = _install("--no-such-flag")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "unknown argument" in proc.stderr
