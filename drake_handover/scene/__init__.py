"""The scene: the plant and its models, and the ground truth behind the metrics (the truth, the hands, why a run failed)."""
