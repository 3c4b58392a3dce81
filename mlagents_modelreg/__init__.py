"""Transfer RL across observation spaces via model-based regularization, for ML-Agents."""

__version__ = "0.1.0"
