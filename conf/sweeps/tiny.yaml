# A seconds-long sweep for tests/test_sweep.py: two variants of conf/debug.yaml, 3 optimizer steps each
# (24 meshes / batch 8 = one epoch, so one validation and a best checkpoint), evaluated on 2 test meshes.
name: tiny
base: [conf/debug.yaml]
overrides: [data.init_args.num_train=24]
seeds: [0]
budget: {max_steps: 3}
trainer: {num_sanity_val_steps: 0}
evaluate:
  config: conf/debug.yaml
  attacks: [rotation, gaussian_noise]
  limit: 2
  num_samples: 500
  points: {rotation: [30]}
variants:
  paper:
    label: paper
  no_curvature:
    overlays: [conf/ablations/no_curvature.yaml]
    label: no l_cur
