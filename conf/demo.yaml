# `make demo`: a short schedule on top of conf/hand.yaml + conf/recipes/hand_fast.yaml. A fixed budget of
# optimizer steps (not wall time), so every machine trains the same model: a slower or busier one takes
# longer, with the same accuracy. StepBudget picks the torch thread count (the idle cores) and prints an ETA.
data:
  init_args: {batch_size: 16}
trainer:
  max_epochs: null
  max_steps: 1200
  default_root_dir: runs/demo
  logger:
    class_path: lightning.pytorch.loggers.WandbLogger
    init_args: {project: lit_meshwm, name: demo, save_dir: runs/demo, offline: true}
  callbacks:
    - class_path: lit_meshwm.callbacks.ModelCheckpoint
      init_args: {monitor: val/bit_acc, mode: max, save_last: true, filename: "best-{epoch}-{step}"}
    - class_path: lit_meshwm.callbacks.FitSummary
    - class_path: lit_meshwm.callbacks.StepBudget
      init_args: {threads: auto, every_n_steps: 100}
