# Seconds on a CPU: a narrow network on deformed icospheres (162 vertices). For tests and bug reports.
seed_everything: 0
model:
  class_path: lit_meshwm.training.system.LitMeshWatermark
  init_args:
    embedder:
      class_path: lit_meshwm.models.MeshEmbedder
      init_args: {num_bits: 16, hidden_channels: 16, num_blocks: 2, num_agg_blocks: 1, residual: true}
    extractor:
      class_path: lit_meshwm.models.MeshExtractor
      init_args: {num_bits: 16, hidden_channels: 16, num_blocks: 2}
    loss:
      class_path: lit_meshwm.losses.WatermarkLoss
      init_args: {msg_loss: bce}
    optimizer:
      class_path: torch.optim.Adam
      init_args: {lr: 1.0e-3}
data:
  class_path: lit_meshwm.data.SyntheticMeshDataModule
  init_args: {shape: icosphere, subdivisions: 2, num_train: 32, num_val: 8, num_test: 8, batch_size: 8}
trainer:
  accelerator: cpu
  devices: 1
  max_epochs: 2
  log_every_n_steps: 1
  default_root_dir: runs/debug
  logger:
    class_path: lightning.pytorch.loggers.CSVLogger
    init_args: {save_dir: runs/debug}
  callbacks:
    - class_path: lit_meshwm.training.callbacks.ModelCheckpoint
      init_args: {monitor: val/bit_acc, mode: max, save_last: true}
    - class_path: lit_meshwm.training.callbacks.FitSummary
