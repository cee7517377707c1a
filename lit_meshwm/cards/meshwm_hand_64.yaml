name: meshwm_hand_64
description: 'Hand stand-in model (fast recipe, 30 min on 2 CPU cores); weak: ~63
  % bit accuracy under the attack layers'
checkpoint: meshwm_hand_64.pt
sha256: e509e6ffeff55e200000224630b9d7662af95fdb2e49dcd2c1570d3d5daed4f4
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
      offset_scale: 0.05
      sparse: true
      input_features: xyz+laplacian
      message_mode: carrier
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
  share_features: false
message: {}
inference: {}
training:
  command: python -m lit_meshwm fit --config conf/hand.yaml --config conf/recipes/hand_fast.yaml
    --data.init_args.batch_size=16 --trainer.max_time 00:00:30:00
  data: procedural Hand stand-in (lit_meshwm.data.hand_standin), 1554 train meshes,
    seed 0
  time: 30 min (3977 optimizer steps of 16 meshes)
  hardware: 2 shared CPU cores, 1 torch thread (OMP_NUM_THREADS=1), no GPU
  per_epoch_metrics: docs/runs/meshwm_hand_64_metrics.csv
metrics:
  hd: 0.06448018278998993
  hd_vertex: 0.0661596013291453
  mrms: 0.015013782928749348
  l_cur: 0.0020587594177163392
  snr_db: 21.274762469137418
  bit_acc:
    attack_layers: 0.6279374999999999
    identity: 0.6353125
    rotation: 0.6178125
    gaussian_noise: 0.5953125
    smoothing: 0.62375
    crop: 0.6265625
  evaluated_on: conf/hand.yaml test split (50 stand-in meshes), python -m lit_meshwm
    evaluate, seed 0
source:
  checkpoint: best-epoch=40-step=3977.ckpt
  epoch: 40
  global_step: 3977
  lightning_version: 2.6.6
