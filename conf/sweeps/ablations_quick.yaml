# A 6-minutes-per-variant version of conf/sweeps/ablations.yaml on top of the fast recipe (the paper's
# recipe does not leave chance in minutes on a CPU), evaluated on the first 20 Hand test meshes.
# This is what docs/ablations.md reports:
#   python -m lit_meshwm sweep conf/sweeps/ablations_quick.yaml
name: ablations_quick
description: >-
  Ablations of the paper's recipe on Hand (batch 32 on CPU instead of the paper's 600 on two GPUs), equal
  training time per variant.
out: runs/sweeps/ablations_quick
base: [conf/hand.yaml, conf/recipes/hand_fast.yaml]
overrides: [data.init_args.batch_size=16]
seeds: [0]
budget: {max_time: "00:00:06:00"}
evaluate:
  config: conf/hand.yaml
  attacks: [paper]
  num_samples: 5000
  limit: 20
  seed: 0
  points: {rotation: [30], smoothing: [0.8], crop: [0.3]}
variants:
  paper:
    label: paper recipe
    expect: "reference: attack layers, l_cur, degree normalisation, BatchNorm"
  no_attack_layers:
    overlays: [conf/ablations/no_attack_layers.yaml]
    label: "no attack layers (†)"
    expect: "lower under every attack: ~30 points below paper at rotation 30 deg; smoothing alpha 0.8 ~70 % vs > 90 % (Asiadragon)"
  no_curvature:
    overlays: [conf/ablations/no_curvature.yaml]
    label: "no l_cur"
    expect: "higher l_cur, visible artifacts on the surface"
  no_degree_norm:
    overlays: [conf/ablations/no_degree_norm.yaml]
    label: "no degree norm"
    expect: "total loss drops a little more slowly (loss_curves.png)"
  no_batchnorm:
    overlays: [conf/ablations/no_batchnorm.yaml]
    label: "no BatchNorm"
    expect: "training fails: feature means swell"
