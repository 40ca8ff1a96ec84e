"""One training loop (`loop.fit`) and one objective per training stage (`objectives.day|sa|ra`)."""
