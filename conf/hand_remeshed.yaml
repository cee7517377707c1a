# The paper's remeshed Hand (Wang et al., Sec. 4.5 and supplement): every Hand shape remeshed
# independently to 1024 vertices, so every mesh has its own topology (a non-template set); model,
# loss, attack layers, optimizer and trainer of conf/hand.yaml, batch 600.
# Data: the Hand source of conf/hand.yaml (real with --data.init_args.root DIR, else the stand-in),
# remeshed once (subdivision + quadric decimation to exactly 1024 vertices) and cached under
# data/hand_remeshed. Note: on a CPU lower the batch, e.g. --data.init_args.batch_size 32.
seed_everything: 0
model:
  class_path: lit_meshwm.training.system.LitMeshWatermark
  init_args:
    embedder:
      class_path: lit_meshwm.models.MeshEmbedder
      init_args: {num_bits: 64, hidden_channels: 64, num_blocks: 5, num_agg_blocks: 2, degree_norm: true, batch_norm: true, residual: false}
    extractor:
      class_path: lit_meshwm.models.MeshExtractor
      init_args: {num_bits: 64, hidden_channels: 64, num_blocks: 5, degree_norm: true, batch_norm: true}
    attacks:
      - class_path: lit_meshwm.attacks.Identity
      - class_path: lit_meshwm.attacks.Rotation
        init_args: {degrees: [0.0, 15.0]}
      - class_path: lit_meshwm.attacks.GaussianNoise
        init_args: {std: [0.0, 0.03]}
      - class_path: lit_meshwm.attacks.LaplacianSmoothing
        init_args: {alpha: [0.0, 0.2]}
      - class_path: lit_meshwm.attacks.Cropping
        init_args: {keep: [0.8, 1.0]}
    loss:
      class_path: lit_meshwm.losses.WatermarkLoss
      init_args: {w_msg: 1.0, w_curvature: 1.0, w_vertex: 5.0, msg_loss: mse}
    optimizer:
      class_path: torch.optim.Adam
      init_args: {lr: 1.0e-4}
data:
  class_path: lit_meshwm.data.datamodules.RemeshedDataModule
  init_args: {source: hand, target_vertices: 1024, root: null, template: null, split_file: null, num_train: 1554, num_val: 50, num_test: 50, batch_size: 600, num_workers: 0, seed: 0}
trainer:
  accelerator: auto
  devices: auto
  max_epochs: 1000
  log_every_n_steps: 1
  default_root_dir: runs/hand_remeshed
  logger:
    class_path: lightning.pytorch.loggers.WandbLogger
    init_args: {project: lit_meshwm, name: hand_remeshed, save_dir: runs/hand_remeshed, offline: true}
  callbacks:
    - class_path: lit_meshwm.training.callbacks.ModelCheckpoint
      init_args: {monitor: val/bit_acc, mode: max, save_last: true, filename: "best-{epoch}-{step}"}
    - class_path: lit_meshwm.training.callbacks.FitSummary
