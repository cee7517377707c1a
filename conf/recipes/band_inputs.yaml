# Overlay: both sub-networks see no coordinates. In place of xyz they get the uniform Laplacian coordinates
# (world components, as "xyz+laplacian" has them) and 12 rotation-invariant scalars of four smoothing bands
# S^a x - S^b x, (a, b) in (0, 1), (1, 4), (4, 16), (16, 48) (lit_meshwm.models.features.band_scalars).
# Vectors stay on the world axes. Measured (docs/training.md, "Inputs without coordinates"): a card's
# weights lose rotation through its coordinate input alone, so these networks read a mesh turned by the
# paper's +-15 deg about as well as the unturned one (not at any angle: the Laplacian input and the
# output vectors still turn). Beyond the paper; it trains from scratch or from a card through
# scripts/transplant_inputs.py. Compose after the fast recipe, e.g.
#   --config conf/general.yaml --config conf/recipes/hand_fast.yaml --config conf/recipes/matched_readout.yaml \
#       --config conf/recipes/band_inputs.yaml
model:
  init_args:
    embedder:
      init_args: {input_features: laplacian+bands}
    extractor:
      init_args: {input_features: laplacian+bands}
