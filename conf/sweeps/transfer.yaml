# The paper's transferability table (supplement, "Quantitative results on remeshed Hand and remeshed
# Asiadragon"): every model is evaluated on the remeshed test set of its dataset.
#   Model      trained on the remeshed data           Model†      the same without attack layers
#   Pre-Model  trained on the original data           Pre-Model†  the same without attack layers
# The paper's numbers (HD, MRMS, l_cur, accuracy % under the attack layers) are shown next to ours.
# The Pre-Model rows of Hand reuse runs/sweeps/ablations/{paper,no_attack_layers} when those are finished
# (same recipe, budget and seed); otherwise they train here.
#   python -m lit_meshwm sweep conf/sweeps/transfer.yaml             # -> runs/sweeps/transfer/table.md
name: transfer
description: >-
  Transfer to remeshed data (1024-vertex remeshes, non-template); batch 32 on CPU, equal training time per
  model; every row evaluated on the first 50 meshes of the remeshed test split of its dataset (Hand has
  50; Asiadragon's 500 would take hours to evaluate on a CPU).
out: runs/sweeps/transfer
overrides: [data.init_args.batch_size=32]
seeds: [0]
budget: {max_time: "00:00:10:00"}
evaluate:
  attacks: [paper]
  limit: 50
  num_samples: 20000
  seed: 0
  points: {rotation: [30], smoothing: [0.8]}
variants:
  hand_model:
    group: Hand
    label: Model
    base: [conf/hand_remeshed.yaml]
    evaluate: {config: conf/hand_remeshed.yaml}
    paper: {HD: 0.112, MRMS: 0.018, l_cur: 0.005, acc: 91.78}
  hand_model_dagger:
    group: Hand
    label: Model†
    base: [conf/hand_remeshed.yaml]
    overlays: [conf/ablations/no_attack_layers.yaml]
    evaluate: {config: conf/hand_remeshed.yaml}
    paper: {HD: 0.101, MRMS: 0.012, l_cur: 0.003, acc: 85.09}
  hand_pre_model:
    group: Hand
    label: Pre-Model
    base: [conf/hand.yaml]
    reuse: runs/sweeps/ablations/paper
    evaluate: {config: conf/hand_remeshed.yaml}
    paper: {HD: 0.113, MRMS: 0.019, l_cur: 0.004, acc: 83.00}
  hand_pre_model_dagger:
    group: Hand
    label: Pre-Model†
    base: [conf/hand.yaml]
    overlays: [conf/ablations/no_attack_layers.yaml]
    reuse: runs/sweeps/ablations/no_attack_layers
    evaluate: {config: conf/hand_remeshed.yaml}
    paper: {HD: 0.099, MRMS: 0.012, l_cur: 0.003, acc: 77.34}
  asiadragon_model:
    group: Asiadragon
    label: Model
    base: [conf/asiadragon_remeshed.yaml]
    evaluate: {config: conf/asiadragon_remeshed.yaml}
    paper: {HD: 0.059, MRMS: 0.014, l_cur: 0.002, acc: 93.25}
  asiadragon_model_dagger:
    group: Asiadragon
    label: Model†
    base: [conf/asiadragon_remeshed.yaml]
    overlays: [conf/ablations/no_attack_layers.yaml]
    evaluate: {config: conf/asiadragon_remeshed.yaml}
    paper: {HD: 0.042, MRMS: 0.010, l_cur: 0.002, acc: 84.63}
  asiadragon_pre_model:
    group: Asiadragon
    label: Pre-Model
    base: [conf/asiadragon.yaml]
    evaluate: {config: conf/asiadragon_remeshed.yaml}
    paper: {HD: 0.069, MRMS: 0.016, l_cur: 0.006, acc: 83.63}
  asiadragon_pre_model_dagger:
    group: Asiadragon
    label: Pre-Model†
    base: [conf/asiadragon.yaml]
    overlays: [conf/ablations/no_attack_layers.yaml]
    evaluate: {config: conf/asiadragon_remeshed.yaml}
    paper: {HD: 0.058, MRMS: 0.012, l_cur: 0.004, acc: 76.51}
