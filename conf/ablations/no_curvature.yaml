# Ablation: no curvature consistency loss (l_cur weight 0); the message and vertex terms are unchanged.
# The paper's expectation: visible artifacts on the watermarked surface. Compose after a dataset config:
#   python -m lit_meshwm fit --config conf/hand.yaml --config conf/ablations/no_curvature.yaml
model:
  init_args:
    loss:
      init_args: {w_curvature: 0.0}
