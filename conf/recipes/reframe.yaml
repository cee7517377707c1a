# Overlay: the extractor reads every attacked mesh in its own unit cube (bounding box), as the user API
# reads a mesh it is given (it cannot know the frame of the original): a crop is enlarged and re-centred,
# a noisy mesh's box grows. Without it, training and `evaluate` read a crop in the original's frame.
# Compose after the recipe:
#   --config conf/general.yaml --config conf/recipes/hand_fast.yaml --config conf/recipes/reframe.yaml
model:
  init_args:
    reframe_attacked: true
