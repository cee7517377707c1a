name: meshwm_asiadragon_64_lcur
description: 'Asiadragon stand-in model after the curvature stage: 93.2 % under the
  attack layers on 50 test meshes at MRMS 0.0104, l_cur 0.0025 (paper: 95.22 %, 0.014,
  0.001)'
checkpoint: meshwm_asiadragon_64_lcur.pt
sha256: 05c9c933fae350775ad257b86c84be4272274cca5e6b110a7801d8a7bfaf2269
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
  command: OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/asiadragon.yaml
    --config conf/recipes/hand_fast.yaml --data.init_args.batch_size=16 --trainer.max_time
    00:00:40:00 --trainer.default_root_dir runs/dragon_v3 --trainer.logger lightning.pytorch.loggers.CSVLogger
    --trainer.logger.save_dir runs/dragon_v3 --trainer.logger.name stage1 && (the
    same with --trainer.max_time 00:01:25:00 --ckpt_path runs/dragon_v3/stage1/version_0/checkpoints/last.ckpt)
    && OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/asiadragon.yaml --config
    conf/recipes/hand_fast.yaml --config conf/recipes/hand_curvature.yaml --data.init_args.batch_size=16
    --model.init_args.init_from=runs/dragon_v3/stage1/version_1/checkpoints/last.ckpt
    --model.init_args.loss.init_args.curvature_budget=0.001 --model.init_args.optimizer.init_args.lr=1e-4
    --trainer.max_time 00:00:15:00 --trainer.default_root_dir runs/dragon_v4 --trainer.logger
    lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir runs/dragon_v4 --trainer.logger.name
    stage2
  data: 'procedural Asiadragon stand-in (lit_meshwm.data.procedural.asiadragon: tet meshes,
    959 vertices, 10364 faces), 7503 train meshes, seed 0'
  time: '100 min: stage 1 85 min (40 min, then resumed from its last.ckpt for 45 min;
    7363 optimizer steps of 16 meshes), stage 2 15 min (1292 steps) from stage 1''s
    final weights; the final stage-2 weights'
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), the other core running
    other work; no GPU
  per_epoch_metrics: docs/runs/meshwm_asiadragon_64_lcur_metrics.csv
metrics:
  hd: 0.04591952203207378
  hd_vertex: 0.046400812429388365
  mrms: 0.010422252598825975
  l_cur: 0.0024653383479798555
  snr_db: 20.263560162366783
  bit_acc:
    attack_layers: 0.9316875000000002
    identity: 0.99
    rotation: 0.8890625
    gaussian_noise: 0.5528125
    smoothing: 0.96625
    crop: 0.9015625
  evaluated_on: conf/asiadragon.yaml test split (50 stand-in meshes), python -m lit_meshwm
    evaluate, seed 0
  informed_embedding:
    # the same networks with the API's default embedding: the embedder's displacement refined for
    # 100 Adam steps against the fixed extractor (lit_meshwm.watermark.refine); extraction unchanged, blind
    command: python -m lit_meshwm evaluate --config conf/asiadragon.yaml --ckpt_path meshwm_asiadragon_64_lcur --refine 100 --limit 50
      --out DIR
    hd: 0.05149217137602827
    mrms: 0.010678021587218709
    l_cur: 0.0009354056591768414
    bit_acc:
      attack_layers: 0.9815
      identity: 1.0
      rotation: 0.978125
      gaussian_noise: 0.656875
      smoothing: 1.0
      crop: 0.9934375
    hardest_settings:
      rotation_30: 0.71125
      gaussian_noise_0.03: 0.656875
      smoothing_0.8: 0.9196875
      crop_0.3: 0.645625
    embed_s: 2.943
    embed_s_note: median per mesh, one torch thread, the other core busy (one pass 0.01 s)
  real_meshes:
  # network alone, one pass, the paper's protocol, on real meshes (armadillo_remeshed.obj, skull.obj,
  # smpl_hand_lowres.obj, smpl_human_man.obj, spot.obj); not stand-in data. Trained on the
  # Asiadragon stand-in only, this card reads at chance on them (docs/training.md)
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_asiadragon_64_lcur --attacks paper --out results/smpl_hand_k10_meshwm_asiadragon_64_lcur
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.0397
      mrms: 0.0160
      l_cur: 0.0098
      bit_acc: {attack_layers: 0.5019, identity: 0.5016, rotation: 0.4922, gaussian_noise: 0.5094, smoothing: 0.4969, crop: 0.5375}
    five_meshes_4_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_asiadragon_64_lcur --attacks paper --out results/real5_k4_meshwm_asiadragon_64_lcur
      num_meshes: 5
      messages_per_mesh: 4
      hd: 0.0429
      mrms: 0.0164
      l_cur: 0.0077
      bit_acc: {attack_layers: 0.5128, identity: 0.5117, rotation: 0.5102, gaussian_noise: 0.5492, smoothing: 0.5117, crop: 0.5094}
      attack_layers_per_file: {armadillo_remeshed: 0.5211, skull: 0.4805, smpl_hand_lowres: 0.5086, smpl_human_man: 0.5062, spot: 0.5477}
source:
  checkpoint: last.ckpt
  epoch: 2
  global_step: 1292
  lightning_version: 2.6.6
