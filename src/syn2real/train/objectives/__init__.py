"""Training objectives: objects with `trainable_parameters`, `train_mode`, `step`, `export` (see `base`)."""
