name: meshwm_general_64
description: 'General model (fine-tuned from the Hand model on the procedural corpus
  for 467 min): 84.4 % of the bits under the attack layers in one network pass on
  unseen procedural meshes; through the API (informed embedding, rotation search)
  see docs/embedding.md'
checkpoint: meshwm_general_64.pt
sha256: 2397e9e36e1f5c8b5ab677f1916eda12b4f421978fd6aae46b3270288bd16d4d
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
  command: 'OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/general.yaml
    --config conf/recipes/hand_fast.yaml --model.init_args.init_from=<meshwm_hand_64
    run, step 2328 checkpoint> --trainer.max_time 00:00:30:00 --trainer.default_root_dir
    runs/general_ft --trainer.logger lightning.pytorch.loggers.CSVLogger --trainer.logger.save_dir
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
    && OMP_NUM_THREADS=1 python -m lit_meshwm fit --config conf/general.yaml --config
    conf/recipes/hand_fast.yaml --config conf/recipes/reframe.yaml --trainer.max_time
    00:08:20:00 --trainer.default_root_dir runs/general_ft --trainer.logger lightning.pytorch.loggers.CSVLogger
    --trainer.logger.save_dir runs/general_ft --trainer.logger.name general_ft --trainer.log_every_n_steps
    10 --ckpt_path runs/general_ft/general_ft/version_4/checkpoints/last.ckpt  # stopped
    by hand at step 20624'
  data: 'procedural general corpus (lit_meshwm.data.procedural.shapes: 11 families, 500-5000
    vertices, random orientations), 2000 train meshes, seed 0'
  time: '467 min of fine-tuning by Lightning''s Timer (20624 optimizer steps of 16
    meshes), from the Hand model after 2328 steps (24 min): 30 min, resumed from that
    run''s last.ckpt (which, written before the ModelCheckpoint fix, held its step-1250
    weights) to 88 min, then resumed from each run''s last.ckpt to 195, 300 and 410
    min, then with conf/recipes/reframe.yaml (attacked meshes read in their own unit
    cube, as the API reads them) to 467 min; the weights at that point'
  hardware: 2 CPU cores, 1 torch thread (OMP_NUM_THREADS=1), the other core running
    other work; no GPU
  per_epoch_metrics: docs/runs/meshwm_general_64_metrics.csv
metrics:
  hd: 0.052197185678248055
  hd_vertex: 0.05498642496870608
  mrms: 0.017498215269399316
  l_cur: 0.08431566709383759
  snr_db: 21.846407073905024
  bit_acc:
    attack_layers: 0.84409375
    identity: 0.91328125
    rotation: 0.6346875
    gaussian_noise: 0.58390625
    smoothing: 0.9071875
    crop: 0.88515625
  evaluated_on: conf/general.yaml test split (100 procedural meshes), python -m lit_meshwm
    evaluate, seed 0
  informed_embedding:
  # the same networks with the API's default embedding: the embedder's displacement refined for
  # 100 Adam steps against the fixed extractor (lit_meshwm.watermark.refine); extraction unchanged, blind, one pose
    command: python -m lit_meshwm evaluate --config conf/general.yaml --ckpt_path meshwm_general_64 --attacks
      paper --refine 100 --out DIR
    hd: 0.056720616350345636
    mrms: 0.013030535136832477
    l_cur: 0.004563063010882605
    bit_acc:
      attack_layers: 0.9580624999999999
      identity: 0.99921875
      rotation: 0.779375
      gaussian_noise: 0.64625
      smoothing: 0.9990625
      crop: 0.99421875
    hardest_settings:
      rotation_30: 0.63546875
      gaussian_noise_0.03: 0.64625
      smoothing_0.8: 0.83328125
      crop_0.3: 0.790625
    embed_s: 1.85
    embed_s_note: median per mesh, one torch thread, the other core busy (one pass 0.01 s)
  real_meshes:
  # network alone, one pass, the paper's protocol, on real meshes (armadillo_remeshed.obj, skull.obj, smpl_hand_lowres.obj, smpl_human_man.obj, spot.obj); not stand-in data
    command: python -m lit_meshwm evaluate --meshes ../shared/meshes --ckpt_path meshwm_general_64 --attacks
      paper --out results/real_meshes_general_64
    num_meshes: 5
    hd: 0.0471
    mrms: 0.0149
    l_cur: 0.0428
    bit_acc:
      attack_layers: 0.8294
      identity: 0.8969
      rotation: 0.6906
      gaussian_noise: 0.5500
      smoothing: 0.8781
      crop: 0.8500
    more_messages:
    # the same with --messages K: K messages per file, each with its own attack draws (one message is one
    # 64-bit draw per file, a noisy figure on five files)
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_general_64
        --attacks paper --out results/real5_k4_general_64
      messages_per_mesh: 4
      hd: 0.0541
      mrms: 0.0165
      l_cur: 0.0479
      bit_acc: {attack_layers: 0.8331, identity: 0.8977, rotation: 0.6781, gaussian_noise: 0.5461, smoothing: 0.8750,
        crop: 0.8656}
      attack_layers_per_file: {armadillo_remeshed: 0.8039, skull: 0.7758, smpl_hand_lowres: 0.9211,
        smpl_human_man: 0.8117, spot: 0.8531}
    smpl_hand_lowres_10_messages:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes/smpl_hand_lowres.obj --messages 10 --ckpt_path
        meshwm_general_64 --attacks paper --out results/smpl_hand_k10_meshwm_general_64
      hd: 0.0490
      mrms: 0.0149
      l_cur: 0.0976
      bit_acc: {attack_layers: 0.9219, identity: 0.9672, rotation: 0.7859, gaussian_noise: 0.6156, smoothing: 0.9531,
        crop: 0.9141}
    # the same card embedded at a lower displacement budget (no retraining): the accuracy at the paper's l_cur
    strength_0.015:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_general_64 --strength 0.015 --attacks paper --out results/real5_k4_general_64_s0.015
      num_meshes: 5
      messages_per_mesh: 4
      hd: 0.0275
      mrms: 0.0084
      l_cur: 0.0128
      bit_acc: {attack_layers: 0.7428, identity: 0.7937, rotation: 0.6320, gaussian_noise: 0.5289, smoothing: 0.7781, crop: 0.7602}
      attack_layers_per_file: {armadillo_remeshed: 0.7109, skull: 0.7094, smpl_hand_lowres: 0.8180, smpl_human_man: 0.7273, spot: 0.7484}
    strength_0.0075:
      command: python -m lit_meshwm evaluate --meshes ../shared/meshes --messages 4 --ckpt_path meshwm_general_64 --strength 0.0075 --attacks paper --out results/real5_k4_general_64_s0.0075
      num_meshes: 5
      messages_per_mesh: 4
      hd: 0.0138
      mrms: 0.0042
      l_cur: 0.0033
      bit_acc: {attack_layers: 0.6384, identity: 0.6625, rotation: 0.5867, gaussian_noise: 0.5172, smoothing: 0.6672, crop: 0.6609}
      attack_layers_per_file: {armadillo_remeshed: 0.6305, skull: 0.6125, smpl_hand_lowres: 0.6703, smpl_human_man: 0.6398, spot: 0.6391}
source:
  checkpoint: reframe_step20k.ckpt
  epoch: 165
  global_step: 20624
  lightning_version: 2.6.6
