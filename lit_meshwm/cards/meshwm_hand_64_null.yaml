name: meshwm_hand_64_null
description: 'Hand model for the paper''s protocol, trained through the curvature-null projection (embedder curvature_null): meshwm_general_64_dense
  fine-tuned 60 min on remeshed Hand stand-ins; network alone, one pass, strength 0.028, 8 projection steps: 93.50 % on the real SMPL
  hand at MRMS 0.0160 and l_cur 0.0000 (10 messages), 86.19 % on the five real meshes, 90.78 % on the stand-in test split. It folds
  1.5-9.9 % of the real meshes'' faces over (3.6 % of the hand''s, visible): not for assets, whose default is the invisible budget;
  superseded by meshwm_hand_64_fold (its fine-tune with the fold term), kept as its starting point'
checkpoint: meshwm_hand_64_null.pt
sha256: d76896d40d81fb14b65f9098f8494cb1e63514285622ec0236b3829e177e3bcc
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
      displacement_rms: 0.028
      frame: world
      curvature_null: 8
      curvature_null_iters: 40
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
  normalization: bbox
  moments_radius: 0.3
  proxy_threshold: 5000
  proxy_vertices: 5000
  proxy_smoothing: 1.0
  curvature_repair: 50
  cluster_threshold: 200000
  strength: null
  refine:
    steps: 100
    lr: 0.002
    margin: 3.0
    w_curvature: 10.0
    seed: 0
  refine_retries: 2
  rotation_search: true
  attack_views: true
  spectral_step: 1.0
  lattice: true
  budget: invisible
training:
  command: OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/general.yaml --config conf/recipes/hand_fast.yaml --config conf/recipes/matched_readout.yaml
    --config conf/recipes/hand_connectivity.yaml --model.init_args.init_from=meshwm_general_64_dense --model.init_args.warmup_steps=0
    --model.init_args.freeze_norm_stats=true --model.init_args.optimizer.init_args.lr=3e-4 --model.init_args.loss.init_args.w_curvature=3.0
    --model.init_args.embedder.init_args.curvature_null=4 --model.init_args.embedder.init_args.curvature_null_iters=40 --model.init_args.embedder.init_args.displacement_rms=0.04
    --trainer.max_time 00:01:00:00 --trainer.default_root_dir runs/handnull --trainer.logger lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir
    runs/handnull --trainer.logger.name handnull --trainer.log_every_n_steps 10 (the card then sets displacement_rms 0.028 and curvature_null
    8 for inference)
  data: 'procedural Hand stand-in alone (the general corpus''s hand family, lit_meshwm.data.procedural.shapes: random poses and orientations,
    40 % at the stand-in''s 778-vertex connectivity, the rest remeshed to 500-3000 vertices), 2000 train meshes, seed 0; no real mesh'
  time: 60 min by Lightning's Timer (2350 steps of 16 meshes), from meshwm_general_64_dense's weights; the final weights (last.ckpt)
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), a second training on the other core; no GPU
  per_epoch_metrics: docs/runs/meshwm_hand_64_null_metrics.csv
metrics:
  hd: 0.0809397794778995
  hd_vertex: 0.08256934187191405
  mrms: 0.013681827000091797
  l_cur: 1.0917381233276351e-07
  snr_db: 21.520609994328
  bit_acc:
    attack_layers: 0.9078125
    identity: 0.9528125
    rotation: 0.65625
    gaussian_noise: 0.8065625
    smoothing: 0.953125
    crop: 0.9165625
  evaluated_on: conf/hand.yaml test split (50 stand-in meshes), python -m lit_meshwm evaluate, seed 0
  real_meshes:
    command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_hand_64_null --attacks paper --out
      results/real5_k4_meshwm_hand_64_null
    num_meshes: 5
    messages_per_mesh: 4
    hd: 0.0894
    mrms: 0.0171
    l_cur: 0.0024
    bit_acc:
      attack_layers: 0.8619
      identity: 0.9141
      rotation: 0.6805
      gaussian_noise: 0.6813
      smoothing: 0.9109
      crop: 0.8859
    curvature_null: 8
    attack_layers_per_file:
      armadillo_remeshed: 0.8656
      skull: 0.7492
      smpl_hand_lowres: 0.9336
      smpl_human_man: 0.8703
      spot: 0.8906
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_hand_64_null
        --attacks paper --out results/smpl_hand_k10_meshwm_hand_64_null
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.0952
      mrms: 0.016
      l_cur: 0.0
      bit_acc:
        attack_layers: 0.935
        identity: 0.9531
        rotation: 0.7438
        gaussian_noise: 0.8109
        smoothing: 0.9594
        crop: 0.9172
      curvature_null: 8
source:
  checkpoint: last.ckpt
  epoch: 18
  global_step: 2350
  lightning_version: 2.6.6
