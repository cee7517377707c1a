import subprocess
import sys


def test_import_is_light():
    code = "import sys, lit_meshwm; print(any(m in sys.modules for m in ('lightning', 'open3d', 'wandb')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_the_default_embedding_runs_without_torch(tmp_path):
    """The invisible budget is numpy and scipy only: a command line that embeds and reads it never pays
    for importing torch, PyG or Lightning (the networks are built on first use, for --budget robust)."""
    import trimesh
    from helpers import irregular_sphere

    v, f = irregular_sphere(seed=1, n=600)
    src = tmp_path / "m.obj"
    trimesh.Trimesh(v, f, process=False).export(src)
    code = ("import sys\nfrom lit_meshwm.cli.meshwm import embed_main, extract_main\n"
            f"assert embed_main([{str(src)!r}, {str(tmp_path / 'w.obj')!r}, '-m', 'HI', '--key', 'k', '-q']) == 0\n"
            f"assert extract_main([{str(tmp_path / 'w.obj')!r}, '--key', 'k', '-q']) == 0\n"
            "print(sorted(m for m in ('torch', 'torch_geometric', 'lightning') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_help_imports_no_solver():
    """``meshwm embed --help`` stays instant: scipy's sparse solvers and spatial trees, torch and Lightning
    are imported where they are used (scipy.sparse alone costs 0.25 s), not by the package or the parser."""
    code = ("import sys\nfrom lit_meshwm.cli.meshwm import embed_main\ntry:\n    embed_main(['--help'])\n"
            "except SystemExit:\n    pass\n"
            "print(sorted(m for m in ('scipy.sparse', 'scipy.spatial', 'torch', 'lightning') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]"
