name: meshwm_hand_64_null
description: 'Hand model for the paper''s protocol, trained through the curvature-null projection (embedder curvature_null): meshwm_general_64_dense
  fine-tuned 60 min on remeshed Hand stand-ins; network alone, one pass, strength 0.028, 8 projection steps: 93.88 % on the real SMPL
  hand at MRMS 0.0146 and l_cur 0.0000 (10 messages), 86.80 % on the five real meshes, 91.21 % on the stand-in test split. It folds
  1.5-9.8 % of the real meshes'' faces over (3.5 % of the hand''s, visible): not for assets, whose default is the invisible budget;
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
  hd: 0.07668353549237998
  hd_vertex: 0.07820303340807887
  mrms: 0.01321456886304115
  l_cur: 1.5305288533292338e-07
  snr_db: 21.64844240949508
  bit_acc:
    attack_layers: 0.9120625
    identity: 0.9559375
    rotation: 0.656875
    gaussian_noise: 0.815
    smoothing: 0.9571875
    crop: 0.9225
  evaluated_on: conf/hand.yaml test split (50 stand-in meshes), python -m lit_meshwm evaluate, seed 0
  real_meshes:
    command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_hand_64_null --attacks paper --out
      results/real5_k4_meshwm_hand_64_null
    num_meshes: 5
    messages_per_mesh: 4
    hd: 0.0829
    mrms: 0.0162
    l_cur: 0.0028
    bit_acc:
      attack_layers: 0.868
      identity: 0.9203
      rotation: 0.6875
      gaussian_noise: 0.6859
      smoothing: 0.9195
      crop: 0.8914
    curvature_null: 8
    attack_layers_per_file:
      armadillo_remeshed: 0.8602
      skull: 0.75
      smpl_hand_lowres: 0.9445
      smpl_human_man: 0.8891
      spot: 0.8961
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_hand_64_null
        --attacks paper --out results/smpl_hand_k10_meshwm_hand_64_null
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.0797
      mrms: 0.0146
      l_cur: 0.0
      bit_acc:
        attack_layers: 0.9387
        identity: 0.9594
        rotation: 0.7625
        gaussian_noise: 0.8125
        smoothing: 0.9688
        crop: 0.9281
      curvature_null: 8
  real_folded_faces:
    command: python scripts/network_distortion.py --ckpt_path meshwm_hand_64_null --render --out results/network_distortion_meshwm_hand_64_null/distortion.json
    measure: faces whose normal turns by more than 90 degrees, one message
    per_file:
      armadillo_remeshed:
        faces: 29170
        folded: 433
        fraction: 0.01484
        normal_change_mean_deg: 9.77
        normal_change_p99_deg: 122.1
      skull:
        faces: 100002
        folded: 9751
        fraction: 0.09751
        normal_change_mean_deg: 25.05
        normal_change_p99_deg: 172.0
      smpl_hand_lowres:
        faces: 1602
        folded: 56
        fraction: 0.03496
        normal_change_mean_deg: 16.8
        normal_change_p99_deg: 149.7
      smpl_human_man:
        faces: 13776
        folded: 413
        fraction: 0.02998
        normal_change_mean_deg: 12.29
        normal_change_p99_deg: 148.7
      spot:
        faces: 5856
        folded: 165
        fraction: 0.02818
        normal_change_mean_deg: 11.21
        normal_change_p99_deg: 163.1
source:
  checkpoint: last.ckpt
  epoch: 18
  global_step: 2350
  lightning_version: 2.6.6
