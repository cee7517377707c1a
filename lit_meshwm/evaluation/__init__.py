"""The evaluation harness: every number the project reports comes from a command here.

- :mod:`~lit_meshwm.evaluation.evaluate`: the paper's protocol (unit cube, attack layers, Table 1) for a
  model card, a checkpoint or a baseline, on a dataset split or any folder of mesh files.
- :mod:`~lit_meshwm.evaluation.methods`: what ``evaluate`` can measure (networks, the user pipeline,
  Bin / L-M / Laplacian) behind one ``embed`` / ``extract`` signature.
- :mod:`~lit_meshwm.evaluation.roundtrip`: the user's round trip (file -> embed -> attack -> file ->
  extract) over the benchmark's attack grid.
- :mod:`~lit_meshwm.evaluation.bench`: latency, throughput and size scaling.
- :mod:`~lit_meshwm.evaluation.sweep`: ablation sweeps and their comparison tables.

The harness calls the same pipeline as the user API (:mod:`lit_meshwm.watermark`).
"""
