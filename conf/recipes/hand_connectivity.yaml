# Overlay on conf/general.yaml: a Hand model that is not tied to one connectivity. The data are the
# procedural Hand stand-in alone (the general corpus's "hand" family: random poses and orientations, 40 %
# kept at the stand-in's own 778-vertex connectivity, the others remeshed to 500-3000 vertices), so the
# model sees a new triangulation in most batches instead of learning one template's. It is still a
# PROCEDURAL stand-in; check a card against a real hand (../shared/meshes/smpl_hand_lowres.obj) with
# `evaluate --meshes`. Compose after the fast recipe, e.g.
#   --config conf/general.yaml --config conf/recipes/hand_fast.yaml --config conf/recipes/matched_readout.yaml \
#       --config conf/recipes/hand_connectivity.yaml --model.init_args.init_from=meshwm_general_64_dense
data:
  init_args: {families: [hand], num_train: 2000, num_val: 50, num_test: 100, min_vertices: 500, max_vertices: 3000}
trainer:
  default_root_dir: runs/hand_connectivity
