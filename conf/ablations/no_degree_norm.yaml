# Ablation: GraphConv without degree normalisation (sum instead of mean over neighbours) in both
# sub-networks. The paper's expectation: the total loss drops a little more slowly. Compose after a
# dataset config:
#   python -m lit_meshwm fit --config conf/hand.yaml --config conf/ablations/no_degree_norm.yaml
model:
  init_args:
    embedder:
      init_args: {degree_norm: false}
    extractor:
      init_args: {degree_norm: false}
