import subprocess
import sys


def test_import_is_light():
    code = "import sys, lit_meshwm; print(any(m in sys.modules for m in ('lightning', 'open3d', 'wandb')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
