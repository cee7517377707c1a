# Overlay: both sub-networks see only rotation-invariant per-vertex scalars and place / read every vector in
# an orthonormal frame of each vertex that turns with the mesh (the radius direction, the part of a smooth
# band S^8 x - S^32 x orthogonal to it, and their cross product: lit_meshwm.geometry.frame.local_frame).
# Embedding is then exactly equivariant and extraction exactly invariant to rotation and translation
# (extraction also to uniform scaling), at any angle, with no canonical frame that a crop or a symmetric
# shape could flip (conf/recipes/principal_frame.yaml). Beyond the paper; it trains from scratch (its
# weights do not match a world-frame card's). Measured on the Hand stand-in, it learns more slowly than
# world coordinates (docs/training.md, "Vectors in each vertex's own frame"). Compose after the fast
# recipe, e.g.
#   --config conf/general.yaml --config conf/recipes/hand_fast.yaml --config conf/recipes/matched_readout.yaml \
#       --config conf/recipes/hand_connectivity.yaml --config conf/recipes/local_frame.yaml
model:
  init_args:
    embedder:
      init_args: {frame: local, input_features: invariant}
    extractor:
      init_args: {frame: local, input_features: invariant}
