name: meshwm_general_64
description: 'General model (fine-tuned from the Hand model on the procedural corpus for 30 min): weak,
  70 % of the bits under the attack layers on unseen procedural meshes, 70 % without attack on five real meshes'
checkpoint: meshwm_general_64.pt
sha256: d7a24f4e4a564bc690a2412a62ab668a59293edeebea7cc7586ee527d709e5dc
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
message: {}
inference: {}
training:
  command: OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/general.yaml --config
    conf/recipes/hand_fast.yaml --model.init_args.init_from=<meshwm_hand_64 run, step
    2328 checkpoint> --trainer.max_time 00:00:30:00 --trainer.default_root_dir runs/general_ft
    --trainer.logger lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir
    runs/general_ft --trainer.logger.name general_ft --trainer.log_every_n_steps 10
  data: 'procedural general corpus (lit_meshwm.data.general: 11 families, 500-5000
    vertices, random orientations), 2000 train meshes, seed 0'
  time: 30 min fine-tuning (1339 optimizer steps of 16 meshes; best validation at
    step 1250), from the Hand model after 2328 steps (24 min)
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), the other core running
    another training; no GPU
  per_epoch_metrics: docs/runs/meshwm_general_64_metrics.csv
metrics:
  hd: 0.05338565916431016
  hd_vertex: 0.05571790956802406
  mrms: 0.01703793218124557
  l_cur: 0.06422690321511756
  snr_db: 21.84640731109963
  bit_acc:
    attack_layers: 0.70215625
    identity: 0.738125
    rotation: 0.57015625
    gaussian_noise: 0.5553125
    smoothing: 0.73078125
    crop: 0.70984375
  evaluated_on: conf/general.yaml test split (100 procedural meshes), python -m lit_meshwm
    evaluate, seed 0
source:
  checkpoint: best-epoch=9-step=1250.ckpt
  epoch: 9
  global_step: 1250
  lightning_version: 2.6.6
