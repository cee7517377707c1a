# Overlay: both sub-networks work in each mesh's principal frame (centroid, principal axes, unit RMS
# radius), so embedding and extraction are invariant to rotation, translation and scale. For corpora whose
# meshes come in arbitrary orientations (conf/general.yaml rotates every mesh at random): there, with world
# coordinates, the fast recipe stayed at chance for 250 steps. Compose after the recipe:
#   --config conf/general.yaml --config conf/recipes/hand_fast.yaml --config conf/recipes/principal_frame.yaml
model:
  init_args:
    embedder:
      init_args: {frame: principal}
    extractor:
      init_args: {frame: principal}
