"""Training: the LightningModule (:mod:`~lit_meshwm.training.system`: embedder, attack layers, extractor
and ``l_w + l_cur + 5 l_m``) and the callbacks that budget and log a run
(:mod:`~lit_meshwm.training.callbacks`). Configured from ``conf/*.yaml`` through ``python -m lit_meshwm fit``.
"""
