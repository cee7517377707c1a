# Ablation (the paper's dagger, "Model†"): train without attack layers. Compose after a dataset config:
#   python -m lit_meshwm fit --config conf/hand.yaml --config conf/ablations/no_attack_layers.yaml
# An empty list means no attack layer during training (LitMeshWatermark.attack_layers is None);
# validation still reports every paper attack (identity, rotation, noise, smoothing, cropping).
model:
  init_args:
    attacks: []
