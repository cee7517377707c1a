# A 6-minutes-per-model version of conf/sweeps/transfer.yaml on top of the fast recipe
# (conf/recipes/hand_fast.yaml; the paper's recipe does not leave chance in minutes on a CPU), batch 16,
# one torch thread. The Hand Pre-Model rows reuse runs/sweeps/ablations_quick/{paper,no_attack_layers}
# (same recipe, budget and seed) when that sweep has finished. This is what docs/ablations.md reports:
#   OMP_NUM_THREADS=1 python -m lit_meshwm sweep conf/sweeps/ablations_quick.yaml
#   OMP_NUM_THREADS=1 python -m lit_meshwm sweep conf/sweeps/transfer_quick.yaml
name: transfer_quick
description: >-
  Transfer to remeshed data (1024-vertex remeshes, non-template); the fast recipe, batch 16 on CPU, 6 minutes of
  training per model; every row evaluated on the first 50 meshes of the remeshed test split of its dataset (Hand has
  50; Asiadragon's 500 would take hours to evaluate on a CPU).
out: runs/sweeps/transfer_quick
overrides: [data.init_args.batch_size=16]
seeds: [0]
budget: {max_time: "00:00:06:00"}
evaluate:
  attacks: [paper]
  limit: 50
  num_samples: 5000
  seed: 0
  points: {rotation: [30], smoothing: [0.8]}
variants:
  hand_model:
    group: Hand
    label: Model
    base: [conf/hand_remeshed.yaml, conf/recipes/hand_fast.yaml]
    evaluate: {config: conf/hand_remeshed.yaml}
    paper: {HD: 0.112, MRMS: 0.018, l_cur: 0.005, acc: 91.78}
  hand_model_dagger:
    group: Hand
    label: Model†
    base: [conf/hand_remeshed.yaml, conf/recipes/hand_fast.yaml]
    overlays: [conf/ablations/no_attack_layers.yaml]
    evaluate: {config: conf/hand_remeshed.yaml}
    paper: {HD: 0.101, MRMS: 0.012, l_cur: 0.003, acc: 85.09}
  hand_pre_model:
    group: Hand
    label: Pre-Model
    base: [conf/hand.yaml, conf/recipes/hand_fast.yaml]
    reuse: runs/sweeps/ablations_quick/paper
    evaluate: {config: conf/hand_remeshed.yaml}
    paper: {HD: 0.113, MRMS: 0.019, l_cur: 0.004, acc: 83.00}
  hand_pre_model_dagger:
    group: Hand
    label: Pre-Model†
    base: [conf/hand.yaml, conf/recipes/hand_fast.yaml]
    overlays: [conf/ablations/no_attack_layers.yaml]
    reuse: runs/sweeps/ablations_quick/no_attack_layers
    evaluate: {config: conf/hand_remeshed.yaml}
    paper: {HD: 0.099, MRMS: 0.012, l_cur: 0.003, acc: 77.34}
  asiadragon_model:
    group: Asiadragon
    label: Model
    base: [conf/asiadragon_remeshed.yaml, conf/recipes/hand_fast.yaml]
    evaluate: {config: conf/asiadragon_remeshed.yaml}
    paper: {HD: 0.059, MRMS: 0.014, l_cur: 0.002, acc: 93.25}
  asiadragon_model_dagger:
    group: Asiadragon
    label: Model†
    base: [conf/asiadragon_remeshed.yaml, conf/recipes/hand_fast.yaml]
    overlays: [conf/ablations/no_attack_layers.yaml]
    evaluate: {config: conf/asiadragon_remeshed.yaml}
    paper: {HD: 0.042, MRMS: 0.010, l_cur: 0.002, acc: 84.63}
  asiadragon_pre_model:
    group: Asiadragon
    label: Pre-Model
    base: [conf/asiadragon.yaml, conf/recipes/hand_fast.yaml]
    evaluate: {config: conf/asiadragon_remeshed.yaml}
    paper: {HD: 0.069, MRMS: 0.016, l_cur: 0.006, acc: 83.63}
  asiadragon_pre_model_dagger:
    group: Asiadragon
    label: Pre-Model†
    base: [conf/asiadragon.yaml, conf/recipes/hand_fast.yaml]
    overlays: [conf/ablations/no_attack_layers.yaml]
    evaluate: {config: conf/asiadragon_remeshed.yaml}
    paper: {HD: 0.058, MRMS: 0.012, l_cur: 0.004, acc: 76.51}
