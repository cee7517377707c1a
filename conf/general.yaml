# A general watermarking model: the model, loss, attack layers and optimizer of conf/hand.yaml (the
# paper's), trained on a diverse PROCEDURAL corpus instead of one shape class, so that it watermarks
# meshes it has never seen (a cow, a skull, a body, an armadillo). Data: lit_meshwm.data.procedural.shapes —
# 11 families (blobs, ellipsoids, superquadrics, tori, genus 1-5 implicit surfaces, capsule
# creatures, terrains, cut spheres / caps, open tubes, the Hand and Asiadragon stand-ins and their
# remeshed variants), open and closed, 500-5000 vertices, every mesh its own topology; generated
# once (about 1-2 minutes on one core) and cached under data/general.
# `python -m lit_meshwm data describe --config conf/general.yaml` lists the families and sizes.
# Batch 16: meshes are up to 5000 vertices (the paper's Hand batch is 600 meshes of 778).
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
  class_path: lit_meshwm.data.general.GeneralMeshDataModule
  init_args: {families: null, num_train: 2000, num_val: 100, num_test: 100, min_vertices: 500, max_vertices: 5000, cache_dir: null, batch_size: 16, num_workers: 0, seed: 0}
trainer:
  accelerator: auto
  devices: auto
  max_epochs: 1000
  log_every_n_steps: 1
  default_root_dir: runs/general
  logger:
    class_path: lightning.pytorch.loggers.WandbLogger
    init_args: {project: lit_meshwm, name: general, save_dir: runs/general, offline: true}
  callbacks:
    - class_path: lit_meshwm.training.callbacks.ModelCheckpoint
      init_args: {monitor: val/bit_acc, mode: max, save_last: true, filename: "best-{epoch}-{step}"}
    - class_path: lit_meshwm.training.callbacks.FitSummary
