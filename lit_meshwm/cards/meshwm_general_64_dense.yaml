name: meshwm_general_64_dense
description: 'General model, dense: meshwm_general_64 fine-tuned for 100 min on procedural meshes of 500-20000 vertices
  with the matched readout; network alone, one pass: 87.13 % on the five real meshes (4 messages each), 95.31 %
  on the real SMPL hand, 87.43 % on the procedural test split; the API default stays meshwm_general_64'
checkpoint: meshwm_general_64_dense.pt
sha256: 471d5bfe4e60688b46e514594b71bc074c712c927b9d0ac34f303eb576630175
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
  command: OMP_NUM_THREADS=2 python -m lit_meshwm fit --config conf/general.yaml --config conf/recipes/hand_fast.yaml
    --model.init_args.extractor.init_args.readout=matched --model.init_args.init_from=meshwm_general_64 --model.init_args.warmup_steps=0
    --model.init_args.optimizer.init_args.lr=3e-4 --data.init_args.min_vertices=500 --data.init_args.max_vertices=20000
    --data.init_args.num_val=50 --trainer.max_time 00:01:00:00 --trainer.default_root_dir runs/dense --trainer.logger
    lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir runs/dense --trainer.logger.name dense --trainer.log_every_n_steps
    10 && (the same with --model.init_args.loss.init_args.w_curvature=3.0 --trainer.max_time 00:01:40:00 --ckpt_path
    runs/dense/dense/version_0/checkpoints/last.ckpt)
  data: 'procedural general corpus (lit_meshwm.data.procedural.shapes: 11 families, 500-20000 vertices log-uniform,
    random orientations), 2000 train meshes, seed 0'
  time: 100 min by Lightning's Timer (60 min, then resumed to 100 min with w_curvature 3), from meshwm_general_64's
    weights; the final weights (last.ckpt)
  hardware: 2 CPU cores, 2 torch threads (OMP_NUM_THREADS=2), evaluations beside it part of the time; no GPU
  per_epoch_metrics: docs/runs/meshwm_general_64_dense_metrics.csv
metrics:
  hd: 0.05805459600152773
  hd_vertex: 0.06107414446890525
  mrms: 0.01751432618408174
  l_cur: 0.1649362819501687
  snr_db: 21.84647911330601
  bit_acc:
    attack_layers: 0.8743124999999999
    identity: 0.93953125
    rotation: 0.606875
    gaussian_noise: 0.71109375
    smoothing: 0.93359375
    crop: 0.9115625
  evaluated_on: conf/general.yaml test split (100 procedural meshes), python -m lit_meshwm evaluate, seed 0
  real_meshes:
    command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_general_64_dense
      --attacks paper --out results/real5_k4_meshwm_general_64_dense
    num_meshes: 5
    messages_per_mesh: 4
    hd: 0.0605
    mrms: 0.0165
    l_cur: 0.0807
    bit_acc:
      attack_layers: 0.8713
      identity: 0.9281
      rotation: 0.6414
      gaussian_noise: 0.6305
      smoothing: 0.9227
      crop: 0.9039
    attack_layers_per_file:
      armadillo_remeshed: 0.8102
      skull: 0.8383
      smpl_hand_lowres: 0.9555
      smpl_human_man: 0.8492
      spot: 0.9031
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path
        meshwm_general_64_dense --attacks paper --out results/smpl_hand_k10_meshwm_general_64_dense
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.053
      mrms: 0.0157
      l_cur: 0.2043
      bit_acc:
        attack_layers: 0.9531
        identity: 0.9828
        rotation: 0.7688
        gaussian_noise: 0.7578
        smoothing: 0.9828
        crop: 0.9313
    strength_0.0235:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_general_64_dense
        --strength 0.0235 --attacks paper --out results/real5_k4_meshwm_general_64_dense_s0.0235
      num_meshes: 5
      messages_per_mesh: 4
      hd: 0.048
      mrms: 0.013
      l_cur: 0.0515
      bit_acc:
        attack_layers: 0.8577
        identity: 0.9203
        rotation: 0.6375
        gaussian_noise: 0.6023
        smoothing: 0.9086
        crop: 0.8906
      strength: 0.0235
      attack_layers_per_file:
        armadillo_remeshed: 0.7836
        skull: 0.8227
        smpl_hand_lowres: 0.9445
        smpl_human_man: 0.8492
        spot: 0.8883
    strength_0.0059:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_general_64_dense
        --strength 0.0059 --attacks paper --out results/real5_k4_meshwm_general_64_dense_s0.0059
      num_meshes: 5
      messages_per_mesh: 4
      hd: 0.0122
      mrms: 0.0033
      l_cur: 0.0037
      bit_acc:
        attack_layers: 0.6572
        identity: 0.6883
        rotation: 0.5586
        gaussian_noise: 0.5344
        smoothing: 0.6828
        crop: 0.6727
      strength: 0.0059
      attack_layers_per_file:
        armadillo_remeshed: 0.5977
        skull: 0.6328
        smpl_hand_lowres: 0.725
        smpl_human_man: 0.6789
        spot: 0.6516
  note: 'network alone, one pass, the paper''s protocol; real_meshes: the five real meshes of ../shared/meshes;
    the rest is the procedural test split. The API (load) was not measured with this card: its default stays meshwm_general_64'
source:
  checkpoint: last.ckpt
  epoch: 16
  global_step: 2010
  lightning_version: 2.6.6
