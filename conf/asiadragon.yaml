# The paper's Asiadragon experiment (Wang et al., Sec. 4): the model, loss, attack layers, optimizer
# and trainer of conf/hand.yaml (L = 64 bits, Adam lr 1e-4), batch 400, 7503 train / 500 test.
# Data: FEM deformations of one tet mesh (959 vertices; graph = every tet edge, faces = 4 triangles
# per tet). Real data with --data.init_args.root DIR (Zhou et al.'s train.npy / test.npy / eval.npy
# + sample.veg or sample_tet.obj, a .veg template + frames, or a folder of meshes), else (source: fem)
# finite-element frames of the real Vega asianDragon.veg (959 vertices, 2591 tets; shipped in
# lit_meshwm/data/assets/asiandragon), simulated by lit_meshwm.data.fem (7503 / 100 / 500 frames,
# built once, a few minutes on one core, cached under data/asiadragon; see docs/asiadragon.md).
# --data.init_args.source standin gives the procedural stand-in dragon instead.
# Note: batch 400 is the paper's (two GPUs); on a CPU lower it, e.g. --data.init_args.batch_size 32.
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
  class_path: lit_meshwm.data.datamodules.AsiadragonDataModule
  init_args: {root: null, template: null, split_file: null, num_train: 7503, num_val: 100, num_test: 500, batch_size: 400, num_workers: 0, seed: 0, source: fem}
trainer:
  accelerator: auto
  devices: auto
  max_epochs: 1000
  log_every_n_steps: 1
  default_root_dir: runs/asiadragon
  logger:
    class_path: lightning.pytorch.loggers.WandbLogger
    init_args: {project: lit_meshwm, name: asiadragon, save_dir: runs/asiadragon, offline: true}
  callbacks:
    - class_path: lit_meshwm.training.callbacks.ModelCheckpoint
      init_args: {monitor: val/bit_acc, mode: max, save_last: true, filename: "best-{epoch}-{step}"}
    - class_path: lit_meshwm.training.callbacks.FitSummary
