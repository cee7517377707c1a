name: meshwm_general_64
description: 'General model (fine-tuned from the Hand model on the procedural corpus
  for 410 min): 83.5 % of the bits under the attack layers in one network pass on
  unseen procedural meshes; through the API (informed embedding, rotation search)
  see docs/embedding.md'
checkpoint: meshwm_general_64.pt
sha256: 12c6d9127493a4ac4d9ce91d2685c738c7ef8aea8b039faf8d324cd3f27f8451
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
    --ckpt_path runs/general_ft/general_ft/version_2/checkpoints/last.ckpt && OMP_NUM_THREADS=1
    python -m lit_meshwm fit --config conf/general.yaml --config conf/recipes/hand_fast.yaml
    --trainer.max_time 00:06:50:00 --trainer.default_root_dir runs/general_ft --trainer.logger
    lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir runs/general_ft
    --trainer.logger.name general_ft --trainer.log_every_n_steps 10 --ckpt_path runs/general_ft/general_ft/version_3/checkpoints/last.ckpt
  data: 'procedural general corpus (lit_meshwm.data.general: 11 families, 500-5000
    vertices, random orientations), 2000 train meshes, seed 0'
  time: '410 min of fine-tuning by Lightning''s Timer (18249 optimizer steps of 16
    meshes), from the Hand model after 2328 steps (24 min): 30 min, resumed from that
    run''s last.ckpt (which, written before the ModelCheckpoint fix, held its step-1250
    weights) to 88 min, then resumed from each run''s last.ckpt to 195, 300 and 410
    min; the final weights'
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), the other core running
    other work; no GPU
  per_epoch_metrics: docs/runs/meshwm_general_64_metrics.csv
metrics:
  hd: 0.053238106697452325
  hd_vertex: 0.05619632644647404
  mrms: 0.01736744557917337
  l_cur: 0.09009583007497562
  snr_db: 21.846406939025993
  bit_acc:
    attack_layers: 0.8347187500000001
    identity: 0.90359375
    rotation: 0.61703125
    gaussian_noise: 0.59734375
    smoothing: 0.8921875
    crop: 0.87109375
  evaluated_on: conf/general.yaml test split (100 procedural meshes), python -m lit_meshwm
    evaluate, seed 0
  informed_embedding:
    # the same networks with the API's default embedding: the embedder's displacement refined for
    # 100 Adam steps against the fixed extractor (lit_meshwm.refine); extraction unchanged, blind, one pose
    command: python -m lit_meshwm evaluate --config conf/general.yaml --ckpt_path meshwm_general_64 --attacks
      paper --refine 100 --out DIR
    hd: 0.05768611053419737
    mrms: 0.012882343701972047
    l_cur: 0.0043734181242469725
    bit_acc:
      attack_layers: 0.95696875
      identity: 0.99890625
      rotation: 0.76265625
      gaussian_noise: 0.6709375
      smoothing: 0.99859375
      crop: 0.9934375
    hardest_settings:
      rotation_30: 0.6225
      gaussian_noise_0.03: 0.6709375
      smoothing_0.8: 0.83671875
      crop_0.3: 0.7878125
    embed_s: 2.289
    embed_s_note: median per mesh, one torch thread, the other core busy (one pass 0.01 s)
source:
  checkpoint: last.ckpt
  epoch: 146
  global_step: 18249
  lightning_version: 2.6.6
