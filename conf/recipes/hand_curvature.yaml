# Stage 2 of the fast recipe: a short fine-tune that brings the curvature change l_cur down to the
# paper's level while the message stays readable. Start it from a stage-1 run of conf/recipes/hand_fast.yaml
# (init_from restores the embedder and extractor weights, no optimiser state); compose after the recipe:
#   python -m lit_meshwm fit --config conf/hand.yaml --config conf/recipes/hand_fast.yaml \
#       --config conf/recipes/hand_curvature.yaml --model.init_args.init_from STAGE1.ckpt --trainer.max_time 00:00:15:00
# Why it works (docs/training.md): the stage-1 network already cancels most of the curvature change of
# its normal displacement with its tangential one; a strong hinge on l_cur above the budget finishes
# the job within a few hundred steps, at a small cost in bits. Measured on the Hand stand-in.
model:
  init_args:
    loss:
      init_args: {w_curvature: 20.0, curvature_budget: 0.002}
    optimizer:
      class_path: torch.optim.Adam
      init_args: {lr: 3.0e-4}
    warmup_steps: 0
