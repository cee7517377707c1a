# `make demo`: a short schedule on top of conf/hand.yaml + conf/recipes/hand_fast.yaml that fits
# 2 CPU cores in well under 15 minutes (training stops after max_time, then validates and reports).
data:
  init_args: {batch_size: 16}
trainer:
  max_epochs: 1000
  max_time: "00:00:10:00"
  default_root_dir: runs/demo
  logger:
    class_path: lightning.pytorch.loggers.WandbLogger
    init_args: {project: lit_meshwm, name: demo, save_dir: runs/demo, offline: true}
