# Overlay: the extractor reads its Laplacian matched filter alone, scaled but not shifted (MeshExtractor's
# readout="matched": no MLP term, no per-bit shift), so a bit's sign is its correlation's whatever the mesh's
# vertex density. The correlation of a smooth displacement shrinks about 5x from 800 to 7k-50k vertices, and
# the "correlation" readout's fixed shift and MLP term then decide bits (docs/training.md, "Density").
# It has the "correlation" readout's weights, so init_from any card of the fast recipe. Compose after it:
#   --config conf/general.yaml --config conf/recipes/hand_fast.yaml --config conf/recipes/matched_readout.yaml \
#       --model.init_args.init_from=meshwm_general_64
model:
  init_args:
    extractor:
      init_args: {readout: matched}
