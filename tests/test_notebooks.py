"""Both notebooks run end to end on tiny settings (so they never rot).

They are executed with nbclient in the venv's ``python3`` kernel; where no such kernel spec is
installed, the code cells are run in order with ``exec`` in one namespace instead (same code, no
Jupyter protocol). Settings reach the notebooks through environment variables.
"""
from __future__ import annotations

import json
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"


def _kernel_available() -> bool:
    try:
        from jupyter_client.kernelspec import find_kernel_specs

        return "python3" in find_kernel_specs()
    except Exception:
        return False


def _run(path: Path, env: dict, monkeypatch, tmp_path: Path, in_process: bool = False) -> nbformat.NotebookNode:
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    nb = nbformat.read(path, as_version=4)
    if _kernel_available() and not in_process:
        from nbclient import NotebookClient

        client = NotebookClient(nb, kernel_name="python3", timeout=300, resources={"metadata": {"path": str(tmp_path)}})
        client.execute()
    else:  # no kernel spec: run the cells ourselves
        monkeypatch.chdir(tmp_path)
        namespace: dict = {"__name__": "__main__"}
        for cell in nb.cells:
            if cell.cell_type == "code":
                exec(compile(cell.source, f"{path.name}[cell]", "exec"), namespace)
    return nb


def _outputs(nb) -> str:
    text = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            text.append(out.get("text", "") or json.dumps(out.get("data", {}).get("text/plain", "")))
    return "\n".join(text)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_inspect_watermark_notebook_trains_embeds_draws_and_extracts(tmp_path, monkeypatch):
    out = tmp_path / "out"
    nb = _run(NOTEBOOKS / "inspect_watermark.ipynb",
              {"LIT_MESHWM_NB_TINY": "1", "LIT_MESHWM_NB_OUT": str(out), "LIT_MESHWM_RENDERER": "matplotlib"},
              monkeypatch, tmp_path)
    for name in ("displacement.png", "displacement.ply", "spectrum.png", "attacked.png"):
        assert (out / name).stat().st_size > 1000, name
    if _kernel_available():
        text = _outputs(nb)
        assert "renderer: matplotlib" in text and "bit accuracy" in text and "Cropping" in text


def test_robustness_notebook_plots_a_labelled_example_when_no_evaluation_is_given(tmp_path, monkeypatch):
    out = tmp_path / "out"
    monkeypatch.delenv("LIT_MESHWM_EVAL_DIR", raising=False)
    nb = _run(NOTEBOOKS / "robustness.ipynb", {"LIT_MESHWM_NB_OUT": str(out)}, monkeypatch, tmp_path)
    assert (out / "robustness.png").stat().st_size > 10_000
    example = json.loads((out / "example" / "metrics.json").read_text())
    assert example["example"] is True and "made-up" in example["method"]
    if _kernel_available():
        assert "EXAMPLE" in _outputs(nb)


def test_robustness_notebook_reads_an_evaluate_folder_with_several_methods(tmp_path, monkeypatch, capsys):
    run = tmp_path / "eval"
    run.mkdir()
    curves = {"rotation": [[0.0, 1.0], [15.0, 0.9]], "quantization": [[11.0, 0.8], [7.0, float("nan")]]}
    (run / "metrics.json").write_text(json.dumps({"methods": [{"method": "ours", "curves": curves},
                                                              {"method": "bin", "curves": curves}]}))
    out = tmp_path / "out"
    # the kernel itself is covered above: run this variant's cells in-process (seconds, not a kernel start)
    _run(NOTEBOOKS / "robustness.ipynb", {"LIT_MESHWM_EVAL_DIR": str(run), "LIT_MESHWM_NB_OUT": str(out)},
         monkeypatch, tmp_path, in_process=True)
    assert (out / "robustness.png").is_file() and not (out / "example").exists()
    text = capsys.readouterr().out
    assert "2 method(s): ours, bin" in text and "EXAMPLE" not in text
