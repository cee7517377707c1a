"""A real 2-process DDP fit on CPU (gloo), with the flags docs/distributed.md shows."""
import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The exact flags of docs/distributed.md's CPU example (plus test-size overrides). SyncBatchNorm is a
# GPU-only feature of torch DDP ("SyncBatchNorm layers only work with GPU modules"), so it is not here.
DDP_FLAGS = ["--trainer.accelerator=cpu", "--trainer.strategy=ddp", "--trainer.devices=2"]


def test_two_process_ddp_fit_then_single_process_evaluate(tmp_path):
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PL_GLOBAL_SEED": "0"}
    cmd = [sys.executable, "-m", "lit_meshwm", "fit", "--config", "conf/debug.yaml", *DDP_FLAGS,
           "--trainer.max_epochs=1", "--trainer.enable_progress_bar=false",
           "--trainer.logger=lightning.pytorch.loggers.CSVLogger", f"--trainer.logger.save_dir={tmp_path}",
           f"--trainer.default_root_dir={tmp_path}", "--data.init_args.batch_size=4"]
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    ranks = set(re.findall(r"rank (\d)/2: trained (\d+) optimizer steps", out))
    assert {r for r, _ in ranks} == {"0", "1"}, out[-2000:]
    # 32 training meshes, 4 per device, 2 devices: 4 steps per rank, global batch 8
    assert all(int(steps) == 4 for _, steps in ranks)
    metrics = next(tmp_path.rglob("metrics.csv")).read_text()
    header = metrics.splitlines()[0].split(",")
    col = header.index("train/global_batch_size")
    values = {line.split(",")[col] for line in metrics.splitlines()[1:] if line.split(",")[col]}
    assert values == {"8.0"}
    ckpt = re.search(r"Best checkpoint: (\S+)", out).group(1)
    ev = subprocess.run([sys.executable, "-m", "lit_meshwm", "evaluate", "--config", "conf/debug.yaml", "--ckpt_path",
                         ckpt, "--out", str(tmp_path / "eval"), "--limit", "2", "--attacks", "rotation",
                         "--num_samples", "500", "--no_progress"], cwd=ROOT, env=env, capture_output=True, text=True,
                        timeout=600)
    assert ev.returncode == 0, ev.stderr[-2000:]
    assert json.loads((tmp_path / "eval/metrics.json").read_text())["num_bits"] == 16
