# The fast recipe (overlay on conf/hand.yaml or conf/asiadragon.yaml): what we measured to learn faster
# on 2 CPU cores. Changes against the paper (see docs/training.md):
#  - embedder predicts a displacement that is linear in the message signs (one learned carrier field per
#    bit, "carrier"), rescaled per mesh to a fixed vertex RMS (displacement_rms: a hard distortion budget
#    in place of the vertex-loss weight);
#  - the extractor adds a correlation readout (per bit, learned per-vertex weights against the Laplacian
#    coordinates) to its pooled MLP;
#  - both sub-networks also see uniform Laplacian coordinates (pos - mean of neighbours);
#  - BCE on logits instead of the MSE message loss; Adam lr 1e-3 instead of 1e-4;
#  - the first warmup_steps optimizer steps run without attack layers.
model:
  init_args:
    embedder:
      init_args: {residual: true, message_mode: carrier, input_features: xyz+laplacian, displacement_rms: 0.03}
    extractor:
      init_args: {input_features: xyz+laplacian, readout: correlation}
    loss:
      init_args: {msg_loss: bce, w_vertex: 1.0}
    optimizer:
      class_path: torch.optim.Adam
      init_args: {lr: 1.0e-3}
    warmup_steps: 100
