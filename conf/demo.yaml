# `make demo`: a short schedule on top of conf/hand.yaml + conf/recipes/hand_fast.yaml. A fixed budget of
# optimizer steps (not wall time), so every machine trains the same model: a slower or busier one takes
# longer, with the same accuracy. One torch thread: the thread count changes the order of float sums, and
# over 1200 steps that moved the attack-layer mix by 2.8 points (0.812 on one thread, 0.840 on two); one
# thread is also the fastest setting whenever anything else runs on a 2-core machine. StepBudget prints
# an ETA every 100 steps (threads: auto uses the idle cores instead, for speed over reproducibility).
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
    - class_path: lit_meshwm.training.callbacks.ModelCheckpoint
      init_args: {monitor: val/bit_acc, mode: max, save_last: true, filename: "best-{epoch}-{step}"}
    - class_path: lit_meshwm.training.callbacks.FitSummary
    - class_path: lit_meshwm.training.callbacks.StepBudget
      init_args: {threads: 1, every_n_steps: 100}
