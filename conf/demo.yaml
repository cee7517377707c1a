# `make demo`: a short schedule on top of conf/hand.yaml that fits 2 CPU cores in minutes.
data:
  init_args: {batch_size: 32}
trainer:
  max_epochs: 1000
  max_time: "00:00:09:00"
