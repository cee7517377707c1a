# Ablation: no BatchNorm in the graph residual blocks of either sub-network. The paper's expectation:
# the feature means swell and training fails. Compose after a dataset config:
#   python -m lit_meshwm fit --config conf/hand.yaml --config conf/ablations/no_batchnorm.yaml
model:
  init_args:
    embedder:
      init_args: {batch_norm: false}
    extractor:
      init_args: {batch_norm: false}
