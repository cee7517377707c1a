# Overlay: the extractor adds a matched filter against band-pass coordinates S^a x - S^b x (S: the neighbour
# mean) to the Laplacian one (MeshExtractor's correlate="laplacian+band"). White noise lands mostly in the
# Laplacian band, the learned displacements mostly in the lower bands (scripts/band_probe.py). init_from a
# card trained without it starts the band filter from the card's Laplacian weights at zero gain, so the
# fine-tune starts from the card's own logits. Compose after the recipe:
#   --config conf/general.yaml --config conf/recipes/hand_fast.yaml --config conf/recipes/band_readout.yaml \
#       --model.init_args.init_from=meshwm_general_64
model:
  init_args:
    extractor:
      init_args: {correlate: laplacian+band, band_steps: [[1, 4], [4, 16]]}
