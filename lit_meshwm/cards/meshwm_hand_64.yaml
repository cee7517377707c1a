name: meshwm_hand_64
description: 'Hand stand-in model (second fast recipe: correlation readout, displacement
  budget 0.03), 55 min on 2 CPU cores: 97.6 % under the attack layers on the test
  split, l_cur 0.024 (the paper''s: 0.003; embed with strength 0.01 for l_cur 0.0023
  at 85.7 %)'
checkpoint: meshwm_hand_64.pt
sha256: 73646bbf33f81304a88b929c3dda95c94cef01170a9e169caafcddc89babb89b
num_bits: 64
model:
  embedder:
    class_path: lit_meshwm.models.MeshEmbedder
    init_args:
      num_bits: 64
      hidden_channels: 64
      num_blocks: 5
      num_agg_blocks: 2
      degree_norm: true
      batch_norm: true
      residual: true
      offset_scale: 1.0
      sparse: true
      input_features: xyz+laplacian
      message_mode: carrier
      displacement_rms: 0.03
      frame: world
  extractor:
    class_path: lit_meshwm.models.MeshExtractor
    init_args:
      num_bits: 64
      hidden_channels: 64
      num_blocks: 5
      mlp_channels: null
      degree_norm: true
      batch_norm: true
      sparse: true
      input_features: xyz+laplacian
      readout: correlation
      correlate: laplacian
      frame: world
  share_features: false
message:  # the message code (lit_meshwm.watermark.settings.CodecSettings; null: the payload's default)
  ecc_symbols: null
  alphabet: null
inference:  # the pipeline's settings (lit_meshwm.watermark.settings.Settings, flat names); load(**kw) overrides them
  budget: invisible
  lattice: true
  spectral_step: 1.0
  refine: {steps: 100, lr: 0.002, margin: 3.0, w_curvature: 10.0, seed: 0}
  refine_retries: 2
  rotation_search: true
  attack_views: true
  strength: null
  proxy_threshold: 5000
  proxy_vertices: 5000
  proxy_smoothing: 1.0
  curvature_repair: 50
  cluster_threshold: 200000
  normalization: bbox
  moments_radius: 0.3
training:
  command: OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/hand.yaml --config
    conf/recipes/hand_fast.yaml --data.init_args.batch_size=16 --trainer.max_time
    00:00:55:00 --trainer.default_root_dir runs/hand_v2 --trainer.logger lightning.pytorch.loggers.CSVLogger
    --trainer.logger.save_dir runs/hand_v2 --trainer.logger.name hand_v2 --trainer.log_every_n_steps
    10
  data: procedural Hand stand-in (lit_meshwm.data.procedural.hand), 1554 train meshes,
    seed 0
  time: 55 min (5326 optimizer steps of 16 meshes; best validation at step 5141)
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), the other core running
    another training; no GPU
  per_epoch_metrics: docs/runs/meshwm_hand_64_metrics.csv
metrics:
  hd: 0.08132326437635023
  hd_vertex: 0.0829440762935592
  mrms: 0.015152138543719615
  l_cur: 0.024012531852543085
  snr_db: 20.874443691838067
  bit_acc:
    attack_layers: 0.9763124999999999
    identity: 0.9984375
    rotation: 0.8675
    gaussian_noise: 0.7853125
    smoothing: 0.996875
    crop: 0.925625
  evaluated_on: conf/hand.yaml test split (50 stand-in meshes), python -m lit_meshwm
    evaluate, seed 0
  real_meshes:
  # network alone, one pass, the paper's protocol, on real meshes (armadillo_remeshed.obj, skull.obj,
  # smpl_hand_lowres.obj, smpl_human_man.obj, spot.obj); not stand-in data. Trained on the Hand
  # stand-in only, this card reads at chance on them (docs/training.md)
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_hand_64 --attacks paper --out results/smpl_hand_k10_meshwm_hand_64
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.0747
      mrms: 0.0175
      l_cur: 0.0290
      bit_acc: {attack_layers: 0.6325, identity: 0.6438, rotation: 0.5703, gaussian_noise: 0.6234, smoothing: 0.6250, crop: 0.6328}
    five_meshes_4_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_hand_64 --attacks paper --out results/real5_k4_meshwm_hand_64
      num_meshes: 5
      messages_per_mesh: 4
      hd: 0.0689
      mrms: 0.0169
      l_cur: 0.0630
      bit_acc: {attack_layers: 0.5347, identity: 0.5352, rotation: 0.5211, gaussian_noise: 0.5500, smoothing: 0.5312, crop: 0.5383}
      attack_layers_per_file: {armadillo_remeshed: 0.4789, skull: 0.5000, smpl_hand_lowres: 0.6281, smpl_human_man: 0.5086, spot: 0.5578}
source:
  checkpoint: best-epoch=52-step=5141.ckpt
  epoch: 52
  global_step: 5141
  lightning_version: 2.6.6
