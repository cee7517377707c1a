name: meshwm_hand_64_lcur
description: 'Hand stand-in model at the paper''s curvature change: the second fast
  recipe (45 min) plus the curvature stage conf/recipes/hand_curvature.yaml (15 min);
  95.2 % under the attack layers on the test split at MRMS 0.016 and l_cur 0.0028
  (the paper''s: 92.1 %, 0.018, 0.003)'
checkpoint: meshwm_hand_64_lcur.pt
sha256: 0363f91d347bd86e9b0b66a27a900490ee3b05272056552f13ca1c75c0ca4210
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
  command: OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/hand.yaml --config
    conf/recipes/hand_fast.yaml --data.init_args.batch_size=16 --trainer.max_time
    00:00:45:00 --trainer.default_root_dir runs/hand_v3 --trainer.logger lightning.pytorch.loggers.CSVLogger
    --trainer.logger.save_dir runs/hand_v3 --trainer.logger.name stage1 --trainer.log_every_n_steps
    10 && OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/hand.yaml --config
    conf/recipes/hand_fast.yaml --config conf/recipes/hand_curvature.yaml --data.init_args.batch_size=16
    --model.init_args.init_from=runs/hand_v3/stage1/version_0/checkpoints/last.ckpt
    --trainer.max_time 00:00:15:00 --trainer.default_root_dir runs/hand_v3 --trainer.logger
    lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir runs/hand_v3 --trainer.logger.name
    stage2 --trainer.log_every_n_steps 10
  data: procedural Hand stand-in (lit_meshwm.data.procedural.hand), 1554 train meshes,
    seed 0
  time: '60 min: stage 1 45 min (4820 optimizer steps of 16 meshes), stage 2 15 min
    (1742 steps) from stage 1''s last.ckpt, which (written before the ModelCheckpoint
    fix) held its validation-best weights of step 4462; the final stage-2 weights'
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), the other core running
    other trainings; no GPU
  per_epoch_metrics: docs/runs/meshwm_hand_64_lcur_metrics.csv
metrics:
  hd: 0.06848204006118844
  hd_vertex: 0.06964183079872695
  mrms: 0.015630996188776402
  l_cur: 0.0028041746828158447
  snr_db: 20.874443189286072
  bit_acc:
    attack_layers: 0.9520000000000001
    identity: 0.999375
    rotation: 0.8671875
    gaussian_noise: 0.595
    smoothing: 0.9903125
    crop: 0.9175
  evaluated_on: conf/hand.yaml test split (50 stand-in meshes), python -m lit_meshwm
    evaluate, seed 0
  informed_embedding:
    # the same networks with the API's default embedding: the embedder's displacement refined for
    # 100 Adam steps against the fixed extractor (lit_meshwm.watermark.refine); extraction unchanged, blind
    command: python -m lit_meshwm evaluate --config conf/hand.yaml --ckpt_path meshwm_hand_64_lcur --refine 100
      --out DIR
    hd: 0.06984090760150989
    mrms: 0.01216238978153603
    l_cur: 0.0023491113719982344
    bit_acc:
      attack_layers: 0.9869375000000001
      identity: 1.0
      rotation: 0.9434375
      gaussian_noise: 0.7121875
      smoothing: 1.0
      crop: 0.9834375
    hardest_settings:
      rotation_30: 0.63
      gaussian_noise_0.03: 0.7121875
      smoothing_0.8: 0.91375
      crop_0.3: 0.6334375
    embed_s: 2.39
    embed_s_note: median per mesh, one torch thread, the other core busy (one pass 0.01 s)
  real_meshes:
  # network alone, one pass, the paper's protocol, on real meshes (smpl_hand_lowres.obj); not stand-in data
    command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --ckpt_path meshwm_hand_64_lcur --attacks
      paper --out results/real_smpl_hand_hand_64_lcur
    num_meshes: 1
    hd: 0.0648
    mrms: 0.0168
    l_cur: 0.0097
    bit_acc:
      attack_layers: 0.5875
      identity: 0.5781
      rotation: 0.5625
      gaussian_noise: 0.5000
      smoothing: 0.5625
      crop: 0.5625
    more_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path
        meshwm_hand_64_lcur --attacks paper --out results/smpl_hand_k10_meshwm_hand_64_lcur
      messages_per_mesh: 10
      hd: 0.0626
      mrms: 0.0168
      l_cur: 0.0067
      bit_acc: {attack_layers: 0.5903, identity: 0.5969, rotation: 0.5484, gaussian_noise: 0.5484, smoothing: 0.5813,
        crop: 0.5719}
source:
  checkpoint: last.ckpt
  epoch: 17
  global_step: 1743
  lightning_version: 2.6.6
