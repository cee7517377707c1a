name: meshwm_hand_64_fold
description: 'Hand model for the paper''s protocol with few folded faces: meshwm_hand_64_null fine-tuned 60 min with the fold term (WatermarkLoss
  w_fold=4) through the curvature-null projection on remeshed Hand stand-ins; network alone, one pass, strength 0.032, 8 projection
  steps: 93.31 % on the real SMPL hand at MRMS 0.0157 and l_cur 0.0000 (10 messages), 83.06 % on the five real meshes, 90.78 % on the
  stand-in test split. It folds 0.14-1.69 % of the real meshes'' faces (meshwm_hand_64_null: 1.5-9.8 %); a few creases remain on the
  palm: not for assets, whose default is the invisible budget'
checkpoint: meshwm_hand_64_fold.pt
sha256: 7b15efac6fb65a0b454a91dfddd096634ad2f7073f7f2d711ab013a5f61b3ea9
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
      displacement_rms: 0.032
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
    --config conf/recipes/hand_connectivity.yaml --model.init_args.init_from=meshwm_hand_64_null --model.init_args.warmup_steps=0 --model.init_args.freeze_norm_stats=true
    --model.init_args.optimizer.init_args.lr=3e-4 --model.init_args.loss.init_args.w_curvature=3.0 --model.init_args.loss.init_args.w_fold=4.0
    --model.init_args.embedder.init_args.curvature_null=4 --model.init_args.embedder.init_args.curvature_null_iters=40 --model.init_args.embedder.init_args.displacement_rms=0.04
    --trainer.max_time 00:01:00:00 --trainer.default_root_dir runs/handfold4 --trainer.logger lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir
    runs/handfold4 --trainer.logger.name handfold4 --trainer.log_every_n_steps 10 (the card then sets displacement_rms 0.032 and curvature_null
    8 for inference)
  data: 'procedural Hand stand-in alone (the general corpus''s hand family, lit_meshwm.data.procedural.shapes: random poses and orientations,
    40 % at the stand-in''s 778-vertex connectivity, the rest remeshed to 500-3000 vertices), 2000 train meshes, seed 0; no real mesh'
  time: 60 min by Lightning's Timer (2515 steps of 16 meshes), from meshwm_hand_64_null's weights; the final weights (last.ckpt)
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), a second training on the other core; no GPU
  per_epoch_metrics: docs/runs/meshwm_hand_64_fold_metrics.csv
metrics:
  hd: 0.08064550305631574
  hd_vertex: 0.08156085009977784
  mrms: 0.014762041213931758
  l_cur: 6.022720472208788e-09
  snr_db: 20.42302948796703
  bit_acc:
    attack_layers: 0.9078125
    identity: 0.9540625
    rotation: 0.6721875
    gaussian_noise: 0.8028125
    smoothing: 0.9521875
    crop: 0.9203125
  evaluated_on: conf/hand.yaml test split (50 stand-in meshes), python -m lit_meshwm evaluate, seed 0
  real_meshes:
    command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_hand_64_fold --attacks paper --out
      results/real5_k4_meshwm_hand_64_fold
    num_meshes: 5
    messages_per_mesh: 4
    hd: 0.0652
    mrms: 0.0163
    l_cur: 0.0003
    bit_acc:
      attack_layers: 0.8306
      identity: 0.8789
      rotation: 0.6789
      gaussian_noise: 0.6406
      smoothing: 0.8727
      crop: 0.8547
    curvature_null: 8
    attack_layers_per_file:
      armadillo_remeshed: 0.843
      skull: 0.7227
      smpl_hand_lowres: 0.9164
      smpl_human_man: 0.8578
      spot: 0.8133
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_hand_64_fold
        --attacks paper --out results/smpl_hand_k10_meshwm_hand_64_fold
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.0704
      mrms: 0.0157
      l_cur: 0.0
      bit_acc:
        attack_layers: 0.9331
        identity: 0.9531
        rotation: 0.7719
        gaussian_noise: 0.7766
        smoothing: 0.9531
        crop: 0.9109
      curvature_null: 8
  real_folded_faces:
    command: python scripts/network_distortion.py --ckpt_path meshwm_hand_64_fold --render --out results/network_distortion_meshwm_hand_64_fold/distortion.json
    measure: faces whose normal turns by more than 90 degrees, one message
    per_file:
      armadillo_remeshed:
        faces: 29170
        folded: 42
        fraction: 0.00144
        normal_change_mean_deg: 4.32
        normal_change_p99_deg: 20.2
      skull:
        faces: 100002
        folded: 744
        fraction: 0.00744
        normal_change_mean_deg: 5.57
        normal_change_p99_deg: 32.7
      smpl_hand_lowres:
        faces: 1602
        folded: 27
        fraction: 0.01685
        normal_change_mean_deg: 11.57
        normal_change_p99_deg: 143.4
      smpl_human_man:
        faces: 13776
        folded: 66
        fraction: 0.00479
        normal_change_mean_deg: 6.14
        normal_change_p99_deg: 36.4
      spot:
        faces: 5856
        folded: 24
        fraction: 0.0041
        normal_change_mean_deg: 4.11
        normal_change_p99_deg: 20.5
source:
  checkpoint: last.ckpt
  epoch: 20
  global_step: 2515
  lightning_version: 2.6.6
