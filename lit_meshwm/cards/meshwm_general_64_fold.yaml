name: meshwm_general_64_fold
description: 'General model for the paper''s protocol: meshwm_general_64_dense trained 70 min through the curvature-null projection,
  then 55 min with the fold term (w_fold=4), on the procedural general corpus; network alone, one pass, strength 0.030, 8 projection
  steps: 87.20 % on the five real meshes at MRMS 0.0157 and l_cur 0.0005 (4 messages; issue 23 asks 92 %), 92.84 % on the real SMPL
  hand, 84.79 % on the procedural test split. It folds 0.30-2.31 % of the real meshes'' faces, and the mark is visible at this distortion
  (bulges on the SMPL man''s belly and thighs): not for assets, whose default is the invisible budget'
checkpoint: meshwm_general_64_fold.pt
sha256: 6b66a658f87eb39b36346521337c4aede39edcfc74a709dcc442f29fa6b8f733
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
  command: OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/general.yaml --config conf/recipes/hand_fast.yaml --model.init_args.extractor.init_args.readout=matched
    --model.init_args.init_from=meshwm_general_64_dense --model.init_args.warmup_steps=0 --model.init_args.optimizer.init_args.lr=3e-4
    --model.init_args.loss.init_args.w_curvature=3.0 --data.init_args.min_vertices=500 --data.init_args.max_vertices=10000 --data.init_args.num_val=50
    --model.init_args.embedder.init_args.curvature_null=4 --model.init_args.embedder.init_args.curvature_null_iters=40 --model.init_args.embedder.init_args.displacement_rms=0.036
    --trainer.max_time 00:01:10:00 --trainer.default_root_dir runs/null --trainer.logger lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir
    runs/null --trainer.logger.name null --trainer.log_every_n_steps 10 && (the same with --model.init_args.init_from=runs/null/version_0/checkpoints/last.ckpt
    --model.init_args.loss.init_args.w_fold=4.0 --trainer.max_time 00:00:55:00 and runs/genfold, logger name genfold, in place of runs/null
    and null; the card then sets displacement_rms 0.030 and curvature_null 8 for inference)
  data: 'procedural general corpus (lit_meshwm.data.procedural.shapes: 11 families, 500-10000 vertices log-uniform, random orientations),
    2000 train meshes, seed 0; no real mesh'
  time: '125 min by Lightning''s Timer: 70 min through the curvature-null projection (822 steps of 16), then 55 min with the fold term
    (858 steps), from meshwm_general_64_dense''s weights; the final weights (last.ckpt)'
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), a second training on the other core; no GPU
  per_epoch_metrics: docs/runs/meshwm_general_64_fold_metrics.csv
metrics:
  hd: 0.06612688716631641
  hd_vertex: 0.07033985719155698
  mrms: 0.015336444763540713
  l_cur: 0.0004731154085560632
  snr_db: 22.05485951527378
  bit_acc:
    attack_layers: 0.8479062500000001
    identity: 0.90734375
    rotation: 0.58796875
    gaussian_noise: 0.71625
    smoothing: 0.900625
    crop: 0.87359375
  evaluated_on: conf/general.yaml test split (100 procedural meshes), python -m lit_meshwm evaluate, seed 0
  real_meshes:
    command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_general_64_fold --attacks paper
      --out results/real5_k4_meshwm_general_64_fold
    num_meshes: 5
    messages_per_mesh: 4
    hd: 0.0696
    mrms: 0.0157
    l_cur: 0.0005
    bit_acc:
      attack_layers: 0.872
      identity: 0.9328
      rotation: 0.6547
      gaussian_noise: 0.6492
      smoothing: 0.925
      crop: 0.9039
    curvature_null: 8
    attack_layers_per_file:
      armadillo_remeshed: 0.8578
      skull: 0.8438
      smpl_hand_lowres: 0.918
      smpl_human_man: 0.8594
      spot: 0.8812
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_general_64_fold
        --attacks paper --out results/smpl_hand_k10_meshwm_general_64_fold
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.0653
      mrms: 0.0138
      l_cur: 0.0
      bit_acc:
        attack_layers: 0.9284
        identity: 0.9531
        rotation: 0.7375
        gaussian_noise: 0.7812
        smoothing: 0.9469
        crop: 0.9
      curvature_null: 8
    messages_8:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 8 --ckpt_path meshwm_general_64_fold --attacks paper
        --out results/real5_k8_meshwm_general_64_fold
      num_meshes: 5
      messages_per_mesh: 8
      hd: 0.0709
      mrms: 0.0159
      l_cur: 0.0006
      bit_acc:
        attack_layers: 0.8762
        identity: 0.9402
        rotation: 0.6758
        gaussian_noise: 0.6371
        smoothing: 0.9355
        crop: 0.909
      curvature_null: 8
  public_check_meshes:
    # four more real meshes nobody here trained on: goathead, koala_low_resolution, sword, wingnut of
    # github.com/odedstein/meshes (CC BY 3.0 / 4.0; authors in data/README.md), read from a user folder
    command: python -m lit_meshwm evaluate --meshes data/public/odedstein_check --messages 4 --ckpt_path meshwm_general_64_fold
      --attacks paper --out results/odcheck_k4_meshwm_general_64_fold
    num_meshes: 4
    messages_per_mesh: 4
    hd: 0.0535
    mrms: 0.0151
    l_cur: 0.0008
    bit_acc:
      attack_layers: 0.8303
      identity: 0.8799
      rotation: 0.5625
      gaussian_noise: 0.665
      smoothing: 0.877
      crop: 0.8613
    attack_layers_per_file:
      goathead: 0.8703
      koala_low_resolution: 0.9016
      sword: 0.6477
      wingnut: 0.9016
  real_folded_faces:
    command: python scripts/network_distortion.py --ckpt_path meshwm_general_64_fold --render --out results/network_distortion_meshwm_general_64_fold/distortion.json
    measure: faces whose normal turns by more than 90 degrees, one message
    per_file:
      armadillo_remeshed:
        faces: 29170
        folded: 87
        fraction: 0.00298
        normal_change_mean_deg: 5.9
        normal_change_p99_deg: 30.9
      skull:
        faces: 100002
        folded: 1488
        fraction: 0.01488
        normal_change_mean_deg: 9.0
        normal_change_p99_deg: 149.2
      smpl_hand_lowres:
        faces: 1602
        folded: 37
        fraction: 0.0231
        normal_change_mean_deg: 14.06
        normal_change_p99_deg: 150.7
      smpl_human_man:
        faces: 13776
        folded: 156
        fraction: 0.01132
        normal_change_mean_deg: 8.61
        normal_change_p99_deg: 102.9
      spot:
        faces: 5856
        folded: 63
        fraction: 0.01076
        normal_change_mean_deg: 6.52
        normal_change_p99_deg: 99.7
source:
  checkpoint: last.ckpt
  epoch: 6
  global_step: 859
  lightning_version: 2.6.6
