name: meshwm_general_64
description: 'General model (fine-tuned from the Hand model on the procedural corpus
  for 300 min): 82.4 % of the bits under the attack layers in one network pass on
  unseen procedural meshes; through the API (informed embedding, rotation search)
  see docs/embedding.md'
checkpoint: meshwm_general_64.pt
sha256: b72c3485bc474d3f2f936170ae7892d8d5d431f64900d08062b1f943b870f1f8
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
    && OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/general.yaml --config
    conf/recipes/hand_fast.yaml --trainer.max_time 00:01:28:00 --trainer.default_root_dir
    runs/general_ft --trainer.logger lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir
    runs/general_ft --trainer.logger.name general_ft --trainer.log_every_n_steps 10
    --ckpt_path runs/general_ft/general_ft/version_0/checkpoints/last.ckpt && OMP_NUM_THREADS=1
    python -m lit_meshwm fit --config conf/general.yaml --config conf/recipes/hand_fast.yaml
    --trainer.max_time 00:03:15:00 --trainer.default_root_dir runs/general_ft --trainer.logger
    lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir runs/general_ft
    --trainer.logger.name general_ft --trainer.log_every_n_steps 10 --ckpt_path runs/general_ft/general_ft/version_1/checkpoints/last.ckpt
    && OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/general.yaml --config
    conf/recipes/hand_fast.yaml --trainer.max_time 00:05:00:00 --trainer.default_root_dir
    runs/general_ft --trainer.logger lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir
    runs/general_ft --trainer.logger.name general_ft --trainer.log_every_n_steps 10
    --ckpt_path runs/general_ft/general_ft/version_2/checkpoints/last.ckpt
  data: 'procedural general corpus (lit_meshwm.data.general: 11 families, 500-5000
    vertices, random orientations), 2000 train meshes, seed 0'
  time: '300 min of fine-tuning by Lightning''s Timer (13160 optimizer steps of 16
    meshes), from the Hand model after 2328 steps (24 min): 30 min, resumed from that
    run''s last.ckpt (which, written before the ModelCheckpoint fix, held its step-1250
    weights) to 88 min, then resumed from each run''s last.ckpt to 195 and 300 min;
    the final weights'
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), the other core running
    other work; no GPU
  per_epoch_metrics: docs/runs/meshwm_general_64_metrics.csv
metrics:
  hd: 0.053157749543259934
  hd_vertex: 0.055870758167545
  mrms: 0.01724402762406498
  l_cur: 0.08675953707421628
  snr_db: 21.84640761860989
  bit_acc:
    attack_layers: 0.8244062499999998
    identity: 0.891875
    rotation: 0.6234375
    gaussian_noise: 0.58484375
    smoothing: 0.88578125
    crop: 0.86125
  evaluated_on: conf/general.yaml test split (100 procedural meshes), python -m lit_meshwm
    evaluate, seed 0
  informed_embedding:
    # the same networks with the API's default embedding: the embedder's displacement refined for
    # 100 Adam steps against the fixed extractor (lit_meshwm.refine); extraction unchanged, blind, one pose
    command: python -m lit_meshwm evaluate --config conf/general.yaml --ckpt_path meshwm_general_64
      --attacks paper --refine 100 --out DIR
    hd: 0.0604593424502654
    mrms: 0.012601656642884198
    l_cur: 0.004426574566424189
    bit_acc:
      attack_layers: 0.9486875
      identity: 0.99828125
      rotation: 0.75109375
      gaussian_noise: 0.64171875
      smoothing: 0.9978125
      crop: 0.9921875
    hardest_settings:
      rotation_30: 0.61765625
      gaussian_noise_0.03: 0.64171875
      smoothing_0.8: 0.8565625
      crop_0.3: 0.7809375
    embed_s: 2.796
    embed_s_note: median per mesh, one torch thread, the other core busy (one pass 0.01 s)
source:
  checkpoint: last.ckpt
  epoch: 105
  global_step: 13160
  lightning_version: 2.6.6
