name: meshwm_asiadragon_64_fem
description: 'Asiadragon model fine-tuned on FEM frames of the real tet mesh: 95.42
  % under the attack layers on 100 FEM test frames at MRMS 0.0082, l_cur 0.0041 in
  one pass; 99.54 % at MRMS 0.0075, l_cur 0.00073 with 100 informed steps on 50 (paper:
  95.22 %, 0.014, 0.001)'
checkpoint: meshwm_asiadragon_64_fem.pt
sha256: 6be92953bcd348cb935f0ed86d1af558c96b973284613ce060265b858141bc57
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
    --config conf/recipes/hand_fast.yaml --data.init_args.batch_size=16 --model.init_args.init_from=meshwm_asiadragon_64_lcur
    --trainer.max_time 00:00:32:00 --trainer.default_root_dir runs/dragon_fem2 --trainer.logger
    lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir runs/dragon_fem2
    --trainer.logger.name stage1 && OMP_NUM_THREADS=1 python -m lit_meshwm fit --config
    conf/asiadragon.yaml --config conf/recipes/hand_fast.yaml --config conf/recipes/hand_curvature.yaml
    --data.init_args.batch_size=16 --model.init_args.init_from=runs/dragon_fem2/stage1/version_0/checkpoints/last.ckpt
    --model.init_args.loss.init_args.curvature_budget=0.001 --model.init_args.optimizer.init_args.lr=1e-4
    --trainer.max_time 00:00:15:00 --trainer.default_root_dir runs/dragon_fem2 --trainer.logger
    lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir runs/dragon_fem2
    --trainer.logger.name stage2
  data: 'FEM frames of the real Vega asianDragon.veg tet mesh (959 vertices, 2591
    tets, 10364 faces; Stanford dragon, research use, see lit_meshwm/data/assets/asiandragon/LICENSE.txt)
    simulated by lit_meshwm.data.fem: 7503 train frames, seed 0 (not Zhou et al.''s
    frames)'
  time: '47 min: stage 1 32 min (2312 optimizer steps of 16 meshes) fine-tuned from
    meshwm_asiadragon_64_lcur, stage 2 15 min (1052 steps) from stage 1''s last weights;
    the final stage-2 weights'
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), no GPU
  per_epoch_metrics: docs/runs/meshwm_asiadragon_64_fem_metrics.csv
metrics:
  hd: 0.044413685456784896
  hd_vertex: 0.04587631446741022
  mrms: 0.008220660190990346
  l_cur: 0.004055058679621203
  snr_db: 20.298694609128805
  bit_acc:
    attack_layers: 0.9541562499999999
    identity: 0.99765625
    rotation: 0.9109375
    gaussian_noise: 0.6125
    smoothing: 0.99359375
    crop: 0.945
  evaluated_on: conf/asiadragon.yaml test split (100 fem meshes), python -m lit_meshwm
    evaluate, seed 0
  real_meshes:
  # network alone, one pass, the paper's protocol, on real meshes (armadillo_remeshed.obj, skull.obj,
  # smpl_hand_lowres.obj, smpl_human_man.obj, spot.obj); not stand-in data. Trained on FEM frames
  # of the one real Asiadragon tet mesh, this card reads at chance on other shapes (docs/training.md)
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path meshwm_asiadragon_64_fem --attacks paper --out results/smpl_hand_k10_meshwm_asiadragon_64_fem
      num_meshes: 1
      messages_per_mesh: 10
      hd: 0.0407
      mrms: 0.0149
      l_cur: 0.0034
      bit_acc: {attack_layers: 0.5147, identity: 0.5125, rotation: 0.5062, gaussian_noise: 0.5188, smoothing: 0.5125, crop: 0.5078}
    five_meshes_4_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_asiadragon_64_fem --attacks paper --out results/real5_k4_meshwm_asiadragon_64_fem
      num_meshes: 5
      messages_per_mesh: 4
      hd: 0.0407
      mrms: 0.0159
      l_cur: 0.0026
      bit_acc: {attack_layers: 0.4895, identity: 0.4922, rotation: 0.4977, gaussian_noise: 0.4914, smoothing: 0.4906, crop: 0.4938}
      attack_layers_per_file: {armadillo_remeshed: 0.5281, skull: 0.5359, smpl_hand_lowres: 0.4367, smpl_human_man: 0.4461, spot: 0.5008}
source:
  checkpoint: last.ckpt
  epoch: 2
  global_step: 1053
  lightning_version: 2.6.6
