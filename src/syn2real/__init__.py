"""syn2real: Synthetic-to-Real self-supervised robust depth estimation (CVPR 2025) as a reproducible pipeline."""

__version__ = "0.1.0"
