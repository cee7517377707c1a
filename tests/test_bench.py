import json

from lit_meshwm.cli import main


def test_bench_quick_writes_every_field(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--out", str(out), "--threads", "1"]) == 0
    res = json.loads(out.read_text())
    lat = res["latency_778"]
    assert lat["num_vertices"] == 778
    for key in ("embed_ms_csr", "embed_ms_gather_scatter", "extract_ms_csr", "extract_ms_gather_scatter",
                "embed_speedup", "extract_speedup"):
        assert lat[key] > 0
    assert res["training"]["meshes_per_s_csr"] > 0 and res["machine"]["threads"] == 1
    assert res["graph_building"]["edges_from_faces_ms"] > 0
    (large,) = res["large"]
    assert large["num_vertices"] >= 1900 and large["embed_s"] > 0 and large["peak_rss_mb"] > 0
    (api,) = res["api"]
    assert api["num_vertices"] >= 5000 and api["network_vertices"] < api["num_vertices"]  # through the proxy
    assert api["embed_s_refine"] > api["embed_s_refine0"] > 0 and api["refine_steps"] > 0 and api["extract_s"] > 0
    assert api["extract_s_no_lattice"] > 0 and api["extract_channel"] == "lattice"
    assert api["extract_channel_no_lattice"] in ("spectral", "network")


def test_default_child_reads_the_mark_and_a_turned_copy_cold():
    from lit_meshwm.evaluation.bench import _default_child

    row = _default_child(1000)
    assert row["read_back"] and row["extract_channel"] == "lattice"  # intact: the lattice alone
    assert row["read_turned"] and row["extract_turned_s"] > 0  # turned, nothing cached: the invariant channel
    assert row["mrms_diag"] <= 2.7e-4
