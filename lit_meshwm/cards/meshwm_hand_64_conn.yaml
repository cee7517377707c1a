name: meshwm_hand_64_conn
description: 'Hand model not tied to one triangulation: meshwm_general_64_dense fine-tuned
  60 min on remeshed Hand stand-ins with its BatchNorm statistics frozen and w_curvature
  3; network alone, one pass: 86.78 % on the real SMPL hand at l_cur 0.035 (the general
  cards: 95.31 % at 0.204, 88.09 % at 0.058), 86.62 % on the stand-in test split at
  l_cur 0.041'
checkpoint: meshwm_hand_64_conn.pt
sha256: ae7c99424cfee7ce9924880fb75dba8f36c9c16d6a321ed340e6bc15f9a8a13a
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
      readout: matched
      correlate: laplacian
      frame: world
      band_steps:
      - - 1
        - 4
      - - 4
        - 16
  share_features: false
message:
  ecc_symbols: null
  alphabet: null
inference:
  budget: invisible
  lattice: true
  spectral_step: 1.0
  refine:
    steps: 100
    lr: 0.002
    margin: 3.0
    w_curvature: 10.0
    seed: 0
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
  command: OMP_NUM_THREADS=2 python -m lit_meshwm fit --config conf/general.yaml --config
    conf/recipes/hand_fast.yaml --config conf/recipes/matched_readout.yaml --config
    conf/recipes/hand_connectivity.yaml --model.init_args.init_from=meshwm_general_64_dense
    --model.init_args.warmup_steps=0 --model.init_args.freeze_norm_stats=true --model.init_args.optimizer.init_args.lr=3e-4
    --model.init_args.loss.init_args.w_curvature=3.0 --trainer.max_time 00:01:00:00
    --trainer.default_root_dir runs/handconn --trainer.logger lightning.pytorch.loggers.CSVLogger
    --trainer.logger.save_dir runs/handconn --trainer.logger.name handconn --trainer.log_every_n_steps
    10
  data: 'procedural Hand stand-in alone (the general corpus''s hand family, lit_meshwm.data.procedural.shapes:
    random poses and orientations, 40 % at the stand-in''s 778-vertex connectivity,
    the rest remeshed to 500-3000 vertices), 2000 train meshes, seed 0'
  time: 60 min by Lightning's Timer (7073 optimizer steps of 16 meshes), from meshwm_general_64_dense's
    weights, BatchNorm statistics frozen; the final weights (last.ckpt)
  hardware: 2 CPU cores, 2 torch threads (OMP_NUM_THREADS=2), short evaluations beside
    it; no GPU
  per_epoch_metrics: docs/runs/meshwm_hand_64_conn_metrics.csv
metrics:
  hd: 0.03955344002487712
  hd_vertex: 0.043601760794241516
  mrms: 0.013574345791346783
  l_cur: 0.041009392711091365
  snr_db: 20.87444282960983
  bit_acc:
    attack_layers: 0.86625
    identity: 0.9346875
    rotation: 0.6884375
    gaussian_noise: 0.59
    smoothing: 0.925625
    crop: 0.9065625
  evaluated_on: conf/hand.yaml test split (50 stand-in meshes), python -m lit_meshwm evaluate, seed 0
  real_meshes:
    command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_hand_64_conn --attacks
      paper --out results/real5_k4_meshwm_hand_64_conn
    num_meshes: 5
    messages_per_mesh: 4
    hd: 0.0422
    mrms: 0.0155
    l_cur: 0.0163
    bit_acc:
      attack_layers: 0.7747
      identity: 0.8414
      rotation: 0.6664
      gaussian_noise: 0.5094
      smoothing: 0.8258
      crop: 0.818
    attack_layers_per_file:
      armadillo_remeshed: 0.7781
      skull: 0.6695
      smpl_hand_lowres: 0.882
      smpl_human_man: 0.7914
      spot: 0.7523
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_hand_64_conn
        --attacks paper --out results/smpl_hand_k10_meshwm_hand_64_conn
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.0392
      mrms: 0.0144
      l_cur: 0.0354
      bit_acc:
        attack_layers: 0.8678
        identity: 0.9187
        rotation: 0.7766
        gaussian_noise: 0.5672
        smoothing: 0.9078
        crop: 0.8938
    smpl_hand_lowres_10_messages_strength_0.015:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_hand_64_conn
        --strength 0.015 --attacks paper --out results/smpl_hand_k10_meshwm_hand_64_conn_s0.015
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.02
      mrms: 0.0072
      l_cur: 0.01
      bit_acc:
        attack_layers: 0.7234
        identity: 0.7641
        rotation: 0.6766
        gaussian_noise: 0.5344
        smoothing: 0.7609
        crop: 0.7531
      strength: 0.015
    smpl_hand_lowres_10_messages_strength_0.0075:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_hand_64_conn
        --strength 0.0075 --attacks paper --out results/smpl_hand_k10_meshwm_hand_64_conn_s0.0075
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.01
      mrms: 0.0036
      l_cur: 0.0027
      bit_acc:
        attack_layers: 0.6172
        identity: 0.6375
        rotation: 0.6
        gaussian_noise: 0.5094
        smoothing: 0.6422
        crop: 0.6406
      strength: 0.0075
  remeshed_hand_standins:
    command: python -m lit_meshwm evaluate --config conf/general.yaml --data data.init_args.families=[hand] --data data.init_args.num_val=50
      --data data.init_args.min_vertices=500 --data data.init_args.max_vertices=3000 --ckpt_path meshwm_hand_64_conn --attacks
      paper --out results/handconn_test_meshwm_hand_64_conn
    num_meshes: 100
    hd: 0.0448
    mrms: 0.0165
    l_cur: 0.0452
    bit_acc:
      attack_layers: 0.7882
      identity: 0.847
      rotation: 0.6673
      gaussian_noise: 0.5677
      smoothing: 0.8361
      crop: 0.8084
    data: 'procedural: the training corpus''s test split (100 hand stand-ins, 500-3000 vertices)'
  note: 'network alone, one pass, the paper''s protocol; the top-level metrics: the Hand stand-in test split of conf/hand.yaml
    (procedural, 778 vertices); real_meshes: the five real meshes of ../shared/meshes'
source:
  checkpoint: last.ckpt
  epoch: 56
  global_step: 7073
  lightning_version: 2.6.6
